"""PID tuning at one frequency (paper B, Section 4.4, eq. 21-23) and the margins a tuning achieves.

One joint is treated as the LTI motor ``G(s) = 1 / (J s^2 + b s)`` (rad per N m). With the PID
``R(s) = K_p + K_i / s + K_d s``, eq. (21) asks the open loop to pass through ``-e^{j phi_m}`` at
``omega_c``: unit gain there, phase ``-pi + phi_m``. Since ``R(j w) = K_p + j (K_d w - K_i / w)``,

    K_p = Re{-e^{j phi_m} / G(j omega_c)},    K_d = (Im{-e^{j phi_m} / G(j omega_c)} + K_i / omega_c) / omega_c.

The printed eq. (23) has ``-K_i / omega_c``: with it the loop misses the specification (for Table 1 it
crosses at 39.4 rad/s with 58.3 deg). Table 1's motor, 40 rad/s and 60 deg give ``K_p = 0.6352`` (paper
0.6357) and ``K_d = 0.01247`` with ``K_i = 0.55``; the paper's 0.0121 is ``Im{...} / omega_c = 0.01212``,
the PD design before ``K_i`` is added, and its gains cross at 39.7 rad/s with a 59.1 deg margin.

The prototype's gains (0.6891, 0.57, 0.0102) with the same motor cross at 39.8 rad/s with a 52.4 deg
margin, not 60 deg. No added inertia explains them: reflecting a mass ``m`` through the drum
(``J + r^2 m``) raises both ``K_p`` and ``K_d``, whereas the prototype has a higher ``K_p`` and a lower
``K_d`` than Table 1 (``m = 0.0187 kg`` matches ``K_p`` but gives ``K_d = 0.0148``; a quarter of the
end-effector, 0.45 kg, gives ``K_p = 1.93``). At 40 rad/s and 60 deg the gains need
``J = 4.28e-4 kg m^2`` and ``b = 1.00e-2 N m s`` (7 % less inertia, 30 % more friction than Table 2).
"""
import cmath
import math

from cdpr.robot import Controller, Robot

# a robot file without [controller]: paper B's specification (Table 1), the integral zero a decade below it
DERIVED_CROSSOVER = 40.0                      # rad/s, omega_c
DERIVED_PHASE_MARGIN = math.pi / 3            # rad, phi_m = 60 deg
INTEGRAL_DECADE = 10.0                        # K_i = K_p omega_c / INTEGRAL_DECADE


def motor_response(inertia: float, damping: float, omega: float) -> complex:
    """``G(j omega) = 1 / (J (j omega)^2 + b j omega)`` (rad/(N m)) of a winch motor."""
    s = 1j * omega
    return 1.0 / (inertia * s * s + damping * s)


def pid_gains(inertia: float, damping: float, crossover: float, phase_margin: float,
              ki: float) -> tuple[float, float]:
    """``K_p`` and ``K_d`` that put the open loop ``R G`` through ``-e^{j phi_m}`` at ``omega_c`` (eq. 21).

    Parameters
    ----------
    inertia, damping : float
        Motor ``J`` (kg m^2) and viscous friction ``b_m`` (N m s).
    crossover : float
        Gain crossover frequency ``omega_c`` (rad/s).
    phase_margin : float
        ``phi_m`` (rad).
    ki : float
        Integral gain (N m/(rad s)), chosen freely.

    Returns
    -------
    (kp, kd) : tuple of float
        N m/rad and N m s/rad.
    """
    target = -cmath.exp(1j * phase_margin) / motor_response(inertia, damping, crossover)
    return target.real, (target.imag + ki / crossover) / crossover


def open_loop_margins(kp: float, ki: float, kd: float, inertia: float, damping: float) -> tuple[float, float]:
    """Gain crossover frequency (rad/s) and phase margin (rad) of the PID on the motor ``G``.

    The crossover is the frequency where ``|R(j w) G(j w)| = 1``: the open loop falls from infinite
    gain (double integrator with integral action) to zero (``K_d / (J w)``), found by bisection on a
    bracket from 1e-6 to 1e6 rad/s; the margin is ``pi + arg(R G)`` there.
    """
    from scipy.optimize import brentq  # analysis only: the FMUs import this module for pid_settings

    def loop(omega):
        return (kp + ki / (1j * omega) + kd * 1j * omega) * motor_response(inertia, damping, omega)

    crossover = brentq(lambda omega: math.log(abs(loop(omega))), 1e-6, 1e6, xtol=1e-12, rtol=1e-14)
    return crossover, math.pi + cmath.phase(loop(crossover))


