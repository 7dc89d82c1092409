"""CTC: paper A's computed-torque control (eq. 34-36), diagonal gains set by the user."""
from fmus.point_mass_robot import PointMassController


class CTC(PointMassController):
    description = "Paper A computed-torque control with diagonal Kp, Kd, torques within bounds"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.parameter("Kp", [1000.0, 1000.0], "1/s2", "Proportional gain per axis", minimum=0.0)
        self.parameter("Kd", [60.0, 60.0], "1/s", "Derivative gain per axis", minimum=0.0)

    def gains(self):
        return tuple(self.Kp), tuple(self.Kd)
