"""A user's robot files, for the tests that write them."""

# a user's 3-cable point mass in a vertical plane
TRIANGLE = """\
[robot]
name = "triangle"
description = "3-cable point mass in a vertical plane"
model = "point_mass"
gravity = [0.0, -9.81]

[end_effector]
mass = 5.0
initial_position = [0.0, 0.1]

[winches]
inertia = [1.0e-3, 1.0e-3, 1.0e-3]
damping = [0.01, 0.01, 0.01]
drum_radius = [0.05, 0.05, 0.05]
torque_min = 0.0
torque_max = 20.0

[cables]
anchors = [[-0.5, 0.5], [0.5, 0.5], [0.0, -0.5]]
"""

# the triangle started higher, with a lowest torque that keeps every cable at >= 10 N at rest
HELD_TRIANGLE = TRIANGLE.replace("initial_position = [0.0, 0.1]", "initial_position = [0.0, 0.25]").replace(
    "torque_min = 0.0", "torque_min = 0.5")
