"""Where paper B's cables are attached on the end-effector decides the oriented workspace."""
import math
from dataclasses import replace

import numpy as np
import pytest

from cdpr.rigid_body.geometry import structure_matrices
from cdpr.rigid_body.model import rigid_body_model
from cdpr.robot import load_robot
from cdpr.tension_distribution.analysis import solve_tensions

PARALLEL = ((-0.05, -0.05), (0.05, -0.05), (0.05, 0.05), (-0.05, 0.05))   # each cable to the corner on its side


def _wfw_count(model, delta, weight):
    """Poses of a 50 mm grid of the frame (5 cm from its sides, 7.5 cm from top and bottom) whose weight
    some tensions within [10, 100] N hold (an exact LP feasibility test)."""
    count = 0
    for y in np.arange(0.075, 0.7251, 0.05):
        for x in np.arange(-0.55, 0.5501, 0.05):
            structure = np.array(structure_matrices((x, y, delta), model)[0])
            count += solve_tensions(structure, [0.0, weight, 0.0], 10.0, 100.0, "lp").solved
    return count


@pytest.mark.parametrize("degrees, crossed_count, parallel_count", [(0.0, 268, 229), (9.0, 264, 15)])
def test_crossed_attachment_gives_the_conventional_scheme_its_larger_wfw(degrees, crossed_count, parallel_count):
    robot = load_robot("paperB_conventional")
    weight = robot.end_effector.mass * -robot.gravity[1]
    parallel = replace(robot, cables=replace(robot.cables, distal_anchors=PARALLEL))
    delta = math.radians(degrees)
    assert _wfw_count(rigid_body_model(robot), delta, weight) == crossed_count
    assert _wfw_count(rigid_body_model(parallel), delta, weight) == parallel_count
