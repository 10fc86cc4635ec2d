"""Refits reuse the built NLP: same answer as a fresh fit, no rebuild (counted in cdpr.cache)."""

from __future__ import annotations

import threading

import numpy as np

from cdpr import cache, load_example
from cdpr.identify.problem import Identifier, identify
from cdpr.identify.synthetic import measure, simulate
from cdpr.sensors.encoder import Sensors, lx_ep_40, winch_encoder

BASE = load_example("sensors2018_prototype")
SENSORS = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=2e-4), lx_ep_40("lE", noise_sd=2e-4))
TRUTH = simulate(BASE.replace_actuator(EA_B=850.0, kA=60.0), np.linspace(0.6276, 0.6742, 25))
FIT = ["EA_B", "kA"]


def _clear() -> tuple[int, int]:
    """Entries dropped: (NLPs, fit Functions)."""
    return cache.clear("identify.nlp"), cache.clear("identify.functions")


def _same(a, b, tol=1e-10):
    for x, y in zip(a.estimates, b.estimates, strict=True):
        assert abs(x.value - y.value) <= tol * max(1.0, abs(x.value))
        assert abs(x.se - y.se) <= tol * max(1.0, abs(x.se))
    assert abs(a.chi2 - b.chi2) <= tol * max(1.0, a.chi2)
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=tol)


def test_a_refit_gives_the_fresh_answer_without_rebuilding():
    e0, e1 = measure(TRUTH, SENSORS, 0), measure(TRUTH, SENSORS, 1)
    _clear()
    fresh = identify(BASE, e0, FIT, SENSORS)
    assert _clear() == (1, 1)  # one NLP and one set of Functions built by the fresh fit
    fresh = identify(BASE, e0, FIT, SENSORS)  # rebuilt from scratch
    misses = cache.info()["misses"]
    other = Identifier(BASE, FIT, SENSORS).fit(e1)  # a new identifier, other data, same size
    again = identify(BASE, e0, FIT, SENSORS)
    assert cache.info()["misses"] == misses  # nothing built by the refits
    assert _clear() == (1, 1)
    _same(fresh, again)
    assert any(abs(a.value - b.value) > 1e-6 for a, b in zip(fresh.estimates, other.estimates, strict=True))


def test_what_changes_the_problem_changes_the_key():
    e0 = measure(TRUTH, SENSORS, 0)
    _clear()
    identify(BASE, e0, FIT, SENSORS)
    # another start (a changed copy of the robot), another size, other encoder errors: new NLPs
    identify(BASE.replace_actuator(kA=62.0), e0, FIT, SENSORS)
    short = measure(simulate(BASE.replace_actuator(EA_B=850.0, kA=60.0),
                             np.linspace(0.6276, 0.6742, 24)), SENSORS, 0)
    identify(BASE, short, FIT, SENSORS)
    shifted = Sensors(SENSORS.lB0, SENSORS.lA.with_errors(offset=1e-4), SENSORS.lE)
    identify(BASE, e0, FIT, shifted)
    # only the declared noise differs: the same problem (the noise weights the data)
    noisier = Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=3e-4), lx_ep_40("lE", noise_sd=3e-4))
    identify(BASE, e0, FIT, noisier)
    assert _clear() == (4, 3)


def test_each_thread_owns_its_nlp():
    e0 = measure(TRUTH, SENSORS, 0)
    _clear()
    main = identify(BASE, e0, FIT, SENSORS)
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("res", identify(BASE, e0, FIT, SENSORS)))
    t.start()
    t.join()
    _same(main, out["res"])
    assert _clear() == (2, 1)  # one NLP per thread (IPOPT's stats are per call), one Functions
