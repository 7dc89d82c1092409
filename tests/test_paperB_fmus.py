"""Paper B's FMUs as built: their model descriptions, their saved and restored state, and the SSP
sources, which must be what orchestrator.studies.paper_b writes."""
import pytest
from fmpy import read_model_description
from test_fmu_state import test_state_restores_exactly_and_survives_serialization as restores_exactly

from helpers.paper_fmus import paper_fmu
from orchestrator.studies.paper_b import conventional_cases, sources
from orchestrator.studies.swap_matrix import cell_name, cells
from ssp import SOURCES

PAPER_B_FMUS = ("RigidBodyCDPR", "CarriageDynamics", "BezierTrajectory", "PIDOffset")


def test_ssp_sources_are_what_paperB_cases_writes(built):
    files = sources(built["fmus"])
    for relative, data in files.items():
        assert (SOURCES / relative).read_bytes() == data, \
            f"{relative} is stale: run `python -m orchestrator.studies.paper_b`"
    matrix = {f"{cell_name(*cell)}.ssd" for cell in cells()}     # written by orchestrator.studies.swap_matrix
    shipped = {p.relative_to(SOURCES).as_posix() for p in SOURCES.glob("**/paperB_*.ss?")}
    assert shipped - matrix == set(files) - matrix
    assert set(conventional_cases()[1]) == {"case1", "case3", "case4", "case5", "case6"}    # the conventional robot


@pytest.mark.parametrize("name", PAPER_B_FMUS)
def test_every_variable_has_a_unit_and_a_description(built, name):
    md = read_model_description(str(built["fmus"][paper_fmu(name)]))
    for variable in md.modelVariables:
        assert variable.description, variable.name
        if variable.type == "Real":
            assert variable.unit, variable.name


def test_direct_feedthrough_is_declared_where_it_is(built):
    """The plant's pose and motor states depend on no input; its forces on the carriage motion (moved
    on to the plant's time), their rates and the tensions on the torques too; the PID's torque on
    every input; the carriages' and the trajectory's outputs on none."""
    def dependencies(name):
        md = read_model_description(str(built["fmus"][paper_fmu(name)]))
        return {u.variable.name: {d.name.split("[")[0] for d in u.dependencies} for u in md.outputs}

    plant = dependencies("RigidBodyCDPR")
    carriages = {"x_c", "v_c", "a_c", "t_c"}
    assert all(not plant[n] for n in ("x", "delta", "omega", "alpha[2]", "alpha_dot[4]"))
    assert plant["F_c[1]"] == plant["L[4]"] == carriages
    assert plant["dF_c[2]"] == plant["T[3]"] == carriages | {"tau"}
    assert dependencies("PIDOffset")["tau[1]"] == {"alpha_ref", "alpha_dot_ref", "alpha_ddot_ref", "alpha", "alpha_dot",
                                                   "T_ref"}
    assert not any(dependencies("CarriageDynamics").values()) and not any(dependencies("BezierTrajectory").values())


@pytest.mark.parametrize("name", PAPER_B_FMUS)
def test_state_restores_exactly_and_survives_serialization_for_paper_b(built, name):
    restores_exactly(built, name)
