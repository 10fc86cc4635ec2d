"""CasADi Functions of the tension problem evaluated: on N poses (maps) or on one pose.

:func:`evaluate` runs a Function on N poses (a map, compiled to C by :func:`compiled` from
:data:`COMPILE_AFTER` poses on, in blocks of :data:`BLOCK`); :class:`Buffers` on one pose
through the calling thread's own buffers (interpreted for its first :data:`COMPILE_AFTER`
calls, then compiled: the same numbers). :func:`plain_buffers` finds the thread's one-pose
buffers of a plain pose (float64 arrays) and copies it in: the per-call path of
:func:`cdpr.tensions.qp.distribute`. Built objects are owned by :mod:`cdpr.cache`; each thread
finds its own again through an index of weak references (:func:`thread_object`).
"""

from __future__ import annotations

import threading
import weakref
from typing import Any

import casadi as ca
import numpy as np

from cdpr.cache import cached, thread_key
from cdpr.codegen import compile_function

__all__ = [
    "BLOCK",
    "COMPILE_AFTER",
    "SMALL",
    "Buffers",
    "PerThread",
    "buffers",
    "compiled",
    "evaluate",
    "evaluate_one",
    "plain_buffers",
    "thread_object",
]


BLOCK = 512  #: Poses per map call of :func:`evaluate` (a map is built once per size)

#: Calls of one pose a thread's :class:`Buffers` makes interpreted before it compiles its Function
#: to C, and the fewest poses of a batch mapped compiled (a rare shape never waits for gcc).
COMPILE_AFTER = 32

#: Batches of at most this many poses are evaluated pose by pose (:func:`evaluate_one`): an
#: interpreted map of a few poses costs more than a few calls of the compiled Function.
SMALL = 4


def compiled(fn: ca.Function) -> ca.Function:
    """``fn`` compiled to C (:func:`cdpr.codegen.compile_function`, cached on disk), else ``fn``.

    The same expression graph, evaluated as machine code (about 5x faster than CasADi's
    interpreter for these Functions, and built once per machine: the library is kept in the
    verified on-disk cache); without a C compiler, or when the compilation fails, the
    interpreted ``fn`` itself.
    """
    return cached(("tensions.compiled", fn.name()), lambda: compile_function(fn) or fn)


def evaluate(fn: ca.Function, *args: np.ndarray) -> np.ndarray:
    """``fn`` on N poses: each argument (N, k_i) [float]; (N, n_out).

    Through CasADi's buffers (no conversion of the arrays): one pose with the thread's own
    :class:`Buffers`, N poses with a map of ``fn`` over blocks of :data:`BLOCK` poses reading the
    arrays in place (an (N, k) C-ordered array is the (k, N) column-major matrix the map takes),
    compiled from :data:`COMPILE_AFTER` poses on: ``fn.map(BLOCK)`` as one library looping in C
    (the same C per pose as :func:`compiled`, the same bits, half the cost of CasADi's map
    calling that library per pose). Up to :data:`SMALL` poses go one by one through the buffers.
    """
    n = args[0].shape[0]
    if n <= SMALL:  # pose by pose through the thread's buffers (compiled once used often)
        b = buffers(fn)
        out = np.empty((n, b.out.size))
        for i in range(n):
            for a, x in zip(b.ins, args, strict=True):
                a[:] = x[i]
            b()
            out[i] = b.out
        return out
    name = fn.name()
    ins = [np.asarray(a, dtype=float) for a in args]
    out = np.empty((n, fn.nnz_out(0)))
    size = BLOCK if n >= BLOCK else 1 << (n - 1).bit_length()  # a power of two: few maps
    fast = n >= COMPILE_AFTER
    buf, ev = cached(thread_key("tensions.map", name, size, "C loop" if fast else "CasADi"),
                     lambda: (fn.map(size) if not fast else compiled(fn).map(size) if size < BLOCK
                              else compile_function(fn.map(size)) or compiled(fn).map(size)).buffer())
    # strided inputs: copied block by block into scratch (kept in tmp: the buffer holds no reference)
    tmp = [None if a.flags.c_contiguous else np.empty((size, *a.shape[1:])) for a in ins]
    for s in range(0, n, size):
        e = min(s + size, n)
        whole = e - s == size  # else the last, partial block: padded with its last pose
        res = out[s:e] if whole else np.empty((size, out.shape[1]))
        for i, a in enumerate(ins):
            if whole and tmp[i] is None:
                buf.set_arg(i, memoryview(a[s:e]))
                continue
            t = tmp[i] = np.empty((size, *a.shape[1:])) if tmp[i] is None else tmp[i]
            t[:e - s], t[e - s:] = a[s:e], a[e - 1]
            buf.set_arg(i, memoryview(t))
        buf.set_res(0, memoryview(res))
        ev()
        if not whole:
            out[s:e] = res[:e - s]
    return out


