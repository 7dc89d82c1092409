"""The FMU a shipped system runs each model as: built for paper A's robot (point-mass models) or paper B's;
and every FMU the shipped build makes (a model of both lists, as CircleTrajectory, for both robots)."""
from fmus.build import MODELS, fmu_name

PAPER_ROBOT = {"point_mass": "paperA", "rigid_body": "paperB"}


def paper_fmu(model):
    """``<robot>_<model>``: the key of ``model``'s FMU in a build's ``fmus``."""
    return next(fmu_name(PAPER_ROBOT[kind], model) for kind, models in MODELS.items() if model in models)


def paper_fmus():
    """Every ``<robot>_<model>`` the shipped build makes, sorted: each robot's models of :data:`MODELS`."""
    return sorted({fmu_name(PAPER_ROBOT[kind], model) for kind, models in MODELS.items() for model in models})
