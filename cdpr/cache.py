"""The one owner of built objects: a bounded, thread-safe cache keyed by content.

Everything cdpr builds that is costly and reusable (CasADi models and Functions, compiled
libraries once loaded, characteristics, NLPs, solvers) lives here, keyed by what it is built
from: a robot's :attr:`~cdpr.robot.Robot.fingerprint` (its content, not its identity, so two equal
robots share their built objects and a changed copy never sees a stale one), an actuator's name,
the purpose and its settings. No other module keeps a module-level cache of built objects.

- **Bounded**: least recently used entries are dropped beyond :data:`MAX_ENTRIES`
  (``$CDPR_CACHE_ENTRIES`` overrides it).
- **Thread-safe**: one lock guards the table; a build runs outside it under a per-key lock, so two
  threads asking for the same missing entry build it once, and a slow build of one entry does not
  block reads of others.
- **A failed build is not cached**: the exception reaches the caller and the next call tries again.

Objects that hold per-call buffers (CasADi Functions evaluated through numpy buffers) are not
thread-safe themselves: key them with :func:`thread_key` so that each thread owns its own.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

__all__ = ["MAX_ENTRIES", "cached", "clear", "info", "thread_key"]

T = TypeVar("T")


def _max_entries() -> int:
    try:
        return max(1, int(os.environ.get("CDPR_CACHE_ENTRIES", "256")))
    except ValueError:
        return 256


#: Largest number of entries kept (least recently used dropped first).
MAX_ENTRIES = _max_entries()

_TABLE: OrderedDict[Hashable, Any] = OrderedDict()
_LOCK = threading.Lock()
_BUILDING: dict[Hashable, threading.RLock] = {}
_STATS = {"hits": 0, "misses": 0, "evictions": 0}


def cached(key: Hashable, build: Callable[[], T]) -> T:
    """The object stored under ``key``, built by ``build()`` on the first request.

    Parameters
    ----------
    key
        A hashable key naming what the object is built from (e.g.
        ``("actuator.model", robot.fingerprint, "A1")``); its first entry names the purpose.
    build
        Builds the object; called at most once per key while the entry is kept.

    Returns
    -------
    object
        The cached object (the same object for every caller until it is evicted).
    """
    with _LOCK:
        if key in _TABLE:
            _TABLE.move_to_end(key)
            _STATS["hits"] += 1
            return _TABLE[key]
        gate = _BUILDING.setdefault(key, threading.RLock())
    with gate:
        with _LOCK:  # built by another thread while this one waited
            if key in _TABLE:
                _TABLE.move_to_end(key)
                _STATS["hits"] += 1
                return _TABLE[key]
        try:
            value = build()
        except BaseException:
            with _LOCK:
                _BUILDING.pop(key, None)
            raise
        with _LOCK:  # stored before the gate goes: a thread arriving now finds the value
            _BUILDING.pop(key, None)
            _STATS["misses"] += 1
            _TABLE[key] = value
            _TABLE.move_to_end(key)
            while len(_TABLE) > MAX_ENTRIES:
                _TABLE.popitem(last=False)
                _STATS["evictions"] += 1
        return value


def thread_key(*key: Hashable) -> tuple[Hashable, ...]:
    """``key`` extended by the calling thread's identity, for objects with per-call buffers."""
    return (*key, threading.get_ident())


def clear(purpose: str | None = None) -> int:
    """Drop every entry (or those whose key starts with ``purpose``); the number dropped."""
    with _LOCK:
        drop = [k for k in _TABLE if purpose is None or (isinstance(k, tuple) and k[:1] == (purpose,))]
        for k in drop:
            del _TABLE[k]
        return len(drop)


def info() -> dict[str, int]:
    """Entries kept, the bound, and the hits, misses and evictions so far."""
    with _LOCK:
        return {"entries": len(_TABLE), "max_entries": MAX_ENTRIES, **_STATS}