def evaluate_one(fn: ca.Function, *args: np.ndarray) -> np.ndarray:
    """``fn`` on one pose through the thread's own :class:`Buffers`: its output buffer itself.

    Each argument is copied into the input buffer of its size (a flat array, or anything of
    that many entries in C order); the returned array is overwritten by the thread's next call
    of ``fn`` (copy what is kept).
    """
    b = buffers(fn)
    for a, x in zip(b.ins, args, strict=True):
        a[:] = x.reshape(-1) if x.ndim > 1 else x
    b()
    return b.out


class Buffers:
    """One thread's input and output buffers of a Function and their trigger (:func:`buffers`).

    ``shared``: arrays to use as the first inputs (each of its input's size), e.g. the pose data
    already in another Function's buffers.

    Fill :attr:`ins` in place, call the object (or :attr:`run`, the same without a Python
    method in between), read :attr:`out` (overwritten by the next call). The Function is
    evaluated interpreted for its first :data:`COMPILE_AFTER` calls, then :func:`compiled` (the
    same expressions: the same numbers); the buffers stay the same arrays.
    """

    __slots__ = ("_buf", "_ev", "_left", "fn", "ins", "out", "run")

    def __init__(self, fn: ca.Function, shared: list[np.ndarray] | tuple = ()) -> None:
        self.fn, self._left = fn, COMPILE_AFTER
        # the first inputs may be another Buffers' arrays (two Functions of the same pose data)
        self.ins = [shared[i] if i < len(shared) else np.zeros(fn.nnz_in(i))
                    for i in range(fn.n_in())]
        if any(a.size != fn.nnz_in(i) for i, a in enumerate(self.ins)):
            raise ValueError(f"shared buffers do not fit {fn.name()}'s inputs")
        self.out = np.zeros(fn.nnz_out(0))
        self._bind(fn)

    def _bind(self, fn: ca.Function) -> None:
        self._buf, self._ev = fn.buffer()
        for i, a in enumerate(self.ins):
            self._buf.set_arg(i, memoryview(a))
        self._buf.set_res(0, memoryview(self.out))
        # what a call runs: the trigger itself once compiled (no Python step in between)
        self.run = self._counted if self._left else self._ev

    def _counted(self) -> None:
        """One interpreted evaluation, counted; the last one binds the compiled Function."""
        self._left -= 1
        if not self._left:
            self._bind(compiled(self.fn))
        self._ev()

    def __call__(self) -> None:
        """Evaluate the Function on :attr:`ins` into :attr:`out` (as :attr:`run` does)."""
        self.run()


def buffers(fn: ca.Function) -> Buffers:
    """The calling thread's :class:`Buffers` of ``fn``."""
    return cached(thread_key("tensions.buffer", fn.name()), lambda: Buffers(fn))


