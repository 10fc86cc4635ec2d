r"""`Trajectory`: EE1's pose over time, its rates and accelerations, as Hermite pieces.

EE1's coordinates are CASPR's joint space of a ``SPATIAL_EULER_XYZ`` joint and cdpr's
:meth:`cdpr.pose.Pose.from_euler`: :math:`q = [x, y, z, r_x, r_y, r_z]` [m, rad] with
:math:`R = R_x(r_x) R_y(r_y) R_z(r_z)`; their time derivatives are the Euler rates, with the
angular velocity in {F} :math:`\omega = T(q)\,\dot r` with
:math:`T = [e_x,\ R_x e_y,\ R_x R_y e_z]` (:func:`cdpr.dynamics.platform.euler_rate_matrix`).

Each piece (:mod:`cdpr.trajectory.hermite`) interpolates the position in each coordinate. Its
orientation is either

- ``"euler"``: each Euler angle a polynomial like the position (cdpr's own splines), or
- ``"geodesic"``: CASPR's interpolation of a spherical joint (``SphericalEulerXYZ``): from the
  piece's start rotation :math:`R_0` about the fixed axis :math:`k` of :math:`R_0^T R_1`,
  :math:`R(t) = R_0\, \mathrm{Rot}(k,\ \theta\, s(t))` with a scalar profile ``s`` of the
  piece's degree (0 to 1 at rest on a CASPR segment), so :math:`\omega = R_0 k\, \theta \dot s`;
  the Euler angles are read back from ``R`` (:func:`cdpr.rotations.matrix_to_euler`) and their
  rates from :math:`\dot r = T^{-1}\omega`, :math:`\ddot r = T^{-1}(\dot\omega - \dot T \dot r)`.

Outside ``[start, end]`` the trajectory holds its end pose at rest.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from cdpr import cache
from cdpr.checks import scalar
from cdpr.dynamics.platform import euler_rate_matrix
from cdpr.errors import InvalidInputError
from cdpr.pose import Pose
from cdpr.rotations import euler_to_matrices, matrix_to_euler
from cdpr.trajectory.hermite import DEGREES, coefficients, derivatives, evaluate, extremes

__all__ = ["COORDINATES", "Geodesic", "Trajectory", "TrajectorySample"]

#: The six coordinates of EE1 and their units (CASPR's SPATIAL_EULER_XYZ joint space).
COORDINATES = (("x", "m"), ("y", "m"), ("z", "m"), ("rx", "rad"), ("ry", "rad"), ("rz", "rad"))


def _euler_function() -> ca.Function:
    """``euler_rates(phi, omega, alpha) -> (phi_dot, phi_ddot)``: the inverse of dynamics' map.

    From :func:`cdpr.dynamics.platform.euler_rate_matrix` ``T``: ``phi_dot = T^-1 omega``,
    ``phi_ddot = T^-1 (alpha - T_dot phi_dot)`` (``T_dot phi_dot`` by AD), kept in
    :mod:`cdpr.cache`.
    """
    def build() -> ca.Function:
        phi, w, al, v = (ca.SX.sym(n, 3) for n in ("phi", "omega", "alpha", "v"))
        T = euler_rate_matrix(phi)
        rd = ca.solve(T, w)
        Td_rd = ca.substitute(ca.jtimes(ca.mtimes(T, v), phi, v), v, rd)
        return ca.Function("euler_rates", [phi, w, al], [rd, ca.solve(T, al - Td_rd)],
                           ["phi", "omega", "alpha"], ["phi_dot", "phi_ddot"])

    return cache.cached(("trajectory.euler_rates",), build)


def _omega_function() -> ca.Function:
    """``omega(phi, phi_dot) = T(phi) phi_dot`` (:func:`cdpr.dynamics.platform.euler_rate_matrix`)."""
    def build() -> ca.Function:
        phi, rd = ca.SX.sym("phi", 3), ca.SX.sym("phi_dot", 3)
        return ca.Function("omega", [phi, rd], [ca.mtimes(euler_rate_matrix(phi), rd)])

    return cache.cached(("trajectory.omega",), build)


def _rotations(angles: np.ndarray) -> np.ndarray:
    """(n, 3, 3) ``R = Rx Ry Rz`` of Euler angles (n, 3) [rad] (:func:`~cdpr.rotations.euler_to_matrices`)."""
    return euler_to_matrices(angles)


def _euler_from_omega(angles: np.ndarray, omega: np.ndarray, alpha: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Euler rates and accelerations (n, 3) from the angular velocity and acceleration in {F}."""
    if len(angles) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    rd, rdd = _euler_function()(angles.T, omega.T, alpha.T)
    return np.asarray(rd, dtype=float).T, np.asarray(rdd, dtype=float).T


