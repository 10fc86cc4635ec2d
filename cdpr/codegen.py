"""C code generation of CasADi Functions, with a verified on-disk cache.

CasADi's default call from Python converts every argument to a ``DM`` and back; the compiled and
buffered calls of :mod:`cdpr.actuator.call` and :mod:`cdpr.tensions.line` avoid both.
:func:`compile_function` generates C for a Function, compiles it with the system's C compiler
(``$CC``, ``cc`` or ``gcc``) into a shared library cached on disk by content hash, and loads it
with ``casadi.external``.

The cache is part of the contract: a library is loaded only if its size and SHA-256 match the
record written when it was built (a truncated or zero-byte file, or one replaced behind cdpr's
back, is rebuilt instead of crashing the process), builds are atomic renames inside the cache
folder (other processes may race), and when the cache cannot be written (read-only folder, full
disk) or no compiler is present, :func:`compile_function` returns None with one warning and the
caller uses the interpreted Function.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import threading
import warnings
from pathlib import Path

import casadi as ca

from cdpr import cache

__all__ = ["c_compiler", "cache_dir", "compile_function"]

log = logging.getLogger(__name__)

_LOCK = threading.Lock()
_WARNED: set[str] = set()
#: CasADi classes that cannot be code-generated (their C source carries an #error).
_NO_CODEGEN = {"Newton", "KinsolInterface", "IpoptInterface"}


def c_compiler() -> str | None:
    """The C compiler used for code generation (``$CC``, ``cc`` or ``gcc``), or None."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return name
    return None


def cache_dir() -> Path:
    """Folder of compiled libraries: ``$CDPR_CACHE``, else ``$XDG_CACHE_HOME/cdpr`` (``~/.cache``)."""
    base = os.environ.get("CDPR_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "cdpr")
    return Path(base)


def _warn_once(key: str, message: str) -> None:
    if key not in _WARNED:
        _WARNED.add(key)
        warnings.warn(message, RuntimeWarning, stacklevel=3)


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _record(lib: Path) -> Path:
    return lib.with_name(lib.name + ".sha256")


def _verified(lib: Path) -> bool:
    """Whether ``lib`` exists and matches the size and SHA-256 recorded at build time."""
    try:
        size_text, digest = _record(lib).read_text().split()
        return lib.stat().st_size == int(size_text) and _digest(lib) == digest
    except (OSError, ValueError):
        return False


def compile_function(fn: ca.Function) -> ca.Function | None:
    """Generate C for ``fn``, compile it (``-O3``) and load it; None when that is not possible.

    Returns None (the caller then uses ``fn`` itself) without a C compiler, for Functions that
    cannot be code-generated (Newton, KINSOL, IPOPT), or, with one ``RuntimeWarning``, when the
    cache folder cannot be written or the compiler fails. A cached library that fails its size
    and checksum check is rebuilt. Thread-safe: one build at a time per process.
    """
    cc = c_compiler()
    if cc is None or fn.class_name() in _NO_CODEGEN:
        return None
    digest = hashlib.sha1(fn.serialize().encode()).hexdigest()[:16]
    lib = cache_dir() / f"{fn.name()}_{digest}.so"
    try:  # loaded once per library path (cdpr.cache); a failure is not kept: tried again
        return cache.cached(("codegen", str(lib)), lambda: _load(fn, cc, lib))
    except _NotBuilt:
        return None


class _NotBuilt(Exception):
    """No library (compiler failure, unwritable cache): the caller uses the interpreted Function."""


def _load(fn: ca.Function, cc: str, lib: Path) -> ca.Function:
    """The verified (else rebuilt) library ``lib`` of ``fn``, loaded; :class:`_NotBuilt` if none."""
    with _LOCK:  # one build at a time per process
        folder = lib.parent
        if not _verified(lib):
            try:
                folder.mkdir(parents=True, exist_ok=True)
                if not _build(fn, cc, lib):
                    raise _NotBuilt(lib)
            except OSError as err:
                _warn_once(str(folder), f"cdpr: cannot write the compile cache {folder} ({err}); "
                           "using interpreted CasADi Functions (slower, same answers). Set "
                           "CDPR_CACHE to a writable folder to compile.")
                raise _NotBuilt(lib) from err
        return ca.external(fn.name(), str(lib))


def _build(fn: ca.Function, cc: str, lib: Path) -> bool:
    """Generate and compile ``fn`` into ``lib`` with its checksum record, by atomic renames."""
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        gen = ca.CodeGenerator(f"{fn.name()}.c")  # no chdir: the prefix names the folder
        gen.add(fn)
        src = Path(gen.generate(tmp + os.sep))
        tmp_lib = Path(tmp) / lib.name
        cmd = [cc, "-O3", "-shared", "-fPIC", str(src), "-o", str(tmp_lib), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            _warn_once(f"cc:{fn.name()}", f"cdpr: C compilation of {fn.name()} failed "
                       f"({proc.stderr[-300:]!r}); using the interpreted Function")
            return False
        tmp_record = Path(tmp) / "record"
        tmp_record.write_text(f"{tmp_lib.stat().st_size} {_digest(tmp_lib)}\n")
        os.replace(tmp_lib, lib)  # same folder: atomic renames, library first
        os.replace(tmp_record, _record(lib))
    return True
