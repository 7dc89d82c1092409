"""NCGPC: paper A's nonlinear continuous-time generalized predictive control (eq. 26-33), on the
robot the FMU is built for: the point mass (2-DOF, paper A) or the planar rigid body (3-DOF), with
fixed anchors or over passive carriages.

Gains from the prediction horizon by eq. (28), the same on every axis; for relative degree 2
``Kp = 10/(3T^2)``, ``Kd = 10/(4T)``, error poles ``(-1.25 +- 1.33j)/T``: CTC with those gains is the
same controller. The law (:mod:`fmus.computed_torque`): ``a = X_r'' + Kd e' + Kp e`` on the nominal
model; on the point mass the virtual force ``F_V = M_eq a + N`` distributed over the motor torques
within ``[tau_min, tau_max]``; on the rigid body the wrench ``W = M_e a - W_g`` distributed over the
cable tensions ``T_set`` within ``[T_min, T_max]`` (``tension_solver``), and the torques that deliver
them along the commanded motion. Saturation is flagged (``saturated``), the best effort applied.

Carriages are taken as measured and at rest: the torques omit the winch terms of the carriage motion
(up to 1.0 N per cable along paper B's Cases I-VI, mostly the winch damping), which the feedback
rejects. The law models rigid cables: on paper B's elastic ones (EA = 1e5 N) a horizon of 0.02 s or
less makes the loop unstable at a 1 ms step (measured), so the default horizon is 0.05 s on the rigid
body and 0.01 s (paper A's Figure 7) on the point mass. The number of cables and carriages is fixed
when the FMU is built.
"""
from typing import Any

from cdpr.control import RELATIVE_DEGREE, ncgpc_gains
from fmus.computed_torque import ComputedTorqueController, Gains
from fmus.errors import ParameterError

# default prediction horizons (s): paper A's Figure 7 on the point mass; on the rigid body 0.05, since
# 0.02 s and below make the loop unstable on paper B's elastic cables (the law models rigid ones: measured)
HORIZON_POINT_MASS, HORIZON_RIGID_BODY = 0.01, 0.05


class NCGPC(ComputedTorqueController):
    description = "Paper A NCGPC: predictive computed-torque law with horizon T, torques (and tensions) within bounds"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.parameter("horizon", HORIZON_POINT_MASS if self.point_mass else HORIZON_RIGID_BODY, "s",
                       "Prediction horizon T", minimum=0.0, strict=True)
        self.parameter("rho", 2.0, "1", "Relative degree of the plant output (Taylor order)")

    def gains(self) -> Gains:
        if self.rho != RELATIVE_DEGREE:
            raise ParameterError(f"rho = {self.rho:g} is not the relative degree of the plant "
                                 f"({RELATIVE_DEGREE}: torques act on the acceleration)")
        k = ncgpc_gains(self.horizon, RELATIVE_DEGREE)
        return (k[0],) * self.axes, (k[1],) * self.axes
