"""Pictures of the robot.

A 3-D view at a pose with cables coloured by tension, and its overlay on workspace slices and
hulls (3-D surfaces and planar polygons); an interactive HTML view of the same (plotly, the
optional ``view`` extra).
"""

from cdpr.view.html import PlotlyNotInstalledError, html_view
from cdpr.view.hulls import plot_hull
from cdpr.view.robot3d import RobotSegments, overlay_robot, plot_robot, robot_segments

__all__ = ["PlotlyNotInstalledError", "RobotSegments", "html_view", "overlay_robot", "plot_hull",
           "plot_robot", "robot_segments"]
