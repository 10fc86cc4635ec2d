"""An identification's data: stacked (:func:`stack`) and checked before IPOPT.

A fit on data that cannot determine its parameters does not fail loudly by itself: IPOPT
diverges ("Diverging_Iterates") on readings in millimetres or in swapped columns, and repeated
rows or a single sample give a "fit" with meaningless intervals (104 copies of one sample count
as 104 independent readings although they share one quantisation error). These checks refuse
such data with a :class:`~cdpr.errors.DataFileError` naming the experiment, the column, the
offending values and what was expected:

- :func:`check_ranges`: every lA reading, referred to the spring's length by the encoder's
  offset and gain, lies in the spring's linear range ``lA0 + spring_range`` and every lE reading
  on the rod ``[0, rod_length]``, each widened by :data:`RANGE_SLACK` of its width plus 5
  reading sd (a hint names millimetres or swapped columns when they explain the values);
- :func:`check_samples`: no sample is repeated exactly (every reading and the pose) unless the
  encoders declare noise, and the distinct samples leave at least one degree of freedom
  (readings - parameters - samples, one lB0 per sample being a nuisance unknown);
- :func:`check_start`: the starting model predicts each channel within :data:`START_SLACK` of
  its range width (median over the samples) of the readings; farther, the start is not in
  IPOPT's basin (a unit or column mistake, or a model far from the robot).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cdpr.errors import DataFileError, InvalidInputError
from cdpr.pose import Pose
from cdpr.robot import CompliantActuator
from cdpr.sensors.data import Experiment
from cdpr.sensors.encoder import Encoder, Sensors

__all__ = ["RANGE_SLACK", "REPEAT_P", "START_SLACK", "check_ranges", "check_samples", "check_start",
           "stack"]

#: Readings may leave their physical range by this fraction of its width (plus 5 sd).
RANGE_SLACK = 0.05
#: Smallest probability of the largest group of identical samples under the declared noise.
REPEAT_P = 1e-6
#: Largest median distance of the starting model's prediction to the readings, as a fraction of
#: the channel's range width.
START_SLACK = 0.25


def _ranges(actuator: CompliantActuator) -> dict[str, tuple[float, float, str]]:
    lo, hi = actuator.lA_range
    what = "the spring's linear range lA0 + spring_range"
    if actuator.spring_curve is not None:  # a force table may reach beyond the linear range
        x = actuator.lA0 + np.asarray(actuator.spring_curve)[:, 0]
        lo, hi = min(lo, float(x.min())), max(hi, float(x.max()))
        what = "the spring's range lA0 + spring_range and its spring_curve table"
    return {"lA": (lo, hi, what),
            "lE": (0.0, actuator.rod_length, "EE2's positions on the rod, 0..rod_length")}


def _hint(values: np.ndarray, other_values: np.ndarray | None, ch: str,
          ranges: dict[str, tuple[float, float, str]]) -> str:
    lo, hi, _ = ranges[ch]
    other = "lE" if ch == "lA" else "lA"
    olo, ohi, _ = ranges[other]
    if other_values is not None and np.all((values >= olo) & (values <= ohi)) \
            and np.all((other_values >= lo) & (other_values <= hi)):
        return f"; these fit the {other} column's range and its values this one's: are the lA" \
               " and lE headers swapped?"
    if np.all(values > 1.0) and np.all((values / 1000 >= lo) & (values / 1000 <= hi)):
        return "; these look like millimetres: give readings in metres"
    return ""


def stack(experiments: Sequence[Experiment], sensors: Sensors, pose: Pose
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The experiments' samples side by side, in the identification's layout.

    Parameters
    ----------
    experiments
        The experiments.
    sensors
        The encoders (their reading sd weight the readings).
    pose
        EE1's pose for experiments without a pose column.

    Returns
    -------
    Y, winv, P
        Readings (3, N) [m] of lB0, lA, lE; their weights 1/sd (3, N), 0 where not recorded;
        EE1's poses (12, N).

    Raises
    ------
    InvalidInputError
        If a recorded channel has no encoder in ``sensors``.
    """
    Y, Winv, P = [], [], []
    base = pose.as_vector()
    for e in experiments:
        n = e.n_samples
        y, wi = np.zeros((3, n)), np.zeros((3, n))
        for i, ch in enumerate(("lB0", "lA", "lE")):
            data, enc = getattr(e, ch), sensors.channels().get(ch)
            if data is None:
                continue
            if enc is None:
                raise InvalidInputError("sensors", sensors,
                                        f"an encoder for the {ch} recorded in {e.name}")
            y[i], wi[i] = data, 1.0 / enc.reading_sd
        Y.append(y)
        Winv.append(wi)
        if e.poses is None:
            P.append(np.tile(base[:, None], (1, n)))
        else:
            P.append(np.column_stack([Pose.from_euler(q[:3], q[3:]).as_vector() for q in e.poses]))
    return np.hstack(Y), np.hstack(Winv), np.hstack(P)


