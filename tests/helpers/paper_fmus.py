"""The FMU a shipped system runs each model as: built for paper A's robot (point-mass models) or paper B's;
and every FMU the shipped build makes (a model of both lists, as CircleTrajectory, for both robots)."""
from cdpr.robot import load_robot
from fmus.build import fmu_name, models_for
from orchestrator.build import shipped_robots

PAPER_A_MODELS = ("PointMassCDPR", "CircleTrajectory", "NCGPC", "CTC")


def paper_fmu(model):
    """``<robot>_<model>``: the key of ``model``'s FMU in a build's ``fmus``, built for the robot a
    shipped system runs it on (paper A's for its four, paper B's for the others)."""
    return fmu_name("paperA" if model in PAPER_A_MODELS else "paperB", model)


def paper_fmus():
    """Every ``<robot>_<model>`` the shipped build makes, sorted: each shipped robot's default models."""
    return sorted(fmu_name(robot, model) for robot in shipped_robots() for model in models_for(load_robot(robot)))
