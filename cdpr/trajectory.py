"""Reference trajectories."""
import math
from collections.abc import Sequence


def circle_reference(t: float, radius: float, angular_acceleration: float, centre_x: float,
                     centre_y: float, start_angle: float = 0.0) -> tuple[float, float, float, float, float, float]:
    """Paper A's circle (eq. 37): ``x = c_x + R sin(a)``, ``y = c_y + R cos(a)``, ``a = a_0 + a'' t^2 / 2``.

    Parameters
    ----------
    t : float
        Time (s) since the start of the motion, ``a(0) = a_0``, ``a'(0) = 0``.
    radius : float
        ``R`` (m).
    angular_acceleration : float
        ``a''`` (rad/s²).
    centre_x, centre_y : float
        Centre of the circle (m).
    start_angle : float
        ``a_0`` (rad): 0 (paper A's) starts straight above the centre, ``pi/2`` to its right.

    Returns
    -------
    tuple of 6 float
        ``(x, y, vx, vy, ax, ay)`` (m, m/s, m/s²), derivatives exact.
    """
    angle = start_angle + 0.5 * angular_acceleration * t * t
    rate = angular_acceleration * t
    s, c = math.sin(angle), math.cos(angle)
    return (centre_x + radius * s, centre_y + radius * c,
            radius * c * rate, -radius * s * rate,
            radius * (c * angular_acceleration - s * rate * rate),
            -radius * (s * angular_acceleration + c * rate * rate))


def circle_through_start(anchors: Sequence[Sequence[float]], start: Sequence[float]
                         ) -> tuple[float, float, float, float]:
    """A robot's circle: centred on the centroid of its proximal anchors, through its initial position.

    Parameters
    ----------
    anchors : sequence of (x, y)
        Proximal anchors ``A_i`` (m): fixed anchors, or winches.
    start : (x, y)
        Initial position of the end-effector (m).

    Returns
    -------
    (radius, centre_x, centre_y, start_angle) : tuple of float
        ``R = |X_0 - c|`` (m), ``c = sum(A_i) / n`` (m) and ``a_0`` (rad) with
        ``X_0 = c + R (sin a_0, cos a_0)``, the arguments of :func:`circle_reference`. Paper A's
        robot gives its circle exactly: ``R = 0.2165 m``, ``c = (0, 0)``, ``a_0 = 0``. A robot that
        starts on the centroid gets ``R = 0`` and ``a_0 = 0``: a reference at rest.
    """
    n = len(anchors)
    centre_x, centre_y = sum(a[0] for a in anchors) / n, sum(a[1] for a in anchors) / n
    dx, dy = start[0] - centre_x, start[1] - centre_y
    return math.hypot(dx, dy), centre_x, centre_y, math.atan2(dx, dy)
