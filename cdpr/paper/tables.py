"""The paper's Tables 4-6 in their own layout, with the paper's numbers beside cdpr's.

The paper's tables are by error type, each over its three quantities LD (EE2's position on the
rod, cdpr's lE), tau_B and tau_D, computed against its MSC ADAMS simulation:

- Table 4, "absolute error" (eq. 40, signed: calculated - simulated): mean and standard deviation;
- Table 5, "absolute imprecision" (eq. 41, the absolute value of eq. 40): mean and standard
  deviation;
- Table 6, "relative error" (eq. 42, eq. 40 over the simulated value): mean [%].

:data:`PAPER_TABLES` holds the printed values; :func:`paper_layout` writes cdpr's statistics in
the same layout, the paper's column first, one column pair per method.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["PAPER_TABLES", "QUANTITY_NAMES", "TABLE_TITLES", "paper_layout"]

#: The paper's printed values (Section 7), ``{table: {quantity: (mean, std)}}``; units mm for
#: lE (the paper's LD), N for the tensions, % for Table 6 (which prints no standard deviation).
PAPER_TABLES: dict[str, dict[str, tuple[float, float]]] = {
    "Table 4": {"lE": (-1.53, 1.71), "tB": (-0.05, 0.27), "tD": (0.01, 0.01)},
    "Table 5": {"lE": (2.09, 0.95), "tB": (0.24, 0.13), "tD": (0.01, 0.01)},
    "Table 6": {"lE": (0.63, float("nan")), "tB": (-1.74, float("nan")), "tD": (0.34, float("nan"))},
}
#: The statistic of each table in a row of :func:`cdpr.paper.experiment.error_statistics` keys:
#: (mean key, std key or None, unit of the lE row).
TABLE_STATS = {"Table 4": ("mean", "std", "mm"), "Table 5": ("abs", "abs_std", "mm"),
               "Table 6": ("rel_pct", None, "%")}
TABLE_TITLES = {
    "Table 4": "Table 4: signed error (eq. 40, calculated - simulated), mean and std",
    "Table 5": "Table 5: absolute error (eq. 41, |calculated - simulated|), mean and std",
    "Table 6": "Table 6: relative error (eq. 42, eq. 40 / simulated), mean [%]",
}
#: Row names: the paper's symbol and cdpr's.
QUANTITY_NAMES = {"lE": "LD (cdpr lE)", "tB": "tau_B", "tD": "tau_D (eq. 39)"}
_UNITS = {"lE": "mm", "tB": "N", "tD": "N"}


def _cell(v: float, digits: int) -> str:
    return "-" if not np.isfinite(v) else f"{v:.{digits}f}"


def paper_layout(table: Sequence[dict[str, Any]], reference: str) -> str:
    """Tables 4-6 as Markdown in the paper's layout against one named reference.

    Parameters
    ----------
    table
        Rows of :func:`cdpr.paper.experiment.error_statistics` per method (``"method"`` and
        ``"{q}_{stat}_{unit}"`` / ``"{q}_rel_pct"`` keys, q in lE, tB, tD).
    reference
        What "simulated" is for cdpr's columns (named in each table's title).

    Returns
    -------
    str
        Three Markdown tables; the first columns are the paper's printed values against ADAMS
        (the paper's signed LD has the opposite sign of cdpr's lE error, see the note).
    """
    out = []
    methods = [r["method"] for r in table]
    for name, (mean_key, std_key, _) in TABLE_STATS.items():
        pairs = ["paper vs ADAMS", *(f"cdpr {m}" for m in methods)]
        if std_key is None:
            head = "| quantity | unit | " + " | ".join(pairs) + " |\n"
            rule = "|---|---|" + "---|" * len(pairs) + "\n"
        else:
            head = "| quantity | unit | " + " | ".join(f"{p}: mean | std" for p in pairs) + " |\n"
            rule = "|---|---|" + "---|---|" * len(pairs) + "\n"
        out.append(f"**{TABLE_TITLES[name]}; cdpr against {reference}**\n\n{head}{rule}")
        for q, label in QUANTITY_NAMES.items():
            unit = "%" if std_key is None else _UNITS[q]
            pm, ps = PAPER_TABLES[name][q]
            cells = [_cell(pm, 2)] if std_key is None else [_cell(pm, 2), _cell(ps, 2)]
            for r in table:
                suffix = "" if std_key is None else f"_{_UNITS[q]}"
                key = f"{q}_{mean_key}" if std_key is None else f"{q}_{mean_key}{suffix}"
                cells.append(_cell(float(r.get(key, np.nan)), 3))
                if std_key is not None:
                    cells.append(_cell(float(r.get(f"{q}_{std_key}{suffix}", np.nan)), 3))
            out.append(f"| {label} | {unit} | " + " | ".join(cells) + " |\n")
        out.append("\n")
    return "".join(out)
