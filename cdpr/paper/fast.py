"""The paper's scheme at the speed of its equations: warm Newton in theta, compiled, buffered.

Same equations, selection rules and flags as the reference implementation
(:mod:`cdpr.paper.reference`, which finds every root of eq. 28 on every sample), organised as
a competent implementation would be:

- each sample starts Newton on eq. 28 from the previous sample's theta (one CasADi Function per
  step, :mod:`cdpr.paper.step`, C-compiled where a compiler exists, called through buffers);
- the force triangle is solved in closed form (2 x 2 normal equations);
- the reference's full root search is the fallback: on the first sample, after a flagged sample,
  and whenever Newton does not converge or lands on a root that breaks a selection rule (C below
  C*, outer torus, eq. 6, eq. 29, taut cables); the step is then evaluated at the root the
  reference selects.
- ``method="paper"`` runs chunks of :data:`CHUNK` samples in one call (``Function.mapaccum``,
  the tensions and theta carried from sample to sample inside the compiled code); a sample that
  needs the fallback ends the chunk and the next chunk starts after it.
- ``method="fixed-point"`` iterates the buffered single step per sample.

:class:`FastPaperScheme` holds the buffers for one robot and pose (a trajectory or batch entry);
:func:`fast_paper_scheme` has the signature and result of :func:`cdpr.paper.scheme.paper_scheme`.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.results import EquilibriumResult
from cdpr.codegen import compile_function
from cdpr.errors import UnreachableError
from cdpr.paper.reference import (
    FORCE_TOL,
    Setup,
    check_inputs,
    iterate,
    judge_of,
    judged,
    make_setup,
    restart_tensions,
    squeeze_result,
)
from cdpr.paper.step import N_OUT, OUT, step_function, step_parameters
from cdpr.pose import Pose
from cdpr.robot import Robot

__all__ = ["FastPaperScheme", "fast_paper_scheme"]

logger = logging.getLogger(__name__)

#: Samples (one-iteration scheme) or iterations (fixed point) per compiled call.
CHUNK = 16
#: Angles of the coarse scan of eq. 28 that seeds Newton without a previous sample: the open
#: lower half of the circle (C below C*, the first selection rule), 0.7 deg apart.
_COLD_SCAN = np.linspace(np.pi, 2.0 * np.pi, 129)[1:-1]
_COS, _SIN = np.cos(_COLD_SCAN), np.sin(_COLD_SCAN)
_RETRIES = 3  # further Newton calls from the last iterate before the full root search
_I = {k: v for k, v in OUT.items() if isinstance(v, int)}
_ACC, _TB, _TD, _TH, _CH = (OUT[k] for k in ("accepted", "tB", "tD", "theta", "change"))
#: Where F_enc and kA sit in the step's parameter vector (:func:`step_parameters`).
_FENC, _KA = 21, 22


def _chunk_function(compiled: bool) -> tuple[ca.Function, bool]:
    """``(state0 [tB, tD, theta], U (2, CHUNK), P (27, CHUNK)) -> (states, outputs)``."""
    def build() -> ca.Function:
        f, _ = step_function(compiled=False)
        s = ca.MX.sym("s", 3)
        u = ca.MX.sym("u", 2)
        p = ca.MX.sym("p", f.size1_in(2))
        out = f(ca.vertcat(u, s), 1.0, p)
        nxt = ca.vertcat(out[_I["tB"]], out[_I["tD"]], out[_I["theta"]])
        acc = ca.Function("cdpr_paper_acc", [s, u, p], [nxt, out])
        return acc.mapaccum("cdpr_paper_chunk", CHUNK)

    fn = cache.cached(("paper.chunk", False), build)  # built once (cdpr.cache)
    ext = cache.cached(("paper.chunk", True), lambda: compile_function(fn)) if compiled else None
    return (ext, True) if ext is not None else (fn, False)


class FastPaperScheme:
    """The paper's scheme for one robot, actuator and pose, with its buffers built once.

    Parameters
    ----------
    robot
        The robot (EE1 held at ``pose``).
    pose
        EE1's pose; the robot's nominal pose when ``None``.
    actuator
        Compliant actuator name or index (the only one when ``None``).
    compiled
        Use the C-compiled step where a C compiler exists (else the interpreted Function).
    judge
        The :class:`~cdpr.actuator.core.ActuatorCore` whose judge checks the answers (its
        ``tol``, ``sensor_sigma``, ``n_sigma``); None: the default tolerances.
    """

    def __init__(self, robot: Robot, *, pose: Pose | None = None,
                 actuator: str | int | None = None, compiled: bool = True,
                 judge: ActuatorCore | None = None) -> None:
        check_inputs(robot, 1.0, 0.0, pose, "paper", None, 1.0, 1)
        self.robot = robot
        self.judge = judge_of(robot, actuator, judge)
        self.setup: Setup = make_setup(robot, pose, actuator)
        self.function, self.compiled = step_function(compiled)
        self.chunk, self.chunk_compiled = _chunk_function(compiled)
        self._x, self._w, self._p = np.zeros(5), np.ones(1), step_parameters(self.setup)
        # A spring curve (a nonlinear law, cdpr.spring) enters the step through its parameters:
        # per sample, F_enc := tA(lA) and kA := 0, so the step's eq. 4 returns the curve's tA.
        self._curve = self.setup.act.spring_curve is not None
        self._out = np.zeros(N_OUT)
        self._buf, self._eval = self.function.buffer()
        for i, a in enumerate((self._x, self._w, self._p)):
            self._buf.set_arg(i, memoryview(a))
        self._buf.set_res(0, memoryview(self._out))
        self._s0, self._U = np.zeros(3), np.zeros((CHUNK, 2))  # column-major (2, CHUNK)
        self._P = np.tile(self._p, (CHUNK, 1))
        self._S, self._O = np.zeros((CHUNK, 3)), np.zeros((CHUNK, N_OUT))
        self._cbuf, self._ceval = self.chunk.buffer()
        for i, a in enumerate((self._s0, self._U, self._P)):
            self._cbuf.set_arg(i, memoryview(a))
        for i, a in enumerate((self._S, self._O)):
            self._cbuf.set_res(i, memoryview(a))

    # ---------------------------------------------------------------------------- one step
    def step(self, lB0: float, lA: float, tB: float, tD: float, theta: float,
             newton: bool = True) -> np.ndarray:
        """One buffered call of the step Function; returns a view of its output buffer."""
        x = self._x
        x[0], x[1], x[2], x[3], x[4] = lB0, lA, tB, tD, theta
        if self._curve:
            self._p[_FENC], self._p[_KA] = float(self.setup.act.tension_A(lA)), 0.0
        self._w[0] = 1.0 if newton else 0.0
        self._eval()
        return self._out

    def _iteration(self, lB0: float, lA: float, tA: float, t: tuple[float, float],
                   theta: float | None) -> np.ndarray:
        """One geometric + wrench iteration: warm Newton, else the reference's root search."""
        if theta is not None:
            o = self._newton(lB0, lA, t, theta)
            if o is not None:
                return o
        else:
            found = [o for th in self._cold_starts(lB0, lA, t)
                     if (o := self._newton(lB0, lA, t, th)) is not None]
            if len(found) == 1:  # several roots pass the rules: the reference's tie-break
                return found[0]
        st = iterate(self.setup, lB0, lA, tA, t)  # may raise UnreachableError, as the reference
        return self.step(lB0, lA, t[0], t[1], st.theta, newton=False).copy()

    def _newton(self, lB0: float, lA: float, t: tuple[float, float], theta: float
                ) -> np.ndarray | None:
        """Newton on eq. 28 from theta (a few calls); the step's output if accepted."""
        for _ in range(1 + _RETRIES):
            o = self.step(lB0, lA, t[0], t[1], theta)
            if o[_ACC] == 1.0:
                return o.copy()
            theta = float(o[_TH])
            if not (o[_I["h2"]] > 0.0 and np.isfinite(theta)):
                return None
        return None

    def _fixed_point_chunks(self, lB0: float, lA: float, t: tuple[float, float], theta: float,
                            tol: float, max_iter: int) -> tuple[np.ndarray | None, int, tuple]:
        """Fixed-point iterations in compiled chunks while Newton is accepted.

        Returns the converged output (or None), the iterations done and the state
        ``(t, theta)`` reached, from which the per-iteration path continues.
        """
        it = 0
        self._U[:, 0], self._U[:, 1] = lB0, lA
        if self._curve:
            self._P[:, _FENC], self._P[:, _KA] = float(self.setup.act.tension_A(lA)), 0.0
        while it < max_iter:
            self._s0[:] = (t[0], t[1], theta)
            self._ceval()
            m = min(CHUNK, max_iter - it)
            O = self._O[:m]
            bad = O[:, _ACC] != 1.0  # this iteration needs the per-iteration path
            conv = ~bad & (O[:, _CH] < tol)
            j_bad = int(np.argmax(bad)) if bad.any() else m
            j_conv = int(np.argmax(conv)) if conv.any() else m
            j = min(j_bad, j_conv + 1)  # iterations of this chunk that count
            if j > 0:
                t, theta = (float(O[j - 1, _TB]), float(O[j - 1, _TD])), float(O[j - 1, _TH])
            it += j
            if j_conv < j_bad:
                return O[j_conv].copy(), it, (t, theta)
            if j_bad < m:
                return None, it, (t, theta)
        return None, it, (t, theta)

    def _cold_starts(self, lB0: float, lA: float, t: tuple[float, float]) -> np.ndarray:
        """Midpoints of the brackets of eq. 28's roots on a coarse scan of the lower half.

        The circle of C and eq. 28 as in :func:`cdpr.paper.geometry.circle_of_C` and the step;
        empty when the spheres do not meet or {C} is undefined (the fallback then says why).
        """
        s = self.setup
        l_B = lB0 * (1.0 + t[0] / s.act.EA_B)
        l_D = s.act.lD0 * (1.0 + t[1] / s.act.EA_D)
        d = s.A - s.B
        d_BA = float(np.sqrt(d @ d))
        x = d / d_BA
        d_BC = (d_BA**2 - lA**2 + l_B**2) / (2.0 * d_BA)  # eq. 10
        h2 = l_B**2 - d_BC**2  # eq. 14
        y = np.array([-x[1], x[0], 0.0])  # z_F x x_C
        y_n = float(np.sqrt(y @ y))
        if not (h2 > 0.0 and y_n >= 1e-12):
            return _COLD_SCAN[:0]
        y /= y_n
        z = np.array([x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2],
                      x[0] * y[1] - x[1] * y[0]])
        C_star = s.B + x * d_BC
        V = self._p[9:12]
        n = _SIN[:, None] * y - _COS[:, None] * z  # eq. 21
        C = C_star + np.sqrt(h2) * (_COS[:, None] * y + _SIN[:, None] * z)
        with np.errstate(divide="ignore", invalid="ignore"):
            lE = (n @ (C_star - s.E)) / (n @ V)  # eq. 26
            f = np.sqrt(np.sum((s.E + lE[:, None] * V - C) ** 2, axis=1)) - l_D  # eq. 28
            i = np.flatnonzero(np.isfinite(f[:-1] + f[1:]) & (f[:-1] * f[1:] <= 0.0))
        return 0.5 * (_COLD_SCAN[i] + _COLD_SCAN[i + 1])

    def _sample(self, lB0: float, lA: float, t: tuple[float, float], theta: float | None,
                method: str, tol: float, max_iter: int) -> tuple[np.ndarray | None, int]:
        tA = float(self.setup.act.tension_A(lA))
        if not tA > 0.0:
            return None, 0
        done = 0
        if method == "fixed-point" and theta is not None:
            o, done, (t, theta) = self._fixed_point_chunks(lB0, lA, t, theta, tol, max_iter)
            if o is not None or done == max_iter:
                return o, done
        it = done
        for it in range(done + 1, (1 if method == "paper" else max_iter) + 1):
            try:
                o = self._iteration(lB0, lA, tA, t, theta)
            except UnreachableError:
                return None, it
            change = float(o[_CH])  # max(|lB0 dtB / EA_B|, |lD0 dtD / EA_D|), the reference's
            t, theta = (float(o[_TB]), float(o[_TD])), float(o[_TH])
            if method == "paper" or change < tol:
                return o, it
            if not np.isfinite(change):
                break
        return None, it

    # ---------------------------------------------------------------------------- the run
    def run(self, lB0: Any, lA: Any, *, method: str = "paper",
            pretension: tuple[float, float] | None = None, tol: float = 1e-12,
            max_iter: int = 200) -> EquilibriumResult:
        """Run the scheme on arrays of (lB0, lA); parameters as :func:`fast_paper_scheme`.

        Returns
        -------
        EquilibriumResult
            Equal to the reference's (to rounding), flags and flagged samples included.
        """
        l_B0, l_A, scalar = check_inputs(self.robot, lB0, lA, None, method, pretension, tol,
                                         max_iter)
        start = time.perf_counter()
        n = len(l_B0)
        self._taut_A = np.asarray(self.setup.act.tension_A(l_A), dtype=float) > 0.0
        O = np.full((n, N_OUT), np.nan)
        iters = np.zeros(n, dtype=int)
        t: tuple[float, float] | None = None
        theta: float | None = None
        k = 0
        while k < n:
            if t is not None and method == "paper" and n - k > 1:
                m = self._run_chunk(l_B0, l_A, k, t, theta, O, iters)
                if m > 0:
                    k += m
                    last = O[k - 1]
                    t, theta = (float(last[_TB]), float(last[_TD])), float(last[_TH])
                    continue
            t0 = restart_tensions(self.setup, float(l_A[k]), pretension) if t is None else t
            o, iters[k] = self._sample(float(l_B0[k]), float(l_A[k]), t0, theta, method, tol,
                                       max_iter)
            if o is None:  # flagged: the next sample starts again from the pre-tension
                t, theta = None, None
            else:
                O[k] = o
                t, theta = (float(o[_TB]), float(o[_TD])), float(o[_TH])
            k += 1
        result = self._assemble(l_B0, l_A, O, iters, method, time.perf_counter() - start)
        bad = np.flatnonzero(np.isnan(result.lE))  # no answer (a lag is judged, not logged)
        if bad.size:
            logger.warning("paper scheme: %d of %d samples flagged, first %d", bad.size, n,
                           bad[0])
        return squeeze_result(result) if scalar else result

    def _run_chunk(self, l_B0: np.ndarray, l_A: np.ndarray, k: int, t: tuple[float, float],
                   theta: float | None, O: np.ndarray, iters: np.ndarray) -> int:
        """Samples k.. in compiled chunks while Newton is accepted; returns how many were."""
        if theta is None:
            return 0
        n, done = len(l_B0), 0
        self._s0[:] = (t[0], t[1], theta)
        while k + done < n:
            j = k + done
            m = min(CHUNK, n - j)
            self._U[:m, 0], self._U[:m, 1] = l_B0[j:j + m], l_A[j:j + m]
            self._U[m:] = self._U[m - 1]
            if self._curve:
                self._P[:, _FENC] = self.setup.act.tension_A(self._U[:, 1])
                self._P[:, _KA] = 0.0
            self._ceval()
            o = self._O[:m].T
            ok = (o[_ACC] == 1.0) & self._taut_A[j:j + m]
            good = m if ok.all() else int(np.argmin(ok))
            O[j:j + good] = self._O[:good]
            iters[j:j + good] = 1
            done += good
            if good < m:
                break
            self._s0[:] = self._S[m - 1]
        return done

    def _assemble(self, l_B0: np.ndarray, l_A: np.ndarray, O: np.ndarray, iters: np.ndarray,
                  method: str, elapsed: float) -> EquilibriumResult:
        with np.errstate(invalid="ignore"):
            conv = np.isfinite(O[:, _I["lE"]]) & (O[:, _I["force"]] <= FORCE_TOL)
        O = np.where(conv[:, None], O, np.nan)
        X = np.column_stack([O[:, OUT["C"]], *(O[:, _I[k]] for k in ("lE", "tB", "tD"))])
        return judged(self.judge, self.setup, l_B0, l_A, X, conv, iters, method, elapsed)


def fast_paper_scheme(
    robot: Robot, lB0: Any, lA: Any, *, pose: Pose | None = None,
    actuator: str | int | None = None, method: str = "paper",
    pretension: tuple[float, float] | None = None, tol: float = 1e-12, max_iter: int = 200,
    compiled: bool = True, judge: ActuatorCore | None = None,
) -> EquilibriumResult:
    """The paper's scheme, fast path; same parameters and result as ``paper_scheme``.

    See :func:`cdpr.paper.scheme.paper_scheme` for the parameters; ``compiled=False`` uses the
    interpreted CasADi Functions even where a C compiler exists.

    Returns
    -------
    EquilibriumResult
    """
    check_inputs(robot, lB0, lA, pose, method, pretension, tol, max_iter)
    return FastPaperScheme(robot, pose=pose, actuator=actuator, compiled=compiled,
                           judge=judge).run(
        lB0, lA, method=method, pretension=pretension, tol=tol, max_iter=max_iter)
