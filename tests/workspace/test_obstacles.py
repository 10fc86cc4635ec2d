"""Obstacles (issue 24 item 5): exact segment geometry against brute-force samplers, the model
file's ``[[obstacles]]`` tables, and maps where an obstacle removes exactly the poses the brute
force says.

Oracles written here, independent of cdpr.geometry: points sampled densely along each segment
(and on triangles and box faces), each point's distance to a box by clamping into it in the box's
frame (the rotation from scipy's ``Rotation.from_euler("XYZ")``), to a sphere by the norm, to a
triangle by a dense barycentric grid; the sampled minimum is an upper bound of the true distance
and, the distance being 1-Lipschitz in the point, lies within half a sampling step of it. A
closed mesh is checked against the solid Box on the box's 12 triangles and against a
tetrahedron's barycentric inside test; the map's cables come from the pose by hand (the pulley's
tangent point from its circle), the actuator's branches from ``solve_robot``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cdpr import Cable, InvalidInputError, ModelFileError, Platform, Pose, Robot, load_example
from cdpr.io import dumps, loads
from cdpr.obstacles import Box, Mesh, Sphere
from cdpr.workspace import ObstacleInterference, PoseGrid, compute_map
from cdpr.workspace.obstacles import robot_cable_segments

RNG = np.random.default_rng(24)


# --- independent point distances and samplers ------------------------------------------------

def point_box(X, center, size, euler=(0.0, 0.0, 0.0)):
    """Distance of points X (..., 3) to a solid box, by clamping in the box's frame."""
    R = Rotation.from_euler("XYZ", euler).as_matrix()
    local = (np.asarray(X) - center) @ R
    h = 0.5 * np.asarray(size)
    return np.linalg.norm(local - np.clip(local, -h, h), axis=-1)


def point_sphere(X, center, radius):
    return np.maximum(np.linalg.norm(np.asarray(X) - center, axis=-1) - radius, 0.0)


