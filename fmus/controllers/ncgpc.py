"""NCGPC: paper A's nonlinear continuous-time generalized predictive control (eq. 26-33).

Gains from the prediction horizon by eq. (28); for the point mass (relative degree 2)
``Kp = 10/(3T^2)``, ``Kd = 10/(4T)``, error poles ``(-1.25 +- 1.33j)/T``.
"""
from cdpr.control import RELATIVE_DEGREE, ncgpc_gains
from fmus.errors import ParameterError
from fmus.point_mass_robot import PointMassController


class NCGPC(PointMassController):
    description = "Paper A NCGPC: predictive computed-torque law with horizon T, torques within bounds"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("horizon", 0.01, "s", "Prediction horizon T", minimum=0.0, strict=True)
        self.parameter("rho", 2.0, "1", "Relative degree of the plant output (Taylor order)")

    def gains(self):
        if self.rho != RELATIVE_DEGREE:
            raise ParameterError(f"rho = {self.rho:g} is not the relative degree of the point-mass plant "
                                 f"({RELATIVE_DEGREE}: torques act on the acceleration)")
        k = ncgpc_gains(self.horizon, RELATIVE_DEGREE)
        return (k[0], k[0]), (k[1], k[1])
