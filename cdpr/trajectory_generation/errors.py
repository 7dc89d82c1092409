"""The errors of the trajectory generator."""
from cdpr.errors import CDPRError


class WaypointError(CDPRError, ValueError):
    """A waypoint or a path between two is outside the workspace; the message names it and why."""