def _axis_rotation(k: np.ndarray, th: np.ndarray) -> np.ndarray:
    """Rodrigues' rotations (n, 3, 3) about unit axes k (n, 3) by angles th (n,) [rad]."""
    K = np.zeros((len(k), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    K = K - K.transpose(0, 2, 1)
    s, c = np.sin(th)[:, None, None], np.cos(th)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


@dataclass(frozen=True, eq=False)
class Geodesic:
    """CASPR's orientation of each piece: ``R = R0 Rot(axis, angle * s(tau))``.

    Attributes
    ----------
    R0
        (k, 3, 3) start rotation of each piece's CASPR segment.
    axis
        (k, 3) unit axis of ``R0^T R1`` (any unit vector where the angle is 0).
    angle
        (k,) its angle [rad], in [0, pi].
    start, end
        (k, 3) the scalar profile's states ``(s, s_dot, s_ddot)`` [-, 1/s, 1/s^2] at the piece's
        ends (``(0, 0, 0)`` to ``(1, 0, 0)`` on a whole CASPR spline segment).
    """

    R0: np.ndarray
    axis: np.ndarray
    angle: np.ndarray
    start: np.ndarray
    end: np.ndarray


@dataclass(frozen=True, eq=False)
class TrajectorySample:
    """EE1's trajectory at n times.

    Attributes
    ----------
    t
        (n,) times [s].
    q, q_dot, q_ddot
        (n, 6) coordinates ``[x, y, z, rx, ry, rz]`` [m, rad], their rates [m/s, rad/s] and
        accelerations [m/s^2, rad/s^2] (Euler rates, not the angular velocity).
    rotation
        (n, 3, 3) R of {M} in {F}.
    """

    t: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    rotation: np.ndarray

    @property
    def poses(self) -> np.ndarray:
        """(n, 12) poses ``[O'(3) m, R(9, column-major)]`` (:meth:`cdpr.pose.Pose.as_vector`)."""
        return np.concatenate([self.q[:, :3], self.rotation.transpose(0, 2, 1).reshape(-1, 9)],
                              axis=1)

    @property
    def angular_velocity(self) -> np.ndarray:
        """(n, 3) EE1's angular velocity in {F} [rad/s] (``T(q) r_dot``)."""
        if len(self.t) == 0:
            return np.zeros((0, 3))
        return np.asarray(_omega_function()(self.q[:, 3:].T, self.q_dot[:, 3:].T), dtype=float).T

    def pose(self, i: int) -> Pose:
        """Sample ``i`` as a :class:`~cdpr.pose.Pose`."""
        return Pose(self.q[i, :3], self.rotation[i])


@dataclass(frozen=True, eq=False)
class Trajectory:
    """EE1's trajectory: Hermite pieces between knot times (see the module's docstring).

    Build one with :func:`cdpr.trajectory.rest_to_rest`, :func:`cdpr.trajectory.via_points`
    or :func:`cdpr.trajectory.read_caspr_trajectories`; evaluate with :meth:`sample` (any
    times) or :meth:`arrays` (a uniform grid).

    Attributes
    ----------
    times
        (k + 1,) knot times [s], increasing.
    degree
        Polynomial degree of every piece: 2, 3 or 5.
    start, end
        (k, 3, 6) each piece's start and end state ``(q, q_dot, q_ddot)``.
    kind
        What built it (``"cubic"``, ``"quintic"``, ``"trapezoidal"``, ``"caspr:<element>"``).
    orientation
        ``"euler"`` or ``"geodesic"`` (CASPR's; then ``geodesic`` is set).
    geodesic
        The pieces' :class:`Geodesic` orientation, or None.
    time_step
        Default sample period of :meth:`arrays` [s] (CASPR's ``time_step``).
    name
        An id (CASPR's trajectory ``id``), or "".
    """

    times: np.ndarray
    degree: int
    start: np.ndarray
    end: np.ndarray
    kind: str = "quintic"
    orientation: str = "euler"
    geodesic: Geodesic | None = None
    time_step: float = 0.01
    name: str = ""
    _coef: tuple[np.ndarray, ...] = field(init=False, repr=False)
    _rot_coef: tuple[np.ndarray, ...] | None = field(init=False, repr=False)
    _R0_angles: np.ndarray | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise InvalidInputError("times", self.times, "at least 2 finite increasing knot"
                                    " times [s]")
        k = t.size - 1
        if self.degree not in DEGREES:
            raise InvalidInputError("degree", self.degree, f"one of {DEGREES}")
        for key in ("start", "end"):
            v = np.asarray(getattr(self, key), dtype=float)
            if v.shape != (k, 3, 6) or not np.all(np.isfinite(v)):
                raise InvalidInputError(key, getattr(self, key), f"finite states ({k}, 3, 6):"
                                        " (q, q_dot, q_ddot) of each piece")
            v.setflags(write=False)
            object.__setattr__(self, key, v)
        if self.orientation not in ("euler", "geodesic") or (
                (self.orientation == "geodesic") != (self.geodesic is not None)):
            raise InvalidInputError("orientation", self.orientation, "'euler', or 'geodesic'"
                                    " with its Geodesic")
        g = self.geodesic
        if g is not None:
            shapes = {"R0": (k, 3, 3), "axis": (k, 3), "angle": (k,), "start": (k, 3),
                      "end": (k, 3)}
            for key, shape in shapes.items():
                v = np.asarray(getattr(g, key), dtype=float)
                if v.shape != shape or not np.all(np.isfinite(v)):
                    raise InvalidInputError(f"geodesic.{key}", getattr(g, key),
                                            f"finite values of shape {shape}")
        object.__setattr__(self, "time_step", scalar("time_step", self.time_step, "s", low=0.0,
                                                     strict=True))
        t.setflags(write=False)
        object.__setattr__(self, "times", t)
        h = np.diff(t)
        object.__setattr__(self, "_coef", derivatives(coefficients(self.degree, h, self.start,
                                                                    self.end)))
        g = self.geodesic
        object.__setattr__(self, "_rot_coef", None if g is None else derivatives(coefficients(
            self.degree, h, g.start[:, :, None], g.end[:, :, None])))
        object.__setattr__(self, "_R0_angles", None if g is None else np.stack(
            [matrix_to_euler(r) for r in g.R0]))

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return float(self.times[-1] - self.times[0])

    @property
    def points(self) -> np.ndarray:
        """(k + 1, 6) the coordinates at the knots [m, rad]."""
        return np.concatenate([self.start[:, 0], self.end[-1:, 0]])

    def sample(self, t: Any) -> TrajectorySample:
        """The trajectory at times ``t`` [s] (a number or a 1-D array).

        Raises
        ------
        InvalidInputError
            Non-finite times.
        """
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        if tt.ndim != 1 or not np.all(np.isfinite(tt)):
            raise InvalidInputError("t", t, "finite times [s] (a number or a 1-D array)")
        T = self.times
        tc = np.clip(tt, T[0], T[-1])
        piece = np.clip(np.searchsorted(T, tc, side="right") - 1, 0, len(T) - 2)
        tau = tc - T[piece]
        q, qd, qdd = evaluate(self._coef, piece, tau)
        last = tc == T[-1]  # the end state exactly (rest is 0, not a rounded 1e-17)
        q[last], qd[last], qdd[last] = self.end[-1]
        if self.geodesic is not None:
            R, q[:, 3:], qd[:, 3:], qdd[:, 3:] = self._geodesic(piece, tau)
        else:
            R = _rotations(q[:, 3:])
        outside = (tt < T[0]) | (tt > T[-1])
        qd[outside] = 0.0
        qdd[outside] = 0.0
        return TrajectorySample(tt, q, qd, qdd, R)

    def _geodesic(self, piece: np.ndarray, tau: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        g = self.geodesic
        assert g is not None and self._rot_coef is not None
        s, sd, sdd = (v[:, 0] for v in evaluate(self._rot_coef, piece, tau))
        k, th = g.axis[piece], g.angle[piece]
        R = g.R0[piece] @ _axis_rotation(k, th * s)
        w_dir = np.einsum("nij,nj->ni", g.R0[piece], k) * th[:, None]
        assert self._R0_angles is not None
        angles = self._R0_angles[piece].copy()  # a piece that does not turn stays at R0
        turning = np.flatnonzero(th)
        if turning.size == 0:  # the rates are 0 (no map to evaluate)
            return R, angles, np.zeros_like(angles), np.zeros_like(angles)
        angles[turning] = np.stack([matrix_to_euler(r) for r in R[turning]])
        rd, rdd = _euler_from_omega(angles, w_dir * sd[:, None], w_dir * sdd[:, None])
        return R, angles, rd, rdd

    def arrays(self, time_step: float | None = None) -> TrajectorySample:
        """The trajectory on the grid ``start, start + dt, ...`` up to and including the end.

        ``time_step`` [s] defaults to :attr:`time_step`; the last sample is the end time.
        """
        dt = self.time_step if time_step is None else scalar("time_step", time_step, "s",
                                                             low=0.0, strict=True)
        n = int(np.floor(self.duration / dt + 1e-9))
        t = self.times[0] + dt * np.arange(n + 1)
        if self.times[-1] - t[-1] > 1e-9 * max(1.0, self.duration):
            t = np.append(t, self.times[-1])
        else:  # the grid's last sample is the end itself, not its rounded neighbour
            t[-1] = self.times[-1]
        return self.sample(t)

    def pose(self, t: float) -> Pose:
        """EE1's :class:`~cdpr.pose.Pose` at time ``t`` [s]."""
        return self.sample(t).pose(0)

    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact largest ``|q_dot|`` and ``|q_ddot|`` (6,) over the trajectory ("euler" orientation).

        With a geodesic orientation the rotational entries are the sampled maxima on the
        :attr:`time_step` grid.
        """
        v, a = extremes(self._coef[0], np.diff(self.times))
        if self.geodesic is not None:
            s = self.arrays()
            v[3:] = np.abs(s.q_dot[:, 3:]).max(axis=0)
            a[3:] = np.abs(s.q_ddot[:, 3:]).max(axis=0)
        return v, a

    def plot(self, path: Any = None) -> Any:
        """Position, velocity and acceleration vs time (:func:`cdpr.trajectory.plots.plot_trajectory`)."""
        from cdpr.trajectory.plots import plot_trajectory

        return plot_trajectory(self, path)
