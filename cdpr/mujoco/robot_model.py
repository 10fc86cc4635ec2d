"""MuJoCo model of the whole robot in motion, built from a :class:`~cdpr.robot.Robot` (MJCF).

The independent multibody check of :class:`cdpr.dynamics.robot.RobotDynamics` (issue 26): MuJoCo
computes its own kinematics, tendon lengths, spring forces and equations of motion; nothing of
cdpr's model is used. SI units; the MuJoCo model:

- EE1: a free body (``freejoint``) with the platform's mass, centre of mass and full inertia
  tensor; its frame is {M}, origin O'. MuJoCo's free joint holds ``qpos = [O'(3), q(4)]`` and
  ``qvel = [v(3) in {F}, omega(3) in {M}]``.
- each EE2: a child body of EE1 at E on a slide joint along ``rod_axis`` (``qpos = lE``, limited to
  the rod), mass ``mass_EE2``, principal moments ``inertia_EE2`` about D (floored at 1e-12 kg m^2).
- each node C: a point body on three world-aligned slide joints; a massless node gets the mass
  ``mass_C_reg`` with its weight cancelled by gravity compensation (as
  :class:`cdpr.mujoco.model.MujocoActuatorModel` and :class:`cdpr.dynamics.model.DynamicsOptions`).
- every ordinary cable: a spatial tendon from its anchor to its attachment, stiffness ``EA / L0``
  with the dead band ``springlength = (0, L0)``: tension ``EA (l - L0) / L0`` above L0, none below
  (eq. 32); likewise B-C (``EA_B / lB0``) and C-D (``EA_D / lD0``); the spring C-A two-sided,
  ``kA`` and ``springlength = lA0``, with the encoder's pull ``F_enc`` as a tendon motor; each
  passive spring two-sided, ``stiffness`` and ``springlength = rest_length`` (``K (l - l0)``).

The inputs (unstretched lengths ``L0`` of the cables, then ``lB0`` of each winch) set the
tendons' stiffness and dead band; they are held over each sample of :meth:`MujocoRobotModel.simulate`.
No damping: the check is on the conservative system. Point anchors only (no swivel pulleys) and
linear springs (MuJoCo's tendon spring is one constant).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from cdpr.errors import InvalidInputError
from cdpr.mujoco.runtime import import_mujoco, mjcf_number, mjcf_vector
from cdpr.robot import Robot

__all__ = ["MujocoRobotModel"]


class MujocoRobotModel:
    """MuJoCo model of the robot: EE1 free, each EE2 on its rod, each node C, tendons.

    Parameters
    ----------
    robot
        The robot (no pulleys, linear springs).
    mass_C_reg
        Mass [kg] of a massless node C (its weight compensated).
    inertia_EE2
        EE2's principal moments about D along {M}'s axes [kg m^2].
    timestep
        Integration step [s] (RK4).

    Raises
    ------
    MujocoNotInstalledError
        If MuJoCo is not installed.
    InvalidInputError
        For a robot with pulleys or spring curves, or a bad argument.
    """

    def __init__(self, robot: Robot, *, mass_C_reg: float = 1e-4,
                 inertia_EE2: Any = (0.0, 0.0, 0.0), timestep: float = 1e-5) -> None:
        self._mj = import_mujoco()
        for name, value in (("mass_C_reg", mass_C_reg), ("timestep", timestep)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise InvalidInputError(name, value, "a finite number > 0")
        I2 = np.asarray(inertia_EE2, dtype=float)
        if I2.shape != (3,) or not np.all(np.isfinite(I2)) or np.any(I2 < 0):
            raise InvalidInputError("inertia_EE2", inertia_EE2, "three moments >= 0 [kg m^2]")
        if any(c.pulley is not None or c.model != "straight" for c in robot.cables) or any(
                a.pulley is not None or a.spring_curve is not None or a.cable_model != "straight"
                for a in robot.actuators):
            raise InvalidInputError("robot", robot.name, "a robot without swivel pulleys, spring"
                                    " curves and sagging cables (MuJoCo's straight tendons,"
                                    " linear springs)")
        self.robot = robot
        self.nc, self.k = len(robot.cables), len(robot.actuators)
        self.xml = self._mjcf(robot, mass_C_reg, np.maximum(I2, 1e-12), timestep)
        self.model = self._mj.MjModel.from_xml_string(self.xml)
        self.data = self._mj.MjData(self.model)
        for j, a in enumerate(robot.actuators):
            self.data.ctrl[j] = -a.F_enc
        m = self.model
        self._adr = {n: int(m.jnt_qposadr[m.joint(n).id]) for n in self._joints()}
        self._vadr = {n: int(m.jnt_dofadr[m.joint(n).id]) for n in self._joints()}
        self._EA = np.array([c.EA for c in robot.cables] + [a.EA_B for a in robot.actuators])

    def _joints(self) -> list[str]:
        names = ["EE1"]
        for a in self.robot.actuators:
            names += [f"C{a.name}_x", f"C{a.name}_y", f"C{a.name}_z", f"lE_{a.name}"]
        return names

    @staticmethod
    def _mjcf(robot: Robot, mass_C_reg: float, I2: np.ndarray, timestep: float) -> str:
        num, vec = mjcf_number, mjcf_vector
        p, pose = robot.platform, robot.pose
        mj = import_mujoco()
        quat = np.zeros(4)
        mj.mju_mat2Quat(quat, np.ascontiguousarray(pose.rotation).flatten())
        I = p.inertia
        full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        world, ee1, tendons, motors = [], [], [], []
        for i, c in enumerate(robot.cables):
            world.append(f'<site name="a{i}" pos="{vec(c.anchor)}"/>')
            ee1.append(f'<site name="b{i}" pos="{vec(c.attachment)}"/>')
            tendons.append(f'<spatial name="cable{i}" stiffness="1" springlength="0 1">'
                           f'<site site="a{i}"/><site site="b{i}"/></spatial>')
        for a in robot.actuators:
            n = a.name
            m_C = a.mass_C if a.mass_C > 0 else mass_C_reg
            gc = "1" if a.mass_C == 0 else "0"
            iC = num(max(m_C * 1e-6, 1e-12))
            world.append(f'<site name="B_{n}" pos="{vec(a.B)}"/>')
            world.append(
                f'<body name="C_{n}" pos="0 0 0" gravcomp="{gc}">'
                + "".join(f'<joint name="C{n}_{ax}" type="slide" axis="{d}"/>'
                          for ax, d in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1")))
                + f'<inertial pos="0 0 0" mass="{num(m_C)}" diaginertia="{iC} {iC} {iC}"/>'
                f'<site name="C_{n}"/></body>')
            ee1.append(f'<site name="A_{n}" pos="{vec(a.A)}"/>')
            ee1.append(
                f'<body name="EE2_{n}" pos="{vec(a.E)}">'
                f'<joint name="lE_{n}" type="slide" axis="{vec(a.rod_axis)}" limited="true"'
                f' range="0 {num(a.rod_length)}"/>'
                f'<inertial pos="0 0 0" mass="{num(a.mass_EE2)}" diaginertia="{vec(I2)}"/>'
                f'<site name="D_{n}"/></body>')
            tendons.append(f'<spatial name="BC_{n}" stiffness="1" springlength="0 1">'
                           f'<site site="B_{n}"/><site site="C_{n}"/></spatial>')
            tendons.append(f'<spatial name="CD_{n}" stiffness="{num(a.EA_D / a.lD0)}"'
                           f' springlength="0 {num(a.lD0)}">'
                           f'<site site="C_{n}"/><site site="D_{n}"/></spatial>')
            tendons.append(f'<spatial name="CA_{n}" stiffness="{num(a.kA)}"'
                           f' springlength="{num(a.lA0)}">'
                           f'<site site="C_{n}"/><site site="A_{n}"/></spatial>')
            motors.append(f'<motor name="encoder_{n}" tendon="CA_{n}" gear="1"/>')
        for j, sp in enumerate(robot.springs):  # after every cable's tendon: their indices hold
            world.append(f'<site name="pa{j}" pos="{vec(sp.anchor)}"/>')
            ee1.append(f'<site name="pb{j}" pos="{vec(sp.attachment)}"/>')
            tendons.append(f'<spatial name="passive{j}" stiffness="{num(sp.stiffness)}"'
                           f' springlength="{num(sp.rest_length)}">'
                           f'<site site="pa{j}"/><site site="pb{j}"/></spatial>')
        return f"""
