"""The one owner of built objects (cdpr.cache) and the robot's content key."""

from __future__ import annotations

import hashlib
import os
import pickle
import threading
import time

import casadi as ca
import numpy as np
import pytest

import cdpr
import cdpr.codegen as compiled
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


@pytest.mark.skipif(compiled.c_compiler() is None, reason="needs a C compiler")
def test_stale_or_corrupted_compiled_library_is_rebuilt(tmp_path, monkeypatch):
    monkeypatch.setenv("CDPR_CACHE", str(tmp_path))
    x = ca.SX.sym("x", 2)
    fn = ca.Function("cdpr_test_cache_fn", [x], [ca.vertcat(ca.sin(x[0]) * x[1], x[0] ** 3)])
    want = np.array([np.sin(0.3) * -1.7, 0.3 ** 3])

    def value():
        ext = compiled.compile_function(fn)
        assert ext is not None
        return np.asarray(ext([0.3, -1.7])).ravel()

    np.testing.assert_allclose(value(), want, rtol=1e-15)
    (lib,) = tmp_path.glob("cdpr_test_cache_fn_*.so")
    record = lib.with_name(lib.name + ".sha256")
    assert value() is not None and len(list(tmp_path.glob("*.so"))) == 1  # loaded once, kept
    def replace(path, data):  # a new file (the loaded library's pages stay mapped)
        tmp = path.with_name("damaged")
        tmp.write_bytes(data)
        os.replace(tmp, path)

    for damage in (lambda: replace(lib, lib.read_bytes()[:100]),  # truncated
                   lambda: replace(lib, b""),  # zero bytes
                   lambda: replace(record, b"1 " + b"0" * 64)):  # stale record
        damage()
        cache.clear("codegen")  # a new process: only the disk is left
        np.testing.assert_allclose(value(), want, rtol=1e-15)  # verified, rebuilt, right
        size, digest = record.read_text().split()  # the library on disk is whole again
        assert lib.stat().st_size == int(size) and hashlib.sha256(lib.read_bytes()).hexdigest() == digest