def check_ranges(experiments: Sequence[Experiment], sensors: Sensors,
                 actuator: CompliantActuator, fitted: Sequence[str] = ()) -> None:
    """Refuse lA and lE readings outside their physical ranges (see the module docstring).

    A channel whose offset is fitted (``lA_offset`` in ``fitted``) may sit anywhere: only its
    span must fit in the range.

    Raises
    ------
    DataFileError
        Naming the experiment, the column, the first offending row and value, the range and, when
        it explains the values, millimetres or swapped columns.
    """
    ranges = _ranges(actuator)
    for e in experiments:
        for ch in ("lA", "lE"):
            y = getattr(e, ch)
            enc = sensors.channels().get(ch)
            if y is None or enc is None:
                continue
            lo, hi, what = ranges[ch]
            x = (y - enc.offset) / enc.gain
            slack = RANGE_SLACK * (hi - lo) + 5 * enc.sd
            if f"{ch}_offset" in fitted:  # the fit places the readings: only their span counts
                lo, hi = float(np.min(x)), float(np.min(x)) + (hi - lo)
                what += " (its span, the offset being fitted)"
            bad = np.flatnonzero((x < lo - slack) | (x > hi + slack))
            if bad.size:
                r = int(bad[0])
                raise DataFileError(
                    e.name, float(y[r]), f"{ch} readings in metres within {what}, [{lo:.4g},"
                    f" {hi:.4g}] m (+- {slack:.2g} m); {bad.size} of {x.size} readings are"
                    f" outside, from {float(np.min(y)):.6g} to {float(np.max(y)):.6g}"
                    + _hint(x, getattr(e, "lE" if ch == "lA" else "lA"), ch, ranges),
                    column=f"{ch} [m]", row=r)