def triangle_samples(a, b, c, n=60):
    """A barycentric grid on the triangle and its spacing bound (the longest edge / n)."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = i + j <= n
    u, v = i[keep] / n, j[keep] / n
    pts = a + u[:, None] * (b - a) + v[:, None] * (c - a)
    step = max(np.linalg.norm(b - a), np.linalg.norm(c - a), np.linalg.norm(c - b)) / n
    return pts, step


def along(p, q, k=2001):
    t = np.linspace(0.0, 1.0, k)[:, None]
    return p + t * (q - p), np.linalg.norm(q - p) / (k - 1)


def brute(p, q, point_distance):
    """(upper bound, half step): the sampled minimum over the segment of a point distance."""
    X, step = along(np.asarray(p, float), np.asarray(q, float))
    return point_distance(X).min(), 0.5 * step


def check(exact, upper, slack):
    assert exact <= upper + 1e-12, (exact, upper)
    assert exact >= upper - slack - 1e-12, (exact, upper, slack)


def random_segment(scale=2.0):
    p = RNG.uniform(-scale, scale, 3)
    q = p + RNG.normal(size=3) * RNG.uniform(0.0, 2.0 * scale)
    return p, q


# --- segment geometry -------------------------------------------------------------------------

def test_segment_box_random_and_oriented_against_sampling():
    for k in range(60):
        center, size = RNG.uniform(-0.5, 0.5, 3), RNG.uniform(0.2, 1.5, 3)
        euler = RNG.uniform(-np.pi, np.pi, 3) if k % 2 else np.zeros(3)
        box = Box(center, size, euler)
        p, q = random_segment()
        upper, slack = brute(p, q, lambda X, c=center, s=size, e=euler: point_box(X, c, s, e))
        check(float(box.distance(p, q)), upper, slack)


def test_segment_box_touching_grazing_parallel_and_through():
    box = Box([0.0, 0.0, 0.0], [2.0, 2.0, 2.0])
    cases = {  # segment -> exact distance (by hand)
        ((1.0, 0.0, 0.0), (3.0, 0.0, 0.0)): 0.0,          # an end on a face: touching
        ((1.0, -3.0, 1.0), (1.0, 3.0, 1.0)): 0.0,          # along an edge line: grazing
        ((-3.0, 1.0, 0.0), (3.0, 1.0, 0.0)): 0.0,          # in a face's plane, across it
        ((-3.0, 0.0, 1.5), (3.0, 0.0, 1.5)): 0.5,          # parallel to a face, 0.5 above
        ((1.5, -3.0, 1.5), (1.5, 3.0, 1.5)): np.sqrt(0.5),  # parallel to an edge
        ((-3.0, -3.0, -3.0), (3.0, 3.0, 3.0)): 0.0,        # through two vertices
        ((2.0, 2.0, 2.0), (3.0, 3.0, 3.0)): np.sqrt(3.0),  # towards a vertex, away
        ((0.2, 0.1, 0.0), (0.3, -0.1, 0.2)): 0.0,          # wholly inside
        ((3.0, 0.0, 0.0), (3.0, 0.0, 0.0)): 2.0,           # a point
        ((1.0, 3.0, 0.0), (3.0, 1.0, 0.0)): np.sqrt(2.0),  # across a corner, (2, 2) nearest
    }
    for (p, q), want in cases.items():
        got = float(box.distance(np.array(p), np.array(q)))
        upper, slack = brute(p, q, lambda X: point_box(X, np.zeros(3), [2.0, 2.0, 2.0]))
        assert got == pytest.approx(want, abs=1e-12), (p, q)
        check(got, upper, slack)


def test_random_parallel_and_in_plane_segments_box_and_triangle():
    """Segments along a box's axes (parallel to its faces and edges, some in a face's plane) and
    in a triangle's plane or parallel to an edge: the degenerate branches of both formulas."""
    for k in range(30):
        center, size = RNG.uniform(-0.5, 0.5, 3), RNG.uniform(0.3, 1.2, 3)
        euler = RNG.uniform(-np.pi, np.pi, 3)
        R = Rotation.from_euler("XYZ", euler).as_matrix()
        axis = k % 3
        local = RNG.uniform(-1.0, 1.0, 3) * size
        if k % 2:  # on a face's plane
            other = (axis + 1) % 3
            local[other] = 0.5 * size[other] * RNG.choice([-1, 1])
        p = center + R @ local
        q = p + R[:, axis] * RNG.uniform(-2.0, 2.0)
        upper, slack = brute(p, q, lambda X, c=center, s=size, e=euler: point_box(X, c, s, e))
        check(float(Box(center, size, euler).distance(p, q)), upper, slack)
    for k in range(12):
        a, b, c = RNG.uniform(-1.0, 1.0, (3, 3))
        if np.linalg.norm(np.cross(b - a, c - a)) < 0.2:
            continue
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        p = a + RNG.uniform(-0.5, 1.0) * (b - a) + RNG.uniform(-0.5, 1.0) * (c - a)
        p = p + (0.0 if k % 2 else RNG.uniform(-0.3, 0.3)) * n
        q = p + (b - a) * RNG.uniform(-1.5, 1.5) if k % 3 else p + (c - a) - (b - a)
        upper, slack = _tri_brute(p, q, a, b, c)
        check(float(Mesh(np.array([a, b, c]), [[0, 1, 2]]).distance(p, q)), upper, slack)


def test_segment_sphere_random_and_tangent():
    for _ in range(40):
        c, r = RNG.uniform(-0.5, 0.5, 3), RNG.uniform(0.1, 1.0)
        p, q = random_segment()
        upper, slack = brute(p, q, lambda X, c=c, r=r: point_sphere(X, c, r))
        check(float(Sphere(c, r).distance(p, q)), upper, slack)
    s = Sphere([0.0, 0.0, 0.0], 1.0)
    assert float(s.distance([-2.0, 1.0, 0.0], [2.0, 1.0, 0.0])) == 0.0  # tangent
    assert float(s.distance([-2.0, 1.5, 0.0], [2.0, 1.5, 0.0])) == pytest.approx(0.5, abs=1e-15)
    assert float(s.distance([0.1, 0.0, 0.0], [0.2, 0.0, 0.0])) == 0.0  # inside


