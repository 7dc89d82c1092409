"""Reference trajectories."""
import math


def circle_reference(t: float, radius: float, angular_acceleration: float, centre_x: float,
                     centre_y: float) -> tuple[float, float, float, float, float, float]:
    """Paper A's circle (eq. 37): ``x = c_x + R sin(a)``, ``y = c_y + R cos(a)``, ``a = a'' t^2 / 2``.

    Parameters
    ----------
    t : float
        Time (s) since the start of the motion, ``a(0) = a'(0) = 0``.
    radius : float
        ``R`` (m).
    angular_acceleration : float
        ``a''`` (rad/s²).
    centre_x, centre_y : float
        Centre of the circle (m).

    Returns
    -------
    tuple of 6 float
        ``(x, y, vx, vy, ax, ay)`` (m, m/s, m/s²), derivatives exact.
    """
    angle = 0.5 * angular_acceleration * t * t
    rate = angular_acceleration * t
    s, c = math.sin(angle), math.cos(angle)
    return (centre_x + radius * s, centre_y + radius * c,
            radius * c * rate, -radius * s * rate,
            radius * (c * angular_acceleration - s * rate * rate),
            -radius * (s * angular_acceleration + c * rate * rate))
