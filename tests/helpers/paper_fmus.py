"""The FMU a shipped system runs each model as: built for paper A's robot (point-mass models) or paper B's."""
from fmus.build import MODELS, fmu_name

PAPER_ROBOT = {"point_mass": "paperA", "rigid_body": "paperB"}


def paper_fmu(model):
    """``<robot>_<model>``: the key of ``model``'s FMU in a build's ``fmus`` (PIDOffset, built for every
    robot: paper B's, which the shipped paper B systems run)."""
    return [fmu_name(PAPER_ROBOT[kind], model) for kind, models in MODELS.items() if model in models][-1]
