"""Shared pieces of the baselines: a robot's numbers as plain arrays, C compilation, a clock.

Nothing here imports cdpr: :func:`actuator_params` and :func:`cable_params` read the fields of a
model object by name (any object with those attributes, e.g. a parsed model file).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

#: the order of the actuator's parameter vector ``q`` (docs/model.md, 1.3 Notation)
NQ = 23
ACTUATOR_FIELDS = ("B", "A", "E", "rod_axis", "lD0", "EA_B", "EA_D", "kA", "lA0", "F_enc",
                   "mass_EE2", "mass_C", "g")


def actuator_params(actuator: Any, gravity: Any) -> dict[str, np.ndarray]:
    """The compliant actuator's numbers: B [m] in {F}; A, E [m] and the rod axis in {M}; the rest SI."""
    out = {k: np.atleast_1d(np.asarray(getattr(actuator, k), dtype=float))
           for k in ACTUATOR_FIELDS if k != "g"}
    out["g"] = np.asarray(gravity, dtype=float)
    out["spring_range"] = np.asarray(actuator.spring_range, dtype=float)
    out["rod_length"] = np.array([float(actuator.rod_length)])
    return out


def param_vector(p: dict[str, np.ndarray]) -> np.ndarray:
    """``q``: the fields of :data:`ACTUATOR_FIELDS` concatenated (:data:`NQ` = 23 numbers)."""
    return np.concatenate([np.ravel(p[k]) for k in ACTUATOR_FIELDS])


def split_params(q: Any) -> dict[str, Any]:
    """The named entries of ``q`` (numpy or CasADi), inverse of :func:`param_vector`."""
    sizes = (3, 3, 3, 3, 1, 1, 1, 1, 1, 1, 1, 1, 3)
    out, k = {}, 0
    for name, s in zip(ACTUATOR_FIELDS, sizes, strict=True):
        out[name] = q[k:k + s] if s > 1 else q[k]
        k += s
    return out


def cable_params(cables: Any) -> dict[str, np.ndarray]:
    """Anchors a (m, 3) in {F}, attachments b (m, 3) in {M}, bounds (m,) [N] of point cables."""
    return {"anchor": np.array([c.anchor for c in cables], float),
            "attachment": np.array([c.attachment for c in cables], float),
            "tmin": np.array([c.tension_min for c in cables], float),
            "tmax": np.array([c.tension_max for c in cables], float)}


def pose_vector(position: Any, rotation: Any) -> np.ndarray:
    """``[O'(3), R(9, column-major)]`` (docs/model.md 1.4)."""
    return np.concatenate([np.asarray(position, float), np.asarray(rotation, float).T.ravel()])


def compile_function(f: ca.Function, folder: str | None = None) -> ca.Function:
    """``f`` generated as C, compiled by the system compiler (``cc -O2``) and loaded back.

    Cached by the hash of the generated source in ``folder`` (default: a temporary folder).
    """
    folder = Path(folder or os.environ.get("BASELINE_CACHE", tempfile.gettempdir())) / "baselines"
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
        cg.add(f)
        src = Path(tmp) / f"{f.name()}.c"
        cg.generate(tmp + "/")
        key = hashlib.sha256(src.read_bytes()).hexdigest()[:16]
        lib = folder / f"{f.name()}_{key}.so"
        if not lib.exists():
            part = lib.with_suffix(f".{os.getpid()}.part")
            subprocess.run(["cc", "-O2", "-fPIC", "-shared", str(src), "-o", str(part), "-lm"],
                           check=True, capture_output=True)
            part.replace(lib)
    return ca.external(f.name(), str(lib))


def clock(fn: Callable[[], Any], repeat: int = 1) -> tuple[Any, float]:
    """``fn()``'s answer and its best wall time over ``repeat`` runs [s]."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best