def _tri_brute(p, q, a, b, c):
    S, step_t = triangle_samples(a, b, c, 50)
    X, step_s = along(np.asarray(p, float), np.asarray(q, float), 401)
    d = np.linalg.norm(X[:, None] - S[None], axis=-1).min()
    return d, 0.5 * step_s + step_t


def test_segment_triangle_random_against_sampling():
    for _ in range(15):
        a, b, c = RNG.uniform(-1.0, 1.0, (3, 3))
        if np.linalg.norm(np.cross(b - a, c - a)) < 0.2:
            continue
        p, q = random_segment(1.5)
        mesh = Mesh(np.array([a, b, c]), [[0, 1, 2]])
        upper, slack = _tri_brute(p, q, a, b, c)
        check(float(mesh.distance(p, q)), upper, slack)


def test_segment_triangle_special_cases():
    a, b, c = np.array([0.0, 0, 0]), np.array([1.0, 0, 0]), np.array([0.0, 1, 0])
    mesh = Mesh(np.array([a, b, c]), [[0, 1, 2]])
    cases = {
        ((0.2, 0.2, 1.0), (0.2, 0.2, -1.0)): 0.0,       # through the interior
        ((0.2, 0.2, 1.0), (0.2, 0.2, 0.3)): 0.3,        # an end over the interior
        ((0.5, 0.5, 1.0), (0.5, 0.5, -1.0)): 0.0,       # through the hypotenuse (grazing)
        ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0)): 0.0,        # ends on a vertex: touching
        ((-1.0, 0.0, 0.0), (2.0, 0.0, 0.0)): 0.0,       # along an edge
        ((-1.0, -0.5, 0.0), (2.0, -0.5, 0.0)): 0.5,     # in the plane, parallel to an edge
        ((0.1, 0.1, 0.0), (0.2, 0.3, 0.0)): 0.0,        # in the plane, inside
        ((-1.0, 0.3, 0.4), (2.0, 0.3, 0.4)): 0.4,       # parallel to the plane, over it
        ((2.0, 2.0, 0.0), (2.0, 2.0, 0.0)): np.sqrt(2.0) * 1.5,  # a point
    }
    for (p, q), want in cases.items():
        got = float(mesh.distance(np.array(p), np.array(q)))
        assert got == pytest.approx(want, abs=1e-12), (p, q)
        upper, slack = _tri_brute(p, q, a, b, c)
        check(got, upper, slack)


def test_mesh_is_its_nearest_triangle_and_vectorises():
    V = RNG.uniform(-1.0, 1.0, (6, 3))
    T = [[0, 1, 2], [3, 4, 5], [0, 3, 5]]
    mesh = Mesh(V, T)
    P, Q = RNG.uniform(-2, 2, (4, 5, 3)), RNG.uniform(-2, 2, (4, 5, 3))
    D = mesh.distance(P, Q)
    each = np.stack([Mesh(V, [t]).distance(P, Q) for t in T]).min(0)
    assert D.shape == (4, 5)
    np.testing.assert_array_equal(D, each)
    for i, j in [(0, 0), (3, 4)]:
        assert D[i, j] == mesh.distance(P[i, j], Q[i, j])


def box_mesh(center, size, euler, outward=True):
    """A box's surface as 12 triangles (a closed mesh), the corners from scipy's rotation."""
    R = Rotation.from_euler("XYZ", euler).as_matrix()
    V = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    T = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    if not outward:
        T = [t[::-1] for t in T]
    return (0.5 * V * size) @ R.T + center, T


