"""The paper's scheme (Sections 4-6) against answers built independently in the test.

Reference states are built here, not by the module: (a) a synthetic state chosen by hand (C in the
plane of B, A, D, tensions by Cramer's rule on the force triangle); (b, d) equilibria of the full
model (force balance at C, EE2's rod balance, both elastic laws) solved with
scipy.optimize.least_squares, from which consistent (lB0, lA) sensor pairs follow.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares

import cdpr
from cdpr import InvalidInputError, UnknownMethodError, UnreachableError
from cdpr.paper import geometric_resolution, paper_scheme, paper_scheme_report, wrench_resolution
from cdpr.paper.geometry import candidate_roots, circle_of_C

ROBOT = cdpr.load_example("sensors2018")
ACT = ROBOT.actuator()
POSE = ROBOT.pose
B = ACT.B
A = POSE.to_frame(ACT.A)
E = POSE.to_frame(ACT.E)
V = POSE.rotation @ ACT.rod_axis
G = ACT.mass_EE2 * ROBOT.gravity


def unit(v):
    return v / np.linalg.norm(v)


# ------------------------------------------------------------------ independent reference states


def synthetic_state(lE, frac, dist):
    """C on the segment from D towards the point B + frac (A - B), at distance dist from D."""
    D = E + lE * V
    P = B + frac * (A - B)
    C = D + dist * unit(P - D)  # in the plane of B, A, D; C->D opposite to C->P: taut triangle
    tA = ACT.tension_A(np.linalg.norm(A - C))
    u_B, u_D, u_A = unit(B - C), unit(D - C), unit(A - C)
    k = np.cross(u_B, u_D)  # Cramer's rule in the plane: tB u_B + tD u_D = -tA u_A
    tB = -tA * np.cross(u_A, u_D) @ k / (k @ k)
    tD = -tA * np.cross(u_B, u_A) @ k / (k @ k)
    return C, D, tA, tB, tD


def _balance(C, D, tB, tD):
    tA = ACT.tension_A(np.linalg.norm(A - C))
    force = tB * unit(B - C) + tD * unit(D - C) + tA * unit(A - C)
    rod = (tD * unit(C - D) + G) @ V
    stretch_D = np.linalg.norm(D - C) - ACT.lD0 * (1 + tD / ACT.EA_D)
    return np.r_[force, rod, stretch_D]


def equilibrium_at(lE, guess=(0.26, 0.49, 0.62, 13.0, 3.5)):
    """Full-model equilibrium with EE2 at lE: C, tB, tD, then lB0 and lA (massless C)."""
    D = E + lE * V
    sol = least_squares(lambda z: _balance(z[:3], D, z[3], z[4]), np.asarray(guess, float),
                        xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert np.abs(sol.fun).max() < 1e-11
    C, tB, tD = sol.x[:3], sol.x[3], sol.x[4]
    lB0 = np.linalg.norm(B - C) / (1 + tB / ACT.EA_B)
    return dict(C=C, D=D, lE=lE, tB=tB, tD=tD, lB0=lB0, lA=np.linalg.norm(A - C), x=sol.x)


def predict_ramp(lB0s, lE_start):
    """Full-model equilibria for given lB0 (continuation); returns lA and lE per sample."""
    z = np.r_[equilibrium_at(lE_start)["x"], lE_start]
    lA, lE = [], []
    for lB0 in lB0s:
        def res(z, lB0=lB0):
            C, tB, tD, l_E = z[:3], z[3], z[4], z[5]
            stretch_B = np.linalg.norm(B - C) - lB0 * (1 + tB / ACT.EA_B)
            return np.r_[_balance(C, E + l_E * V, tB, tD), stretch_B]

        sol = least_squares(res, z, xtol=1e-15, ftol=1e-15, gtol=1e-15)
        assert np.abs(sol.fun).max() < 1e-11
        z = sol.x
        lA.append(np.linalg.norm(A - z[:3]))
        lE.append(z[5])
    return np.array(lA), np.array(lE)


def closure_scan(lB, lA, lD, n):
    """Brute-force eq. 28 on n angles, written here from the geometry (not the module's code)."""
    d = np.linalg.norm(A - B)
    x = (A - B) / d
    a = (d**2 - lA**2 + lB**2) / (2 * d)
    Cs, h = B + a * x, np.sqrt(lB**2 - a**2)
    y = unit(np.cross([0, 0, 1.0], x))
    z = np.cross(x, y)
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    C = Cs + h * (np.cos(th)[:, None] * y + np.sin(th)[:, None] * z)
    nrm = np.cross(x, C - Cs)  # normal of the plane through the axis B-A and C
    lE = ((Cs - E) @ nrm.T) / (nrm @ V)
    D = E + lE[:, None] * V
    return th, np.linalg.norm(D - C, axis=1) - lD


# ------------------------------------------------------------------ (a) synthetic exact states


@pytest.mark.parametrize(
    ("lE", "frac", "dist"),
    [(0.15, 0.7, 0.21), (0.20, 0.8, 0.23), (0.23, 0.9, 0.18), (0.12, 0.6, 0.25)],
)
def test_synthetic_state_recovered(lE, frac, dist):
    C, D, tA, tB, tD = synthetic_state(lE, frac, dist)
    assert tB > 0 and tD > 0
    lB, lA, lD = np.linalg.norm(B - C), np.linalg.norm(A - C), np.linalg.norm(D - C)
    geo = geometric_resolution(B, A, E, V, lB, lA, lD, tension_A=tA, weight_EE2=G)
    k = geo.selected
    assert k >= 0, geo.reason
    np.testing.assert_allclose(geo.C[k], C, atol=1e-10)
    assert abs(geo.lE[k] - lE) < 1e-10
    w = wrench_resolution(B, A, geo.C[k], geo.D[k], V, tA, G, POSE.position)
    assert abs(w.tension_B - tB) < 1e-8 and abs(w.tension_D - tD) < 1e-8
    assert w.triangle_residual < 1e-10
    tC = (G @ V) / (unit(D - C) @ V)  # eq. 39 written here
    assert abs(w.tension_C_rod - tC) < 1e-9 and abs(w.rod_check - (tC - tD)) < 1e-9
    force = G + tD * unit(C - D)  # eq. 36: perpendicular part, moment about O'
    f_T = force - (force @ V) * V
    np.testing.assert_allclose(w.wrench_EE2[:3], f_T, atol=1e-9)
    np.testing.assert_allclose(w.wrench_EE2[3:], np.cross(D - POSE.position, f_T), atol=1e-9)


def test_synthetic_state_tilted_rod():
    """EE1 tilted by 0.2 rad about x and 0.1 rad about y: the rod is no longer vertical."""
    pose = cdpr.Pose.from_euler(POSE.position, (0.2, 0.1, 0.0))
    A_t, E_t, V_t = pose.to_frame(ACT.A), pose.to_frame(ACT.E), pose.rotation @ ACT.rod_axis
    D = E_t + 0.17 * V_t
    C = D + 0.22 * unit(B + 0.75 * (A_t - B) - D)
    lB, lA, lD = (np.linalg.norm(p - C) for p in (B, A_t, D))
    geo = geometric_resolution(B, A_t, E_t, V_t, lB, lA, lD, tension_A=ACT.tension_A(lA))
    assert geo.selected >= 0, geo.reason
    np.testing.assert_allclose(geo.C[geo.selected], C, atol=1e-10)
    assert abs(geo.lE[geo.selected] - 0.17) < 1e-10


def test_circle_of_C_and_spheres_that_do_not_meet():
    C, _, _, _, _ = synthetic_state(0.15, 0.7, 0.21)
    lB, lA = np.linalg.norm(B - C), np.linalg.norm(A - C)
    circle = circle_of_C(B, A, lB, lA)
    assert abs(np.linalg.norm(C - circle.C_star) - circle.h) < 1e-12  # C on the circle
    assert abs((C - circle.C_star) @ (A - B)) < 1e-12
    assert abs(circle.y_C[2]) < 1e-15 and circle.z_C[2] > 0
    with pytest.raises(UnreachableError, match="do not meet"):
        circle_of_C(B, A, 0.3, 0.1)


# ------------------------------------------------------------------ (b) the fixed point


@pytest.fixture(scope="module")
def equilibria():
    out, guess = [], (0.26, 0.49, 0.62, 13.0, 3.5)
    for lE in np.linspace(0.15, 0.235, 6):
        s = equilibrium_at(lE, guess)
        guess = s["x"]
        out.append(s)
    return out


def test_fixed_point_satisfies_elastic_laws_and_balance(equilibria):
    lB0 = np.array([s["lB0"] for s in equilibria])
    lA = np.array([s["lA"] for s in equilibria])
    r = paper_scheme(ROBOT, lB0, lA, method="fixed-point")
    assert r.converged.all() and r.method == "fixed-point" and r.mode == "estimate"
    assert (r.iterations > 1).all()
    for i, s in enumerate(equilibria):
        C, D, tB, tD = r.C[i], r.D[i], r.tension_B[i], r.tension_D[i]
        assert abs(np.linalg.norm(B - C) - lB0[i] * (1 + tB / ACT.EA_B)) < 1e-9
        assert abs(np.linalg.norm(D - C) - ACT.lD0 * (1 + tD / ACT.EA_D)) < 1e-9
        assert abs(np.linalg.norm(A - C) - lA[i]) < 1e-9
        assert np.abs(_balance(C, D, tB, tD)[:3]).max() < 1e-9
        # the sensor closes the system: the rod balance then holds as well, and it is the truth
        assert abs(r.rod_residual[i]) < 1e-8
        assert abs(r.lE[i] - s["lE"]) < 1e-9
        assert abs(tB - s["tB"]) < 1e-7 and abs(tD - s["tD"]) < 1e-7
    assert r.residual.max() < 1e-9


def test_fixed_point_repelled_at_the_low_end_is_flagged():
    """At lB0 ~ 0.531 m (lE = 0.10 m) the paper's iteration map has a slope ~1.34: it repels."""
    s = equilibrium_at(0.10, (0.24, 0.53, 0.65, 17.7, 4.2))
    rep = paper_scheme_report(ROBOT, [s["lB0"]], [s["lA"]], method="fixed-point")
    assert not rep.result.converged[0] and np.isnan(rep.result.lE[0])
    assert rep.reasons[0]


# ------------------------------------------------------------------ (c) all roots, the right one


@pytest.mark.parametrize("lE", [0.12, 0.18, 0.23])
def test_all_candidate_roots_found(lE):
    C, D, tA, _, _ = synthetic_state(lE, 0.75, 0.22)
    lB, lA, lD = np.linalg.norm(B - C), np.linalg.norm(A - C), np.linalg.norm(D - C)
    th, f = closure_scan(lB, lA, lD, 400_000)
    changes = np.flatnonzero(np.sign(f) != np.sign(np.roll(f, -1)))
    changes = changes[np.isfinite(f[changes]) & (np.abs(f[changes]) < 1e-2)]  # not the poles
    roots = candidate_roots(circle_of_C(B, A, lB, lA), E, V, lD)
    assert len(roots) == len(changes)
    assert np.abs(roots - th[changes]).max() < 2e-5
    geo = geometric_resolution(B, A, E, V, lB, lA, lD, tension_A=tA, weight_EE2=G)
    passing = np.logical_and.reduce(list(geo.rules.values()))
    assert passing.sum() == 1  # the paper's rules leave one root
    np.testing.assert_allclose(geo.C[geo.selected], C, atol=1e-10)


def test_near_tangent_pair_is_not_missed():
    """Two roots closer together than the scan's spacing (a rod almost tangent to the torus)."""
    C, D, _, _, _ = synthetic_state(0.18, 0.75, 0.22)
    lB, lA, lD = np.linalg.norm(B - C), np.linalg.norm(A - C), np.linalg.norm(D - C)
    th, f = closure_scan(lB, lA, lD, 400_000)
    fin = np.isfinite(f)
    i = np.flatnonzero(fin & (f < np.roll(f, 1)) & (f < np.roll(f, -1)))[0]
    lD2 = lD + f[i] + 1e-8  # shift eq. 28 so that this local minimum is 10 nm below zero
    _, f2 = closure_scan(lB, lA, lD2, 400_000)
    n_brute = int(np.sum((np.sign(f2) != np.sign(np.roll(f2, -1))) & (np.abs(f2) < 1e-2)))
    roots = candidate_roots(circle_of_C(B, A, lB, lA), E, V, lD2)
    assert len(roots) == n_brute
    close = np.abs(roots - th[i]) < 1e-3
    assert close.sum() == 2  # the pair straddles the minimum


# ------------------------------------------------------------------ (d) one iteration on a ramp


def _ramp_errors(step):
    lB0 = np.arange(0.62, 0.665, step)
    lA, lE = predict_ramp(lB0, 0.19)
    fp = paper_scheme(ROBOT, lB0, lA, method="fixed-point")
    one = paper_scheme(ROBOT, lB0, lA, method="paper")
    assert fp.converged.all() and one.converged.all() and (one.iterations == 1).all()
    assert np.abs(fp.lE - lE).max() < 1e-9  # the fixed point is the truth
    settled = lB0 > 0.63  # after the transient from the default pre-tension
    err_lE = np.abs(one.lE - fp.lE)[settled].max()
    return err_lE, np.abs(one.tension_B - fp.tension_B)[settled].max()


def test_one_iteration_scheme_converges_towards_fixed_point(capsys):
    e_lE, e_tB = _ramp_errors(0.45e-3)  # the paper's spacing: 18 mm/s x 0.025 s
    f_lE, f_tB = _ramp_errors(0.1125e-3)
    with capsys.disabled():
        print(f"\none-iteration vs fixed point, 0.45 mm/sample: |dlE| {e_lE * 1e3:.4f} mm,"
              f" |dtB| {e_tB:.4f} N; 0.1125 mm/sample: {f_lE * 1e3:.4f} mm, {f_tB:.4f} N")
    assert f_lE < 0.5 * e_lE and f_tB < 0.5 * e_tB
    assert e_lE < 1e-3  # well under the paper's reported 2.09 mm mean lE error


# ------------------------------------------------------------------ (e) flagged samples


@pytest.mark.parametrize("method", ["paper", "fixed-point"])
def test_spheres_that_do_not_meet_are_flagged(method, equilibria):
    good = equilibria[3]
    lB0 = np.array([good["lB0"], good["lB0"], 0.30, good["lB0"]])
    lA = np.array([good["lA"], 0.005, good["lA"], good["lA"]])
    rep = paper_scheme_report(ROBOT, lB0, lA, method=method)
    r = rep.result
    np.testing.assert_array_equal(r.converged, [True, False, False, True])
    assert np.isnan(r.lE[1:3]).all() and np.isnan(r.C[1:3]).all()
    assert np.isnan(r.tension_B[1:3]).all() and not r.valid[1:3].any()
    assert "do not meet" in rep.reasons[1] and "do not meet" in rep.reasons[2]
    assert rep.reasons[0] == rep.reasons[3] == ""
    fresh = paper_scheme(ROBOT, lB0[3], lA[3], method=method)  # restarts from the pre-tension
    assert abs(r.lE[3] - fresh.lE) < 1e-12
    if method == "fixed-point":
        assert abs(r.lE[3] - good["lE"]) < 1e-9


def test_scalar_sample_and_non_positive_sensor_tension():
    s = equilibrium_at(0.2)
    r = paper_scheme(ROBOT, s["lB0"], s["lA"], method="fixed-point")
    assert r.lE.shape == () and r.C.shape == (3,) and bool(r.converged)
    robot = ROBOT.replace_actuator(lA0=0.2)  # tA = 2.2 + 63.6 (lA - 0.2) < 0 for lA < 0.165
    rep = paper_scheme_report(robot, s["lB0"], 0.1)
    assert not rep.result.converged and "tA" in rep.reasons[0]


def test_massive_node_warns():
    s = equilibrium_at(0.2)
    with pytest.warns(UserWarning, match="Hypothesis 2"):
        paper_scheme(ROBOT.replace_actuator(mass_C=0.01), s["lB0"], s["lA"])


# ------------------------------------------------------------------ (f) bad inputs


OK = dict(lB0=[0.6, 0.62], lA=[0.1, 0.09])


@pytest.mark.parametrize(
    ("change", "name"),
    [
        (dict(lB0=[0.6, np.nan]), "lB0"),
        (dict(lB0=[0.6, -0.1]), "lB0"),
        (dict(lB0=[[0.6, 0.62]]), "lB0"),
        (dict(lB0="x"), "lB0"),
        (dict(lA=[0.1, 0.1, 0.1]), "lA"),
        (dict(lA=[0.1, -0.1]), "lA"),
        (dict(pretension=(1.0,)), "pretension"),
        (dict(pretension=(-1.0, 2.0)), "pretension"),
        (dict(tol=0.0), "tol"),
        (dict(max_iter=0), "max_iter"),
        (dict(pose="up"), "pose"),
        (dict(actuator="nope"), "actuator"),
    ],
)
def test_bad_inputs_raise_typed_errors(change, name):
    kw = OK | change
    with pytest.raises(InvalidInputError) as err:
        paper_scheme(ROBOT, **kw)
    assert err.value.name == name


def test_bad_robot():
    with pytest.raises(InvalidInputError) as err:
        paper_scheme(None, **OK)
    assert err.value.name == "robot"


def test_unknown_method():
    with pytest.raises(UnknownMethodError, match="fixed-point"):
        paper_scheme(ROBOT, 0.6, 0.1, method="newton")
