"""A computed workspace map: per-pose feasibility, margins, reasons, and its NPZ file."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.io.model_file import loads
from cdpr.workspace.chunks import REASONS, Reason
from cdpr.workspace.grid import PoseGrid, WorkspaceSettings

__all__ = ["WorkspaceMap"]


@dataclass(frozen=True)
class WorkspaceMap:
    """A tension-feasibility map: per pose (``grid.shape``) and per internal state (``+ (K,)``).

    Attributes
    ----------
    model_name
        The robot's name.
    model_text
        The robot as model-file TOML text (reload with :func:`cdpr.io.model_file.loads`).
    grid
        The poses.
    settings
        The internal states and tolerances.
    feasible
        The robot can hold the pose for at least one of the lE values (bool, ``grid.shape``).
    margin
        Best capacity margin (docs/model.md) over the lE values [N] (NaN where no equilibrium or
        the wrench is outside the span of the cables).
    reason
        Reason code (:data:`REASONS`), 0 where feasible; for an infeasible pose, the reason at the
        lE value that came closest (largest margin, else the first lE).
    limit_cable
        Cable index of a bound reason (-1 otherwise), int16.
    lE_min, lE_max
        Smallest and largest feasible lE [m] among the samples (NaN where none).
    lE_contiguous
        The feasible lE samples form one run (no infeasible sample between them).
    feasible_k, margin_k, reason_k, limit_cable_k, lB0_k
        The same per lE sample, shape ``grid.shape + (K,)``; ``lB0_k`` is the winch length [m]
        of the actuator's equilibrium (``grid.shape + (K, k)`` with k > 1 actuators, model order).
    stats
        Timing and run information: ``time_s``, ``poses_per_s``, ``chunk``, ``n_chunks``,
        ``executor``.
    criterion, criteria_names
        With ``compute_map(criteria=...)``: which check decided each pose (``grid.shape``,
        int16): -1 feasible, 0 the map's own (actuator and tensions, see ``reason``), ``i + 1``
        the criterion ``criteria_names[i]`` (``reason`` is then ``Reason.CRITERION``); None and
        () without criteria.
    limit_actuator, limit_actuator_k
        Index (model order) of the actuator whose check gave an actuator reason (the first that
        failed), -1 otherwise (int16, ``grid.shape`` and per sample); None in maps saved
        before they were recorded.
    """

    model_name: str
    model_text: str
    grid: PoseGrid
    settings: WorkspaceSettings
    feasible: np.ndarray
    margin: np.ndarray
    reason: np.ndarray
    limit_cable: np.ndarray
    lE_min: np.ndarray
    lE_max: np.ndarray
    lE_contiguous: np.ndarray
    feasible_k: np.ndarray
    margin_k: np.ndarray
    reason_k: np.ndarray
    limit_cable_k: np.ndarray
    lB0_k: np.ndarray
    stats: dict[str, Any] = field(default_factory=dict)
    criterion: np.ndarray | None = None
    criteria_names: tuple[str, ...] = ()
    limit_actuator: np.ndarray | None = None
    limit_actuator_k: np.ndarray | None = None

    _ARRAYS = ("feasible", "margin", "reason", "limit_cable", "lE_min", "lE_max",
               "lE_contiguous", "feasible_k", "margin_k", "reason_k", "limit_cable_k", "lB0_k")

    @classmethod
    def from_samples(cls, robot_text: str, grid: PoseGrid, settings: WorkspaceSettings,
                     k_arrays: dict[str, np.ndarray], stats: dict[str, Any], *,
                     name: str | None = None) -> WorkspaceMap:
        """Aggregate per-sample (N, K) arrays over the lE samples into a map.

        ``name`` is the robot's name (default: parsed from ``robot_text``).
        """
        f, mg, rs = k_arrays["feasible"], k_arrays["margin"], k_arrays["reason"]
        lE = np.array(settings.lE) if settings.lE else np.array([np.nan])
        any_f = f.any(axis=1)
        score = np.where(np.isnan(mg), -np.inf, mg)
        best = np.argmax(score, axis=1)
        ar = np.arange(len(f))
        with np.errstate(invalid="ignore"):
            lE_min = np.where(any_f, np.min(np.where(f, lE, np.inf), axis=1), np.nan)
            lE_max = np.where(any_f, np.max(np.where(f, lE, -np.inf), axis=1), np.nan)
        first = np.argmax(f, axis=1)
        last = f.shape[1] - 1 - np.argmax(f[:, ::-1], axis=1)
        runs = f.sum(axis=1)
        contiguous = any_f & (runs == last - first + 1)
        mg_best = mg[ar, best]
        shape, K = grid.shape, f.shape[1]

        def g(a: np.ndarray) -> np.ndarray:
            return a.reshape(shape)

        def gk(a: np.ndarray) -> np.ndarray:
            return a.reshape((*shape, K, *a.shape[2:]))

        act = k_arrays.get("actuator")
        return cls(
            loads(robot_text).name if name is None else name, robot_text, grid, settings,
            g(any_f), g(mg_best), g(rs[ar, best]), g(k_arrays["limit_cable"][ar, best]),
            g(lE_min), g(lE_max), g(contiguous),
            gk(f), gk(mg), gk(rs), gk(k_arrays["limit_cable"]), gk(k_arrays["lB0"]), stats,
            limit_actuator=None if act is None else g(act[ar, best]),
            limit_actuator_k=None if act is None else gk(act))

    @property
    def fraction(self) -> float:
        """Fraction of the grid's poses that are feasible."""
        return float(np.mean(self.feasible))

    def reason_counts(self, by_cable: bool = False) -> dict[str, int]:
        """Number of poses per reason, non-zero counts only.

        Parameters
        ----------
        by_cable
            False: keys are the texts of :data:`REASONS`. True: a bound reason is split per
            cable and names it, e.g. ``"tensions: lower bound of cable 3 'c3' cannot be met"``.
        """
        if not by_cable:
            codes, counts = np.unique(self.reason, return_counts=True)
            return {REASONS[int(c)]: int(n) for c, n in zip(codes, counts, strict=True)}
        robot = loads(self.model_text)
        names = [c.name for c in robot.cables]
        actuators = [a.name for a in robot.actuators]
        act = (np.full(self.reason.shape, -1) if self.limit_actuator is None
               else self.limit_actuator)
        pairs, counts = np.unique(np.stack([self.reason.ravel().astype(int),
                                            self.limit_cable.ravel().astype(int),
                                            np.asarray(act).ravel().astype(int)]),
                                  axis=1, return_counts=True)
        out: dict[str, int] = {}
        for (code, j, i), n in zip(pairs.T, counts, strict=True):
            if code in (Reason.LOWER_BOUND, Reason.UPPER_BOUND) and 0 <= j < len(names):
                side = "lower" if code == Reason.LOWER_BOUND else "upper"
                key = f"tensions: {side} bound of cable {j} {names[j]!r} cannot be met"
            elif len(actuators) > 1 and 0 <= i < len(actuators):
                text = REASONS[int(code)].removeprefix("actuator: ")
                key = f"actuator {i} {actuators[i]!r}: {text}"
            else:
                key = REASONS[int(code)]
            out[key] = out.get(key, 0) + int(n)
        return out

    def summary(self) -> dict[str, Any]:
        """Plain summary (JSON): model, grid, settings, feasible fraction, reasons, stats."""
        ok = self.feasible
        return {
            "model": self.model_name, "poses": self.grid.size, "grid_shape": self.grid.shape,
            "lE_m": list(self.settings.lE), "feasible_poses": int(ok.sum()),
            "feasible_fraction": self.fraction,
            "margin_N": {"max": float(np.nanmax(self.margin)) if ok.any() else None,
                         "median_feasible": float(np.median(self.margin[ok])) if ok.any()
                         else None},
            "reasons": self.reason_counts(by_cable=True),
            "stats": self.stats,
        }

    def save(self, path: str | Path) -> Path:
        """Write the map, grid, settings and the model's TOML text to an ``.npz`` archive."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: getattr(self, k) for k in self._ARRAYS}
        np.savez_compressed(
            p, **arrays, grid_x=self.grid.x, grid_y=self.grid.y, grid_z=self.grid.z,
            grid_rotations=self.grid.rotations, model_text=np.array(self.model_text),
            settings=np.array(json.dumps(dataclasses.asdict(self.settings))),
            stats=np.array(json.dumps(self.stats, default=str)),
            **({} if self.criterion is None else {
                "criterion": self.criterion, "criteria_names": np.array(self.criteria_names)}),
            **({} if self.limit_actuator is None else {
                "limit_actuator": self.limit_actuator,
                "limit_actuator_k": self.limit_actuator_k}),
        )
        return p

    @classmethod
    def load(cls, path: str | Path) -> WorkspaceMap:
        """Read a map written by :meth:`save`.

        Raises
        ------
        InvalidInputError
            If the file is not a workspace map archive.
        """
        try:
            with np.load(path) as z:
                data = {k: z[k] for k in z.files}
            grid = PoseGrid(data["grid_x"], data["grid_y"], data["grid_z"],
                            data["grid_rotations"])
            s = json.loads(str(data["settings"]))
            settings = WorkspaceSettings(**{**s, "lE": tuple(s["lE"]),
                                            "lE_table": tuple(map(tuple, s.get("lE_table", ())))})
            text = str(data["model_text"])
            arrays = {k: data[k] for k in cls._ARRAYS}
            if "criterion" in data:
                arrays["criterion"] = data["criterion"]
                arrays["criteria_names"] = tuple(str(v) for v in data["criteria_names"])
            for key in ("limit_actuator", "limit_actuator_k"):
                if key in data:
                    arrays[key] = data[key]
        except (OSError, KeyError, ValueError) as err:
            raise InvalidInputError("path", str(path), "a workspace map .npz") from err
        return cls(loads(text).name, text, grid, settings, **arrays,
                   stats=json.loads(str(data["stats"])))
