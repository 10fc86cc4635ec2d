"""Calibration measurements: EE1's measured poses and the measured cable lengths, CSV format.

Format (one measured pose per row)::

    # cdpr-calibration 1
    x [m],y [m],z [m],rx [rad],ry [rad],rz [rad],cable 1 [m],cable 2 [m],...
    0.012,-0.300,2.104,0.010,-0.020,0.150,8.7613,8.8020,...

Columns: EE1's pose as all six of ``x``, ``y``, ``z`` [m] and the Euler angles ``rx``, ``ry``,
``rz`` [rad] (``R = Rx Ry Rz``, docs/model.md section 1.4), then one column per measured cable,
headed by the cable's name, holding its measured length [m]. A unit in brackets is optional, but
if given it must be ``[m]`` (positions, lengths) or ``[rad]`` (angles). Lines starting with ``#``
are comments. No empty cell, NaN or repeated column is accepted: every problem is a
:class:`~cdpr.errors.DataFileError` naming the file, the row and the column. The file is UTF-8,
with or without a byte-order mark (:mod:`cdpr.io.text`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cdpr.errors import DataFileError
from cdpr.io.text import read_text
from cdpr.sensors.data import number_row

__all__ = ["POSE_NAMES", "CalibrationData", "load_calibration_data"]

#: The pose columns (without units) and their units.
POSE_NAMES = {"x": "m", "y": "m", "z": "m", "rx": "rad", "ry": "rad", "rz": "rad"}
_HEADER = re.compile(r"^(.*?)\s*\[([^\]]*)\]$")


@dataclass(frozen=True, eq=False)
class CalibrationData:
    """Measured poses of EE1 and the cable lengths measured at each.

    Parameters
    ----------
    poses
        (N, 6) ``[x, y, z, rx, ry, rz]`` per pose: O' in {F} [m] and Euler angles [rad],
        ``R = Rx Ry Rz``. The poses define the frames: {F} is the frame they are measured in,
        {M} the frame they locate.
    lengths
        (N, m) measured length [m] of each cable in ``cables`` at each pose.
    cables
        Names of the measured cables (columns of ``lengths``), each once.
    name
        A label (the file name when loaded).

    Raises
    ------
    DataFileError
        Shapes that do not match (``poses`` not (N, 6), ``lengths`` not (N, len(cables))), no
        pose, a value that is not a finite number (naming its row and column), a length <= 0,
        a repeated or empty cable name.
    """

    poses: np.ndarray
    lengths: np.ndarray
    cables: tuple[str, ...]
    name: str = "<data>"

    def __post_init__(self) -> None:
        cables = tuple(self.cables) if isinstance(self.cables, (list, tuple)) else None
        if (not cables or any(not isinstance(c, str) or not c for c in cables)
                or len(set(cables)) != len(cables)):
            raise DataFileError(self.name, self.cables, "the measured cables' names, each once")
        object.__setattr__(self, "cables", cables)
        shapes = {"poses": (None, 6), "lengths": (None, len(cables))}
        n = None
        for key, (_, cols) in shapes.items():
            try:
                a = np.array(getattr(self, key), dtype=float)
            except (TypeError, ValueError):
                raise DataFileError(self.name, getattr(self, key), "real numbers",
                                    column=key) from None
            what = ("(N, 6) poses [x, y, z (m), rx, ry, rz (rad)]" if key == "poses" else
                    f"(N, {cols}) lengths [m], one column per cable of {list(cables)}")
            if a.ndim != 2 or a.shape[1] != cols or a.shape[0] == 0:
                raise DataFileError(self.name, a.shape, what, column=key)
            n = a.shape[0] if n is None else n
            if a.shape[0] != n:
                raise DataFileError(self.name, a.shape, f"{n} rows, one per pose, as the poses",
                                    column=key)
            names = list(POSE_NAMES) if key == "poses" else list(cables)
            bad = np.argwhere(~np.isfinite(a))
            if bad.size:
                r, c = (int(x) for x in bad[0])
                raise DataFileError(self.name, float(a[r, c]), "a finite number (no NaN, no empty"
                                    " cell)", column=names[c], row=r)
            if key == "lengths" and np.any(a <= 0):
                r, c = (int(x) for x in np.argwhere(a <= 0)[0])
                raise DataFileError(self.name, float(a[r, c]), "a length > 0 [m]",
                                    column=names[c], row=r)
            a.setflags(write=False)
            object.__setattr__(self, key, a)

    @property
    def n_poses(self) -> int:
        """Number of measured poses N."""
        return int(self.poses.shape[0])

    def save_csv(self, path: str | Path) -> Path:
        """Write the CSV format (17 significant digits) and return the path."""
        p = Path(path)
        head = [f"{k} [{u}]" for k, u in POSE_NAMES.items()] + [f"{c} [m]" for c in self.cables]
        lines = ["# cdpr-calibration 1", ",".join(head)]
        lines += [",".join(f"{v:.17g}" for v in row)
                  for row in np.column_stack([self.poses, self.lengths])]
        p.write_text("\n".join(lines) + "\n", encoding="utf-8")
        return p


def _column(name: str, cell: str, ln: int) -> tuple[str, str | None]:
    """A header cell as ``(name, unit or None)``, checking the unit of a pose or length column."""
    m = _HEADER.match(cell)
    key, unit = (m.group(1), m.group(2).strip()) if m else (cell, None)
    want = POSE_NAMES.get(key, "m")
    if not key:
        raise DataFileError(name, cell, "a column name (a pose column or a cable's name)",
                            line=ln)
    if unit is not None and unit != want:
        raise DataFileError(name, cell, f"the unit [{want}] for the column {key!r}", column=cell,
                            line=ln)
    return key, unit


def load_calibration_data(path: str | Path) -> CalibrationData:
    """Load calibration measurements from a CSV file (format in this module's docstring).

    Parameters
    ----------
    path
        A ``.csv`` file.

    Returns
    -------
    CalibrationData

    Raises
    ------
    DataFileError
        A missing file, another encoding than UTF-8, a missing pose column, a bad unit, a
        repeated column, a cell that is not a number, a row of the wrong length, no data row:
        naming the file, the line, the row and the column.
    """
    p = Path(path)
    name = str(p)
    if not p.is_file():
        raise DataFileError(name, name, "an existing calibration file (CSV)")
    text = read_text(p, DataFileError, "a calibration file (CSV)")  # UTF-8, optional BOM
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    for ln, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s or s.startswith("#"):
            continue
        cells = [c.strip() for c in s.split(",")]
        if header is None:
            header = [_column(name, c, ln)[0] for c in cells]
            dup = sorted({c for c in header if header.count(c) > 1})
            if dup:
                raise DataFileError(name, dup, "each column once", column=dup[0], line=ln)
            missing = [k for k in POSE_NAMES if k not in header]
            if missing:
                raise DataFileError(name, cells, f"all six pose columns (missing {missing})",
                                    column=missing[0], line=ln)
            if len(header) == len(POSE_NAMES):
                raise DataFileError(name, cells, "at least one cable length column (headed by"
                                    " the cable's name)", line=ln)
            continue
        rows.append(number_row(name, header, cells, len(rows), ln))  # typed errors
        lines.append(ln)
    if header is None or not rows:
        raise DataFileError(name, None, "a header row and at least one data row")
    data = np.array(rows)
    cols: dict[str, Any] = {c: data[:, i] for i, c in enumerate(header)}
    cables = tuple(c for c in header if c not in POSE_NAMES)
    try:
        return CalibrationData(np.column_stack([cols[k] for k in POSE_NAMES]),
                               np.column_stack([cols[c] for c in cables]), cables, name)
    except DataFileError as err:
        if err.row is None:
            raise
        raise DataFileError(name, err.value, err.expected, column=err.column, row=err.row,
                            line=lines[err.row]) from None