def test_closed_mesh_is_a_solid_and_equals_the_box():
    for k in range(10):
        center, size = RNG.uniform(-0.5, 0.5, 3), RNG.uniform(0.3, 1.2, 3)
        euler = RNG.uniform(-np.pi, np.pi, 3)
        V, T = box_mesh(center, size, euler, outward=bool(k % 2))  # either orientation
        solid, shell = Mesh(V, T, closed=True), Mesh(V, T)
        box = Box(center, size, euler)
        P = np.concatenate([RNG.uniform(-2, 2, (20, 3)), center + RNG.uniform(-0.1, 0.1, (5, 3))])
        Q = np.concatenate([RNG.uniform(-2, 2, (20, 3)), center + RNG.uniform(-0.1, 0.1, (5, 3))])
        np.testing.assert_allclose(solid.distance(P, Q), box.distance(P, Q), atol=1e-12)
        assert np.all(shell.distance(P[20:], Q[20:]) > 0)  # wholly inside: the shell is apart
        X = RNG.uniform(-1.5, 1.5, (200, 3))
        np.testing.assert_array_equal(solid.inside(X), point_box(X, center, size, euler) == 0)
    tet = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    mesh = Mesh(tet, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], closed=True)
    X = RNG.uniform(-0.2, 1.0, (400, 3))
    bary_inside = (X >= 0).all(1) & (X.sum(1) <= 1)  # the tetrahedron's barycentric test
    np.testing.assert_array_equal(mesh.inside(X), bary_inside)
    for bad, value in [({"closed": True}, True), ({"closed": "yes"}, "yes")]:
        with pytest.raises(InvalidInputError) as info:
            Mesh(tet, [[0, 2, 1], [0, 1, 3], [0, 3, 2]], **bad)  # one face missing
        assert info.value.name == "mesh.closed" and info.value.value == value


def box_surface(center, size, R, n=25):
    """Points on a box's six faces (n x n each) in {F} and the grid's spacing bound."""
    g = np.linspace(-0.5, 0.5, n)
    u, v = (a.ravel() for a in np.meshgrid(g, g))
    faces = []
    for axis in range(3):
        for side in (-0.5, 0.5):
            X = np.zeros((u.size, 3))
            X[:, axis] = side
            X[:, (axis + 1) % 3], X[:, (axis + 2) % 3] = u, v
            faces.append(X * size)
    pts = np.concatenate(faces) @ R.T + center
    return pts, np.linalg.norm(size) / (n - 1)


@pytest.mark.parametrize("kind", ["sphere", "box", "mesh"])
def test_box_distance_platform_box_against_sampling(kind):
    for _ in range(8):
        half = RNG.uniform(0.1, 0.4, 3)
        c = RNG.uniform(-1.0, 1.0, 3)
        R = Rotation.from_euler("XYZ", RNG.uniform(-np.pi, np.pi, 3)).as_matrix()
        pts, step = box_surface(c, 2 * half, R, 15 if kind == "mesh" else 25)
        inside = None
        if kind == "sphere":
            o = Sphere(RNG.uniform(-0.5, 0.5, 3), RNG.uniform(0.1, 0.5))
            d = point_sphere(pts, o.center, o.radius).min()
            inside = point_box(o.center, c, 2 * half, Rotation.from_matrix(R).as_euler("XYZ"))
            inside = inside == 0.0
        elif kind == "box":
            size, eul = RNG.uniform(0.2, 0.8, 3), RNG.uniform(-np.pi, np.pi, 3)
            o = Box(RNG.uniform(-0.5, 0.5, 3), size, eul)
            d = point_box(pts, o.center, size, eul).min()
            inside = np.any(point_box(o.edges.reshape(-1, 3), c, 2 * half,
                                      Rotation.from_matrix(R).as_euler("XYZ")) == 0.0)
        else:
            a, b, cc = RNG.uniform(-1.0, 1.0, (3, 3))
            o = Mesh(np.array([a, b, cc]), [[0, 1, 2]])
            S, st = triangle_samples(a, b, cc, 40)
            d = np.linalg.norm(pts[:, None] - S[None], axis=-1).min()
            step += st
            inside = np.any(point_box(S, c, 2 * half, Rotation.from_matrix(R).as_euler("XYZ"))
                            == 0.0)
        got = float(o.box_distance(c[None], R[None], half)[0])
        if inside:  # one inside the other: the surfaces' sampled gap says nothing
            assert got == 0.0
            continue
        assert got <= d + 1e-12
        assert got >= d - step - 1e-12


