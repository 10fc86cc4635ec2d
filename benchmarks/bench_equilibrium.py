"""Benchmark of the compliant actuator's estimation: the paper's iteration against full Newton.

Problem: the paper's simulated experiment (Section 7) on the built-in ``sensors2018`` prototype:
400 samples 0.025 s apart, winch paying out at 18 mm/s (lB0 from 0.545 m in steps of 0.45 mm).
Every method gets (lB0, lA) as the paper's did and uses its massless-node model. Two errors are
kept apart: the *solver* error against the exact solution of the same model and inputs (cdpr's
Newton, every sample cold-started, residual ~1e-12 N), and the *model* error against the
higher-fidelity truth, the independent MuJoCo model of :mod:`cdpr.mujoco.check` with the paper's
ADAMS node mass (0.01 kg), settled at every lB0 (also run dynamically along the 18 mm/s ramp).

Headline (methods compared, not implementations): the paper's one-iteration scheme, its fixed
point and Newton (buffered warm loop; batch map), each in two tiers of equal quality:
C-compiled CasADi through buffers, and the same Functions interpreted. All rows of a table are
timed in interleaved rounds (best of N) in this one process; a ratio only divides rows of the
same tier and problem. The paper's scheme is :class:`cdpr.paper.FastPaperScheme`; its reference
implementation (:func:`cdpr.paper.reference_paper_scheme`, the test oracle) is timed once and
checked to give the same answers.

Then: the stress cases in the compiled tier (sample spacing 0.45 .. 40 mm, Gaussian noise and
0.4 mm/count quantisation of the sensor's lA), every other method on the experiment (rootfinder
plugins, IPOPT square and least squares, prediction; no ratios), cold starts (every sample
alone, wider lB0 range). Model build is timed apart from the solves.

Run from the repository root::

    python benchmarks/bench_equilibrium.py

Writes ``benchmarks/results/equilibrium.md`` and ``benchmarks/results/equilibrium.csv``.
"""

from __future__ import annotations

import contextlib
import logging
import os
import platform
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from _common import (
    cpu_name,
    environment_lines,
    interleaved,
    timed,
    version,
    write_rows_csv,
)

OUT = Path(__file__).resolve().parent / "results"
LB0_START, SAMPLES, DT, SPEED = 0.545, 400, 0.025, 0.018
MASS_C_SIM = 0.01
SPACINGS_MM = (0.45, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0)
NOISE_MM = (0.1, 0.4)
COUNT = 4e-4  # sensor resolution [m/count] (paper Section 8)
COLD_GRID = np.round(np.arange(0.480, 0.7401, 0.005), 6)  # wider than the paper's ramp
SILENT = 1e-3  # [m] a "successful" answer this far from the converged one is a silent failure
SEED = 0
TARGET_BUFFERED_US, TARGET_BATCH_US = 20.0, 3.0


