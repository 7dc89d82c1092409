"""The base of this project's components: a :class:`fmus.base.Component` built for a robot file.

What the FMI plumbing does not know and every component here hands it: the robot the FMU was built
for (:data:`ROBOT_FILE` in its resources, staged there by :mod:`fmus.build`) and the package's
identity in the model description (author, license, and the version of ``cdpr``, one number for the
package and every FMU). A class, not functions, because pythonfmu reads the identity from the
component's class.
"""
from cdpr import __version__
from cdpr.robot import PointMassRobot, RigidBodyRobot, load_robot
from fmus.base import Component

ROBOT_FILE = "robot.toml"   # the robot an FMU is built for, in its resources (fmus/build.py stages it)


class RobotComponent(Component):
    """Base of every cdpr-cosim FMU (not an FMU itself)."""

    author = "cdpr-cosim"
    license = "MIT"
    version = __version__

    def robot(self) -> PointMassRobot | RigidBodyRobot:
        """The description of the robot this FMU was built for (:data:`ROBOT_FILE` in its resources)."""
        return load_robot(self.resource(ROBOT_FILE))
