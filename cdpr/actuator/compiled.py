"""Fast paths: C code generation of the rootfinders and buffered calls for control loops.

CasADi's default call from Python converts every argument to a ``DM`` and back (~30-40 us for the
actuator's rootfinder). Two remedies, both optional and measured in ``benchmarks/``:

- :func:`compile_function` generates C for a Function, compiles it with the system's C compiler
  (``cc``/``gcc``, or ``$CC``) into a shared library cached on disk by content hash, and loads it
  with ``casadi.external``. Without a compiler it returns None and callers fall back, with a
  warning, to the interpreted Function.
- :class:`BufferedSolver` holds one rootfinder's input and output buffers (``Function.buffer``)
  and warm-starts each call from the previous solution: the call path for a control loop.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import threading
from pathlib import Path
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from cdpr.errors import InvalidInputError

if TYPE_CHECKING:
    from cdpr.actuator.solver import ActuatorSolver

__all__ = ["BufferedSolver", "c_compiler", "compile_function"]

log = logging.getLogger(__name__)


def c_compiler() -> str | None:
    """The C compiler used for code generation (``$CC``, ``cc`` or ``gcc``), or None."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return name
    return None


def _cache_dir() -> Path:
    base = os.environ.get("CDPR_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "cdpr")
    path = Path(base)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        path = Path(tempfile.gettempdir()) / "cdpr-cache"
        path.mkdir(parents=True, exist_ok=True)
    return path


_LOADED: dict[str, ca.Function] = {}
_LOCK = threading.Lock()
#: CasADi classes that cannot be code-generated (their C source carries an #error).
_NO_CODEGEN = {"Newton", "KinsolInterface", "IpoptInterface"}


def compile_function(fn: ca.Function) -> ca.Function | None:
    """Generate C for ``fn``, compile it (``-O3``) and load it; None without a C compiler.

    The library is cached in ``$CDPR_CACHE`` (default ``~/.cache/cdpr``) under a hash of the
    Function's serialisation, so each model compiles once per machine.
    """
    cc = c_compiler()
    if cc is None or fn.class_name() in _NO_CODEGEN:
        return None
    digest = hashlib.sha1(fn.serialize().encode()).hexdigest()[:16]
    with _LOCK:  # one compilation at a time per process; the file swap below is atomic
        if digest in _LOADED:
            return _LOADED[digest]
        folder = _cache_dir()
        lib = folder / f"{fn.name()}_{digest}.so"
        if not lib.exists() and not _build(fn, cc, lib):
            return None
        ext = ca.external(fn.name(), str(lib))
        _LOADED[digest] = ext
        return ext


def _build(fn: ca.Function, cc: str, lib: Path) -> bool:
    """Generate and compile ``fn`` into ``lib``, atomically (other processes may race)."""
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        gen = ca.CodeGenerator(f"{fn.name()}.c")  # no chdir: the prefix names the folder
        gen.add(fn)
        src = Path(gen.generate(tmp + os.sep))
        tmp_lib = Path(tmp) / lib.name
        cmd = [cc, "-O3", "-shared", "-fPIC", str(src), "-o", str(tmp_lib), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            log.warning("C compilation failed (%s); using the interpreted function",
                        proc.stderr[-500:])
            return False
        os.replace(tmp_lib, lib)  # same folder: an atomic rename
    return True


class BufferedSolver:
    """A warm-started rootfinder with preallocated buffers, for repeated single solves.

    Parameters
    ----------
    solver
        The :class:`~cdpr.actuator.solver.ActuatorSolver`.
    mode
        ``"predict"``, ``"estimate"`` or ``"inverse"``.
    method
        Rootfinder plugin; ``"fast_newton"`` (default) also code-generates.
    compiled
        Use the C-compiled rootfinder when a compiler is present.
    pose
        EE1's pose (default: the model's); change it with :meth:`set_pose`.

    Notes
    -----
    :meth:`solve` returns a view of the internal solution buffer (copy it to keep it) and does
    **not** run the validity checks: it is the inner loop of a controller that already knows it
    stays in the valid range. Check with :meth:`result` when needed.
    """

    def __init__(self, solver: ActuatorSolver, mode: str = "predict", *,
                 method: str = "fast_newton", compiled: bool = True, pose=None) -> None:
        self.solver = solver
        self.mode = solver.model.mode(mode).name
        rf = solver.model.rootfinder(self.mode, method)
        self.function = (compile_function(rf) if compiled else None) or rf
        self.compiled = self.function is not rf
        nx, n_given = len(solver.model.mode(mode).unknowns), len(solver.model.mode(mode).given)
        self.x = np.zeros(nx)
        self.p = np.zeros(12 + n_given)
        self.out = np.zeros(nx)
        self._buf, self._eval = self.function.buffer()
        self._buf.set_arg(0, memoryview(self.x))
        self._buf.set_arg(1, memoryview(self.p))
        self._buf.set_res(0, memoryview(self.out))
        self.set_pose(pose)
        self._warm = False

    def set_pose(self, pose=None) -> None:
        """Set EE1's pose for the following solves."""
        self.p[:12] = self.solver._pose(pose).as_vector()
        self._warm = False

    def solve(self, *given: float) -> np.ndarray:
        """Solve for the mode's inputs (``lB0``; ``lA, lB0``; or ``lE``), warm-started.

        Returns
        -------
        numpy.ndarray
            The mode's unknowns (view of the output buffer).
        """
        if len(given) != self.p.size - 12:
            raise InvalidInputError("given", given, f"{self.p.size - 12} value(s) for {self.mode}")
        self.p[12:] = given
        if not self._warm:
            self.x[:] = self.solver._guess(self.mode, self.p[12:], _pose_of(self.p))
            self._warm = True
        self._eval()
        if np.all(np.isfinite(self.out)):
            self.x[:] = self.out
        return self.out

    def result(self):
        """The checked :class:`~cdpr.actuator.results.EquilibriumResult` of the last solve."""
        return self.solver.assemble(self.mode, self.out[None, :].copy(), self.p[None, :].copy(),
                                    np.array([True]), np.array([-1]), method="buffered",
                                    time_s=0.0, single=True)


def _pose_of(p: np.ndarray):
    from cdpr.robot import Pose

    return Pose(p[:3], p[3:12].reshape(3, 3, order="F"))
