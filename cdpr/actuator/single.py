"""The core's methods for one sample, registered by name: rootfinders and IPOPT.

- ``newton``, ``fast_newton``, ``kinsol``: the mode's square system through the one
  solve-and-check call (:class:`~cdpr.actuator.call.SolveCall`), from a guess or a cold start;
- ``ipopt``: the square system as IPOPT constraints with the cables one-sided by bounds
  (prediction, inverse), or, for estimation, weighted least squares over all seven equations
  (the misfit is reported and judged, see :data:`~cdpr.actuator.results.VALIDITY_FLAGS`).

Each is a ``solve(core, mode, given, pose, guess, **options)`` registered in
:mod:`cdpr.actuator.registry`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from cdpr.actuator.call import VALID
from cdpr.actuator.core import ActuatorCore
from cdpr.actuator.model import MODES, ROOTFINDERS
from cdpr.actuator.registry import Method, register
from cdpr.actuator.results import NOT_REPORTED, ONE_FALSE, ONE_TRUE, ROW_SIZE, EquilibriumResult
from cdpr.actuator.start import cold_start
from cdpr.errors import InvalidInputError
from cdpr.pose import Pose

_F64 = np.dtype(np.float64)

__all__ = ["DEFAULT_SIGMA", "IPOPT_LSQ_OK", "solve_ipopt", "solve_rootfinder", "start",
           "warm_solve"]

#: Default standard deviations of the equations in the IPOPT least-squares estimation: forces
#: 1e-3 N, elastic lengths 1e-5 m (the winch encoder's 9.7 um count), the sensor's lA 0.4 mm
#: (one count), the rod balance 1e-3 N.
DEFAULT_SIGMA = (1e-3, 1e-3, 1e-3, 1e-5, 1e-5, 4e-4, 1e-3)

#: IPOPT statuses accepted for the least-squares estimation: at a nonzero misfit the objective's
#: gradient, not the equations, vanishes, and IPOPT may stop on a tiny step.
IPOPT_LSQ_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level",
                "Search_Direction_Becomes_Too_Small")


def start(core: ActuatorCore, mode: str, given: np.ndarray, pose: Pose, method: str
          ) -> tuple[np.ndarray, EquilibriumResult | None]:
    """A cold start, and the flagged slack state when it shows B-C slack (else None).

    At the minimum of the potential energy with one-sided cables, ``|BC| <= lB0`` means the winch
    cable carries nothing: there is no equilibrium with the winch pulling, and the state is
    reported flagged (``taut_B`` and ``converged`` False) instead of solved. A sagging B-C
    (``cable_model = "catenary"``) is not judged so: a heavy cable longer than its chord still
    carries its weight, and the straight start's chord says nothing about it (it is solved).
    """
    x0 = cold_start(core, mode, given, pose)
    if (mode == "inverse" or core.actuator.cable_model != "straight"
            or float(np.linalg.norm(x0[:3] - core.actuator.B)) > given[-1]):
        return x0, None
    x0[MODES[mode].x("tB")] = 0.0
    p = np.r_[pose.as_vector(), given]
    return x0, core.assemble(mode, x0[None, :], p[None, :], np.array([False]), np.array([0]),
                             method=method, time_s=0.0, single=True)


def solve_rootfinder(core: ActuatorCore, mode: str, given: np.ndarray, pose: Pose, guess: Any,
                     *, method: str = "newton") -> EquilibriumResult:
    """One sample of a mode's square system by a rootfinder plugin, through the judged call.

    The solve, every residual, the result's fields and its validity flags come from one call
    (:meth:`~cdpr.actuator.core.ActuatorCore.judged_call`, through :func:`warm_solve`); the
    rootfinder is the method's own. ``fast_newton`` goes through the C-compiled call when a
    compiler is present (the call a :class:`~cdpr.actuator.buffered.BufferedSolver` uses); the
    other plugins do not generate code and are interpreted.
    """
    t0 = time.perf_counter()
    if guess is None:
        guess, slack = start(core, mode, given, pose, method)
        if slack is not None:
            return slack
    return warm_solve(core, mode, method)(given, pose, guess, t0=t0)


def _state_runs(mode: str) -> list[tuple[slice, slice]]:
    """Byte slices ``(to, from)`` that copy a mode's unknowns out of a result row's bytes.

    A row starts with the full state ``w`` (:data:`~cdpr.actuator.results.ROW_STATE`), so
    unknown ``k`` is row entry ``MODES[mode].unknowns[k]``; consecutive entries make one run.
    """
    runs: list[list[int]] = []
    for k, i in enumerate(MODES[mode].unknowns):
        if runs and runs[-1][2] == 8 * i:
            runs[-1][2] += 8
        else:
            runs.append([8 * k, 8 * i, 8 * i + 8])
    return [(slice(a, a + c - b), slice(b, c)) for a, b, c in runs]


def warm_solve(core: ActuatorCore, mode: str, method: str
               ) -> Callable[..., EquilibriumResult]:
    """``solve(given, pose, guess, strict=False, t0=None) -> EquilibriumResult``: one judged call.

    The path of a single sample with a guess: ``given`` the mode's checked inputs (floats),
    ``pose`` a Pose or None (checked as :meth:`ActuatorCore.check_pose
    <cdpr.actuator.core.ActuatorCore.check_pose>`, once per pose object), ``guess`` the mode's
    unknowns or a previous one-sample result (checked as :meth:`ActuatorCore.check_guess
    <cdpr.actuator.core.ActuatorCore.check_guess>`, with quick paths for a float64 array, a list
    of numbers and a result of a single solve, whose row's state is copied as bytes; a NaN or inf
    in a guess, which gives no valid root, is looked for when the verdict is not valid and then
    raises the check's error). The inputs are stored into the calling thread's judged call (the
    pose only when it is another array than the last call's), the call solves and judges, and
    the result keeps a copy of the row's bytes, its verdict taken from the call's (the
    construction of :meth:`EquilibriumResult.from_row
    <cdpr.actuator.results.EquilibriumResult.from_row>`, inlined); ``time_s`` counts from
    ``t0`` (``time.perf_counter()``, default: the call's start); ``strict`` raises the typed
    error of a failed check (:meth:`~cdpr.actuator.core.ActuatorCore.raise_if_invalid`). Bound
    to the calling thread's call: keep it in that thread.
    """
    call = core.judged_call(mode, method, method == "fast_newton")  # the calling thread's
    clock, check_pose, check_guess, raise_if_invalid = (
        time.perf_counter, core.check_pose, core.check_guess, core.raise_if_invalid)
    new, result, not_reported, true, false = (object.__new__, EquilibriumResult, NOT_REPORTED,
                                              ONE_TRUE, ONE_FALSE)
    x0, p, ev = call.x0[0], call.p[0], call.trigger
    x0_, given_, pose_, flag_, row_ = (memoryview(x0), memoryview(p[12:]), memoryview(p[:12]),
                                       memoryview(call.flag[0]), memoryview(call.row[0]))
    x0b, runs, row_bytes = x0_.cast("B"), _state_runs(mode), 8 * ROW_SIZE
    one = runs[0][1] if len(runs) == 1 else None  # (predict, estimate: one slice)
    nx, two, nominal, isfinite, ndarray = x0.size, p.size == 14, core.robot.pose, \
        math.isfinite, np.ndarray  # (a robot is frozen: its pose is this one)
    always = mode == "inverse"  # its closed forms ignore some guesses: check them first

    def store_guess(guess: Any) -> None:
        """x0 = guess, not a float64 vector: a list of numbers by numpy, else checked."""
        if (type(guess) is list or type(guess) is tuple) and len(guess) == nx:
            try:
                x0[:] = guess
                return
            except (TypeError, ValueError):
                pass
        x0[:] = check_guess(mode, guess)  # the exact check, or its typed error

    def solve(given: Any, pose: Pose | None, guess: Any, strict: bool = False,
              t0: float | None = None) -> EquilibriumResult:
        if t0 is None:
            t0 = clock()
        memo = core.pose_memo
        if memo is None or (pose is not memo[0] and (pose is not None or nominal
                                                     is not memo[0])):
            check_pose(pose)
            memo = core.pose_memo
        tg = type(guess)
        if tg is ndarray:
            try:
                x0_[:] = memoryview(guess)  # float64 (nx,): the memoryview checks, or raises
            except (TypeError, ValueError):
                store_guess(guess)
        elif tg is result:  # a previous result: its state's bytes, when it has a row
            raw = guess.__dict__.get("_raw")
            if type(raw) is bytes and len(raw) == row_bytes:
                if one is not None:
                    x0b[:] = raw[one]
                else:
                    for to, src in runs:
                        x0b[to] = raw[src]
            else:
                x0[:] = check_guess(mode, guess)  # a batch's (typed error) or built result
        else:
            store_guess(guess)
        if always and not isfinite(sum(x0_.tolist())):
            check_guess(mode, guess)  # its typed error
        if memo[1] is not call.pose:
            pose_[:] = memoryview(memo[1])
            call.pose = memo[1]
        given_[0] = given[0]
        if two:
            given_[1] = given[1]
        ev()
        valid = flag_[0] == VALID
        if not valid and not isfinite(sum(x0_.tolist())):
            check_guess(mode, guess)  # a non-finite guess is the caller's: its typed error
        res = new(result)
        d = res.__dict__
        d["_raw"], d["iterations"], d["method"], d["mode"], d["time_s"], d["_valid"] = (
            bytes(row_), not_reported, method, mode, clock() - t0, true if valid else false)
        if strict and not valid:
            raise_if_invalid(res)
        return res

    return solve


def solve_ipopt(core: ActuatorCore, mode: str, given: np.ndarray, pose: Pose, guess: Any, *,
                sigma: Sequence[float] = DEFAULT_SIGMA) -> EquilibriumResult:
    """One sample by IPOPT: the square system as constraints, or least squares for estimation.

    Parameters
    ----------
    sigma
        Estimation only: standard deviations of the 7 equations [N, N, N, m, m, m, N].
    """
    p = np.r_[pose.as_vector(), given]
    t0 = time.perf_counter()
    x0 = guess
    if x0 is None:
        x0, slack = start(core, mode, given, pose, "ipopt")
        if slack is not None and mode != "estimate":
            return slack
    lo, hi = core.model.tension_bounds(mode)
    if mode != "estimate":
        with core.lock, core.model.lock:  # (the model, and so its solvers, may be shared)
            solver = core.model.square_ipopt[mode]
            sol = solver(x0=x0, p=p, lbx=lo, ubx=hi, lbg=0.0, ubg=0.0)
            st = solver.stats()
        return core.assemble(mode, np.asarray(sol["x"]).T, p[None, :],
                             np.array([bool(st["success"])]), np.array([st.get("iter_count", -1)]),
                             method="ipopt", time_s=time.perf_counter() - t0, single=True)
    sig = np.asarray(sigma, dtype=float)
    if sig.shape != (7,) or not np.all(np.isfinite(sig)) or np.any(sig <= 0):
        raise InvalidInputError("sigma", sigma, "7 finite standard deviations > 0")
    with core.lock, core.model.lock:
        solver = core.model.lsq_solver
        sol = solver(x0=x0, p=np.r_[p, sig], lbx=lo, ubx=hi)
        st = solver.stats()
    misfit = float(np.sqrt(float(sol["f"])))
    ok = st["return_status"] in IPOPT_LSQ_OK
    return core.assemble("estimate", np.asarray(sol["x"]).T, p[None, :], np.array([ok]),
                         np.array([st.get("iter_count", -1)]), method="ipopt",
                         time_s=time.perf_counter() - t0, single=True, lsq=True, misfit=misfit)


for _name in ROOTFINDERS:
    register(Method(
        _name, ("predict", "estimate", "inverse"),
        lambda core, mode, given, pose, guess, _m=_name: solve_rootfinder(
            core, mode, given, pose, guess, method=_m),
        rootfinder=True, description=f"CasADi rootfinder {_name!r} on the mode's square system",
        warm=lambda core, mode, _m=_name: warm_solve(core, mode, _m)))
register(Method("ipopt", ("predict", "estimate", "inverse"), solve_ipopt,
                description="IPOPT: square system with one-sided cables; estimation: least squares"))