# --- validation, the robot's field and the model file -----------------------------------------

def test_obstacles_refuse_bad_input_naming_the_field():
    bad = [
        (lambda: Box([0, 0, 0], [1, 0, 1]), "box.size"),
        (lambda: Box([0, 0], [1, 1, 1]), "box.center"),
        (lambda: Box([0, 0, 0], [1, 1, 1], [0, np.nan, 0]), "box.euler"),
        (lambda: Sphere([0, 0, 0], -1.0), "sphere.radius"),
        (lambda: Sphere([0, 0, 0], True), "sphere.radius"),
        (lambda: Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]]), "mesh.triangles"),
        (lambda: Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 1.0]]), "mesh.triangles"),
        (lambda: Mesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]]), "mesh.triangles"),
        (lambda: Mesh([[0, 0], [1, 0], [0, 1]], [[0, 1, 2]]), "mesh.vertices"),
        (lambda: Sphere([0, 0, 0], 1.0, name=3), "obstacle.name"),
    ]
    for make, name in bad:
        with pytest.raises(InvalidInputError) as info:
            make()
        assert info.value.name == name


def test_robot_holds_obstacles_immutably_and_default_is_empty():
    robot = load_example("eight_cable")
    assert robot.obstacles == ()
    s = Sphere([0.3, 0.4, 0.3], 0.05)
    with_obs = dataclasses.replace(robot, obstacles=[s])
    assert with_obs.obstacles == (s,) and isinstance(with_obs.obstacles, tuple)
    assert with_obs != robot and with_obs.fingerprint != robot.fingerprint
    with pytest.raises(dataclasses.FrozenInstanceError):
        with_obs.obstacles = ()
    with pytest.raises(ValueError):
        s.center[0] = 1.0
    with pytest.raises(InvalidInputError) as info:
        dataclasses.replace(robot, obstacles=[s, "wall"])
    assert info.value.name == "obstacles[1]"
    with pytest.raises(InvalidInputError, match="obstacles"):
        dataclasses.replace(robot, obstacles=s)


MESH = Mesh([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.1], [1.0, 1.0, 0.0]],
            [[0, 1, 2], [1, 3, 2]], name="floor patch")


def test_model_file_round_trip_and_unchanged_without_obstacles():
    robot = load_example("eight_cable")
    text = dumps(robot)
    assert "obstacles" not in text and loads(text) == robot
    obs = (Box([0.1, 0.2, 0.3], [0.1, 0.2, 0.3], [0.1, -0.2, 0.3], name="crate"),
           Box([0.5, 0.5, 0.0], [1.0, 1.0, 0.02]), Sphere([0.2, 0.8, 0.4], 0.07), MESH,
           Mesh(*box_mesh([0.3, 0.3, 0.3], [0.1, 0.2, 0.1], [0.0, 0.0, 0.5]), closed=True))
    with_obs = dataclasses.replace(robot, obstacles=obs)
    again = loads(dumps(with_obs))
    assert again == with_obs  # bit-exact: euler, not a matrix, is stored
    assert again.obstacles[3].triangles.dtype.kind == "i" and again.obstacles[4].closed
    assert dumps(again) == dumps(with_obs)
    assert dumps(with_obs).startswith(text)  # the obstacles are appended