def check_samples(experiments: Sequence[Experiment], Y: np.ndarray, winv: np.ndarray,
                  P: np.ndarray, n_parameters: int, sensors: Sensors) -> None:
    """Refuse repeated samples without noise and too few distinct samples (module docstring).

    Repeated samples (every reading and the pose equal) are refused when the recorded lA and lE
    encoders declare no noise besides quantisation: their reading errors are then one and the
    same, not independent. With declared noise they are independent draws that quantisation made
    equal, and only count once towards the distinct samples.

    Parameters
    ----------
    experiments
        The experiments, in the order of the stacked samples.
    Y, winv, P
        Readings (3, N) [m], their weights (3, N) (0 where not recorded) and poses (12, N).
    n_parameters
        Fitted variables.
    sensors
        The encoders (their ``noise_sd``).

    Raises
    ------
    DataFileError
        Naming the experiment and the rows of the first repeat, or the number of distinct
        samples needed.
    """
    names = [e.name for e in experiments for _ in range(e.n_samples)]
    rows = np.concatenate([np.arange(e.n_samples) for e in experiments])
    key = np.vstack([np.where(winv > 0, Y, 0.0), winv, P]).T
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    n, distinct = key.shape[0], first.size
    recorded = [enc for i, (ch, enc) in enumerate(sensors.channels().items())
                if ch != "lB0" and np.any(winv[i] > 0)]
    inverse = np.asarray(inverse).ravel()
    if distinct < n and _repeats_unexplained(int(np.max(np.bincount(inverse))), recorded):
        dup = int(np.flatnonzero(np.arange(n) != first[inverse])[0])
        orig = int(first[inverse[dup]])
        raise DataFileError(
            names[dup], f"{n - distinct} of {n} samples repeat an earlier one",
            f"each sample once: row {rows[dup]} repeats row {rows[orig]} of {names[orig]} in every"
            " reading and the pose, more often than the encoders' declared noise explains (with"
            " no noise besides quantisation, repeats share one reading error and carry no new"
            " information): keep one of each, or declare the encoders' noise (noise_sd,"
            " --lA-noise/--lE-noise)",
            row=int(rows[dup]))
    per = np.count_nonzero(winv) / n - 1  # readings per sample besides its (unknown) lB0
    dof = round(distinct * per) - n_parameters
    if dof < 1:
        need = (f"at least {int(np.floor(n_parameters / per)) + 1} distinct samples"
                if per > 0 else "an lA or lE column besides the winch")
        raise DataFileError(
            names[0], f"{distinct} distinct sample(s) of {n}",
            f"{need} for {n_parameters} parameter(s): each sample's lB0 is an unknown too, so"
            f" these leave {dof} degrees of freedom (at least 1 is needed)")


def _repeats_unexplained(group: int, encoders: Sequence[Encoder]) -> bool:
    """Whether ``group`` identical samples are too unlikely under the encoders' white noise.

    Two readings of one length with white noise ``sd`` quantised at ``count`` coincide with
    probability about ``min(1, count / (2 sd sqrt(pi)))``; ``group`` identical samples have about
    that to the power ``group - 1`` per channel. Below :data:`REPEAT_P` (or with no noise at
    all, where repeats share one error) they are refused.
    """
    logp = 0.0
    for enc in encoders:
        if enc.noise_sd == 0:
            return True
        logp += (group - 1) * min(0.0, float(np.log(enc.count / (2 * enc.noise_sd * np.sqrt(np.pi)))))
    return logp < np.log(REPEAT_P)


def check_start(experiments: Sequence[Experiment], Y: np.ndarray, H0: np.ndarray,
                winv: np.ndarray, actuator: CompliantActuator, fitted: Sequence[str] = ()
                ) -> None:
    """Refuse data whose channels the starting model misses by far (module docstring).

    Parameters
    ----------
    Y, H0, winv
        Readings, the starting model's predicted readings and the weights (3, N).
    actuator
        The actuator (the channels' ranges).
    fitted
        The fitted names: a channel whose offset is fitted is judged by the spread of its miss
        about the median (the offset takes the rest).

    Raises
    ------
    DataFileError
        Naming the experiment and column, the median distance and the readings' span.
    """
    ranges = _ranges(actuator)
    k0 = 0
    for e in experiments:
        sl = slice(k0, k0 + e.n_samples)
        k0 += e.n_samples
        for i, ch in ((1, "lA"), (2, "lE")):
            if not np.all(winv[i, sl] > 0):
                continue
            lo, hi, _ = ranges[ch]
            miss = Y[i, sl] - H0[i, sl]
            if f"{ch}_offset" in fitted:
                miss = miss - np.median(miss)
            dev = float(np.median(np.abs(miss)))
            if dev > START_SLACK * (hi - lo):
                r = int(np.argmax(np.abs(miss)))
                raise DataFileError(
                    e.name, float(Y[i, sl][r]), f"{ch} readings near the starting model's: it"
                    f" predicts {float(H0[i, sl][r]):.6g} m here and misses the column by"
                    f" {dev:.3g} m in the median (more than {START_SLACK:g} of the range"
                    f" {hi - lo:.3g} m). Check the column's unit and header, or start from a"
                    " model closer to the robot", column=f"{ch} [m]", row=r)
