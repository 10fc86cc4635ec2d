"""The synthetic generator's options: rod friction through the dynamics, a nonlinear spring.

Friction bound. In a slow, steady sweep EE2's acceleration vanishes and its rod balance (the
model's ``r_rod = (-tD u_CD + m_EE2 g) . V``, eqs. 35-39) carries the friction of the dynamics,
``r_rod = c_v vE + F_c tanh(vE / w)``. That is the static balance of an EE2 of mass
``m_EE2 - (c_v vE + F_c tanh(vE / w)) / (g . V)``. Between two runs that differ only by the
Coulomb force, with ``|vE| >> w`` (here |vE| ~ 12 mm/s, w = 1 mm/s, tanh = 1 - 1e-10), lA therefore
differs by ``lA_static(m_EE2 + s F_c / (g . V)) - lA_static(m_EE2)`` with ``s = -sign(vE)``: +1
when EE2 rises (up sweep), -1 when it sinks. Both sides are computed independently (the ODE;
the static solver with a changed mass). What remains is the transient from the rest start, which
the node's drag damps out within about 1 s; after 1.2 s the steady-state prediction must hold to
5 % (its second-order terms in ``F_c / (m_EE2 g)`` ~ 5 % are ~0.3 %).
"""

from __future__ import annotations

import numpy as np
import pytest

from cdpr import InvalidInputError, load_example
from cdpr.dynamics import DynamicsOptions
from cdpr.identify import measure, paper_sweep, simulate, synthetic_experiment
from cdpr.sensors import Sensors

BASE = load_example("sensors2018_prototype")
F_C = 0.2  # Coulomb friction on the rod [N]
DAMP = {"damping_C": 1.0, "friction_viscous": 2.0}
STEADY = 48  # samples after 1.2 s at 0.025 s


@pytest.fixture(scope="module")
def sweeps():
    out = {}
    for d in ("up", "down"):
        lB0 = paper_sweep(d)
        out[d] = {"lB0": lB0,
                  "free": simulate(BASE, lB0, dynamics=DynamicsOptions(**DAMP)),
                  "fric": simulate(BASE, lB0, dynamics=DynamicsOptions(friction_coulomb=F_C,
                                                                          **DAMP))}
    return out


def _static_lA(mass_shift, lB0):
    a = BASE.actuator()
    return simulate(BASE.replace_actuator(mass_EE2=a.mass_EE2 + mass_shift), lB0).lA


def test_coulomb_friction_makes_a_hysteresis_of_the_predicted_sign_and_size(sweeps):
    a = BASE.actuator()
    gV = float(BASE.gravity @ (BASE.pose.rotation @ a.rod_axis))  # g . V > 0: the rod hangs
    dm = F_C / gV
    for d, s in (("up", +1.0), ("down", -1.0)):
        r = sweeps[d]
        np.testing.assert_allclose(r["fric"].lB0, r["lB0"], atol=1e-12)  # sampled as the sweep
        vE = r["fric"].vE[STEADY:]
        assert np.all(-np.sign(vE) == s)  # EE2 rises on the up sweep
        diff = (r["fric"].lA - r["free"].lA)[STEADY:]
        pred = (_static_lA(s * dm, r["lB0"]) - _static_lA(0.0, r["lB0"]))[STEADY:]
        assert np.all(np.sign(diff) == np.sign(pred))
        np.testing.assert_allclose(diff, pred, rtol=0.05)
    # the hysteresis: up minus down at the same winch length, friction on minus off
    up, dn = sweeps["up"], sweeps["down"]
    common = np.intersect1d(np.round(up["lB0"], 12), np.round(dn["lB0"], 12))
    assert common.size > 80
    iu = np.searchsorted(-up["lB0"], -common)
    idn = np.searchsorted(dn["lB0"], common)
    keep = (iu >= STEADY) & (idn >= STEADY)
    hyst = ((up["fric"].lA[iu] - dn["fric"].lA[idn]) - (up["free"].lA[iu] - dn["free"].lA[idn]))
    bound = _static_lA(dm, common) - _static_lA(-dm, common)
    assert np.all(hyst[keep] > 0)
    np.testing.assert_allclose(hyst[keep], bound[keep], rtol=0.05)


def test_viscous_rod_friction_acts_as_the_speed_times_c_v(sweeps):
    # doubling c_v adds c_v vE to the rod balance: to first order a mass shift -c_v vE / (g . V)
    r = sweeps["up"]
    lB0 = r["lB0"][STEADY:]
    more = simulate(BASE, r["lB0"], dynamics=DynamicsOptions(
        damping_C=DAMP["damping_C"], friction_viscous=2 * DAMP["friction_viscous"]))
    a = BASE.actuator()
    gV = float(BASE.gravity @ (BASE.pose.rotation @ a.rod_axis))
    h = 1e-3
    dlA_dm = (_static_lA(h, lB0) - _static_lA(-h, lB0)) / (2 * h)
    pred = dlA_dm * (-DAMP["friction_viscous"] * more.vE[STEADY:] / gV)
    diff = (more.lA - r["free"].lA)[STEADY:]
    np.testing.assert_allclose(diff, pred, rtol=0.1, atol=2e-5)


def test_dynamic_truth_is_read_by_the_sensors(sweeps):
    exp = measure(sweeps["down"]["fric"], Sensors.prototype(), seed=1)
    assert exp.n_samples == sweeps["down"]["lB0"].size
    assert np.max(np.abs(exp.lA - sweeps["down"]["fric"].lA)) < 0.41e-3  # one 0.4 mm count


def test_dynamic_sweep_needs_an_even_winch_speed():
    with pytest.raises(InvalidInputError, match="lB0"):
        simulate(BASE, [0.63, 0.64, 0.66], dynamics=DynamicsOptions())
    with pytest.raises(InvalidInputError, match="dynamics"):
        simulate(BASE, [0.63, 0.64], dynamics={"friction_coulomb": 0.1})


def test_spring_curve_option_sets_the_truth_law():
    kA = BASE.actuator().kA
    curve = [[0.0, 0.0], [0.07, 0.07 * kA], [0.12, 0.07 * kA + 0.05 * 2 * kA]]
    lB0 = paper_sweep("up")[::10]
    syn = synthetic_experiment(BASE, lB0, spring_curve=curve, seed=None)
    np.testing.assert_array_equal(syn.robot.actuator().spring_curve, curve)
    direct = simulate(BASE.replace_actuator(spring_curve=curve), lB0)
    np.testing.assert_allclose(syn.truth.lA, direct.lA, atol=1e-14)
    linear = simulate(BASE, lB0)
    stiffer = linear.lA > 0.071
    assert np.all(syn.truth.lA[stiffer] < linear.lA[stiffer])
