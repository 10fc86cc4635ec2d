"""Attacks on the tension fast paths (issue 21): threads, the caller's arrays, block edges.

Every answer is checked against the same call made once, single-threaded, on pristine copies of
the inputs (bit for bit), or against CasADi's interpreter where the compiled path is attacked.
"""

from __future__ import annotations

import numpy as np
import pytest
from races import race as _race

from cdpr.tensions import distribute_batch


def _batch(n: int, m: int = 7, seed: int = 0) -> tuple:
    """N random poses of a 6 x m wrench matrix, bounds [1, 30] N: feasible and infeasible mixed.

    Even poses balance tensions drawn in [5, 25] N (feasible), odd ones a random wrench.
    """
    rng = np.random.default_rng(seed)
    W = rng.normal(size=(n, 6, m))
    w = 5.0 * rng.normal(size=(n, 6))
    w[::2] = -np.einsum("nij,nj->ni", W[::2], rng.uniform(5.0, 25.0, size=(len(w[::2]), m)))
    return W, w, np.full(m, 1.0), np.full(m, 30.0)


@pytest.mark.parametrize("path", ["distribute_batch", "feasible_segment"])
def test_batch_result_does_not_alias_the_callers_bounds(path):
    from cdpr.tensions import feasible_segment

    W, w, lo, hi = _batch(40)
    seg = (distribute_batch(W, w, lo, hi).segment if path == "distribute_batch"
           else feasible_segment(W, w, lo, hi))
    i = int(np.flatnonzero(seg.reason == 1)[0])  # an empty segment: its reason names the bounds
    text, tmin, tmax = seg.reason_text(i), seg.tmin.copy(), seg.tmax.copy()
    lo[:], hi[:], W[:], w[:] = 5.0, 7.0, 0.0, 0.0  # the caller reuses its arrays
    assert seg.reason_text(i) == text
    np.testing.assert_array_equal(seg.tmin, tmin)
    np.testing.assert_array_equal(seg.tmax, tmax)
    assert "30 N" in text or "1 N" in text


def _one_pose_problems() -> list:
    """Single poses of two shapes (6 x 7 free; 6 x 8 with cable 0 fixed): (args, fixed)."""
    W7, w7, lo7, hi7 = _batch(12, 7, seed=1)
    W8, w8, lo8, hi8 = _batch(12, 8, seed=2)
    probs = [((W7[i], w7[i], lo7, hi7), None) for i in range(12)]
    probs += [((W8[i], w8[i], lo8, hi8), {0: 12.5}) for i in range(12)]
    return probs


def _fields(r) -> tuple:
    return (r.tensions.tobytes(), r.feasible, r.reason, r.residual, r.violation, r.margin,
            r.solver)


@pytest.mark.parametrize("attack", ["clear", "evict"])
def test_threads_distribute_while_the_cache_is_cleared(attack, monkeypatch):

    from cdpr import cache
    from cdpr.tensions import distribute

    probs = _one_pose_problems()
    want = [_fields(distribute(*a, fixed=f)) for a, f in probs]  # single thread, first
    assert {r[6] for r in want} == {"exact"} and len({r[1] for r in want}) == 2
    if attack == "evict":  # a tiny bound: every new entry evicts another
        monkeypatch.setattr(cache, "MAX_ENTRIES", 2)
    def work(k: int) -> set:
        order = probs if k % 2 else probs[::-1]  # the same and different shapes at once
        return {(id(a[0]), _fields(distribute(*a, fixed=dict(f) if f else None)))
                for _ in range(40)  # past COMPILE_AFTER calls: the buffers switch to compiled
                for a, f in order}

    got = _race(work, 4, cache.clear if attack == "clear"
                else lambda: cache.cached(("test.evict", object()), object), 0.01)
    expect = {(id(a[0]), r) for (a, _), r in zip(probs, want, strict=True)}
    for k in range(4):
        assert got[k] == expect  # every answer bit for bit the single thread's


def _answers(b) -> list:
    """Every array of a TensionBatch, as bytes (bit-for-bit comparisons)."""
    seg = b.segment
    return [np.ascontiguousarray(a).tobytes() for a in (
        b.tensions, b.feasible, b.reason, b.residual, b.violation, b.margin, seg.lambda_min,
        seg.lambda_max, seg.lambda_margin, seg.particular, seg.direction, seg.limit_low,
        seg.limit_high)]


def _planar(n: int, seed: int = 3) -> tuple:
    """N poses of a planar 2 x 3 problem (d = 2: a small Function, a quick compilation)."""
    return _batch(n, 3, seed)[0][:, :2], _batch(n, 3, seed)[1][:, :2], np.full(3, 1.0), \
        np.full(3, 30.0)


