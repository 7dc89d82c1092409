"""Paper B's joint-space control (Section 4.3, eq. 18-20): a PID per motor plus an offset ``tau_o``,

    tau_i = K_p eps_i + K_d eps_i' + K_i int eps_i + tau_o,i,    eps_i = alpha_i* - alpha_i,

run as a digital controller: at each sample ``t_k`` the torque is computed from the sample and held
until the next one (the paper's 1 ms control period).

- Derivative: on ``eps' = alpha*' - alpha'``, the measured motor rate against the reference rate (no
  numerical differentiation). With a filter time constant ``T_f > 0`` the derivative term uses
  ``d``, the rate through a first-order lag ``T_f d' + d = eps'`` solved exactly over each sample with
  ``eps'`` held: ``d_{k+1} = eps'_k + (d_k - eps'_k) e^{-h/T_f}``; with ``T_f = 0``, ``d = eps'``.
- Integral: ``I_{k+1} = I_k + h eps_k`` (the error held over the sample).
- Anti-windup: the torque is clamped to ``[tau_min, tau_max]``; while clamped, the integral is frozen
  when the error would drive the torque further out (conditional integration).
- Offset, in one of three readings (:data:`FEEDFORWARD`; the paper prints the first, eq. 19):
  0. ``tau_o,i = r_w T_o*``, the same on every motor;
  1. ``tau_o,i = r_w T_i*(t)``, the static tension of cable ``i`` at the reference pose (Section 4.2);
  2. ``tau_o,i = r_w T_i*(t) + J_i alpha_i*'' + b_m,i alpha_i*'``, reading 1 with the motor model of
     eq. 13 along the joint reference.
- Start: ``I_0 = 0``, or *preloaded* so that at rest on the reference (``eps = eps' = 0``) the torque is
  the static torque ``r_w T_i*`` of the trajectory generator: ``I_0 = r_w (T_i* - T_o,i) / K_i`` with
  ``T_o,i`` the offset's tension (``T_o*``, or ``T_i*`` itself under readings 1 and 2, where ``I_0 = 0``).
  The loop then starts in the equilibrium the generator computed, as if the robot had been holding
  its start pose.
"""
import math
from collections.abc import Sequence

# feedforward -> (the offset it adds, the sentence of paper B it rests on)
FEEDFORWARD = {
    0: ("r_w T_o* on every motor, eq. 19 as printed",
        "tau_o can be set, in a first approach, equal for all cables to a fixed value within the allowed "
        "tension range T_o* in [T_min, T_max] multiplied by the winch pulley radius, r_w (Section 4.3)"),
    1: ("r_w T_i*(t) per motor, the static tensions of the trajectory generator",
        "for the established values of Q_e* and T_1 = T_o*, the static equilibrium problem is solved "
        "(Section 4.2 c), with eq. 19's 'in a first approach' leaving room for a per-cable offset"),
    2: ("r_w T_i*(t) + J alpha_i*'' + b_m alpha_i*' per motor, reading 1 plus the motor model along the "
        "joint reference",
        "the motor sets' dynamics can be expressed as tau = J alpha'' + b_m alpha' + r_w T (eq. 13)"),
}


def offset_torques(feedforward: int, tension_offset: float, static_tensions: Sequence[float], rates: Sequence[float],
                   accelerations: Sequence[float], drum_radius: float, inertia: Sequence[float],
                   damping: Sequence[float]) -> list[float]:
    """The offset ``tau_o`` per motor (N m) under a reading of :data:`FEEDFORWARD`.

    Parameters
    ----------
    feedforward : {0, 1, 2}
    tension_offset : float
        ``T_o*`` (N), reading 0.
    static_tensions : sequence of float
        ``T_i*(t)`` (N), readings 1 and 2.
    rates, accelerations : sequence of float
        ``alpha_i*'`` (rad/s) and ``alpha_i*''`` (rad/s2), reading 2.
    drum_radius : float
        ``r_w`` (m).
    inertia, damping : sequence of float
        ``J_i`` (kg m2) and ``b_m,i`` (N m s), reading 2.
    """
    if feedforward == 0:
        return [drum_radius * tension_offset] * len(static_tensions)
    if feedforward == 1:
        return [drum_radius * t for t in static_tensions]
    return [drum_radius * t + j * a + b * r
            for t, r, a, j, b in zip(static_tensions, rates, accelerations, inertia, damping)]


def pid_torques(errors: Sequence[float], error_rates: Sequence[float], integrals: Sequence[float], kp: Sequence[float],
                ki: Sequence[float], kd: Sequence[float], offsets: Sequence[float], tau_min: float,
                tau_max: float) -> tuple[list[float], list[float]]:
    """Torques of eq. (20) within the bounds.

    Parameters
    ----------
    errors, error_rates, integrals : sequence of float
        ``eps`` (rad), the derivative term's rate (rad/s) and ``int eps`` (rad s), per motor.
    kp, ki, kd : sequence of float
        Gains per motor (N m/rad, N m/(rad s), N m s/rad).
    offsets : sequence of float
        ``tau_o`` per motor (N m), :func:`offset_torques`.
    tau_min, tau_max : float
        Torque bounds (N m).

    Returns
    -------
    torques : list of float
        Clamped (N m).
    unclamped : list of float
        Before clamping (N m), for the anti-windup.
    """
    unclamped = [p * e + d * r + i * s + o
                 for e, r, s, p, i, d, o in zip(errors, error_rates, integrals, kp, ki, kd, offsets)]
    return [tau_min if t < tau_min else tau_max if t > tau_max else t for t in unclamped], unclamped


def integrate(integrals: Sequence[float], errors: Sequence[float], unclamped: Sequence[float], tau_min: float,
              tau_max: float, h: float) -> list[float]:
    """Advance ``int eps`` over a sample of ``h`` seconds with conditional integration (anti-windup)."""
    return [s if (t > tau_max and e > 0.0) or (t < tau_min and e < 0.0) else s + h * e
            for s, e, t in zip(integrals, errors, unclamped)]


def filter_rates(filtered: Sequence[float], rates: Sequence[float], h: float, time_constant: float) -> list[float]:
    """First-order lag of the error rates over ``h`` seconds (``time_constant`` > 0, s), exact for held rates."""
    decay = math.exp(-h / time_constant)
    return [r + (f - r) * decay for f, r in zip(filtered, rates)]


def preloaded_integrals(static_tensions: Sequence[float], offset_tensions: Sequence[float], drum_radius: float,
                        ki: Sequence[float]) -> list[float]:
    """``I_0 = r_w (T_i* - T_o,i) / K_i`` (rad s): the integral holding the static torques at rest, with
    ``T_o,i`` (N) the tension of the offset on motor ``i``."""
    return [drum_radius * (t - o) / k for t, o, k in zip(static_tensions, offset_tensions, ki)]
