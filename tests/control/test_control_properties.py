"""Hypothesis properties of the control layer against independent oracles (no simulation run).

- The period refusal of :class:`ControlOptions` (rule 1 of cdpr.control.sampling) agrees with the
  sampled winch loop simulated step by step in plain numpy, for random PID gains and periods.
- :func:`limit_command` without EE1 is numpy's clip to the tension bounds, naming "tension"
  exactly when it clipped.
- Rule 2 on one mode: refused iff ``exp(Re dt) > 1 %`` and ``|Im| dt >= pi``, written out.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from cdpr.control import ControlOptions, limit_command
from cdpr.control.sampling import check_modes
from cdpr.errors import InvalidInputError

SETTINGS = settings(max_examples=60, deadline=None)


def _growth(kp: float, ki: float, kd: float, dt: float, steps: int = 3000) -> float:
    """|lB0| after ``steps`` samples of the winch's PID on ``d lB0/dt = u`` from 1 (numpy)."""
    lB0 = prev = 1.0
    integral = 0.0
    for _ in range(steps):
        e = -lB0
        u = kp * e + integral - kd * (lB0 - prev) / dt
        integral += ki * e * dt
        prev, lB0 = lB0, lB0 + dt * u
        if not abs(lB0) < 1e6:
            return math.inf
    return abs(lB0) + abs(prev - lB0)


@SETTINGS
@given(kp=st.floats(0.5, 100.0), ki=st.floats(0.0, 500.0), kd=st.floats(0.0, 0.5),
       dt=st.floats(1e-3, 0.3))
def test_period_refusal_agrees_with_the_sampled_loop(kp, ki, kd, dt) -> None:
    g = _growth(kp, ki, kd, dt)
    assume(g < 1e-3 or g > 10.0)  # the simulation is decisive (not on the boundary)
    try:
        ControlOptions(dt=dt, kp_winch=kp, ki_winch=ki, kd_winch=kd)
        accepted = True
    except InvalidInputError as exc:
        assert exc.name == "dt"
        accepted = False
    assert accepted == (g < 1e-3)


@SETTINGS
@given(raw=st.floats(-2.0, 2.0), lo=st.floats(-1.0, 1.0), width=st.floats(0.0, 1.0),
       side=st.sampled_from(["both", "low", "high"]))
def test_limit_command_is_the_clip_to_the_tension_bounds(raw, lo, width, side) -> None:
    bounds = {"both": (lo, lo + width), "low": (lo, math.inf), "high": (-math.inf, lo)}[side]
    cmd, names = limit_command(raw, 0.0, bounds=bounds)
    assert cmd == float(np.clip(raw, *bounds))
    assert names == (("tension",) if cmd != raw else ())


@SETTINGS
@given(re=st.floats(-500.0, -0.1), im=st.floats(0.1, 500.0), dt=st.floats(1e-4, 1.0))
def test_sampling_rule_on_one_mode(re, im, dt) -> None:
    # refused iff the mode neither decays below 1 % within a sample nor is sampled > 2x/period
    settles = math.exp(re * dt) <= 0.01
    aliased = im * dt >= math.pi
    assume(abs(math.exp(re * dt) - 0.01) > 1e-9 and abs(im * dt - math.pi) > 1e-9)
    try:
        check_modes(np.array([complex(re, im), complex(re, -im), -1.0]), dt)
        refused = False
    except InvalidInputError as exc:
        assert exc.name == "dt"
        refused = True
    assert refused == (aliased and not settles)