def test_schema_keys_are_the_obstacle_classes_fields():
    from cdpr.io import SCHEMA
    from cdpr.io.schema import OBSTACLE_KEYS
    from cdpr.obstacles import OBSTACLE_KINDS

    keys = {k.key: k for k in SCHEMA if k.table == "obstacles"}
    assert set(OBSTACLE_KEYS) == set(OBSTACLE_KINDS)
    listed = {"kind"}
    for kind, (required, optional) in OBSTACLE_KEYS.items():
        fields = {f.name: f for f in dataclasses.fields(OBSTACLE_KINDS[kind])}
        assert set(fields) == required | optional
        for name in optional:  # the schema's default is the constructor's
            f = fields[name]
            default = f.default_factory() if f.default is dataclasses.MISSING else f.default
            if isinstance(default, str):
                assert keys[name].default == default
            else:
                np.testing.assert_array_equal(default, keys[name].default)
        for name in required:
            assert fields[name].default is dataclasses.MISSING
            assert kind in keys[name].default  # "required (box, sphere)"
        listed |= required | optional
    assert listed == set(keys)


BASE = dumps(load_example("planar4"))


@pytest.mark.parametrize(("table", "path"), [
    ('kind = "cylinder"\ncenter = [0.0, 0.0, 0.0]', "obstacles[0].kind"),
    ("center = [0.0, 0.0, 0.0]", "obstacles[0].kind"),
    ('kind = "sphere"\ncenter = [0.0, 0.0, 0.0]', "obstacles[0].radius"),
    ('kind = "sphere"\ncenter = [0.0, 0.0, 0.0]\nradius = 0.1\nsize = [1.0, 1.0, 1.0]',
     "obstacles[0].size"),
    ('kind = "sphere"\ncenter = [0.0, 0.0, 0.0]\nradius = -0.1', "obstacles[0].radius"),
    ('kind = "box"\ncenter = [0.0, 0.0]\nsize = [1.0, 1.0, 1.0]', "obstacles[0].center"),
    ('kind = "box"\ncenter = [0.0, 0.0, 0.0]\nsize = [1.0, 1.0, 1.0]\neuler = [0.0, "x", 0.0]',
     "obstacles[0].euler"),
    ('kind = "mesh"\nvertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\n'
     "triangles = [[0, 1, 5]]", "obstacles[0].triangles"),
    ('kind = "mesh"\nvertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]',
     "obstacles[0].triangles"),
    ('kind = "mesh"\nvertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\n'
     "triangles = [[0, 1, 2]]\nclosed = true", "obstacles[0].closed"),
    ('kind = "mesh"\nvertices = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\n'
     "triangles = [[0.0, 1.0, 2.0]]", "obstacles[0].triangles"),
])
def test_malformed_obstacle_tables_are_typed_errors(table, path):
    with pytest.raises(ModelFileError) as info:
        loads(BASE + "\n[[obstacles]]\n" + table + "\n")
    assert info.value.name == path
    with pytest.raises(ModelFileError) as info:
        loads("obstacles = 3\n" + BASE)
    assert info.value.name == "obstacles"


# --- the criterion ------------------------------------------------------------------------------

def frame_robot(obstacles=()):
    """Eight corner cables of a 2 m cube, no actuator; one cable over a swivel pulley."""
    corners = [(1, 1, 1), (-1, 1, 1), (-1, -1, 1), (1, -1, 1),
               (1, 1, -1), (-1, 1, -1), (-1, -1, -1), (1, -1, -1)]
    cables = [Cable(f"c{i}", list(c), [c[0] * 0.1, c[1] * 0.1, c[2] * 0.05], tension_min=1.0,
                    tension_max=500.0) for i, c in enumerate(corners)]
    cables[0] = dataclasses.replace(cables[0], pulley_axis=[0.0, 0.0, 1.0], pulley_radius=0.05)
    return Robot("frame", cables, Platform(1.0, [0, 0, 0], [0.01, 0.01, 0.01],
                                           Pose.from_euler([0, 0, 0])), obstacles=obstacles)