@pytest.mark.skipif(__import__("cdpr.codegen").codegen.c_compiler() is None,
                    reason="needs a C compiler")
def test_block_map_library_damaged_unwritable_or_disk_full(tmp_path, monkeypatch):
    import errno
    import os
    import pathlib
    import warnings

    from cdpr import cache
    from cdpr.tensions.evaluation import BLOCK

    args = _planar(BLOCK + 1)  # one whole block (the compiled map) and one partial

    def run(folder) -> list:
        monkeypatch.setenv("CDPR_CACHE", str(folder))
        cache.clear()  # a new process: only the disk is left
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # the unwritable cache's warning
            return _answers(distribute_batch(*args))

    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    interpreted = run(blocker / "cache")  # cannot be created (even by root): no compilation
    assert not list(tmp_path.glob("**/*.so"))
    folder = tmp_path / "cache"
    assert run(folder) == interpreted  # compiled: the same bits as CasADi's interpreter
    (lib,) = folder.glob(f"map{BLOCK}_*.so")  # the block map's library

    def replace(data: bytes) -> None:  # a new file (the loaded library's pages stay mapped)
        tmp = lib.with_name("damaged")
        tmp.write_bytes(data)
        os.replace(tmp, lib)

    for data in (lib.read_bytes()[: lib.stat().st_size // 3], b"", b"\x7fELF garbage"):
        replace(data)
        assert run(folder) == interpreted  # checked, rebuilt, right
        assert lib.stat().st_size > 1000
    replace(b"")
    lib.with_name(lib.name + ".sha256").unlink()  # no record: rebuilt too
    assert run(folder) == interpreted

    def full(*_a, **_k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pathlib.Path, "write_text", full)  # the record cannot be written
    assert run(tmp_path / "full") == interpreted
    assert not list((tmp_path / "full").glob("*.so"))


#: Poses of the largest batch of the edge tests (the others are its first poses).
_EDGE = 2 * 512 + 1


@pytest.fixture(scope="module")
def edge_problem():
    """2 * BLOCK + 1 poses and each pose's answer alone (one pose: the thread's buffers)."""
    from cdpr.tensions.evaluation import BLOCK

    assert _EDGE == 2 * BLOCK + 1
    W, w, lo, hi = _batch(_EDGE, 7, seed=4)
    alone = [_answers(distribute_batch(W[i], w[i], lo, hi)) for i in range(_EDGE)]
    return W, w, lo, hi, alone


@pytest.mark.parametrize("n", [4, 5, 31, 32, 33, 511, 512, 513, 1024, 1025])
def test_block_edges_equal_each_pose_alone(n, edge_problem):
    W, w, lo, hi, alone = edge_problem
    b = _answers(distribute_batch(W[:n], w[:n], lo, hi))
    for k, field in enumerate(b):  # pose i of the batch is the pose alone, bit for bit
        per = len(field) // n
        want = b"".join(a[k] for a in alone[:n])
        assert field == want, (n, k, [i for i in range(n)
                                      if field[i * per:(i + 1) * per] != alone[i][k]][:5])


@pytest.mark.parametrize("layout", ["strided", "fortran", "float32", "readonly", "lists"])
def test_layouts_equal_contiguous_float64(layout, edge_problem):
    W, w, lo, hi, _ = edge_problem
    n = 513  # a whole block and a partial one
    W32 = W[:n].astype(np.float32)
    if layout == "strided":  # every other pose of a larger array, a transposed view of each
        big = np.empty((2 * n, 7, 6))
        big[::2] = W[:n].transpose(0, 2, 1)
        Wl, wl = big[::2].transpose(0, 2, 1), np.repeat(w[:n], 2, axis=0)[::2]
        want_W, want_w = W[:n], w[:n]
    elif layout == "fortran":
        Wl, wl = np.asfortranarray(W[:n]), np.asfortranarray(w[:n])
        want_W, want_w = W[:n], w[:n]
    elif layout == "float32":
        Wl, wl = W32, w[:n].astype(np.float32)
        want_W, want_w = W32.astype(np.float64), wl.astype(np.float64)
    elif layout == "readonly":
        Wl, wl = W[:n].copy(), w[:n].copy()
        Wl.setflags(write=False)
        wl.setflags(write=False)
        want_W, want_w = W[:n], w[:n]
    else:
        Wl, wl = W[:n].tolist(), w[:n].tolist()
        want_W, want_w = W[:n], w[:n]
    assert not (isinstance(Wl, np.ndarray) and layout != "readonly" and Wl.flags.c_contiguous
                and Wl.dtype == np.float64)
    want = _answers(distribute_batch(np.ascontiguousarray(want_W), np.ascontiguousarray(want_w),
                                     lo, hi))
    assert _answers(distribute_batch(Wl, wl, lo, hi)) == want
    bw = np.broadcast_to(want_w[0], (n, 6))  # one wrench broadcast (zero strides)
    assert (_answers(distribute_batch(want_W, bw, lo, hi))
            == _answers(distribute_batch(want_W, np.ascontiguousarray(bw), lo, hi)))


def _margin_bytes(out: dict) -> list:
    return [np.ascontiguousarray(out[k]).tobytes() for k in (
        "margin", "tensions", "singular", "failed", "fallback", "basis", "fixed_clearance",
        "scale", "regular")]


@pytest.mark.parametrize("m", [7, 8])  # one free redundancy (the line's map), two
def test_capacity_margin_layouts_edges_and_the_callers_arrays(m, edge_problem):
    from cdpr.tensions.margin import capacity_margin

    if m == 7:
        W, w, lo, hi, _ = edge_problem
    else:
        W, w, lo, hi = _batch(_EDGE, 8, seed=5)
    n = 513
    lo_n, hi_n = np.broadcast_to(lo, (n, m)), np.broadcast_to(hi, (n, m))
    want = _margin_bytes(capacity_margin(W[:n].copy(), w[:n].copy(), lo_n.copy(), hi_n.copy()))
    alone = [_margin_bytes(capacity_margin(W[i:i + 1].copy(), w[i:i + 1].copy(), lo[None].copy(),
                                           hi[None].copy())) for i in range(0, n, 16)]
    for j, i in enumerate(range(0, n, 16)):  # pose i of the batch is the pose alone
        for k, field in enumerate(want[:9]):
            per = len(field) // n
            assert field[i * per:(i + 1) * per] == alone[j][k], (i, k)
    big = np.empty((2 * n, m, 6))
    big[::2] = W[:n].transpose(0, 2, 1)
    ro = [W[:n].copy(), w[:n].copy()]
    for a in ro:
        a.setflags(write=False)
    for args in ((big[::2].transpose(0, 2, 1), np.repeat(w[:n], 2, axis=0)[::2], lo_n, hi_n),
                 (np.asfortranarray(W[:n]), np.asfortranarray(w[:n]), np.asfortranarray(lo_n),
                  hi_n),
                 (*ro, lo_n, hi_n)):
        assert _margin_bytes(capacity_margin(*args)) == want
    Wc, wc, lc, hc = W[:n].copy(), w[:n].copy(), lo_n.copy(), hi_n.copy()
    out = capacity_margin(Wc, wc, lc, hc)
    Wc[:], wc[:], lc[:], hc[:] = 0.0, 0.0, -1.0, 1.0  # the caller reuses its arrays
    assert _margin_bytes(out)[:9] == want[:9]  # the answers (the eliminated problem: below)


def test_capacity_margin_does_not_alias_the_callers_arrays():
    """Its answer has no view of W, lo, hi (its eliminated problem, which viewed them where
    every cable is free, is no longer returned)."""
    from cdpr.tensions.margin import capacity_margin

    W, w, lo, hi = _batch(40, 8, seed=6)
    lo, hi = np.broadcast_to(lo, (40, 8)).copy(), np.broadcast_to(hi, (40, 8)).copy()
    out = capacity_margin(W, w, lo, hi)
    want = _margin_bytes(out)
    W[:], lo[:], hi[:] = 0.0, -1.0, 1.0
    assert _margin_bytes(out) == want


def _lazy_results() -> list:
    """Answers of distribute whose reason or margin are lazy (LazyText, LazyMargin), and plain."""
    from cdpr.tensions import distribute
    from cdpr.tensions.result import LazyMargin, LazyText

    W7, w7, lo7, hi7 = _batch(8, 7, seed=7)
    W9, w9, lo9, hi9 = _batch(8, 9, seed=8)
    out = [distribute(W7[i], w7[i], lo7, hi7) for i in range(8)]
    out += [distribute(W9[i], w9[i], lo9, hi9, solver="quadprog") for i in range(8)]
    kinds = {type(r.reason_value) for r in out} | {type(r.margin_value) for r in out}
    assert {LazyText, LazyMargin} <= kinds  # both lazy kinds are attacked
    return out


def _plain(r) -> tuple:
    """A result's fields as plain values (the lazy ones read), its time left out."""
    return (r.tensions.tobytes(), r.tensions.flags.writeable, r.feasible, r.reason, r.residual,
            r.violation, np.float64(r.margin).tobytes(), r.solver, r.objective)


def _lazy_in_child(_: int) -> list:
    return _lazy_results()  # pickled back to the parent, lazy fields unread


def test_lazy_results_pickle_deepcopy_and_cross_processes():
    import copy
    import multiprocessing
    import pickle

    fresh = _lazy_results()
    want = [_plain(r) for r in _lazy_results()]
    for proto in range(pickle.HIGHEST_PROTOCOL + 1):  # unread lazy fields pickled
        assert [_plain(pickle.loads(pickle.dumps(r, proto))) for r in _lazy_results()] == want
    assert [_plain(copy.deepcopy(r)) for r in fresh] == want
    assert [_plain(copy.copy(r)) for r in _lazy_results()] == want
    with multiprocessing.get_context("fork").Pool(1) as pool:  # answers made in a child process
        (child,) = pool.map(_lazy_in_child, [0])
    assert [_plain(r) for r in child] == want


def test_lazy_margin_unread_when_the_caller_overwrites_its_arrays():
    import threading

    from cdpr.tensions import distribute
    from cdpr.tensions.result import LazyMargin

    W, w, lo, hi = _batch(8, 9, seed=8)
    want = [_plain(distribute(W[i].copy(), w[i].copy(), lo.copy(), hi.copy(), solver="quadprog"))
            for i in range(8)]
    got = [distribute(W[i], w[i], lo, hi, solver="quadprog") for i in range(8)]
    assert any(type(r.margin_value) is LazyMargin and not r.margin_value.computed for r in got)

    def overwrite() -> None:  # another thread reuses the caller's arrays before any read
        W[:], w[:], lo[:], hi[:] = 0.0, 1.0, -5.0, 5.0

    t = threading.Thread(target=overwrite)
    t.start()
    t.join()
    assert [_plain(r) for r in got] == want


def test_qp_path_threads_while_the_cache_is_cleared():

    from cdpr import cache
    from cdpr.tensions import distribute

    W9, w9, lo9, hi9 = _batch(6, 9, seed=9)
    W7, w7, lo7, hi7 = _batch(6, 7, seed=10)
    probs = [(W9[i], w9[i], lo9, hi9) for i in range(6)] + [(W7[i], w7[i], lo7, hi7)
                                                              for i in range(6)]
    want = [_plain(distribute(*a, solver="quadprog")) for a in probs]
    def work(_: int) -> list:  # 3 x 12 calls per thread, the cache cleared every 50 ms
        return [[_plain(distribute(*a, solver="quadprog")) for a in probs] for _ in range(3)]

    got = _race(work, 3, cache.clear, 0.05)
    for k in range(3):
        assert all(run == want for run in got[k])


@pytest.mark.parametrize("variant", ["lists", "float32", "np_float_fixed", "tuple_fixed",
                                     "fortran", "readonly", "int_tol", "names"])
def test_one_pose_fast_path_equals_the_general_path(variant):
    from cdpr.tensions import distribute

    W8, w8, lo8, hi8 = _batch(10, 8, seed=11)
    for i in range(10):
        W, w, lo, hi = W8[i], w8[i], lo8, hi8
        if variant == "float32":
            W, w = W.astype(np.float32), w.astype(np.float32)
        plain = _plain(distribute(W.astype(float), w.astype(float), lo, hi, fixed={3: 12.5}))
        kw = {"fixed": {3: 12.5}}
        if variant == "lists":
            W, w, lo, hi = W.tolist(), w.tolist(), lo.tolist(), hi.tolist()
        elif variant == "np_float_fixed":
            kw["fixed"] = {np.int64(3): np.float64(12.5)}
        elif variant == "tuple_fixed":
            kw["fixed"] = ([3], [12.5])
        elif variant == "fortran":
            W = np.asfortranarray(W8[i].T.copy()).T  # a transposed (non-C) view
        elif variant == "readonly":
            W = W.copy()
            W.setflags(write=False)
        elif variant == "int_tol":
            plain = _plain(distribute(W, w, lo, hi, fixed={3: 12.5}, tol=1.0))
            kw["tol"] = 1
        elif variant == "names":
            kw["names"] = [f"cable {j}" for j in range(8)]  # the default names, given
        assert _plain(distribute(W, w, lo, hi, **kw)) == plain, i


def _map_bytes(mp) -> dict:
    return {k: np.ascontiguousarray(v).tobytes() for k, v in vars(mp).items()
            if isinstance(v, np.ndarray)}


@pytest.mark.parametrize("shape", [(7, 73), (8, 64), (27, 19), (25, 41)])  # 511 .. 1025 poses
def test_compute_map_block_edges_independent_of_the_chunks(shape):
    import cdpr
    from cdpr.workspace import PoseGrid, compute_map

    robot = cdpr.load_example("eight_cable")
    grid = PoseGrid(x=np.linspace(0.1, 0.62, shape[0]), y=np.linspace(0.1, 0.86, shape[1]),
                    z=np.array([0.45]), rotations=np.eye(3))
    whole = compute_map(robot, grid, lE=0.2, progress=False)
    assert 0 < whole.feasible.sum() < grid.size
    want = _map_bytes(whole)
    assert len(want) >= 8
    for chunk in (5, 511, 513):  # other blocks of the compiled map, partial blocks elsewhere
        assert _map_bytes(compute_map(robot, grid, lE=0.2, progress=False, chunk=chunk)) == want


def test_block_map_with_a_failing_compiler(tmp_path, monkeypatch):
    import shutil
    import warnings

    from cdpr import cache
    from cdpr.tensions.evaluation import BLOCK

    if shutil.which("false") is None:
        pytest.skip("needs the 'false' command as a failing compiler")
    args = _planar(BLOCK + 3, seed=12)
    monkeypatch.setenv("CDPR_CACHE", str(tmp_path / "a_file" / "cache"))
    (tmp_path / "a_file").write_text("")  # not a folder: nothing can be compiled or written
    cache.clear()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        interpreted = _answers(distribute_batch(*args))
        monkeypatch.setenv("CDPR_CACHE", str(tmp_path / "cache"))
        monkeypatch.setenv("CC", "false")  # exits 1: every compilation fails
        cache.clear()
        assert _answers(distribute_batch(*args)) == interpreted
    assert not list((tmp_path / "cache").glob("*.so"))


def test_compute_map_in_threads_while_the_cache_is_cleared():
    from concurrent.futures import ThreadPoolExecutor

    import cdpr
    from cdpr import cache
    from cdpr.workspace import PoseGrid, compute_map

    robot = cdpr.load_example("eight_cable")
    grid = PoseGrid(x=np.linspace(0.1, 0.62, 25), y=np.linspace(0.1, 0.86, 41),
                    z=np.array([0.45]), rotations=np.eye(3))
    want = _map_bytes(compute_map(robot, grid, lE=0.2, progress=False))

    def work(_: int) -> list:  # chunks of 600 poses: whole and partial blocks, in 2 threads
        with ThreadPoolExecutor(2) as ex:
            return [_map_bytes(compute_map(robot, grid, lE=0.2, progress=False, chunk=600,
                                           executor=ex)) for _ in range(2)]

    got = _race(work, 2, cache.clear, 0.05)
    assert all(m == want for k in got for m in got[k])


@pytest.mark.parametrize("m", [7, 9])  # one free redundancy (the batch), three (the QP path)
def test_zero_wrench_matrix(m):
    """Every cable's wrench zero (rank 0): the equalities hold for any tensions when ``w = 0``
    (the margin is the bounds' alone, ``(t_max - t_min) / 2``), for none when ``w != 0``."""
    from cdpr.tensions import distribute
    from cdpr.tensions.margin import capacity_margin

    lo, hi = np.full(m, 1.0), np.full(m, 30.0)
    W, w = np.zeros((3, 6, m)), np.zeros((3, 6))
    w[2, 1] = 4.0  # outside the span of the cables
    out = capacity_margin(W, w, np.broadcast_to(lo, (3, m)), np.broadcast_to(hi, (3, m)))
    np.testing.assert_allclose(out["margin"][:2], 14.5, rtol=1e-9)
    assert np.isnan(out["margin"][2]) and out["singular"].tolist() == [False, False, True]
    for i in range(3):
        r = distribute(W[i], w[i], lo, hi)
        assert r.feasible == (i < 2)
        if i < 2:
            assert np.all((r.tensions >= lo) & (r.tensions <= hi)) and r.residual == 0.0
            np.testing.assert_allclose(r.margin, 14.5, rtol=1e-9)
        else:
            assert "span" in r.reason and np.isnan(r.margin)
    if m == 7:
        b = distribute_batch(W, w, lo, hi)
        assert b.feasible.tolist() == [True, True, False] and b.reason[2] == 3
        np.testing.assert_allclose(b.margin[:2], 14.5, rtol=1e-9)
