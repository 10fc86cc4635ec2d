"""An experiment's measurements: the CSV and NPZ formats, loading with validation, writing.

Format (one sample per row; docs in docs/guide/estimation-identification.md and
:func:`load_experiment`)::

    # cdpr-experiment 1
    # winch_zero = 0.545        [m]  lB0 at winch count 0 (needed with a "winch [count]" column)
    # winch_count = 9.996e-06   [m]  cable per winch count (default: the prototype's)
    # lA_count = 0.000408163    [m]  per lA count (default: the LX-EP-40's 1/2.45 mm)
    time [s],lB0 [m],lA [m],lE [m]
    0.000,0.62500,0.09388,0.20206
    ...

Columns: ``time [s]`` (required, strictly increasing, evenly spaced: a gap of more than 1.5
median steps is a dropped sample and an error); the winch as ``lB0 [m]`` or ``winch [count]``
(one of them); the spring-branch encoder as ``lA [m]`` or ``lA [count]`` (one of them);
optionally EE2's position ``lE [m]`` or ``lE [count]`` (the paper's Section 8 "lD"); optionally
EE1's pose as all six of ``x [m]``, ``y [m]``, ``z [m]``, ``rx [rad]``, ``ry [rad]``,
``rz [rad]`` (Euler angles, docs/model.md section 1.4). No empty cell, NaN or unknown column is
accepted: every problem is a :class:`~cdpr.errors.DataFileError` naming the file, the row and
the column. The file is UTF-8, with or without a byte-order mark (a spreadsheet's); another
encoding is a :class:`~cdpr.errors.DataFileError` naming the byte offset. Counts are converted
to readings in metres with the counts given in the header.

An NPZ file holds the same columns as arrays keyed by their headers (``"time [s]"``...) and the
header values as 0-d arrays keyed ``"# winch_zero"``...
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.errors import DataFileError
from cdpr.io.text import read_text
from cdpr.sensors.encoder import LX_EP_40_COUNTS_PER_MM, winch_count

__all__ = ["GAP_FACTOR", "POSE_COLUMNS", "Experiment", "load_experiment", "number_row"]

#: A time step longer than this many median steps is a dropped sample.
GAP_FACTOR = 1.5
POSE_COLUMNS = ("x [m]", "y [m]", "z [m]", "rx [rad]", "ry [rad]", "rz [rad]")
_CHANNELS = {"lB0": ("lB0 [m]", "winch [count]"), "lA": ("lA [m]", "lA [count]"),
             "lE": ("lE [m]", "lE [count]")}
_COUNT_KEYS = {"winch [count]": "winch_count", "lA [count]": "lA_count", "lE [count]": "lE_count"}
_DEFAULT_COUNTS = {"winch_count": winch_count(), "lA_count": 1e-3 / LX_EP_40_COUNTS_PER_MM,
                   "lE_count": 1e-3 / LX_EP_40_COUNTS_PER_MM}
_KNOWN = {"time [s]", *POSE_COLUMNS, *(c for cs in _CHANNELS.values() for c in cs)}
_META = {"winch_zero", "winch_count", "lA_count", "lE_count"}


@dataclass(frozen=True, eq=False)
class Experiment:
    """One recorded (or synthetic) experiment: readings in metres, one per sample.

    Parameters
    ----------
    time
        Sample times [s], strictly increasing, evenly spaced (no dropped sample).
    lB0
        Winch readings of the unstretched cable length [m].
    lA
        Spring-branch encoder readings [m].
    lE
        EE2-encoder readings of EE2's position along the rod [m], or None.
    poses
        EE1's pose per sample as ``(N, 6)`` ``[x, y, z, rx, ry, rz]`` [m, rad], or None (the
        model's pose).
    name
        A label (the file name when loaded).
    allow_gaps
        Accept uneven time steps (then a dropped sample is not an error).
    """

    time: np.ndarray
    lB0: np.ndarray
    lA: np.ndarray
    lE: np.ndarray | None = None
    poses: np.ndarray | None = None
    name: str = "<data>"
    allow_gaps: bool = field(default=False, compare=False)

    def __post_init__(self) -> None:
        n = None
        for key in ("time", "lB0", "lA", "lE", "poses"):
            v = getattr(self, key)
            if v is None and key in ("lE", "poses"):
                continue
            col = _column_of(key)
            try:
                a = np.array(v, dtype=float)
            except (TypeError, ValueError):
                raise DataFileError(self.name, v, "real numbers", column=col) from None
            want = 2 if key == "poses" else 1
            if a.ndim != want or (key == "poses" and a.shape[1] != 6) or a.shape[0] == 0:
                raise DataFileError(self.name, a.shape, "(N,) samples" if want == 1 else
                                    "(N, 6) poses [x, y, z, rx, ry, rz]", column=col)
            n = a.shape[0] if n is None else n
            if a.shape[0] != n:
                raise DataFileError(self.name, a.shape[0], f"{n} samples, as the time column",
                                    column=col)
            bad = np.argwhere(~np.isfinite(a))
            if bad.size:
                r = int(bad[0][0])
                c = POSE_COLUMNS[int(bad[0][1])] if key == "poses" else col
                raise DataFileError(self.name, a[r].tolist() if a.ndim > 1 else float(a[r]),
                                    "a finite number (no NaN, no empty cell)", column=c, row=r)
            a.setflags(write=False)
            object.__setattr__(self, key, a)
        _check_time(self.name, self.time, self.allow_gaps)
        for key in ("lB0", "lA"):
            neg = np.flatnonzero(getattr(self, key) < 0)
            if neg.size:
                raise DataFileError(self.name, float(getattr(self, key)[neg[0]]),
                                    "a length >= 0 [m]", column=_column_of(key), row=int(neg[0]))

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time.shape[0])

    def columns(self) -> dict[str, np.ndarray]:
        """The columns keyed by their headers, readings in metres."""
        out = {"time [s]": self.time, "lB0 [m]": self.lB0, "lA [m]": self.lA}
        if self.lE is not None:
            out["lE [m]"] = self.lE
        if self.poses is not None:
            out.update({c: self.poses[:, i] for i, c in enumerate(POSE_COLUMNS)})
        return out

    def save_csv(self, path: str | Path) -> Path:
        """Write the CSV format (readings in metres, 17 significant digits) and return the path."""
        p = Path(path)
        cols = self.columns()
        data = np.column_stack(list(cols.values()))
        lines = ["# cdpr-experiment 1", ",".join(cols)]
        lines += [",".join(f"{v:.17g}" for v in row) for row in data]
        p.write_text("\n".join(lines) + "\n", encoding="utf-8")
        return p

    def save_npz(self, path: str | Path) -> Path:
        """Write the NPZ format (arrays keyed by the CSV headers) and return the path."""
        p = Path(path)
        with p.open("wb") as f:
            np.savez(f, **self.columns())
        return p


def _column_of(key: str) -> str:
    return {"time": "time [s]", "poses": "pose"}.get(key) or _CHANNELS[key][0]


def _check_time(name: str, t: np.ndarray, allow_gaps: bool) -> None:
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        r = int(bad[0]) + 1
        raise DataFileError(name, float(t[r]), f"a time > {t[r - 1]:.9g} s of the previous row "
                            "(strictly increasing)", column="time [s]", row=r)
    if allow_gaps or dt.size < 2:
        return
    step = float(np.median(dt))
    gaps = np.flatnonzero(dt > GAP_FACTOR * step)
    if gaps.size:
        r = int(gaps[0]) + 1
        missing = round(float(dt[gaps[0]]) / step) - 1
        raise DataFileError(name, float(t[r]), f"the next sample {step:.6g} s after "
                            f"{t[r - 1]:.9g} s: about {missing} sample(s) dropped before this "
                            "row (pass allow_gaps=True to accept)", column="time [s]", row=r)


def _assemble(name: str, cols: dict[str, np.ndarray], meta: dict[str, float],
              lines: list[int] | None, allow_gaps: bool) -> Experiment:
    unknown = [c for c in cols if c not in _KNOWN]
    if unknown:
        raise DataFileError(name, unknown[0], f"a known column among {sorted(_KNOWN)} (with its "
                            "unit in brackets)", column=unknown[0])
    if "time [s]" not in cols:
        raise DataFileError(name, sorted(cols), "a 'time [s]' column", column="time [s]")
    for c, v in cols.items():  # NaN check here too, to name the CSV line
        bad = np.flatnonzero(~np.isfinite(v))
        if bad.size:
            r = int(bad[0])
            raise DataFileError(name, float(v[r]), "a finite number (no NaN, no empty cell)",
                                column=c, row=r, line=None if lines is None else lines[r])
    out: dict[str, Any] = {}
    for key, (metres, counts) in _CHANNELS.items():
        have = [c for c in (metres, counts) if c in cols]
        if len(have) == 2:
            raise DataFileError(name, have, f"only one of {metres!r}, {counts!r}", column=counts)
        if not have:
            if key != "lE":
                raise DataFileError(name, sorted(cols), f"a column {metres!r} or {counts!r}",
                                    column=metres)
            continue
        c = have[0]
        v = cols[c]
        if c == counts:
            nonint = np.flatnonzero(v != np.rint(v))
            if nonint.size:
                r = int(nonint[0])
                raise DataFileError(name, float(v[r]), "an integer count", column=c, row=r,
                                    line=None if lines is None else lines[r])
            v = v * meta.get(_COUNT_KEYS[c], _DEFAULT_COUNTS[_COUNT_KEYS[c]])
            if key == "lB0":
                if "winch_zero" not in meta:
                    raise DataFileError(name, None, "a header line '# winch_zero = <lB0 at count "
                                        "0 [m]>' with a 'winch [count]' column", column=c)
                v = v + meta["winch_zero"]
        out[key] = v
    pose_cols = [c for c in POSE_COLUMNS if c in cols]
    if pose_cols and len(pose_cols) != 6:
        missing = [c for c in POSE_COLUMNS if c not in cols]
        raise DataFileError(name, pose_cols, f"all six pose columns (missing {missing})",
                            column=missing[0])
    poses = np.column_stack([cols[c] for c in POSE_COLUMNS]) if pose_cols else None
    try:
        return Experiment(cols["time [s]"], out["lB0"], out["lA"], out.get("lE"), poses, name,
                          allow_gaps)
    except DataFileError as err:
        if lines is None or err.row is None or err.line is not None:
            raise
        raise DataFileError(name, err.value, err.expected, column=err.column, row=err.row,
                            line=lines[err.row]) from None


def number_row(name: str, header: list[str], cells: list[str], row: int, line: int
               ) -> list[float]:
    """One CSV data row as numbers, an empty cell as NaN (for the caller's finite check).

    Parameters
    ----------
    name
        The file (for the message).
    header
        The column names.
    cells
        The row's cells, stripped.
    row, line
        The data row's index (0-based) and its line in the file (1-based).

    Raises
    ------
    DataFileError
        Another number of cells than the header's, or a cell that is not a number, naming the
        file, line, row and column.
    """
    if len(cells) != len(header):
        raise DataFileError(name, len(cells), f"{len(header)} cells as in the header", row=row,
                            line=line)
    out = []
    for c, cell in zip(header, cells, strict=True):
        try:
            out.append(float(cell) if cell else math.nan)
        except ValueError:
            raise DataFileError(name, cell, "a number", column=c, row=row, line=line) from None
    return out


def _read_csv(path: Path) -> tuple[dict[str, np.ndarray], dict[str, float], list[int]]:
    name = str(path)
    text = read_text(path, DataFileError, "an experiment file (CSV)")  # UTF-8, optional BOM
    meta: dict[str, float] = {}
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    for ln, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s:
            continue
        if s.startswith("#"):
            body = s[1:].split("[")[0].strip()
            if "=" in body:
                key, _, val = (x.strip() for x in body.partition("="))
                if key not in _META:
                    raise DataFileError(name, key, f"a header key among {sorted(_META)}", line=ln)
                try:
                    meta[key] = float(val)
                except ValueError:
                    raise DataFileError(name, val, f"a number for {key}", line=ln) from None
                if not math.isfinite(meta[key]):
                    raise DataFileError(name, val, f"a finite number for {key}", line=ln)
            continue
        cells = [c.strip() for c in s.split(",")]
        if header is None:
            header = cells
            dup = {c for c in cells if cells.count(c) > 1}
            if dup:
                raise DataFileError(name, sorted(dup), "each column once", column=sorted(dup)[0],
                                    line=ln)
            continue
        rows.append(number_row(name, header, cells, len(rows), ln))
        lines.append(ln)
    if header is None or not rows:
        raise DataFileError(name, None, "a header row and at least one data row")
    data = np.array(rows)
    return {c: data[:, i] for i, c in enumerate(header)}, meta, lines


def load_experiment(path: str | Path, *, allow_gaps: bool = False) -> Experiment:
    """Load an experiment from a CSV or NPZ file (format in this module's docstring).

    Parameters
    ----------
    path
        ``.csv`` or ``.npz`` file.
    allow_gaps
        Accept uneven time steps instead of reporting dropped samples.

    Raises
    ------
    DataFileError
        For any malformed content, naming the file, the column and the row (and the CSV line).
    """
    p = Path(path)
    if not p.is_file():
        raise DataFileError(str(p), str(p), "an existing .csv or .npz file")
    if p.suffix.lower() == ".npz":
        try:
            with np.load(p, allow_pickle=False) as z:
                raw = {k: np.asarray(z[k]) for k in z.files}
        except (OSError, ValueError) as err:
            raise DataFileError(str(p), str(err), "a readable .npz file") from None
        meta = {k[1:].strip(): float(v) for k, v in raw.items() if k.startswith("#")}
        bad = [k for k in meta if k not in _META]
        if bad:
            raise DataFileError(str(p), bad[0], f"a header key among {sorted(_META)}")
        cols = {}
        for k, v in raw.items():
            if k.startswith("#"):
                continue
            if v.ndim != 1 or not np.issubdtype(v.dtype, np.number):
                raise DataFileError(str(p), v.shape, "a 1-d numeric array", column=k)
            cols[k] = v.astype(float)
        return _assemble(str(p), cols, meta, None, allow_gaps)
    if p.suffix.lower() != ".csv":
        raise DataFileError(str(p), p.suffix, "a .csv or .npz file")
    cols, meta, lines = _read_csv(p)
    return _assemble(str(p), cols, meta, lines, allow_gaps)
