"""Pictures of the robot.

A 3-D view at a pose with cables coloured by tension, and its overlay on workspace slices.
"""

from cdpr.view.robot3d import RobotSegments, overlay_robot, plot_robot, robot_segments

__all__ = ["RobotSegments", "overlay_robot", "plot_robot", "robot_segments"]
