"""What the importers share: values a file lacks, duplicate names, a wrench-feasible nominal pose.

Nothing an importer defaults is silent: each value a file lacks is either given by the caller
(``EA=``, ``tension_max=``, ``pose=``; ``cdpr import --EA``, ``--tension-max``) or defaulted with
an :class:`ImportDefaultWarning` and one entry in the robot's ``source`` line per field.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence

import numpy as np

from cdpr.cable import Cable
from cdpr.errors import PhysicsError
from cdpr.kinematics import gravity_wrench, motion_selection, robot_kinematics
from cdpr.passive_wrench import spring_wrenches
from cdpr.pose import Pose
from cdpr.robot import Robot
from cdpr.tensions.margin import capacity_margin

__all__ = ["DEFAULT_EA", "FileNotes", "ImportDefaultWarning", "feasible_vertical_pose",
           "unique_names"]

#: cdpr's default axial stiffness [N] (:class:`cdpr.cable.Cable`'s ``EA``: the prototype's nylon).
DEFAULT_EA: float = next(f.default for f in dataclasses.fields(Cable) if f.name == "EA")


class ImportDefaultWarning(UserWarning):
    """A value the imported file does not hold was defaulted by cdpr (named in the warning)."""


class FileNotes:
    """The notes of one import: defaulted fields (each warned once) and other facts for ``source``.

    Parameters
    ----------
    what
        The file, as named in the warnings (e.g. ``"WireX file 'CoGiRo'"``).
    """

    def __init__(self, what: str) -> None:
        self.what = what
        self.entries: list[str] = []

    def default(self, field: str, value: str, why: str) -> None:
        """Record (and warn about) a field set to ``value`` because the file lacks it (``why``)."""
        self.entries.append(f"{field}: {value} (cdpr default: {why})")
        warnings.warn(f"{self.what}: {field} set to {value}, {why}; give it explicitly to silence"
                      " this warning", ImportDefaultWarning, stacklevel=3)

    def note(self, text: str, *, warn: bool = False) -> None:
        """Record a fact about the import in ``source`` (and warn when ``warn``)."""
        self.entries.append(text)
        if warn:
            warnings.warn(f"{self.what}: {text}", ImportDefaultWarning, stacklevel=3)

    def source(self, head: str) -> str:
        """The robot's ``source`` line: ``head`` then every entry, separated by ``"; "``."""
        return "; ".join([head, *self.entries])


def unique_names(names: Sequence[str], notes: FileNotes) -> list[str]:
    """Names made unique by the rule: the k-th use (k >= 2) of a name N becomes ``"N#k"``.

    A candidate already taken by another cable takes the next k. Each rename is warned about and
    recorded in ``notes`` (e.g. MACARM's two cables ``"1"`` become ``"1"`` and ``"1#2"``).
    """
    taken = set(names)
    seen: dict[str, int] = {}
    out = []
    for i, n in enumerate(names):
        seen[n] = seen.get(n, 0) + 1
        if seen[n] == 1:
            out.append(n)
            continue
        k = seen[n]
        while f"{n}#{k}" in taken:
            k += 1
        new = f"{n}#{k}"
        taken.add(new)
        out.append(new)
        notes.note(f"cable {i + 1} renamed {n!r} -> {new!r} (duplicate name; rule: the k-th use"
                   " of a name N becomes N#k)", warn=True)
    return out


def _margins(robot: Robot, poses: list[Pose]) -> np.ndarray:
    """Capacity margin [N] of EE1's weight (and springs) at each pose (-inf: singular, none)."""
    lo = np.array([c.tension_min for c in robot.cables])
    hi = np.array([c.tension_max for c in robot.cables])
    out = np.full(len(poses), -np.inf)
    for k, pose in enumerate(poses):
        try:
            W = robot_kinematics(robot, pose).W
        except PhysicsError:  # a pulley's plane undetermined or a zero-length cable
            continue
        S = motion_selection(robot.motion_pattern, pose.rotation)
        w = gravity_wrench(robot.platform.mass, robot.platform.center_of_mass, pose,
                           robot.gravity) + spring_wrenches(robot, pose.as_vector()[None])[0]
        m = capacity_margin((S @ W)[None], (S @ w)[None], lo[None], hi[None])["margin"][0]
        out[k] = m if np.isfinite(m) else -np.inf
    return out


def feasible_vertical_pose(robot: Robot, n: int = 121) -> tuple[Pose, float, bool]:
    """The pose of largest capacity margin on the vertical below the nominal pose, if needed.

    When the nominal pose (e.g. the anchors' centroid) holds EE1's weight with every tension in
    its bounds (capacity margin >= 0, :func:`cdpr.tensions.capacity_margin`) it is kept;
    otherwise ``n`` poses down the vertical (along gravity), from it to the diagonal of the
    anchors' bounding box below the lowest anchor, are tried, with the same rotation.

    Returns
    -------
    pose, margin, moved
        The pose, its capacity margin [N] (``-inf``: no wrench-feasible pose on that line) and
        whether it differs from the nominal pose.
    """
    pose = robot.pose
    m0 = _margins(robot, [pose])[0]
    g = robot.gravity / np.linalg.norm(robot.gravity)
    anchors = np.array([c.anchor for c in robot.cables])
    extent = float(np.linalg.norm(np.ptp(anchors, axis=0)))
    top, bottom = float(pose.position @ g), float((anchors @ g).max() + extent)
    if m0 >= 0 or bottom <= top:
        return pose, m0, False
    steps = np.linspace(0.0, bottom - top, n)[1:]
    poses = [Pose(pose.position + s * g, pose.rotation) for s in steps]
    margins = _margins(robot, poses)
    k = int(np.argmax(margins))
    if margins[k] < 0:
        return pose, m0, False
    return poses[k], float(margins[k]), True
