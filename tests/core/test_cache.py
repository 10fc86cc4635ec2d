"""The one owner of built objects (cdpr.cache) and the robot's content key."""

from __future__ import annotations

import pickle
import threading
import time

import pytest

import cdpr
from cdpr import cache


def test_built_once_and_shared():
    calls = []
    key = ("test.shared", 1)
    a = cache.cached(key, lambda: calls.append(1) or object())
    b = cache.cached(key, lambda: calls.append(1) or object())
    assert a is b and calls == [1]


def test_two_threads_build_once():
    calls = []
    key = ("test.threads", 2)

    def build():
        calls.append(1)
        time.sleep(0.05)
        return object()

    out = []
    threads = [threading.Thread(target=lambda: out.append(cache.cached(key, build))) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and len({id(o) for o in out}) == 1


def test_failed_build_is_not_cached():
    key = ("test.fail", 3)
    with pytest.raises(ZeroDivisionError):
        cache.cached(key, lambda: 1 / 0)
    assert cache.cached(key, lambda: "ok") == "ok"


def test_bounded_least_recently_used_first(monkeypatch):
    monkeypatch.setattr(cache, "MAX_ENTRIES", 3)
    cache.clear()
    for k in range(3):
        cache.cached(("test.lru", k), lambda k=k: k)
    cache.cached(("test.lru", 0), lambda: "rebuilt")  # touch 0: 1 is now the oldest
    cache.cached(("test.lru", 3), lambda: 3)
    assert cache.info()["entries"] == 3
    assert cache.cached(("test.lru", 0), lambda: "rebuilt") == 0
    assert cache.cached(("test.lru", 1), lambda: "rebuilt") == "rebuilt"


def test_reentrant_build():
    key = ("test.nested", 4)
    inner = ("test.nested", 5)
    assert cache.cached(key, lambda: cache.cached(inner, lambda: 7) + 1) == 8


def test_thread_key_differs_per_thread():
    here = cache.thread_key("test.tk")
    there = []
    t = threading.Thread(target=lambda: there.append(cache.thread_key("test.tk")))
    t.start()
    t.join()
    assert here != there[0] and here[:1] == there[0][:1]


def test_clear_by_purpose():
    cache.cached(("test.purpose_a", 1), lambda: 1)
    cache.cached(("test.purpose_b", 1), lambda: 1)
    assert cache.clear("test.purpose_a") == 1
    assert cache.cached(("test.purpose_b", 1), lambda: 2) == 1


def test_fingerprint_is_content():
    a, b = cdpr.load_example("eight_cable"), cdpr.load_example("eight_cable")
    assert a is not b and a.fingerprint == b.fingerprint
    changed = a.replace_actuator(mass_C=a.actuator().mass_C + 1e-12)
    assert changed.fingerprint != a.fingerprint
    assert pickle.loads(pickle.dumps(a)).fingerprint == a.fingerprint
    assert cdpr.load_example("sensors2018").fingerprint != a.fingerprint
