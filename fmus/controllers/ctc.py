"""CTC: paper A's computed-torque control (eq. 34-36), diagonal gains set by the user, on the robot the
FMU is built for: the point mass (2-DOF, paper A) or the planar rigid body (3-DOF), with fixed
anchors or over passive carriages.

The law (:mod:`fmus.computed_torque`), as NCGPC's: ``a = X_r'' + Kd e' + Kp e`` on the nominal model;
on the point mass the virtual force ``F_V = M_eq a + N`` distributed over the motor torques within
``[tau_min, tau_max]``; on the rigid body the wrench ``W = M_e a - W_g`` distributed over the cable
tensions ``T_set`` within ``[T_min, T_max]`` (``tension_solver``), and the torques that deliver them
along the commanded motion. With ``Kp = 10/(3T^2)``, ``Kd = 10/(4T)`` on every axis it is NCGPC of
horizon ``T``. Saturation is flagged (``saturated``), the best effort applied.

Carriages are taken as measured and at rest: the torques omit the winch terms of the carriage motion
(up to 1.0 N per cable along paper B's Cases I-VI, mostly the winch damping), which the feedback
rejects. The law models rigid cables: on paper B's elastic ones (EA = 1e5 N) gains of NCGPC with a
horizon of 0.02 s or less make the loop unstable at a 1 ms step (measured); the default gains
(``Kp = 1000``, ``Kd = 60``) lie between NCGPC's of 0.04 s and 0.06 s. The number of cables and
carriages is fixed when the FMU is built.
"""
from typing import Any

from fmus.computed_torque import ComputedTorqueController, Gains


class CTC(ComputedTorqueController):
    description = "Paper A computed-torque control with diagonal Kp, Kd, torques (and tensions) within bounds"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.parameter("Kp", [1000.0] * self.axes, "1/s2", "Proportional gain per axis", minimum=0.0)
        self.parameter("Kd", [60.0] * self.axes, "1/s", "Derivative gain per axis", minimum=0.0)

    def gains(self) -> Gains:
        return tuple(self.Kp), tuple(self.Kd)
