"""``cdpr import``: a CASPR model (bodies + cables XML) or a WireX ``.wcrfx`` file to a model file."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from cdpr.cli.common import command, output_file
from cdpr.errors import InvalidInputError, ModelFileError
from cdpr.interop.caspr import PASSIVE_SPRINGS, read_caspr
from cdpr.interop.caspr_cables import PASSIVE
from cdpr.interop.wirex import read_wcrfx
from cdpr.io.model_file import save

__all__: list[str] = []


def _arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--format", choices=("caspr", "wirex"), default=None,
                   help="input format (default: wirex for .wcrfx, caspr for .xml)")
    p.add_argument("--cables", default=None,
                   help="CASPR: the cables XML (MODEL is then the bodies XML)")
    p.add_argument("--cable-set", default=None, help="CASPR: cable set id (default: the file's)")
    p.add_argument("--name", default=None, help="model name (default: the file's)")
    p.add_argument("--out", default=None, help="cdpr model file to write (.toml)")
    p.add_argument("--EA", type=float, default=None,
                   help="axial stiffness [N] where the file has none (CASPR: every cable; WireX:"
                        " a cable type without elasticity); default: cdpr's, with a warning")
    p.add_argument("--tension-max", type=float, default=None,
                   help="WireX: largest tension [N] of chains whose winch type the file lacks;"
                        " default 100 N, with a warning")
    p.add_argument("--passive-springs", choices=PASSIVE_SPRINGS, default="model",
                   help="CASPR: passive springs (force K (l - l0) set by the geometry) are"
                        " modelled as the robot's springs (default: their pull is in every"
                        " analysis), omitted (a warning naming each spring and the wrench they"
                        " exert at the nominal pose) or refused")


@command("import", "read a CASPR model (bodies + --cables XML) or a WireX .wcrfx into cdpr TOML")
def run_import(args: argparse.Namespace) -> dict[str, Any]:
    """Import MODEL (a foreign file) and write it as a cdpr model file with ``--out``."""
    src = Path(args.model)
    if args.out:  # before reading: a bad --out is not found after the work
        output_file(args.out, "--out", force=True, suffix=".toml")
    if src.suffix.lower() == ".toml":
        raise InvalidInputError("model", args.model, "a CASPR bodies XML or a WireX .wcrfx file"
                                " to import (a .toml file is a cdpr model file already: give it"
                                " to the other commands as it is)")
    if not src.is_file():
        raise InvalidInputError("model", args.model, "an existing CASPR bodies XML or WireX"
                                f" .wcrfx file (file not found: {args.model})")
    fmt = args.format or ("wirex" if src.suffix.lower() == ".wcrfx" else "caspr")
    if fmt == "caspr":
        if args.cables is None:
            raise InvalidInputError("--cables", None, "the CASPR cables XML file (MODEL is read"
                                    " as CASPR's bodies XML; for a WireX file give --format"
                                    " wirex or a .wcrfx name)")
        if not Path(args.cables).is_file():
            raise InvalidInputError("--cables", args.cables, "an existing CASPR cables XML file"
                                    f" (file not found: {args.cables})")
        try:
            robot = read_caspr(src, args.cables, args.cable_set, name=args.name, EA=args.EA,
                               passive_springs=args.passive_springs)
        except ModelFileError as err:
            if err.value != PASSIVE:
                raise
            raise ModelFileError(err.name, err.value, f"{err.expected} (here: cdpr import"
                                 " --passive-springs model, or omit)") from None
    else:
        robot = read_wcrfx(src, name=args.name, EA=args.EA, tension_max=args.tension_max)
    out: dict[str, Any] = {"name": robot.name, "format": fmt, "m": robot.m,
                           "cables": [c.name for c in robot.cables],
                           "springs": [s.name for s in robot.springs], "source": robot.source}
    if args.out:
        out["path"] = save(robot, args.out)
    return out


run_import.arguments = _arguments  # type: ignore[attr-defined]