def cable_ends_by_hand(robot, P):
    """Segments of the ordinary cables from the pose: the pulley's exit point from its geometry."""
    out = []
    for pose in P:
        O, R = pose[:3], pose[3:].reshape(3, 3).T
        segs = []
        for c in robot.cables:
            b = O + R @ c.attachment
            a = c.anchor
            if c.pulley_axis is not None:  # the tangent point of the pulley circle towards b
                k = c.pulley_axis
                e = (b - a) - ((b - a) @ k) * k
                e /= np.linalg.norm(e)
                M = a + c.pulley_radius * e
                x, y = (b - M) @ e, (b - M) @ k
                d = np.hypot(x, y)
                phi = np.arctan2(y, x) - np.arccos(c.pulley_radius / d)
                a = M + c.pulley_radius * (np.cos(phi) * e + np.sin(phi) * k)
            segs.append((a, b))
        out.append(segs)
    return out


def test_map_removes_exactly_the_poses_the_brute_force_says():
    box = Box([0.45, 0.0, 0.55], [0.3, 0.4, 0.3], [0.0, 0.3, 0.2])
    sphere = Sphere([-0.5, -0.5, -0.3], 0.15)
    # a wall panel: a rectangle (two triangles), its brute force a box of zero thickness
    w_c, w_size, w_eul = np.array([-0.1, 0.6, -0.5]), np.array([0.6, 0.0, 0.6]), [0.2, 0.0, 0.3]
    corners = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]]) * 0.5 * w_size
    wall = Mesh(corners @ Rotation.from_euler("XYZ", w_eul).as_matrix().T + w_c,
                [[0, 1, 2], [0, 2, 3]])
    robot = frame_robot((box, sphere, wall))
    grid = PoseGrid.slice(robot, "z", 0.0, step=0.1, bounds=((-0.6, 0.6), (-0.6, 0.6), (0.0, 0.0)))
    clearance = 0.03
    crit = ObstacleInterference(clearance)
    base = compute_map(robot, grid, progress=False)
    wmap = compute_map(robot, grid, criteria=[crit], progress=False)
    P = grid.poses()
    expected = []
    for segs in cable_ends_by_hand(robot, P):
        d = []
        for a, b in segs:
            for f in (lambda X: point_box(X, box.center, box.size, box.euler),
                      lambda X: point_sphere(X, sphere.center, sphere.radius),
                      lambda X: point_box(X, w_c, w_size, w_eul)):
                upper, slack = brute(a, b, f)
                assert not (clearance - slack - 1e-9 <= upper <= clearance + 1e-9)  # unambiguous
                d.append(upper)
        expected.append(min(d) > clearance)
    expected = np.array(expected)
    assert 0 < (~expected & base.feasible.ravel()).sum() < base.feasible.sum()  # it bites
    D = crit.cable_distances(robot, P).min(1)  # (n, obstacles): each obstacle removes poses
    assert np.all((D <= clearance).sum(0) > 0), (D <= clearance).sum(0)
    np.testing.assert_array_equal(wmap.feasible.ravel(), base.feasible.ravel() & expected)
    np.testing.assert_array_equal(crit.evaluate(robot, P), expected)


