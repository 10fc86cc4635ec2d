"""The cascade controller alone (cdpr.control.CascadeController) on plants whose answer is known.

Anti-windup: a saturated loop (winch speed limit; a clamped outer command) must not overshoot
after the saturation ends, where the plain integrator (anti_windup="none", same gains) does.
"""

from __future__ import annotations

import numpy as np
import pytest

from cdpr import InvalidInputError
from cdpr.control import CascadeController, ControlOptions

DT = 0.01


def _winch_step(anti_windup: str, n: int = 600) -> np.ndarray:
    """The inner loop on a pure integrator plant (lB0' = u), a 20 mm step, 10 mm/s speed limit."""
    o = ControlOptions(kp_winch=5.0, ki_winch=20.0, v_max=0.01, a_max=1.0,
                       anti_windup=anti_windup)
    c = CascadeController(o)
    lB0, out = 0.0, []
    for _ in range(n):
        u, _, _ = c.inner(0.02, lB0, 0.0)
        assert abs(u) <= o.v_max
        lB0 += u * DT
        out.append(lB0)
    return np.array(out)


def test_winch_anti_windup_prevents_overshoot() -> None:
    plain = _winch_step("none")
    for scheme in ("back-calculation", "clamping"):
        held = _winch_step(scheme)
        assert held[-1] == pytest.approx(0.02, abs=1e-5)  # both settle on the command
        over_plain, over_held = plain.max() - 0.02, held.max() - 0.02
        assert over_plain > 2e-3  # the wound-up integrator overshoots by millimetres
        assert over_held < 0.1 * over_plain


def _outer_clamped(anti_windup: str, n: int = 1000, release: int = 150) -> np.ndarray:
    """Outer loop on an ideal plant (lE = lE0 + (lB0 - lB0_ff) / g), the command clamped at
    lB0_ff + 2 mm for the first ``release`` samples while the reference asks for 10 mm of lE."""
    o = ControlOptions(kp_outer=0.3, ki_outer=3.0, anti_windup=anti_windup)
    c = CascadeController(o)
    g, ff, lE0, ref = 1.5, 0.65, 0.20, 0.21
    lE, out = lE0, []
    for k in range(n):
        def clamp(raw: float, k: int = k) -> tuple[float, tuple[str, ...]]:
            return (min(raw, ff + 0.002), ("tension",)) if k < release and raw > ff + 0.002 \
                else (raw, ())
        cmd, _ = c.outer(ref, lE, ff, g, clamp)
        lE = lE0 + (cmd - ff) / g
        out.append(lE)
    return np.array(out)


def test_outer_anti_windup_prevents_overshoot() -> None:
    plain = _outer_clamped("none")
    for scheme in ("back-calculation", "clamping"):
        held = _outer_clamped(scheme)
        assert held[-1] == pytest.approx(0.21, abs=1e-6)
        assert plain.max() - 0.21 > 1e-3
        assert held.max() - 0.21 < 0.1 * (plain.max() - 0.21)


def test_acceleration_limit() -> None:
    o = ControlOptions(kp_winch=100.0, ki_winch=0.0, v_max=1.0, a_max=2.0)
    c = CascadeController(o)
    us = [c.inner(0.05, 0.0, 0.0) for _ in range(3)]
    assert [u for u, _, _ in us] == pytest.approx([0.02, 0.04, 0.06])
    assert all(acc for _, _, acc in us)


@pytest.mark.parametrize("field, value", [("dt", 0.0), ("v_max", -1.0), ("kp_outer", np.nan),
                                          ("tension_max", -5.0), ("anti_windup", "magic")])
def test_bad_options(field: str, value: object) -> None:
    with pytest.raises(InvalidInputError, match=field):
        ControlOptions(**{field: value})
