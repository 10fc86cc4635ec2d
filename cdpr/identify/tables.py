"""Repeatability and deviation tables from data, as the paper's Tables 8-10.

- :func:`repeatability_table` (Table 8): several runs over the same winch stretch are
  interpolated onto a common lB0 grid. At each grid point it takes the range (max - min) and the
  sample standard deviation across runs, and reports their maximum and mean.
- :func:`deviation_table` (Tables 9, 10): the error ``measured - predicted`` of one channel,
  with its max (largest in magnitude, signed), min (smallest in magnitude, signed), mean and
  standard deviation. It also gives the measured range, and the relative error as the mean error
  over that range (Table 10's "mean error comparing with the range of each measure"). The sign
  is the paper's Section 8 one (real minus model); eq. 40 of the simulation section uses model
  minus simulation instead.
- :func:`predict_readings`: what a model predicts each encoder reads at an experiment's winch
  readings, for measured-vs-predicted tables of a model that was not fitted to the data.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from cdpr.actuator.solver import ActuatorSolver
from cdpr.errors import InvalidInputError
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.sensors.data import Experiment
from cdpr.sensors.encoder import Sensors

__all__ = ["deviation_table", "predict_readings", "repeatability_table"]


def deviation_table(measured: Any, predicted: Any) -> dict[str, float]:
    """Deviation of measured from predicted readings of one channel [m] (Tables 9 and 10).

    Returns
    -------
    dict
        ``range_min``, ``range_max`` (measured) [m], ``max_error``, ``min_error``,
        ``mean_error``, ``sd_error`` [m] and ``relative_error`` [-] = mean error / range.
    """
    m = np.asarray(measured, float)
    p = np.asarray(predicted, float)
    if m.shape != p.shape or m.ndim != 1 or m.size < 2:
        raise InvalidInputError("predicted", p.shape, f"the shape of measured {m.shape}, >= 2")
    if not (np.all(np.isfinite(m)) and np.all(np.isfinite(p))):
        raise InvalidInputError("measured", "NaN", "finite readings")
    e = m - p
    span = float(m.max() - m.min())
    return {"range_min": float(m.min()), "range_max": float(m.max()),
            "max_error": float(e[np.argmax(np.abs(e))]), "min_error": float(e[np.argmin(np.abs(e))]),
            "mean_error": float(e.mean()), "sd_error": float(e.std(ddof=1)),
            "relative_error": float(e.mean() / span) if span > 0 else float("nan")}


def repeatability_table(experiments: Sequence[Experiment], channel: str = "lA",
                        n_grid: int | None = None) -> dict[str, float]:
    """Repeatability of a channel over runs of the same sweep (Table 8) [m].

    Parameters
    ----------
    experiments
        Two or more runs; each is interpolated in its winch reading lB0.
    channel
        ``"lA"`` or ``"lE"``.
    n_grid
        Points of the common lB0 grid over the runs' overlap (default: the fewest samples).

    Returns
    -------
    dict
        ``max_range``, ``mean_range``, ``max_sd``, ``mean_sd`` [m] and the grid's ``lB0_min``,
        ``lB0_max`` [m].
    """
    if channel not in ("lA", "lE"):
        raise InvalidInputError("channel", channel, "'lA' or 'lE'")
    exps = list(experiments)
    if len(exps) < 2:
        raise InvalidInputError("experiments", len(exps), "two or more runs")
    for e in exps:
        if getattr(e, channel) is None:
            raise InvalidInputError("experiments", e.name, f"runs that record {channel}")
    lo = max(float(e.lB0.min()) for e in exps)
    hi = min(float(e.lB0.max()) for e in exps)
    if not hi > lo:
        raise InvalidInputError("experiments", (lo, hi), "runs whose lB0 ranges overlap")
    n = n_grid if n_grid is not None else min(e.n_samples for e in exps)
    grid = np.linspace(lo, hi, n)
    curves = []
    for e in exps:
        order = np.argsort(e.lB0, kind="stable")
        curves.append(np.interp(grid, e.lB0[order], getattr(e, channel)[order]))
    C = np.vstack(curves)
    rng = C.max(axis=0) - C.min(axis=0)
    sd = C.std(axis=0, ddof=1)
    return {"max_range": float(rng.max()), "mean_range": float(rng.mean()),
            "max_sd": float(sd.max()), "mean_sd": float(sd.mean()), "lB0_min": lo, "lB0_max": hi}


def predict_readings(robot: Robot, experiment: Experiment, sensors: Sensors | None = None, *,
                     actuator: str | int | None = None) -> dict[str, np.ndarray]:
    """The readings [m] a model predicts at an experiment's winch readings (no quantisation).

    The winch reading is converted to lB0 with the winch encoder's offset and scale, the
    equilibrium is solved along the samples (a trajectory), and the lengths are mapped through
    the lA and lE encoders' offset and scale. Returns ``{"lA": ..., "lE": ...}`` (``lE`` when
    recorded) and, if the model has no valid equilibrium at some samples, their indices as
    ``"invalid_samples"`` (their predictions are kept, flagged, not dropped).
    """
    sensors = Sensors.prototype() if sensors is None else sensors
    enc = sensors.lB0
    lB0 = (experiment.lB0 - enc.offset) / enc.gain
    poses = None if experiment.poses is None else [
        Pose.from_euler(q[:3], q[3:]) for q in experiment.poses]
    res = ActuatorSolver(robot, actuator).trajectory(lB0, poses=poses)
    out = {"lA": sensors.lA.gain * np.asarray(res.lA) + sensors.lA.offset}
    if experiment.lE is not None and sensors.lE is not None:
        out["lE"] = sensors.lE.gain * np.asarray(res.lE) + sensors.lE.offset
    bad = np.flatnonzero(~np.asarray(res.valid))
    if bad.size:
        out["invalid_samples"] = bad
    return out