def test_given_obstacles_platform_checks_and_refusals():
    robot = frame_robot()
    P = PoseGrid.slice(robot, "z", 0.0, step=0.2, bounds=((-0.4, 0.4), (-0.4, 0.4), (0.0, 0.0))).poses()
    with pytest.raises(InvalidInputError, match="obstacle"):
        ObstacleInterference().evaluate(robot, P)
    plate = Box([0.0, 0.0, 0.0], [0.2, 0.2, 0.1])
    wall = Box([0.6, 0.0, 0.0], [0.55, 2.0, 2.0])  # thicker than EE1: its corners go in
    corners = box_surface(np.zeros(3), plate.size, np.eye(3), n=2)[0]
    as_box = ObstacleInterference(obstacles=[wall], platform=plate, cables=False)
    as_pts = ObstacleInterference(obstacles=wall, platform=corners, cables=False)
    x = P[:, 0]
    want = x + 0.1 < 0.325  # EE1's box (half width 0.1) clear of the wall's face at x = 0.325
    np.testing.assert_array_equal(as_box.evaluate(robot, P), want)
    np.testing.assert_array_equal(as_pts.evaluate(robot, P), want)
    thin = Box([0.35, 0.0, 0.0], [0.05, 2.0, 2.0])  # between EE1's corners at x = 0.3: only
    assert not ObstacleInterference(obstacles=thin, platform=plate, cables=False).evaluate(
        robot, P[x > 0.25]).any()  # the solid box sees it
    assert ObstacleInterference(obstacles=thin, platform=corners, cables=False).evaluate(
        robot, P[x > 0.25]).all()
    d = as_box.platform_distances(robot, P)[:, 0]
    np.testing.assert_allclose(d, np.maximum(0.325 - (x + 0.1), 0.0), atol=1e-12)
    for kwargs, name in [({"clearance": -1.0}, "clearance"), ({"platform": [1, 2, 3]}, "platform"),
                         ({"cables": False}, "cables"), ({"clearance": True}, "clearance")]:
        with pytest.raises(InvalidInputError) as info:
            ObstacleInterference(**kwargs)
        assert info.value.name == name
    with pytest.raises(InvalidInputError) as info:
        ObstacleInterference(obstacles=[wall, 5]).evaluate(robot, P)
    assert info.value.name == "obstacles[1]"


def test_actuator_branches_use_the_solved_node_c():
    from cdpr.statics import solve_robot

    robot = load_example("eight_cable")
    pose = robot.pose
    eq = solve_robot(robot, pose, lE=0.2)
    C = np.asarray(eq.actuators[0].C, float).reshape(3)
    P = np.concatenate([pose.position, pose.rotation.T.ravel()])[None]
    a, b, names, ok = robot_cable_segments(robot, P, lE=0.2)
    act = robot.actuators[0]
    assert ok.all() and names[-3:] == tuple(f"{act.name}/{s}" for s in ("B-C", "C-A", "C-D"))
    np.testing.assert_allclose(b[0, -3], C, atol=1e-9)
    np.testing.assert_allclose(a[0, -2], C, atol=1e-9)
    np.testing.assert_allclose(b[0, -2], pose.to_frame(act.A), atol=1e-12)
    np.testing.assert_allclose(a[0, -3], act.B, atol=0)
    D = pose.to_frame(act.E) + 0.2 * (pose.rotation @ act.rod_axis)
    np.testing.assert_allclose(b[0, -1], D, atol=1e-9)
    # a small ball on the spring branch's midpoint: only that criterion's cable meets it
    mid = 0.5 * (C + pose.to_frame(act.A))
    crit = ObstacleInterference(obstacles=Sphere(mid, 0.002), lE=0.2)
    D = crit.cable_distances(robot, P)[0, :, 0]
    assert D[-2] == 0.0 and crit.evaluate(robot, P).tolist() == [False]
    assert np.all(D[:-3] > 0)
    with pytest.raises(InvalidInputError, match="lE"):
        ObstacleInterference(obstacles=Sphere(mid, 0.002)).evaluate(robot, P)
    # the map fills lE in
    grid = PoseGrid.slice(robot, "z", pose.position[2], step=0.05,
                          bounds=((pose.position[0] - 0.05, pose.position[0] + 0.05),
                                  (pose.position[1] - 0.05, pose.position[1] + 0.05),
                                  (0.0, 1.0)))
    far = ObstacleInterference(obstacles=Sphere([5.0, 5.0, 5.0], 0.1))
    base = compute_map(robot, grid, lE=0.2, progress=False)
    wmap = compute_map(robot, grid, lE=0.2, criteria=[far], progress=False)
    np.testing.assert_array_equal(wmap.feasible, base.feasible)