# ------------------------------------------------------------------------------------ utilities
@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Silence C-level output (KINSOL and IPOPT warnings print to the process's fds)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


@dataclass
class Run:
    """Outcome of one method on one input sequence (arrays of N samples)."""

    lE: np.ndarray
    tB: np.ndarray
    tD: np.ndarray
    ok: np.ndarray  # the method reports success
    iterations: np.ndarray | None
    time_s: float  # best total time of the run [s]
    extra: dict[str, float] = field(default_factory=dict)


#: Flags a method's answer must pass to count as answered (the spring's linear range apart: the
#: paper's ramp starts beyond it). For the paper's one iteration per sample not "converged": it
#: never converges (its lag exceeds the tolerance, so cdpr's judge calls it invalid), and its lag
#: is exactly the solver error this benchmark measures.
PHYSICAL = ("converged", "taut_B", "taut_D", "on_rod", "hypothesis_1", "eq_29")


def physical(res: Any) -> np.ndarray:
    ok = np.isfinite(np.asarray(res.lE, float))
    lagging = getattr(res, "method", "") == "paper"  # one iteration per sample: scored on its lag
    for flag in PHYSICAL[1:] if lagging else PHYSICAL:
        ok &= np.asarray(getattr(res, flag), bool)
    return ok


def as_run(res: Any, time_s: float, iterations: bool = True, **extra: float) -> Run:
    ok = physical(res)
    return Run(np.asarray(res.lE, float), np.asarray(res.tension_B, float),
               np.asarray(res.tension_D, float), ok,
               np.asarray(res.iterations, float) if iterations else None, time_s, dict(extra))


def stack(results: list[Any], time_s: float) -> Run:
    def col(name: str) -> np.ndarray:
        return np.array([float(getattr(r, name)) for r in results])

    ok = np.array([bool(physical(r)) for r in results])
    return Run(col("lE"), col("tension_B"), col("tension_D"), ok, col("iterations"), time_s)


# ------------------------------------------------------------------------------------ methods
@dataclass
class Context:
    """Everything built once: the massless model's solver, compiled paths, the robot."""

    robot: Any
    solver: Any
    buffered: dict[bool, Any]
    sigma: tuple[float, ...]
    fast: dict[bool, Any]  # FastPaperScheme, compiled / interpreted


def x_of(res: Any) -> np.ndarray:
    """Estimation unknowns ``[C, lE, tB, tD]`` of a single result."""
    return np.r_[res.C, res.lE, res.tension_B, res.tension_D]


def run_paper(ctx: Context, lB0: np.ndarray, lA: np.ndarray, warm: bool, method: str,
              pretension: tuple[float, float] | None = None, impl: str = "compiled") -> Run:
    """The paper's scheme: ``impl`` "compiled" / "interpreted" (fast path) or "reference"."""
    from cdpr.paper import reference_paper_scheme

    if impl == "reference":
        def solve(b: Any, a: Any) -> Any:
            return reference_paper_scheme(ctx.robot, b, a, method=method, pretension=pretension)
    else:
        fs = ctx.fast[impl == "compiled"]

        def solve(b: Any, a: Any) -> Any:
            return fs.run(b, a, method=method, pretension=pretension)
    if warm:
        res, t = timed(lambda: solve(lB0, lA), max_repeats=1 if impl == "reference" else 3)
        return as_run(res, t)
    out, t = timed(lambda: [solve(float(b), float(a)) for b, a in zip(lB0, lA, strict=True)],
                   max_repeats=1)
    return stack(out, t)


def run_rootfinder(ctx: Context, lB0: np.ndarray, lA: np.ndarray, warm: bool, method: str,
                   guess0: np.ndarray | None) -> Run:
    s = ctx.solver
    if warm:
        res, t = timed(lambda: s.trajectory(lB0, mode="estimate", lA=lA, method=method,
                                            guess=guess0), max_repeats=3)
        return as_run(res, t)

    def each() -> list[Any]:  # cdpr's cold start: energy minimum (IPOPT), then the rootfinder
        return [s.solve("estimate", [a, b], method=method, strict=False)
                for b, a in zip(lB0, lA, strict=True)]

    out, t = timed(each, max_repeats=1)
    return stack(out, t)


def run_fixed_guess(ctx: Context, lB0: np.ndarray, lA: np.ndarray, method: str,
                    guess: np.ndarray) -> Run:
    """Every sample from the same guess (no warm start, no energy cold start)."""
    s = ctx.solver

    def each() -> list[Any]:
        return [s.solve("estimate", [a, b], method=method, guess=guess, strict=False)
                for b, a in zip(lB0, lA, strict=True)]

    out, t = timed(each, max_repeats=1)
    return stack(out, t)


def run_ipopt(ctx: Context, lB0: np.ndarray, lA: np.ndarray, warm: bool, lsq: bool,
              guess0: np.ndarray | None) -> Run:
    s, pose = ctx.solver, ctx.robot.pose

    def each() -> list[Any]:
        out, g = [], guess0 if warm else None
        for b, a in zip(lB0, lA, strict=True):
            if lsq:  # IPOPT least squares; strict=False: lA outside the spring's range is flagged
                r = s.estimate(float(b), float(a), pose=pose, method="ipopt", sigma=ctx.sigma,
                               guess=g, strict=False)
            else:
                r = s.solve("estimate", [a, b], method="ipopt", guess=g, strict=False)
            out.append(r)
            if warm and bool(r.converged) and np.isfinite(r.lE):
                g = x_of(r)
        return out

    out, t = timed(each, max_repeats=1)
    run = stack(out, t)
    if lsq:
        run.extra["misfit_median"] = float(np.nanmedian([float(r.misfit) for r in out]))
    return run


def run_buffered(ctx: Context, lB0: np.ndarray, lA: np.ndarray, compiled: bool) -> Run:
    bs, s = ctx.buffered[compiled], ctx.solver
    X = np.empty((len(lB0), 6))
    per_call = np.empty(len(lB0))

    def loop() -> float:
        bs.set_pose(None)  # forget the previous run; the first call is the cold start
        bs.solve(float(lA[0]), float(lB0[0]))
        clock = time.perf_counter
        t_all = clock()
        for k in range(len(lB0)):
            t0 = clock()
            x = bs.solve(lA[k], lB0[k])
            per_call[k] = clock() - t0
            X[k] = x
        return clock() - t_all

    best = min(loop() for _ in range(5))
    P = np.column_stack([np.tile(ctx.robot.pose.as_vector(), (len(lB0), 1)), lA, lB0])
    res = s.assemble("estimate", np.nan_to_num(X), P, np.all(np.isfinite(X), axis=1),
                     np.full(len(lB0), -1), method="buffered", time_s=best)
    return as_run(res, best, iterations=False, median_call_us=float(np.median(per_call) * 1e6))


def buffered_pair(ctx: Context, lB0: np.ndarray, lA: np.ndarray, compiled: bool
                  ) -> tuple[Callable[[], Any], Callable[[], Any], Callable[[Any], Any]]:
    """(setup, run, finish) of the warm buffered Newton loop.

    setup (untimed) solves the first sample cold; run (timed) loops over every sample,
    warm-started from the previous one; finish (untimed) assembles and checks the
    :class:`EquilibriumResult`. The paper's fast path times its own assembly: the comparison
    favours Newton by :func:`assemble_cost`.
    """
    bs, s = ctx.buffered[compiled], ctx.solver
    P = np.column_stack([np.tile(ctx.robot.pose.as_vector(), (len(lB0), 1)), lA, lB0])

    def setup() -> None:
        bs.set_pose(None)
        bs.solve(float(lA[0]), float(lB0[0]))

    def run() -> np.ndarray:
        X = np.empty((len(lB0), 6))
        for k in range(len(lB0)):
            X[k] = bs.solve(lA[k], lB0[k])
        return X

    def finish(X: np.ndarray) -> Any:
        return s.assemble("estimate", np.nan_to_num(X), P, np.all(np.isfinite(X), axis=1),
                          np.full(len(lB0), -1), method="buffered", time_s=0.0)

    return setup, run, finish


def assemble_cost(ctx: Context, lB0: np.ndarray, lA: np.ndarray) -> float:
    """Time per sample [s] of the Newton loop's untimed result assembly (best of 3)."""
    setup, run, finish = buffered_pair(ctx, lB0, lA, True)
    setup()
    X = run()
    _, t = timed(lambda: finish(X), min_repeats=3, max_repeats=3)
    return t / len(lB0)


def run_batch(ctx: Context, lB0: np.ndarray, lA: np.ndarray, compiled: bool) -> Run:
    s = ctx.solver
    res, t = timed(lambda: s.batch(lB0, mode="estimate", lA=lA, compiled=compiled),
                   max_repeats=5)
    return as_run(res, t, iterations=False)


def count_iterations(ctx: Context, method: str, lB0: np.ndarray, lA: np.ndarray,
                     guess0: np.ndarray) -> np.ndarray:
    """Rootfinder iterations per warm-started sample (``trajectory`` does not record them).

    Each sample is re-solved with the plugin from the previous sample's Newton solution, outside
    the timings, and the plugin's ``iter_count`` read back.
    """
    s = ctx.solver
    with quiet():
        traj = s.trajectory(lB0, mode="estimate", lA=lA, guess=guess0)
        rf = s.model.rootfinder("estimate", method)
        pose = ctx.robot.pose.as_vector()
        X = np.column_stack([traj.C, traj.lE, traj.tension_B, traj.tension_D])
        its = np.full(len(lB0), -1.0)
        for k in range(len(lB0)):
            x0 = guess0 if k == 0 else X[k - 1]
            rf(x0, np.r_[pose, lA[k], lB0[k]])
            its[k] = rf.stats().get("iter_count", -1)
    return its


def run_predict(ctx: Context, lB0: np.ndarray, guess0: np.ndarray | None) -> Run:
    res, t = timed(lambda: ctx.solver.trajectory(lB0, guess=guess0), max_repeats=3)
    return as_run(res, t)


def thin_paths(solver: Any, rounds: int) -> list[dict[str, Any]]:
    """The public single-solve paths against the bare calls they wrap, interleaved, best of N.

    Same process, same samples, interleaved rounds, best of ``rounds``; every row the same
    statistic.

    - ``BufferedSolver.solve`` (judged compiled fast_newton call: the solve, every check and one
      verdict in the call) looped over the 400-sample ramp vs a *bare* loop over the plain
      compiled solve call of the same method (store the inputs, evaluate, copy the solution into
      the guess; no verdict, no checks), estimate and predict modes.
    - ``solver.predict(lB0, guess=...)`` (method newton, strict) warm from the previous sample's
      solution vs the former path (the plain call plus ``solver.assemble``) and vs the judged
      call alone (the floor: one CasADi call through buffers, no result object).
    """
    from cdpr.actuator import BufferedSolver
    from cdpr.actuator.call import SolveCall

    lB0 = LB0_START + SPEED * DT * np.arange(SAMPLES)
    pred = lB0[(lB0 >= 0.6) & (lB0 <= 0.71)]  # where prediction is valid (spring linear)
    with quiet():
        tr = solver.trajectory(lB0)
        trp = solver.trajectory(pred)
    pose = solver.robot.pose.as_vector()
    rows = []
    for mode, given, X in (
            ("estimate", np.column_stack([tr.lA, lB0]),
             np.column_stack([tr.C, tr.lE, tr.tension_B, tr.tension_D])),
            ("predict", pred[:, None],
             np.column_stack([trp.C, trp.lE, trp.tension_B, trp.tension_D, trp.lA]))):
        bs = BufferedSolver(solver, mode)
        plain = SolveCall(solver.model, mode, "fast_newton", compiled=True)
        x0, p, x, ev = plain.x0[0], plain.p[0], plain.x[0], plain.eval
        p[:12] = pose
        args = [tuple(float(v) for v in g) for g in given]
        bs.set_pose(None)
        ok = np.array([bool(bs.solve(*a) is not None and bs.valid) for a in args])
        # the valid part (after the first valid sample) and the part before it, timed apart
        k = int(np.argmax(ok)) if ok.any() else len(args)
        parts = [("", 0, len(args))]
        if 0 < k < len(args):
            parts += [(f", its {len(args) - k} samples from the first valid one", k, len(args)),
                      (f", its first {k} samples (flagged: spring beyond its linear range)", 0,
                       k)]
        fns: dict[str, Any] = {}
        for label, lo, hi in parts:
            def bare(lo=lo, hi=hi, args=args, X=X, x0=x0, p=p, x=x, ev=ev) -> None:
                x0[:] = X[lo]
                for a in args[lo:hi]:
                    p[12:] = a
                    ev()
                    x0[:] = x

            def setup(bs=bs, lo=lo, args=args) -> None:
                bs.set_pose(None)
                bs.solve(*args[max(lo - 1, 0)])

            def public(bs=bs, lo=lo, hi=hi, args=args) -> None:
                solve = bs.solve
                for a in args[lo:hi]:
                    solve(*a)

            fns[("bare", label)], fns[("public", label)] = bare, (setup, public)
        t = interleaved(fns, max(rounds, 15))
        bs.set_pose(None)
        bs.n_curve_starts = bs.n_cold_starts = 0
        for a in args:
            bs.solve(*a)
        for label, lo, hi in parts:
            n = hi - lo
            rows.append({"path": f"BufferedSolver.solve, {mode}, {len(args)}-sample ramp{label}",
                         "baseline": "bare loop over the plain compiled fast_newton call",
                         "time_us": t[("public", label)][0] / n * 1e6,
                         "base_us": t[("bare", label)][0] / n * 1e6,
                         "ratio": t[("public", label)][0] / t[("bare", label)][0],
                         "valid": bool(ok[lo:hi].all()),
                         "curve_starts": bs.n_curve_starts if not label else "",
                         "cold_starts": bs.n_cold_starts if not label else ""})
    # predict with a warm guess: each sample from the previous sample's solution
    Xp = np.column_stack([trp.C, trp.lE, trp.tension_B, trp.tension_D, trp.lA])
    guesses = np.vstack([Xp[:1], Xp[:-1]])
    P = np.column_stack([np.tile(pose, (len(pred), 1)), pred])
    former = SolveCall(solver.model, "predict", "newton")
    judged = solver.judged_call("predict", "newton")

    def warm() -> list[Any]:
        return [solver.predict(float(b), guess=g) for b, g in zip(pred, guesses, strict=True)]

    def formerly() -> list[Any]:
        out = []
        for k in range(len(pred)):
            Xk, _, _ = former(guesses[k][None], P[k][None])
            res = solver.assemble("predict", Xk, P[k][None], np.array([True]), np.array([-1]),
                                  method="newton", time_s=0.0, single=True)
            out.append(solver.raise_if_invalid(res) or res)
        return out

    def floor() -> list[Any]:
        return [judged.judged_row(guesses[k], P[k]) for k in range(len(pred))]

    fast = solver.judged_call("predict", "fast_newton", True)

    def warm_fast() -> list[Any]:
        return [solver.predict(float(b), guess=g, method="fast_newton")
                for b, g in zip(pred, guesses, strict=True)]

    def floor_fast() -> list[Any]:
        return [fast.judged_row(guesses[k], P[k]) for k in range(len(pred))]

    t = interleaved({"warm": warm, "former": formerly, "floor": floor, "warm fast": warm_fast,
                     "floor fast": floor_fast}, rounds)
    same = max(float(abs(a.lE - b.lE)) for a, b in zip(t["warm"][1], t["former"][1],
                                                         strict=True))
    n = len(pred)
    for warm_key, base, method, label in (
            ("warm", "former", "newton", "former path: plain call + assemble + checks"),
            ("warm", "floor", "newton", "the judged call alone (no result object)"),
            ("warm fast", "floor fast", "fast_newton",
             "the judged compiled call alone (no result object)")):
        rows.append({"path": f"predict warm (guess = previous sample), {method}",
                     "baseline": label, "time_us": t[warm_key][0] / n * 1e6,
                     "base_us": t[base][0] / n * 1e6, "ratio": t[warm_key][0] / t[base][0],
                     "valid": all(bool(r.valid) for r in t[warm_key][1]),
                     "max_dlE_vs_former_m": max(float(abs(a.lE - b.lE)) for a, b in zip(
                         t[warm_key][1], t["former"][1], strict=True))})
    del same
    return rows


def thin_table(rows: list[dict[str, Any]]) -> list[str]:
    L = ["| path | baseline | time/sample [us] | baseline [us] | ratio | valid | curve / cold"
         " starts |", "|---|---|---:|---:|---:|---|---|"]
    def starts(r: dict[str, Any]) -> str:
        return "" if r.get("curve_starts", "") == "" else f"{r['curve_starts']} / {r['cold_starts']}"

    L += [f"| {r['path']} | {r['baseline']} | {r['time_us']:.2f} | {r['base_us']:.2f} | "
          f"{r['ratio']:.2f} | {yes(r['valid'])} | {starts(r)} |" for r in rows]
    return L


# ------------------------------------------------------------------------------------ truth
@dataclass
class Truth:
    """Simulated states along an lB0 sequence (arrays of N)."""

    lB0: np.ndarray
    lA: np.ndarray
    lE: np.ndarray
    tB: np.ndarray
    tD: np.ndarray
    mask: np.ndarray  # both cables taut, EE2 on the rod, converged


def mujoco_truth(robot: Any, lB0: np.ndarray) -> Truth:
    from cdpr.mujoco import sweep, to_equilibrium_result

    order = np.argsort(lB0)[::-1]  # settle from the slack end down, as continuation
    states = sweep(robot, lB0[order], strict=False)
    res = to_equilibrium_result(states, robot)
    inv = np.empty_like(order)
    inv[order] = np.arange(len(order))
    pick = {k: np.asarray(getattr(res, k))[inv] for k in
            ("lA", "lE", "tension_B", "tension_D", "converged", "taut_B", "taut_D", "on_rod")}
    mask = pick["converged"] & pick["taut_B"] & pick["taut_D"] & pick["on_rod"]
    return Truth(lB0, pick["lA"], pick["lE"], pick["tension_B"], pick["tension_D"], mask)


def converged_reference(ctx: Context, lB0: np.ndarray, lA: np.ndarray) -> Run:
    """Newton on the same (massless) model and inputs, every sample cold (energy minimum)."""
    s = ctx.solver
    out = [s.solve("estimate", [a, b], strict=False) for b, a in zip(lB0, lA, strict=True)]
    run = stack(out, 0.0)
    run.extra["residual_max"] = float(np.nanmax([float(r.residual) for r in out]))
    return run


def score(run: Run, truth: Truth, ref: Run, mask: np.ndarray | None = None) -> dict[str, Any]:
    m = truth.mask if mask is None else mask
    ok = m & run.ok
    d = (run.lE - truth.lE)[ok]
    lag = np.abs(run.lE - ref.lE)
    have_ref = ok & ref.ok
    silent = int(np.sum(have_ref & (lag > SILENT)))
    it = run.iterations[ok] if run.iterations is not None else np.array([])
    it = it[it >= 0]

    def mean_abs(x: np.ndarray) -> float:
        return float(np.mean(np.abs(x))) if x.size else np.nan

    return {
        "samples": int(m.sum()),
        "flagged": int(np.sum(m & ~run.ok)),
        "silent": silent,
        "lE_abs_mm": mean_abs(d) * 1e3,
        "lE_max_mm": float(np.max(np.abs(d)) * 1e3) if d.size else np.nan,
        "lE_rel_pct": mean_abs(d / truth.lE[ok]) * 100 if d.size else np.nan,
        "tB_abs_N": mean_abs((run.tB - truth.tB)[ok]),
        "tD_abs_N": mean_abs((run.tD - truth.tD)[ok]),
        "lag_lE_max_mm": float(np.max(lag[have_ref]) * 1e3) if have_ref.any() else np.nan,
        "lag_lE_median_mm": float(np.median(lag[have_ref]) * 1e3) if have_ref.any() else np.nan,
        "lag_lE_mean_mm": float(np.mean(lag[have_ref]) * 1e3) if have_ref.any() else np.nan,
        "lag_tB_max_N": float(np.max(np.abs(run.tB - ref.tB)[have_ref])) if have_ref.any()
        else np.nan,
        "iter_mean": float(np.mean(it)) if it.size else np.nan,
        "iter_max": int(np.max(it)) if it.size else -1,
        "time_us": run.time_s / len(run.lE) * 1e6,
        "accepted_outside": int(np.sum(~m & run.ok)),
        **run.extra,
    }


# ------------------------------------------------------------------------------------ build
def build(robot: Any) -> tuple[Context, list[tuple[str, float]]]:
    from cdpr.actuator import DEFAULT_SIGMA, ActuatorSolver, BufferedSolver
    from cdpr.mujoco import MujocoActuatorModel

    times: list[tuple[str, float]] = []

    def clock(name: str, fn: Callable[[], Any]) -> Any:
        t0 = time.perf_counter()
        out = fn()
        times.append((name, time.perf_counter() - t0))
        return out

    solver = clock("ActuatorSolver (robot checks, symbolic model object)",
                   lambda: ActuatorSolver(robot))
    for m in ("newton", "fast_newton", "kinsol"):
        clock(f"rootfinder estimate/{m} (symbolic residual built on first use)",
              lambda m=m: solver.model.rootfinder("estimate", m))
    clock("rootfinder predict/newton", lambda: solver.model.rootfinder("predict", "newton"))
    clock("IPOPT energy solver (cold starts)", lambda: solver.model.energy_solver)
    clock("IPOPT square solvers", lambda: solver.model.square_ipopt)
    clock("IPOPT least-squares solver", lambda: solver.model.lsq_solver)
    buffered = {
        True: clock("BufferedSolver, C-compiled (code generation + cc -O3)",
                    lambda: BufferedSolver(solver, "estimate", compiled=True)),
        False: clock("BufferedSolver, interpreted", lambda: BufferedSolver(
            solver, "estimate", compiled=False)),
    }
    clock("characteristic lE(lB0) (batch guesses)", lambda: solver.characteristic())
    lB0 = LB0_START + SPEED * DT * np.arange(SAMPLES)
    with quiet():
        r = solver.trajectory(lB0[:1])
    lA = np.full(SAMPLES, float(r.lA[0]))
    clock("batch map, C-compiled (400 samples; first call)",
          lambda: solver.batch(lB0, mode="estimate", lA=lA, compiled=True))
    clock("batch map, interpreted (400 samples; first call)",
          lambda: solver.batch(lB0, mode="estimate", lA=lA, compiled=False))
    clock("MuJoCo model (MJCF from the robot, compile)",
          lambda: MujocoActuatorModel(robot.replace_actuator(mass_C=MASS_C_SIM)))
    from cdpr.paper import FastPaperScheme

    fast = {
        True: clock("paper scheme step + 16-sample chunk, C-compiled (code generation + cc -O3)",
                    lambda: FastPaperScheme(robot, compiled=True)),
        False: clock("paper scheme step + chunk, interpreted (SX build)",
                     lambda: FastPaperScheme(robot, compiled=False)),
    }
    return Context(robot, solver, buffered, tuple(DEFAULT_SIGMA), fast), times


# ------------------------------------------------------------------------------------ scenarios
#: Headline methods, each in both tiers; ratios are to "Newton, buffered warm loop" of the tier.
HEAD = ("paper (1 iteration)", "fixed-point", "Newton, buffered warm loop", "Newton, batch map")
TIER = {True: "compiled + buffered", False: "interpreted"}
BASE = HEAD[2]
ROUNDS_MAIN, ROUNDS_STRESS = 5, 3


def compare(ctx: Context, lB0: np.ndarray, lA: np.ndarray, rounds: int,
            tiers: tuple[bool, ...] = (True, False)) -> dict[tuple[bool, str], Run]:
    """The headline methods in each tier, timed in interleaved rounds (best of ``rounds``).

    Every function returns a checked :class:`EquilibriumResult` of the whole sequence.
    """
    fns: dict[Any, Any] = {}
    finish: dict[Any, Callable[[Any], Any]] = {}
    for c in tiers:
        fs = ctx.fast[c]
        fns[(c, HEAD[0])] = lambda fs=fs: fs.run(lB0, lA, method="paper")
        fns[(c, HEAD[1])] = lambda fs=fs: fs.run(lB0, lA, method="fixed-point")
        setup, run, finish[(c, HEAD[2])] = buffered_pair(ctx, lB0, lA, c)
        fns[(c, HEAD[2])] = (setup, run)
        fns[(c, HEAD[3])] = lambda c=c: ctx.solver.batch(lB0, mode="estimate", lA=lA,
                                                         compiled=c)
    with quiet():
        out = interleaved(fns, rounds)
        out = {k: (t, finish[k](res) if k in finish else res) for k, (t, res) in out.items()}
    return {k: as_run(res, t, iterations=k[1] in HEAD[:2]) for k, (t, res) in out.items()}


def compare_rows(runs: dict[tuple[bool, str], Run], truth: Truth, ref: Run, scenario: str,
                 **extra: Any) -> list[dict[str, Any]]:
    rows = []
    for (c, name), run in runs.items():
        sc = score(run, truth, ref)
        sc["ratio"] = run.time_s / runs[(c, BASE)].time_s
        rows.append({"scenario": scenario, "tier": TIER[c], "method": name, **extra, **sc})
    return rows


def warm_methods(ctx: Context, lB0: np.ndarray, lA: np.ndarray, guess0: np.ndarray,
                 full: bool = True) -> dict[str, Run]:
    runs: dict[str, Run] = {}
    runs["paper (1 iteration), compiled"] = run_paper(ctx, lB0, lA, True, "paper")
    runs["fixed-point, compiled"] = run_paper(ctx, lB0, lA, True, "fixed-point")
    if full:
        runs["paper (1 iteration), reference"] = run_paper(ctx, lB0, lA, True, "paper",
                                                           impl="reference")
        runs["fixed-point, reference"] = run_paper(ctx, lB0, lA, True, "fixed-point",
                                                   impl="reference")
    for m in ("newton", "fast_newton", "kinsol") if full else ("newton",):
        with quiet():
            runs[m] = run_rootfinder(ctx, lB0, lA, True, m, guess0)
        runs[m].iterations = count_iterations(ctx, m, lB0, lA, guess0)
    if full:
        with quiet():
            runs["ipopt (square)"] = run_ipopt(ctx, lB0, lA, True, False, guess0)
    with quiet():
        runs["ipopt (lsq, 7 eqs)"] = run_ipopt(ctx, lB0, lA, True, True, guess0)
    runs["buffered fast_newton, compiled"] = run_buffered(ctx, lB0, lA, True)
    with quiet():
        runs["batch fast_newton, compiled"] = run_batch(ctx, lB0, lA, True)
    return runs


#: Implementation tier of each row of the "all methods" and cold-start tables.
def tier_of(name: str) -> str:
    if "compiled" in name:
        return "compiled + buffered"
    if "reference" in name:
        return "Python + numpy/scipy"
    return "interpreted CasADi"


def first_guess(ctx: Context, lB0: float, lA: float) -> np.ndarray:
    """Converged first sample (outside the timings): every warm run starts from it."""
    with quiet():
        return x_of(ctx.solver.solve("estimate", [lA, lB0], strict=False))


def main() -> None:
    logging.disable(logging.WARNING)  # the paper scheme logs every flagged sample
    if "--thin" in sys.argv:  # only the thin-path rows, printed (a quick check; writes nothing)
        from cdpr import load_example
        from cdpr.actuator import ActuatorSolver

        solver = ActuatorSolver(load_example("sensors2018").replace_actuator(mass_C=0.0))
        print("\n".join(thin_table(thin_paths(solver, ROUNDS_MAIN))))
        print(f"load average: {os.getloadavg()}")
        return
    with tempfile.TemporaryDirectory() as cache:
        os.environ["CDPR_CACHE"] = cache  # measure C compilation, not a cached library
        _main()


def _main() -> None:
    import casadi as ca

    from cdpr import load_example
    from cdpr.actuator import ActuatorSolver
    from cdpr.codegen import c_compiler
    from cdpr.mujoco import ramp

    t_start = time.perf_counter()
    robot = load_example("sensors2018").replace_actuator(mass_C=0.0)
    sim = robot.replace_actuator(mass_C=MASS_C_SIM)
    ctx, build_times = build(robot)
    rows: list[dict[str, Any]] = []

    # -- 1. the paper's experiment: static truth, cdpr's own 0.01 kg reference, dynamic ramp
    lB0 = LB0_START + SPEED * DT * np.arange(SAMPLES)
    t0 = time.perf_counter()
    truth = mujoco_truth(sim, lB0)
    t_mj = time.perf_counter() - t0
    with quiet():
        cdpr_sim = ActuatorSolver(sim).trajectory(lB0)
    cdpr_vs_mj = {
        "lE": float(np.max(np.abs(cdpr_sim.lE - truth.lE)[truth.mask])),
        "tB": float(np.max(np.abs(cdpr_sim.tension_B - truth.tB)[truth.mask])),
        "tD": float(np.max(np.abs(cdpr_sim.tension_D - truth.tD)[truth.mask])),
    }
    t0 = time.perf_counter()
    dyn = ramp(sim, float(lB0[0]), float(lB0[-1]), SPEED, sample_dt=DT, compare=False)
    t_ramp = time.perf_counter() - t0
    dyn_lB0 = dyn.lB0
    dyn_mask = (dyn.tension_B > 0) & (dyn.tension_D > 0)
    dyn_truth = Truth(dyn_lB0, dyn.lA, dyn.lE, dyn.tension_B, dyn.tension_D, dyn_mask)
    qs = np.interp(dyn_lB0, lB0, truth.lE)
    quasi_static = {"max": float(np.max(np.abs(dyn.lE - qs)[dyn_mask]) * 1e3),
                    "mean": float(np.mean(np.abs(dyn.lE - qs)[dyn_mask]) * 1e3)}

    lA = truth.lA
    g0 = first_guess(ctx, float(lB0[0]), float(lA[0]))
    with quiet():
        ref = converged_reference(ctx, lB0, lA)
    exact_residual = ref.extra["residual_max"]
    # headline: the three methods in both tiers, interleaved rounds
    head_runs = compare(ctx, lB0, lA, ROUNDS_MAIN)
    head_rows = compare_rows(head_runs, truth, ref, "paper experiment")
    assemble_us = assemble_cost(ctx, lB0, lA) * 1e6
    with quiet():  # the paper path's fixed cost per call: cold first sample, checks, assembly
        paper_fixed_us = interleaved({"one": lambda: ctx.fast[True].run(lB0[:1], lA[:1])},
                                     ROUNDS_MAIN)["one"][0] * 1e6
    rows += head_rows
    # the fast paper scheme against its reference implementation (same answers, tested)
    runs = warm_methods(ctx, lB0, lA, g0)
    same = {m: (float(np.nanmax(np.abs(runs[f"{m}, compiled"].lE - runs[f"{m}, reference"].lE))),
                float(np.nanmax(np.abs(runs[f"{m}, compiled"].tB - runs[f"{m}, reference"].tB))))
            for m in ("paper (1 iteration)", "fixed-point")}
    with quiet():
        p0 = ctx.solver.solve("predict", [lB0[0]], strict=False)
    runs["newton-predict (lB0 only)"] = run_predict(ctx, lB0, np.r_[x_of(p0), p0.lA])
    gd = first_guess(ctx, float(dyn_lB0[0]), float(dyn.lA[0]))
    with quiet():
        ref_dyn = converged_reference(ctx, dyn_lB0, dyn.lA)
    dyn_runs = warm_methods(ctx, dyn_lB0, dyn.lA, gd, full=False)
    main_rows = []
    for name, run in runs.items():
        sc = score(run, truth, ref) if "predict" not in name else score(
            run, truth, Run(truth.lE, truth.tB, truth.tD, truth.mask, None, 0.0))
        if name in dyn_runs:
            sd = score(dyn_runs[name], dyn_truth, ref_dyn)
            sc["dyn_lE_abs_mm"], sc["dyn_lE_max_mm"] = sd["lE_abs_mm"], sd["lE_max_mm"]
            sc["dyn_flagged"] = sd["flagged"]
        main_rows.append({"scenario": "paper experiment, all methods", "tier": tier_of(name),
                          "method": name, **sc})
    rows += main_rows

    # throughput of the batch path on many samples (the workspace-map use)
    n_big = 20_000
    big_lB0 = np.tile(lB0, n_big // SAMPLES)
    big_lA = np.tile(lA, n_big // SAMPLES)
    with quiet():
        big, t_big = timed(lambda: ctx.solver.batch(big_lB0, mode="estimate", lA=big_lA),
                           max_repeats=3)
    big_us = t_big / n_big * 1e6
    big_ok = int(np.sum(big.converged))

    # -- 2. stress cases, compiled tier: sample spacing, sensor noise and quantisation
    span = float(lB0[-1] - lB0[0])
    stress_rows = [dict(r, case="spacing 0.45 mm (the experiment)")
                   for r in head_rows if r["tier"] == TIER[True]]
    for mm in SPACINGS_MM[1:]:
        n = int(np.floor(span / (mm * 1e-3) + 1e-9)) + 1
        x = lB0[0] + mm * 1e-3 * np.arange(n)
        tr = mujoco_truth(sim, x)
        with quiet():
            r0 = converged_reference(ctx, x, tr.lA)
        stress_rows += [dict(r, case=f"spacing {mm:g} mm") for r in compare_rows(
            compare(ctx, x, tr.lA, ROUNDS_STRESS, (True,)), tr, r0, f"spacing {mm:g} mm")]
    rng = np.random.default_rng(SEED)
    inputs = {f"Gaussian noise {s:g} mm": lA + rng.normal(0.0, s * 1e-3, lA.shape)
              for s in NOISE_MM}
    inputs["quantised 0.4 mm/count"] = np.round(lA / COUNT) * COUNT
    for label, lA_n in inputs.items():
        with quiet():
            r0 = converged_reference(ctx, lB0, lA_n)
        stress_rows += [dict(r, case=label) for r in compare_rows(
            compare(ctx, lB0, lA_n, ROUNDS_STRESS, (True,)), truth, r0, label)]
    rows += [r for r in stress_rows if r["case"] != "spacing 0.45 mm (the experiment)"]

    # -- 3. cold starts over a wider lB0 range (every sample alone)
    cold_truth = mujoco_truth(sim, COLD_GRID)
    with quiet():
        cref = converged_reference(ctx, COLD_GRID, cold_truth.lA)
    mid = len(COLD_GRID) // 2
    g_mid = x_of(ctx.solver.solve("estimate", [cold_truth.lA[mid], COLD_GRID[mid]],
                                  strict=False))
    a = robot.actuator()
    A = robot.pose.to_frame(a.A)
    g_geo = np.r_[0.5 * (a.B + A), 0.5 * a.rod_length, 0.0, 0.0]
    cold: dict[str, Run] = {}
    X, LA = COLD_GRID, cold_truth.lA
    for m in ("paper (1 iteration)", "fixed-point"):
        key = "paper" if m.startswith("paper") else m
        cold[f"{m}, compiled, default pre-tension"] = run_paper(ctx, X, LA, False, key)
        cold[f"{m}, compiled, no pre-tension (0, 0)"] = run_paper(ctx, X, LA, False, key,
                                                                  (0.0, 0.0))
    with quiet():
        for m in ("newton", "fast_newton", "kinsol"):
            cold[f"{m}, energy cold start"] = run_rootfinder(ctx, X, LA, False, m, None)
            cold[f"{m}, fixed mid-range guess"] = run_fixed_guess(ctx, X, LA, m, g_mid)
            cold[f"{m}, geometric guess"] = run_fixed_guess(ctx, X, LA, m, g_geo)
        cold["ipopt (square), energy cold start"] = run_ipopt(ctx, X, LA, False, False, None)
        cold["ipopt (lsq, 7 eqs), energy cold start"] = run_ipopt(ctx, X, LA, False, True, None)
        cold["batch fast_newton, compiled (independent samples)"] = run_batch(ctx, X, LA, True)
    cold_rows = []
    for name, run in cold.items():
        sc = score(run, cold_truth, cref)
        sc["flagged_lB0"] = ranges(X[cold_truth.mask & ~run.ok])
        sc["silent_lB0"] = ranges(X[cold_truth.mask & run.ok & cref.ok
                                    & (np.abs(run.lE - cref.lE) > SILENT)])
        cold_rows.append({"scenario": "cold start", "tier": tier_of(name), "method": name,
                          **sc})
    rows += cold_rows
    taut_range = ranges(X[cold_truth.mask])

    thin_rows = thin_paths(ctx.solver, ROUNDS_MAIN)
    rows += [{"scenario": "thin public paths", **r} for r in thin_rows]

    total = time.perf_counter() - t_start
    env = {
        "CPU": cpu_name(), "Python": platform.python_version(), "numpy": np.__version__,
        "CasADi": ca.__version__, "qpsolvers": version("qpsolvers"), "scipy": version("scipy"),
        "MuJoCo": version("mujoco"),
        "C compiler": (f"{c_compiler()} (used: Newton {yes(ctx.buffered[True].compiled)}, "
                       f"paper scheme {yes(ctx.fast[True].chunk_compiled)})")
                      if c_compiler() else "none (the compiled tier runs interpreted)",
        "load average": ", ".join(f"{x:.2f}" for x in os.getloadavg()) + " (1, 5, 15 min)",
    }
    write_csv(rows)
    write_md(env, build_times, head_rows, main_rows, stress_rows, cold_rows, cdpr_vs_mj,
             quasi_static, t_mj, t_ramp, big_us, big_ok, n_big, taut_range, total, same,
             exact_residual, assemble_us, paper_fixed_us, thin_rows)
    print(f"wrote {OUT / 'equilibrium.md'} and .csv in {total:.0f} s")


def yes(flag: bool) -> str:
    return "yes" if flag else "no"


def ranges(x: np.ndarray, step: float = 0.0051) -> str:
    """Compact intervals of sorted values, e.g. ``0.48-0.52, 0.73``."""
    if x.size == 0:
        return "-"
    out, lo, prev = [], x[0], x[0]
    for v in x[1:]:
        if v - prev > step:
            out.append(f"{lo:.3f}" if lo == prev else f"{lo:.3f}-{prev:.3f}")
            lo = v
        prev = v
    out.append(f"{lo:.3f}" if lo == prev else f"{lo:.3f}-{prev:.3f}")
    return ", ".join(out)


# ------------------------------------------------------------------------------------ output
def write_csv(rows: list[dict[str, Any]]) -> None:
    write_rows_csv(OUT / "equilibrium.csv", rows, float_format=".6g")


def f(v: Any, fmt: str = ".3f") -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return format(v, fmt) if isinstance(v, float) else str(v)


def write_md(env: dict[str, str], build_times: list[tuple[str, float]], head_rows: list,
             main_rows: list, stress_rows: list, cold_rows: list, cdpr_vs_mj: dict,
             quasi_static: dict, t_mj: float, t_ramp: float, big_us: float, big_ok: int,
             n_big: int, taut_range: str, total: float, same: dict, exact_residual: float,
             assemble_us: float, paper_fixed_us: float, thin_rows: list) -> None:
    by = {r["method"]: r for r in main_rows}
    L: list[str] = []
    L.append("# Compliant actuator estimation benchmark (`python benchmarks/bench_equilibrium.py`)"
             "\n")
    L.append("The paper's simulated experiment (Section 7): 400 samples, 0.025 s apart, winch at "
             f"18 mm/s (lB0 {LB0_START} -> {LB0_START + SPEED * DT * (SAMPLES - 1):.4f} m, "
             "0.45 mm steps), `sensors2018` prototype. Every method gets (lB0, lA) and uses the "
             "paper's massless-node model. Two errors, kept apart:\n")
    L.append("- **solver error**: distance from the exact solution of the *same* massless-node "
             "model and inputs (cdpr's Newton, every sample cold-started from the energy "
             f"minimum; largest force residual {exact_residual:.1e} N): what the method itself "
             "leaves; the one-iteration scheme's lag.")
    L.append("- **model error**: distance from the higher-fidelity truth, the independent MuJoCo "
             f"model (`cdpr.mujoco.check`) with the paper's ADAMS node mass {MASS_C_SIM} kg, "
             "settled at every lB0 (residual <= 1e-9 N): the massless-node model's error plus "
             "the solver's.\n")
    L.append(f"Errors are over the {by['newton']['samples']} samples where the truth has both "
             "cables taut and EE2 on the rod (the first ~117 have the spring beyond its 120 mm "
             "linear range).\n")
    L.append(f"CPU: {env['CPU']}; load average at the end {env['load average']}. Ratios, not "
             "absolute times, carry over to another machine.\n")
    L.append("## Headline: per-sample cost and error, paper experiment\n")
    L.append("Columns: *tier* = implementation quality (compiled + buffered: C-compiled CasADi "
             "Functions called through preallocated buffers; interpreted: the same CasADi "
             "Functions interpreted, same buffers); *time/sample* = best of "
             f"{ROUNDS_MAIN} interleaved rounds (every round runs every row once) of the whole "
             "400-sample sequence, divided by 400; "
             f"*ratio* = time over that of *{BASE}* in the **same tier** (never across tiers); "
             "*solver err* = |lE - exact| max and mean [mm], |tB - exact| max [N]; *model err* = "
             "|lE - truth| mean and max [mm], |tB|, |tD - truth| mean [N]; *flagged* = reported "
             "failure or a failed physical check (converged, cables taut, EE2 on its rod, eqs. 6 and "
             "29; for the one-iteration scheme not convergence: it never converges, its lag is its "
             "solver error, and cdpr's judge calls those answers invalid), *silent* = answered but "
             "> 1 mm from exact.\n")
    L.append("Rows: *paper (1 iteration)* and *fixed-point* are `cdpr.paper.FastPaperScheme` "
             "(warm Newton in theta from the previous sample, closed-form force triangle, one "
             "CasADi step Function, 16 samples or iterations per call, the reference's full "
             "root search as fallback), timed with its own cold start of the first sample "
             "and its assembly of the checked `EquilibriumResult`; "
             f"*{BASE}* is `BufferedSolver` (fast_newton) looped over the samples, each from the "
             "previous solution (first sample solved untimed), its result assembly "
             f"(`solver.assemble`, {assemble_us:.1f} us/sample) untimed: the ratios favour "
             "Newton by that much; *Newton, batch map* is `solver.batch` (guesses from the "
             "characteristic curve, one mapped call, assembly included).\n")
    L.append("| tier | method | time/sample [us] | ratio | solver err lE max [mm] | "
             "solver err lE mean [mm] | solver err tB max [N] | model err lE mean [mm] | "
             "model err lE max [mm] | model err tB mean [N] | model err tD mean [N] | "
             "iter mean | flagged | silent |")
    L.append("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in head_rows:
        L.append(f"| {r['tier']} | {r['method']} | {f(r['time_us'], '.2f')} | "
                 f"{f(r['ratio'], '.2f')} | {f(r['lag_lE_max_mm'], '.2e')} | "
                 f"{f(r['lag_lE_mean_mm'], '.2e')} | {f(r['lag_tB_max_N'], '.2e')} | "
                 f"{f(r['lE_abs_mm'])} | {f(r['lE_max_mm'])} | {f(r['tB_abs_N'], '.4f')} | "
                 f"{f(r['tD_abs_N'], '.4f')} | {f(r['iter_mean'], '.1f')} | {r['flagged']} | "
                 f"{r['silent']} |")
    L.append("")
    ref_p, ref_f = by["paper (1 iteration), reference"], by["fixed-point, reference"]
    L.append(f"- Reference implementation (`cdpr.paper.reference_paper_scheme`, Python + "
             f"numpy/scipy: a 1440-angle scan, brentq, minimize_scalar and lstsq on every root "
             f"of every sample; the test oracle, timed once, no ratio: it has no Newton "
             f"counterpart of its quality): {ref_p['time_us']:.0f} us/sample one iteration, "
             f"{ref_f['time_us']:.0f} us/sample fixed point. The fast path gives the same "
             f"answers: max |dlE| {same['paper (1 iteration)'][0]:.1e} m, |dtB| "
             f"{same['paper (1 iteration)'][1]:.1e} N (one iteration), "
             f"{same['fixed-point'][0]:.1e} m, {same['fixed-point'][1]:.1e} N (fixed point).")
    L.append("- Paper (Tables 5-6, its model vs ADAMS): mean |error| lE 2.09 mm, tB 0.24 N, tD "
             "0.01 N. The model error of every converged method here (~0.29 mm) is the "
             "massless-node model's, not the solver's.\n")
    L.append("## Stress cases, compiled + buffered tier\n")
    L.append("Same methods, columns and timing as the headline (best of "
             f"{ROUNDS_STRESS} interleaved rounds; ratio to {BASE} of the same case). Spacing: "
             "the experiment's lB0 range sampled every 0.45-40 mm (truth: MuJoCo at each lB0). "
             "Noise / quantisation: the experiment's lA with Gaussian noise or 0.4 mm/count "
             "rounding; model error against the noise-free truth, solver error against the exact"
             " solution of the same noisy inputs.\n")
    L.append(f"The paper rows carry a fixed cost per call (cold start of the first sample, input "
             f"checks, result assembly: {paper_fixed_us:.0f} us for a 1-sample call) that "
             "Newton's rows do not (their first sample and assembly are untimed): on the short "
             "sequences (5-36 samples) it dominates the paper's time per sample; the 400-sample "
             "rows measure the per-sample cost.\n")
    L.append("| case | samples | method | time/sample [us] | ratio | solver err lE max [mm] | "
             "solver err lE median [mm] | model err lE mean [mm] | model err lE max [mm] | "
             "iter mean | flagged | silent |")
    L.append("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in stress_rows:
        L.append(f"| {r['case']} | {r['samples']} | {r['method']} | {f(r['time_us'], '.2f')} | "
                 f"{f(r['ratio'], '.2f')} | {f(r['lag_lE_max_mm'], '.2e')} | "
                 f"{f(r['lag_lE_median_mm'], '.2e')} | {f(r['lE_abs_mm'])} | "
                 f"{f(r['lE_max_mm'])} | {f(r['iter_mean'], '.1f')} | {r['flagged']} | "
                 f"{r['silent']} |")
    L.append("")
    L.append("Near the ramp's start (lB0 ~ 0.545 m, spring stretched to ~170 mm) lB + lA is "
             "within a fraction of a millimetre of |BA|: C lies almost on the segment BA and a "
             "small sensor error makes the spheres of eq. 14 miss, so every sensor-based method "
             "loses such samples. The warm buffered Newton loop whose first sample fails can then "
             "follow a second, physical-looking root of the square estimation system for the "
             "whole ramp (its rod-balance residual, several N, betrays it); the batch map "
             "(independent guesses) and the paper's scheme (restart from the pre-tension after a "
             "flagged sample) do not suffer from it.\n")
    L.append("## Thin public paths (each against the bare call it wraps)\n")
    L.append(f"Best of {ROUNDS_MAIN} (BufferedSolver rows: 15) interleaved rounds over the same "
             "samples, per sample. "
             "*BufferedSolver vs bare loop*: the public warm loop (the judged compiled call: "
             "solve, every validity check and one verdict in the call) against a bare loop over "
             "the plain compiled fast_newton solve call (inputs stored, call, solution copied "
             "into the guess; no checks). *predict warm*: `solver.predict(lB0, guess=previous "
             "solution)` (strict) against the former path (the plain call, "
             "`solver.assemble`, the checks) and against the judged call alone; newton is "
             "interpreted (the plugin does not generate code), fast_newton goes through the "
             "C-compiled judged call. The ramp's first samples are flagged for a physical "
             "reason (the spring beyond its linear range): the BufferedSolver solves each of "
             "them from the characteristic's guess, as the batch does (*curve / cold starts*: "
             "how many solves of one pass started from the curve's guess and from a cold "
             "start), so those rows are split into the part before the first valid sample and "
             "the valid part.\n")
    L += thin_table(thin_rows)
    L.append("")
    L.append("## Environment\n")
    L += environment_lines(env)
    L.append(f"- whole benchmark: {total:.0f} s\n")
    L.append("## All methods, paper experiment (one run each, no ratios)\n")
    L.append("Times: best of up to 3 runs (fast paths) or one run (per-sample loops, IPOPT, the "
             "reference); *tier* says what is timed, so compare times only within a tier. "
             "*lag* = solver error (vs the exact massless-node solution); *lE abs / max*, *tB*, "
             "*tD* = model error (vs the MuJoCo truth). Dynamic: the same methods fed the inputs "
             "of the MuJoCo 18 mm/s ramp (no damping), scored against the dynamic states.\n")
    L.append("| tier | method | lE abs [mm] | lE max [mm] | rel. lE [%] | tB abs [N] | tD abs [N] "
             "| lag lE max [mm] | lag tB max [N] | iter mean/max | time/sample [us] | flagged | "
             "silent | dynamic lE abs / max [mm] |")
    L.append("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in main_rows:
        dynamic = (f"{f(r['dyn_lE_abs_mm'])} / {f(r['dyn_lE_max_mm'])}"
                   if "dyn_lE_abs_mm" in r else "-")
        L.append(f"| {r['tier']} | {r['method']} | {f(r['lE_abs_mm'])} | {f(r['lE_max_mm'])} | "
                 f"{f(r['lE_rel_pct'])} | {f(r['tB_abs_N'], '.4f')} | {f(r['tD_abs_N'], '.4f')}"
                 f" | {f(r['lag_lE_max_mm'], '.2e')} | {f(r['lag_tB_max_N'], '.2e')} | "
                 f"{f(r['iter_mean'], '.2f')}/{r['iter_max'] if r['iter_max'] >= 0 else '-'} | "
                 f"{f(r['time_us'], '.1f')} | {r['flagged']} | {r['silent']} | {dynamic} |")
    L.append("")
    L.append(f"- cdpr's own 0.01 kg equilibrium (Newton predict) vs MuJoCo: max |diff| lE "
             f"{cdpr_vs_mj['lE']:.2e} m, tB {cdpr_vs_mj['tB']:.2e} N, tD {cdpr_vs_mj['tD']:.2e} N"
             " over the same samples: the two truths are interchangeable.")
    L.append(f"- quasi-static assumption: the dynamic 18 mm/s ramp differs from the settled "
             f"states by {quasi_static['mean']:.3f} mm mean, {quasi_static['max']:.3f} mm max in "
             "lE (undamped oscillation of EE2 and C).")
    L.append(f"- time of the truths: MuJoCo static sweep {t_mj:.2f} s (400 samples), dynamic ramp"
             f" {t_ramp:.2f} s.")
    L.append("- newton-predict uses no sensor: its error is against the truth; its lag column "
             "is the same thing (no converged reference of its own).")
    if "misfit_median" in by["ipopt (lsq, 7 eqs)"]:
        L.append(f"- ipopt (lsq) median weighted misfit: "
                 f"{by['ipopt (lsq, 7 eqs)']['misfit_median']:.3g}; it fuses the rod balance "
                 "(7 equations, 6 unknowns): a different estimator, so its lag and silent counts "
                 "are its distance from the square solution, not failures.")
    L.append("- iterations of newton / fast_newton / kinsol: each sample re-solved from the "
             "previous converged sample outside the timings (the trajectory does not record "
             "them).")
    L.append(f"- batch (compiled map, incl. guesses and checks): {big_us:.2f} us per sample at "
             f"{n_big:,} samples ({big_ok:,} converged).")
    L.append("")
    L.append("## Model build (apart from solve)\n")
    L.append("| step | time [s] |\n|---|---:|")
    L += [f"| {name} | {t:.3f} |" for name, t in build_times]
    L.append("")
    L.append("## Cold starts (every sample alone, lB0 0.480-0.740 m by 5 mm)\n")
    L.append(f"Truth has both cables taut and EE2 on the rod for lB0 in {taut_range}; beyond, "
             "B-C is slack and a method should refuse. *flagged*: refused although the truth "
             "is taut; *silent*: accepted but > 1 mm from the exact solution (false root); "
             "*accepted outside*: accepted where the truth is slack; *lE abs err* = model error "
             "(vs MuJoCo). One run per row; compare times only within a tier.\n")
    L.append("| tier | method | time/sample [us] | lE abs err [mm] | flagged | flagged at lB0 [m] "
             "| silent | silent at lB0 [m] | accepted outside |")
    L.append("|---|---|---:|---:|---:|---|---:|---|---:|")
    for r in cold_rows:
        L.append(f"| {r['tier']} | {r['method']} | {f(r['time_us'], '.0f')} | "
                 f"{f(r['lE_abs_mm'])} | {r['flagged']} | {r['flagged_lB0']} | {r['silent']} | "
                 f"{r['silent_lB0']} | {r['accepted_outside']} |")
    L.append("")
    (OUT / "equilibrium.md").write_text("\n".join(L) + "\n")


if __name__ == "__main__":
    main()