<mujoco model="cdpr_robot">
  <option gravity="{vec(robot.gravity)}" timestep="{num(timestep)}" integrator="RK4"/>
  <worldbody>
    {"".join(world)}
    <body name="EE1" pos="{vec(pose.position)}" quat="{vec(quat)}">
      <freejoint name="EE1"/>
      <inertial pos="{vec(p.center_of_mass)}" mass="{num(p.mass)}" fullinertia="{vec(full)}"/>
      {"".join(ee1)}
    </body>
  </worldbody>
  <tendon>{"".join(tendons)}</tendon>
  <actuator>{"".join(motors)}</actuator>
</mujoco>
"""

    def set_inputs(self, u: Any) -> None:
        """Unstretched lengths ``[L0(nc), lB0(k)]`` [m]: each cable's stiffness and dead band.

        Raises
        ------
        InvalidInputError
            Not ``nc + k`` finite lengths > 0.
        """
        u = np.asarray(u, dtype=float).ravel()
        if u.shape != (self.nc + self.k,) or not np.all(np.isfinite(u)) or np.any(u <= 0):
            raise InvalidInputError("u", u.tolist(), f"{self.nc + self.k} lengths > 0 [m]")
        cables = list(range(self.nc)) + [self.nc + 3 * j for j in range(self.k)]
        for col, ten in enumerate(cables):  # the winch cables B-C: every actuator's first tendon
            self.model.tendon_stiffness[ten] = self._EA[col] / u[col]
            self.model.tendon_lengthspring[ten, 0] = 0.0
            self.model.tendon_lengthspring[ten, 1] = u[col]

    def set_state(self, position: Any, quaternion: Any, velocity: Any, omega: Any,
                  C: Any = (), lE: Any = (), vC: Any = (), vE: Any = ()) -> None:
        """Set the state and compute MuJoCo's forward kinematics.

        O' [m], the quaternion (w, x, y, z), v [m/s] and omega [rad/s] in {F}, each node C
        (k, 3) [m], each lE (k,) [m] and their rates.
        """
        d, a = self.data, self._adr
        q = np.asarray(quaternion, dtype=float)
        q = q / np.linalg.norm(q)
        d.qpos[a["EE1"]:a["EE1"] + 3] = position
        d.qpos[a["EE1"] + 3:a["EE1"] + 7] = q
        R = np.zeros(9)
        self._mj.mju_quat2Mat(R, q)
        v0 = self._vadr["EE1"]
        d.qvel[v0:v0 + 3] = velocity
        d.qvel[v0 + 3:v0 + 6] = R.reshape(3, 3).T @ np.asarray(omega, dtype=float)  # in {M}
        C, vC = np.reshape(C, (self.k, 3)), np.reshape(vC, (self.k, 3))
        for j, act in enumerate(self.robot.actuators):
            for i, ax in enumerate("xyz"):
                d.qpos[a[f"C{act.name}_{ax}"]] = C[j, i]
                d.qvel[self._vadr[f"C{act.name}_{ax}"]] = vC[j, i]
            d.qpos[a[f"lE_{act.name}"]] = np.ravel(lE)[j]
            d.qvel[self._vadr[f"lE_{act.name}"]] = np.ravel(vE)[j]
        d.time = 0.0
        self._mj.mj_forward(self.model, d)

    def state(self) -> dict[str, np.ndarray]:
        """``position`` O' [m], ``quaternion``, ``C`` (k, 3) [m], ``lE`` (k,) [m] now."""
        d, a = self.data, self._adr
        C = np.array([[d.qpos[a[f"C{act.name}_{ax}"]] for ax in "xyz"]
                      for act in self.robot.actuators]).reshape(self.k, 3)
        lE = np.array([d.qpos[a[f"lE_{act.name}"]] for act in self.robot.actuators])
        e = a["EE1"]
        return {"position": np.array(d.qpos[e:e + 3]), "quaternion": np.array(d.qpos[e + 3:e + 7]),
                "C": C, "lE": lE}

    def simulate(self, inputs: Any, dt: float, lengths: Any = None) -> dict[str, np.ndarray]:
        """Integrate from the state set, ``inputs[i]`` held over ``[i dt, (i + 1) dt)``.

        Parameters
        ----------
        inputs
            (N, nc + k): the unstretched lengths [m], or their rates [m/s] when ``lengths`` is
            given (then the lengths ramp linearly from ``lengths`` [m], set at the midpoint of
            every MuJoCo step: second order in the step).
        dt
            Sample period [s], a whole number of MuJoCo steps.
        lengths
            Initial lengths for rate inputs (None: ``inputs`` are lengths).

        Returns
        -------
        dict
            :meth:`state`'s arrays stacked over the ``N + 1`` sample times.
        """
        U = np.asarray(inputs, dtype=float)
        h = float(self.model.opt.timestep)
        n = round(dt / h)
        if not (n >= 1 and abs(n * h - dt) <= 1e-9 * dt):
            raise InvalidInputError("dt", dt, f"a whole number of MuJoCo steps ({h:g} s)")
        L = None if lengths is None else np.asarray(lengths, dtype=float).ravel().copy()
        rows = [self.state()]
        for u in U:
            if L is None:
                self.set_inputs(u)
                self._mj.mj_step(self.model, self.data, nstep=n)
            else:
                for s in range(n):
                    self.set_inputs(L + u * (s + 0.5) * h)
                    self._mj.mj_step(self.model, self.data)
                L = L + u * n * h
            rows.append(self.state())
        return {key: np.array([r[key] for r in rows]) for key in rows[0]}