def printed_eq23_kd(inertia: float, damping: float, crossover: float, phase_margin: float, ki: float) -> float:
    """``K_d`` of the printed eq. (23), ``(-K_i / omega_c + Im{-e^{j phi_m} / G(j omega_c)}) / omega_c``
    (N m s/rad): the sign of ``K_i`` is wrong there, so the loop misses the specification."""
    target = -cmath.exp(1j * phase_margin) / motor_response(inertia, damping, crossover)
    return (target.imag - ki / crossover) / crossover


def motor_for_gains(kp: float, ki: float, kd: float, crossover: float,
                    phase_margin: float) -> tuple[float, float]:
    """The motor ``(J, b)`` (kg m^2, N m s) for which eq. (21) gives ``kp`` and ``kd`` at ``omega_c`` and ``phi_m``.

    ``-e^{j phi}/G(j w) = (J w^2 cos phi + b w sin phi) + j (J w^2 sin phi - b w cos phi)``: linear in
    ``J`` and ``b``, equal to ``K_p + j (K_d w - K_i / w)``.
    """
    w, c, s = crossover, math.cos(phase_margin), math.sin(phase_margin)
    real, imag = kp, kd * w - ki / w
    # [[w^2 c, w s], [w^2 s, -w c]] (J, b) = (real, imag); determinant -w^3
    return (real * w * c + imag * w * s) / (w ** 3), (real * w * w * s - imag * w * w * c) / (w ** 3)


def pid_settings(robot: Robot) -> Controller:
    """The PID with offset's settings for ``robot``: the file's ``[controller]``, or designed for its motor.

    Without ``[controller]``: ``T_o*`` the middle of :attr:`cdpr.robot.Robot.tension_range`, omega_c =
    :data:`DERIVED_CROSSOVER` and phi_m = :data:`DERIVED_PHASE_MARGIN` (paper B's specification),
    ``K_i = K_p omega_c /`` :data:`INTEGRAL_DECADE` (the integral zero a decade below the crossover),
    ``K_p`` and ``K_d`` by eq. 21 (:func:`pid_gains`) for the winch motor, the same on every cable
    (:func:`cdpr.robot.load_robot` refuses a file without ``[controller]`` whose motors differ).

    Parameters
    ----------
    robot : cdpr.robot.Robot
        From :func:`cdpr.robot.load_robot`, of either model.

    Returns
    -------
    cdpr.robot.Controller
        ``tension_offset`` (N), ``crossover_frequency`` (rad/s), ``phase_margin`` (rad), ``kp``
        (N m/rad), ``ki`` (N m/(rad s)), ``kd`` (N m s/rad).
    """
    if robot.controller is not None:
        return robot.controller
    low, high = robot.tension_range
    inertia, damping = robot.winches.inertia[0], robot.winches.damping[0]
    kp, _ = pid_gains(inertia, damping, DERIVED_CROSSOVER, DERIVED_PHASE_MARGIN, 0.0)
    ki = kp * DERIVED_CROSSOVER / INTEGRAL_DECADE
    return Controller(tension_offset=0.5 * (low + high), crossover_frequency=DERIVED_CROSSOVER,
                      phase_margin=DERIVED_PHASE_MARGIN, kp=kp, ki=ki,
                      kd=pid_gains(inertia, damping, DERIVED_CROSSOVER, DERIVED_PHASE_MARGIN, ki)[1])


def designed_gains(robot: Robot) -> tuple[float, float]:
    """``(K_p N m/rad, K_d N m s/rad)`` that eq. 21 gives for ``robot``'s winch motor (that of its first
    cable) at the crossover, phase margin and ``K_i`` of its :func:`pid_settings`: what the robot's gains
    would be if designed exactly (for paper B's Table 1, against the printed 0.6357 and 0.0121)."""
    settings = pid_settings(robot)
    return pid_gains(robot.winches.inertia[0], robot.winches.damping[0], settings.crossover_frequency,
                     settings.phase_margin, settings.ki)