def plain_buffers(W: Any, w: Any, tmin: Any, tmax: Any, fixed: Any, tol: Any, dof: Any,
                  one: tuple | None, many: tuple | None) -> Any:
    """The calling thread's one-pose buffers of a plain pose, the pose copied in; else None.

    The plain case: numpy float64 arrays ``W`` (d, m), ``w`` (d), ``tmin``, ``tmax`` (m) with
    ``d == dof``, a float ``tol`` in ``(0, inf)``, ``fixed`` None or ``{int: float}`` (its
    cables ``keys``, in the caller's order). Their values are not checked here: the one-pose
    Functions check them (their ``valid`` output) and the caller's full checks raise.

    ``one`` and ``many`` are ``(purpose, entry)`` for one free redundancy (``m - k == d + 1``)
    and for two or more: the buffers are those of the cache entry ``(purpose, d, m, keys)``,
    a :class:`PerThread` built by ``entry(d, m, keys)`` (None when ``keys`` name no buffers),
    found again through the thread's index (:func:`thread_object`). None for ``one`` or
    ``many``: that case is not sought. The buffers have the input views ``mat`` (d, m), ``w``,
    ``lo``, ``hi``, ``vals`` (k, the fixed tensions sorted by cable) and ``pos`` (where each of
    the caller's ``fixed``, in its order, goes in ``vals``).
    """
    if not (type(W) is type(w) is type(tmin) is type(tmax) is _ND and type(tol) is float
            and W.dtype is w.dtype is tmin.dtype is tmax.dtype is _F8 and W.ndim == 2):
        return None  # a dtype equal to float64 but not numpy's own object: the general path
    d, m = W.shape
    if not (d == dof and type(dof) is int and w.shape == (d,) and tmin.shape == tmax.shape == (m,)
            and 0.0 < tol < _INF):
        return None
    if fixed is None:
        keys: tuple = ()
    elif type(fixed) is dict:
        keys = tuple(fixed)
        for j, v in fixed.items():  # 7.0 or True equal an int key: not the plain case
            if type(j) is not int or type(v) is not float:
                return None
    else:
        return None
    nf = m - len(keys)
    kind = one if nf == d + 1 else many if nf >= d + 2 else None
    if kind is None:
        return None
    key = (kind[0], d, m, keys)
    try:  # the thread's index hit inline (the hot path); a miss through thread_object
        b = _INDEX.refs[key]()
    except (AttributeError, KeyError):
        b = None
    if b is None:
        b = thread_object(key, kind[1], d, m, keys)
        if b is None:
            return None
    b.mat[...] = W
    b.w[...] = w
    b.lo[...] = tmin
    b.hi[...] = tmax
    if len(keys) == 1:
        b.vals[0] = v  # the one fixed tension (the check's last value)
    elif keys:
        vals = b.vals
        for q, x in zip(b.pos, fixed.values(), strict=True):
            vals[q] = x
    return b


def thread_object(key: tuple, entry: Any, *args: Any) -> Any:
    """The calling thread's object of the cache entry ``key`` (a :class:`PerThread`), or None.

    ``entry(*args)`` builds the entry (a :class:`PerThread`, or None when ``key`` names no
    object) on the cache's first request (:func:`cdpr.cache.cached`). A thread finds its object
    again through its own index of weak references (one dictionary read, no lock): the index
    owns nothing, so an entry evicted from :mod:`cdpr.cache` or cleared dies with its objects
    and the next call rebuilds it.
    """
    try:
        obj = _INDEX.refs[key]()
    except (AttributeError, KeyError):  # the thread's first call, or a new key
        obj = None
    if obj is None:
        made = cached(key, lambda: entry(*args))
        if made is None:
            return None
        obj = made.get()
        _INDEX.__dict__.setdefault("refs", {})[key] = weakref.ref(obj)
    return obj


class PerThread:
    """Each thread's own object of one cache entry, ``build(*args)`` on the thread's first :meth:`get`.

    The entry itself (in :mod:`cdpr.cache`, keyed without the thread) is shared; the objects
    live in a :class:`threading.local`, so they go with their thread, and a thread finds its
    own with one attribute read (no second cache lookup per call).
    """

    __slots__ = ("_args", "_build", "_local")

    def __init__(self, build: Any, *args: Any) -> None:
        self._build, self._args, self._local = build, args, threading.local()

    def get(self) -> Any:
        """The calling thread's object (built on its first call)."""
        try:
            return self._local.value
        except AttributeError:
            value = self._local.value = self._build(*self._args)
            return value



#: Each thread's index ``refs`` of weak references to its one-pose buffers (:func:`thread_object`):
#: the cache's entries (:class:`PerThread`) own them, so :mod:`cdpr.cache` stays their one owner.
_INDEX = threading.local()
_ND = np.ndarray
_F8 = np.dtype(np.float64)
_INF = float("inf")
