"""The map's fast paths do not change its answers: memory layouts, blocks and trusted arrays.

Oracles: CasADi's interpreter of the same Function (against the compiled block map, whole
blocks and a padded last one, strided and broadcast inputs); EE1's balance written here in
plain numpy from eqs. 3, 34 and 36 (against :func:`loaded_wrenches` on an actuator batch); the
reason rule of :data:`cdpr.workspace.map.REASONS` applied pose by pose in Python (against the
map's vectorised reason codes); :func:`limit_cable` on full (n, c) bound arrays (against one
broadcast row).
"""

from __future__ import annotations

import numpy as np
import pytest

from cdpr import load_example
from cdpr.actuator.results import VALIDITY_FLAGS
from cdpr.statics.loaded import actuator_states, loaded_wrenches
from cdpr.tensions.evaluation import BLOCK, evaluate
from cdpr.tensions.formulas import elimination_function
from cdpr.workspace import PoseGrid, compute_map
from cdpr.workspace.chunks import Reason, limit_cable


@pytest.fixture(scope="module")
def eight():
    return load_example("eight_cable")


def test_block_map_is_the_interpreter_for_strided_and_broadcast_inputs():
    rng = np.random.default_rng(3)
    n, d, m, idx = 2 * BLOCK + 77, 6, 8, (7,)  # whole blocks and a padded last one
    fn = elimination_function(d, m, idx)
    W = rng.normal(size=(d, m, n)).transpose(2, 0, 1)  # the wrench matrices' transposed view
    w = rng.normal(size=(n, d))
    lo = np.broadcast_to(rng.uniform(0, 1, m), (n, m))  # one row for every pose
    hi = np.broadcast_to(rng.uniform(50, 60, m), (n, m))
    vals = rng.uniform(5, 10, (n, 1))
    args = (W.reshape(n, d * m), w, lo, hi, vals)
    assert not args[0].flags.c_contiguous and not lo.flags.c_contiguous
    out = evaluate(fn, *args)
    contiguous = [np.ascontiguousarray(a) for a in args]
    assert out.tobytes() == evaluate(fn, *contiguous).tobytes()  # the layout changes no bit
    interp = np.array(fn.map(n)(*[a.T for a in contiguous])).T
    np.testing.assert_allclose(out, interp, rtol=1e-12, atol=1e-12)
    for k in (BLOCK - 1, 40):  # a smaller map, and the smallest compiled one
        part = evaluate(fn, *[a[:k] for a in args])
        np.testing.assert_allclose(part, interp[:k], rtol=1e-12, atol=1e-12)


def test_loaded_wrenches_of_a_batch_are_the_plain_balance(eight):
    robot = eight
    P = PoseGrid.slice(robot, "z", 0.62, 0.1).poses()
    st = actuator_states(robot, P, [0.2])
    ok = np.flatnonzero(st.valid[0])
    assert ok.size > 20
    P, st = P[ok], st.subset(ok)
    W, w, tA = loaded_wrenches(robot, P, st)
    a = robot.actuators[0]
    g = np.asarray(robot.gravity, float)
    for i in range(0, len(P), 7):
        O, R = P[i, :3], P[i, 3:12].reshape(3, 3).T  # R stored column-major
        cols = []
        for c in robot.cables:  # eq. 3: u from the attachment to the anchor, moment about O'
            b = R @ np.asarray(c.attachment, float)
            u = np.asarray(c.anchor, float) - (O + b)
            u = u / np.linalg.norm(u)
            cols.append(np.r_[u, np.cross(b, u)])
        bA = R @ np.asarray(a.A, float)
        u = st.C[0, i] - (O + bA)
        u = u / np.linalg.norm(u)
        cols.append(np.r_[u, np.cross(bA, u)])
        np.testing.assert_allclose(W[i], np.column_stack(cols), rtol=0, atol=1e-12)
        f1 = robot.platform.mass * g  # eq. 34: EE1's weight at its centre of mass
        w1 = np.r_[f1, np.cross(R @ np.asarray(robot.platform.center_of_mass, float), f1)]
        CD = st.C[0, i] - st.D[0, i]  # eq. 36: EE2's push through the rod, at D
        f2 = st.tension_D[0, i] * CD / np.linalg.norm(CD) + a.mass_EE2 * g
        w2 = np.r_[f2, np.cross(st.D[0, i] - O, f2)]
        np.testing.assert_allclose(w[i], w1 + w2, rtol=0, atol=1e-9)
        assert tA[i, 0] == st.tension_A[0, i]


def test_reason_codes_follow_the_rule_pose_by_pose():
    robot = load_example("two_actuators")
    grid = PoseGrid.box(robot, 0.08)
    P = grid.poses()
    wmap = compute_map(robot, grid, lE=0.2, progress=False)
    st = actuator_states(robot, P, [0.2, 0.2])
    codes = {f: Reason[n] for f, n in zip(VALIDITY_FLAGS, (
        "ACTUATOR_NOT_CONVERGED", "WINCH_SLACK", "PLAIN_SLACK", "SPRING_RANGE", "EE2_OFF_ROD",
        "D_NOT_BELOW_C", "EQ_29", "ROD_BALANCE"), strict=True)}
    reason, actuator = wmap.reason.ravel(), wmap.limit_actuator.ravel()
    seen = set()
    for i in range(len(P)):
        want, who = 0, -1
        for j in range(len(robot.actuators)):  # the first actuator (model order) that fails
            if not st.down[j, i]:
                want, who = Reason.ROD_UPWARDS, j
            else:  # its first failed check
                failed = [f for f in VALIDITY_FLAGS if not st.flags[f][j, i]]
                want, who = (codes[failed[0]], j) if failed else (0, -1)
            if want:
                break
        if want:
            seen.add(int(want))
            assert (reason[i], actuator[i]) == (want, who), i
        else:
            assert reason[i] not in codes.values() and reason[i] != Reason.ROD_UPWARDS, i
            assert actuator[i] == -1, i
    assert len(seen) >= 2  # the grid reaches several kinds of actuator failure


def test_limit_cable_of_one_row_of_bounds_is_that_of_full_arrays():
    rng = np.random.default_rng(8)
    n, c = 400, 7
    lo, hi = rng.uniform(0, 5, c), rng.uniform(40, 60, c)
    t = rng.uniform(-20, 80, (n, c))
    t[:50, 2] = t[:50, 5] = -10.0  # ties of the worst violation
    B = rng.normal(size=(n, c, 1))
    full = limit_cable(t, np.tile(lo, (n, 1)), np.tile(hi, (n, 1)), B)
    row = limit_cable(t, lo, hi, B)
    for a, b in zip(full, row, strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b)
