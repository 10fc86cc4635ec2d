"""The encoders read the plant, one actuator's EKF is updated: the loop every closed loop runs.

:func:`cdpr.control.simulate.simulate_control` (EE2's cascade) and
:func:`cdpr.tracking.loop.track` (EE1's tracking, one filter per actuator) both step
:class:`FilterLoop`: per sample, the winch encoder reads the true lB0 and the LX-EP-40 the true
lA (counts, then the length; seeded noise, winch first), the filter's compiled update
(:class:`cdpr.estimation.ekf.FilterStepper`) runs at EE1's pose, and a failed update is raised
naming the actuator, the sample and its time.
"""

from __future__ import annotations

import numpy as np

from cdpr.control.options import ControlOptions
from cdpr.errors import ConvergenceError, InvalidInputError
from cdpr.estimation.ekf import QuasiStaticEKF
from cdpr.estimation.stepper import FilterStepper
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.sensors.encoder import Encoder, Sensors, lx_ep_40, winch_encoder

__all__ = ["FilterLoop", "loop_sensors", "read"]


def loop_sensors(sensors: Sensors | None) -> Sensors:
    """The closed loops' encoders: ``sensors``, or the prototype's winch encoder and LX-EP-40.

    The default LX-EP-40 has 0.4 mm of white noise on lA.

    Raises
    ------
    InvalidInputError
        If ``sensors`` is neither a :class:`cdpr.sensors.Sensors` nor None.
    """
    if sensors is None:
        return Sensors(winch_encoder(), lx_ep_40("lA", noise_sd=4e-4))
    if not isinstance(sensors, Sensors):
        raise InvalidInputError("sensors", sensors, "a cdpr.sensors.Sensors or None")
    return sensors


def read(enc: Encoder, truth: float, rng: np.random.Generator | None) -> float:
    """The length [m] an encoder reports for a true length ``truth`` [m] (counts, then length)."""
    return float(enc.length(enc.counts(truth, rng)))


class FilterLoop:
    """One actuator's EKF stepped on encoder readings of the plant, sample by sample.

    Parameters
    ----------
    robot
        The controller's model (the filter's).
    name
        The actuator's name.
    options
        EE2's cascade options: the filter's ``q_e``, gate and outlier handling; the random walk
        of lB0 per sample is ``max(1 mm, v_max dt)`` (the winch moves by up to ``v_max dt``
        between samples; the filter has no input).
    pose
        EE1's pose at the first sample.
    lB0_sensor, lA_sensor
        The encoders the filter's noise model is built from.
    readers
        The encoders that read the plant (default the same two; a noise-free run passes them
        without noise).
    """

    def __init__(self, robot: Robot, name: str, options: ControlOptions, pose: Pose,
                 lB0_sensor: Encoder, lA_sensor: Encoder,
                 readers: tuple[Encoder, Encoder] | None = None) -> None:
        self.name = name
        self.ekf = QuasiStaticEKF(robot, name, lB0_sensor=lB0_sensor, lA_sensor=lA_sensor,
                                  q_e=options.q_e, q_lB0=max(1e-3, options.v_max * options.dt),
                                  pose=pose, gate=options.gate, outliers=options.outliers)
        self.enc_B, self.enc_A = readers if readers is not None else (lB0_sensor, lA_sensor)
        self.stepper: FilterStepper | None = None

    def update(self, lB0: float, lA: float, rng: np.random.Generator | None,
               pose: np.ndarray | None, k: int, t: float) -> tuple[float, FilterStepper]:
        """Read the true ``lB0`` and ``lA`` [m], update the filter at ``pose`` (12,).

        ``pose`` None keeps the filter's pose. The first update starts the filter at the first
        winch reading (:meth:`QuasiStaticEKF.stepper`). ``k`` and ``t`` [s] name the sample in
        an error.

        Returns
        -------
        zB, stepper
            The winch reading [m] and the stepper holding the estimate (``y``, ``sigma``,
            ``gated``).

        Raises
        ------
        ConvergenceError
            If the update fails.
        """
        zB = read(self.enc_B, lB0, rng)
        zA = read(self.enc_A, lA, rng)
        if self.stepper is None:
            self.stepper = self.ekf.stepper(zB)
        st = self.stepper
        if pose is not None:
            st.pose[:] = pose
        st.z[0], st.z[1] = zB, zA
        try:
            st.update()
        except ConvergenceError as exc:
            raise ConvergenceError(f"the EKF of actuator {self.name!r} failed at sample {k} "
                                   f"(t = {t:.4g} s): {exc}") from exc
        return zB, st
