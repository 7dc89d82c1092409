"""``cdpr-cosim tune-pid``: paper B's PID gains at one crossover frequency and phase margin (eq. 21-23).

The joint is the motor ``G(s) = 1 / (J s^2 + b_m s)`` of a robot description of either model (paper A's
``C_i`` is its ``b_m``), the same on every cable: a robot whose winches differ is refused, as one
``[controller]`` holds one set of gains. ``K_p`` comes from eq. (22);
``K_d`` from eq. (21) exactly, ``(Im{-e^{j phi_m}/G(j omega_c)} + K_i / omega_c) / omega_c``, which is the
one the command recommends; the printed eq. (23), with ``-K_i / omega_c``, is shown beside it with the
crossover and margin each really gives. The robot file's own gains are checked the same way, and the
motor that would explain them at the requested specification is reported.
"""
import argparse
import math

from cdpr.errors import RobotError
from cdpr.pid_tuning import motor_for_gains, open_loop_margins, pid_gains, pid_settings, printed_eq23_kd
from cdpr.robot import load_robot


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--omega-c", type=float, required=True, metavar="RAD_S",
                        help="gain crossover frequency (rad/s)")
    parser.add_argument("--phase-margin", type=float, required=True, metavar="DEG", help="phase margin (degrees)")
    parser.add_argument("--ki", type=float, required=True, help="integral gain K_i (N m/(rad s))")
    parser.add_argument("--robot", default="paperB", help="bundled robot name or TOML file (default: paperB)")


def _margins(kp: float, ki: float, kd: float, inertia: float, damping: float) -> str:
    crossover, margin = open_loop_margins(kp, ki, kd, inertia, damping)
    return f"crosses at {crossover:.2f} rad/s with {math.degrees(margin):.2f} deg"


def run(args: argparse.Namespace) -> int:
    if not (args.omega_c > 0 and 0 < args.phase_margin < 180 and args.ki >= 0):
        raise RobotError(f"--omega-c {args.omega_c:g} must be > 0, --phase-margin {args.phase_margin:g} within "
                         f"(0, 180) deg, --ki {args.ki:g} >= 0")
    robot = load_robot(args.robot)
    motors = robot.winches
    if len(set(motors.inertia)) > 1 or len(set(motors.damping)) > 1:
        raise RobotError(f"{args.robot}: tune-pid tunes one motor and winches.inertia = {list(motors.inertia)}, "
                         f"winches.damping = {list(motors.damping)} differ between cables")
    inertia, damping = motors.inertia[0], motors.damping[0]
    margin = math.radians(args.phase_margin)
    kp, kd = pid_gains(inertia, damping, args.omega_c, margin, args.ki)
    kd_printed = printed_eq23_kd(inertia, damping, args.omega_c, margin, args.ki)
    kd_pd = pid_gains(inertia, damping, args.omega_c, margin, 0.0)[1]
    print(f"{robot.name}: G(s) = 1 / (J s^2 + b_m s), J = {inertia:g} kg m^2, b_m = {damping:g} N m s")
    print(f"specification: omega_c = {args.omega_c:g} rad/s, phi_m = {args.phase_margin:g} deg, K_i = {args.ki:g}")
    print(f"Kp = {kp:.5f} N m/rad (eq. 22)")
    print(f"Kd = {kd:.6f} N m s/rad (eq. 21 exactly: + K_i/omega_c; {_margins(kp, args.ki, kd, inertia, damping)})")
    print(f"Kd = {kd_printed:.6f} N m s/rad (printed eq. 23: - K_i/omega_c; "
          f"{_margins(kp, args.ki, kd_printed, inertia, damping)})")
    print(f"Kd = {kd_pd:.6f} N m s/rad (K_i = 0: the PD design)")
    gains = pid_settings(robot)
    print(f"{robot.name} gains Kp = {gains.kp:g}, Ki = {gains.ki:g}, Kd = {gains.kd:g}: "
          f"{_margins(gains.kp, gains.ki, gains.kd, inertia, damping)}")
    j, b = motor_for_gains(gains.kp, gains.ki, gains.kd, args.omega_c, margin)
    print(f"  eq. 21 gives them at this specification for J = {j:.4g} kg m^2, b_m = {b:.4g} N m s "
          f"({100 * (j / inertia - 1):+.0f} %, {100 * (b / damping - 1):+.0f} % of the robot file's motor)")
    # a load reflected through the drum adds r^2 m to J: the mass that matches K_p, and its K_d
    r = motors.drum_radius
    w = args.omega_c
    mass = ((gains.kp - damping * w * math.sin(margin)) / (w * w * math.cos(margin)) - inertia) / r ** 2
    kd_mass = pid_gains(inertia + r * r * mass, damping, args.omega_c, margin, gains.ki)[1]
    print(f"  a mass of {mass:.4g} kg reflected through the r_w = {r:g} m drum matches Kp, with Kd = {kd_mass:.4g}"
          f"{'' if abs(kd_mass - gains.kd) < 5e-5 else ' (not the file: no added inertia explains these gains)'}")
    return 0


COMMAND = ("PID gains of paper B's eq. 21-23 for a crossover and phase margin", add_arguments, run)
