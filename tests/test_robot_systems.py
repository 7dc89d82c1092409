"""Systems wired by the port contract (orchestrator/systems.py): the connections read off the FMUs
equal the shipped systems'; `cdpr-cosim build --robot` makes runnable systems for a robot, refuses
the loops that cannot wire before anything runs, and builds nothing for a robot file that cannot
work; a controller FMU a user writes by the contract replaces ours by changing one `source`."""
import math
import zipfile

import numpy as np
import pytest
from lxml import etree
from pythonfmu.builder import FmuBuilder

from helpers.commands import cli
from helpers.hostile import unpack
from orchestrator.results import read_csv
from orchestrator.ssp import NS
from orchestrator.systems import WiringError, wiring
from ssp import SOURCES


def _connections(ssd):
    root = etree.parse(str(ssd)).getroot()
    return [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
            for c in root.iterfind(".//ssd:Connection", NS)]


def test_the_contract_wires_the_shipped_systems_as_their_sources_do(built):
    fmus = built["fmus"]
    paper_a = {"trajectory": fmus["paperA_CircleTrajectory"], "controller": fmus["paperA_NCGPC"],
               "plant": fmus["paperA_PointMassCDPR"]}
    assert wiring(paper_a) == _connections(SOURCES / "paperA_ncgpc_circle.ssd")
    paper_b = {"trajectory": fmus["paperB_BezierTrajectory"], "controller": fmus["paperB_PIDOffset"],
               "plant": fmus["paperB_RigidBodyCDPR"], "carriages": fmus["paperB_CarriageDynamics"]}
    connections = wiring(paper_b)
    assert sorted(connections) == sorted(_connections(SOURCES / "paperB_case1.ssd"))
    first_loop = next(i for i, c in enumerate(connections) if "carriages" not in (c[0], c[2]))
    assert all("carriages" in (c[0], c[2]) for c in connections[:first_loop])   # the carriages' first


def test_a_loop_that_cannot_wire_is_refused_naming_what_the_controller_needs(built):
    fmus = built["fmus"]
    with pytest.raises(WiringError) as refused:    # the circle gives a rigid body its pose references only
        wiring({"trajectory": fmus["paperB_CircleTrajectory"], "controller": fmus["paperB_PIDOffset"],
                "plant": fmus["paperB_RigidBodyCDPR"], "carriages": fmus["paperB_CarriageDynamics"]})
    assert str(refused.value) == (
        "controller (paperB_PIDOffset.fmu) needs joint references and the reference's static tensions "
        "(alpha_ref[1..4], alpha_dot_ref[1..4], alpha_ddot_ref[1..4], T_ref[1..4]) and no component of the "
        "system gives them: trajectory (paperB_CircleTrajectory.fmu), plant (paperB_RigidBodyCDPR.fmu), "
        "carriages (paperB_CarriageDynamics.fmu)")


@pytest.fixture(scope="module")
def paper_a_robot_build(tmp_path_factory):
    out = tmp_path_factory.mktemp("robot-build")
    run = cli("build", "--robot", "paperA", "--out", out)
    assert run.returncode == 0, run.stderr
    return out, run.stdout


def test_build_robot_makes_the_paper_a_loops_and_they_run_as_the_shipped_ones(paper_a_robot_build, built, tmp_path):
    out, _ = paper_a_robot_build
    assert {p.name for p in (out / "ssp").glob("*.ssp")} >= {"paperA_ncgpc_circle.ssp", "paperA_ctc_circle.ssp"}
    with zipfile.ZipFile(out / "ssp" / "paperA_ncgpc_circle.ssp") as archive:
        assert "resources/paperA_plant.ssv" in archive.namelist()     # the robot's parameter set, bound
    # the shipped system as the session built it (by name, `run` would build everything into ./build)
    shipped = cli("run", built["ssps"]["paperA_ncgpc_circle"], "--stop-time", "0.3", "--out", tmp_path / "shipped",
                  "--no-plots")
    # the robot's circle is paper A's but for the angular acceleration, which the shipped SSD binds (eq. 37)
    made = cli("run", out / "ssp" / "paperA_ncgpc_circle.ssp", "--stop-time", "0.3", "--out", tmp_path / "made",
               "--no-plots", "--set", f"trajectory.angular_acceleration={8 * math.pi!r}")
    assert shipped.returncode == made.returncode == 0, made.stderr
    assert (tmp_path / "made" / "results.csv").read_bytes() == (tmp_path / "shipped" / "results.csv").read_bytes()


def test_build_robot_refuses_a_bad_robot_file_and_builds_nothing(tmp_path):
    bad = tmp_path / "inverted_bounds.toml"
    text = (SOURCES.parent / "cdpr" / "robots" / "paperA.toml").read_text()
    assert "torque_min = 0.01 " in text
    bad.write_text(text.replace("torque_min = 0.01 ", "torque_min = 20.0 "))
    run = cli("build", "--robot", "paperA", "--robot", bad, "--out", tmp_path / "out")
    assert run.returncode == 1
    [message] = run.stderr.strip().splitlines()
    assert message.startswith(f"error: {bad}: winches.torque_min = 20") and "winches.torque_max" in message
    assert not (tmp_path / "out").exists()          # not even the good robot's FMUs


USER_CONTROLLER = '''
import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

ANCHORS = np.array([[-0.325, -0.325], [0.325, -0.325], [0.325, 0.325], [-0.325, 0.325]])
INPUTS = ("x", "y", "vx", "vy", "x_ref", "y_ref", "vx_ref", "vy_ref", "ax_ref", "ay_ref")


class UserPD(Fmi2Slave):
    """A user's controller: Cartesian PD on the winches' reflected inertia, gains from a horizon,
    1 N of pretension, torques by the pseudo-inverse (no bounds)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.horizon = 0.05
        self.register_variable(Real("horizon", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        for name in INPUTS:
            setattr(self, name, 0.2165 if name in ("y", "y_ref") else 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        self.tau = [0.0] * 4
        for i in range(4):
            self.register_variable(Real(f"tau[{i + 1}]", causality=Fmi2Causality.output,
                                        getter=lambda i=i: self.tau[i]))

    def do_step(self, t, h):
        self.tau = list(user_torques(self.horizon, *(getattr(self, n) for n in INPUTS)))
        return True


def user_torques(horizon, x, y, vx, vy, x_ref, y_ref, vx_ref, vy_ref, ax_ref, ay_ref):
    towards = ANCHORS - [x, y]
    S = (towards / np.linalg.norm(towards, axis=1)[:, None]).T
    kp, kd = 10 / (3 * horizon ** 2), 10 / (4 * horizon)
    a = np.array([ax_ref + kp * (x_ref - x) + kd * (vx_ref - vx), ay_ref + kp * (y_ref - y) + kd * (vy_ref - vy)])
    force = (0.01 * np.eye(2) + 8.0 * S @ S.T) @ a
    return 0.01 * (1.0 + np.linalg.pinv(S) @ force)
'''


def test_a_users_controller_fmu_replaces_ours_by_one_source(ncgpc_ssp, tmp_path):
    script = tmp_path / "user_pd.py"
    script.write_text(USER_CONTROLLER)
    fmu = FmuBuilder.build_FMU(script, dest=tmp_path / "UserPD.fmu")
    folder = unpack(ncgpc_ssp, tmp_path / "system")
    ssd = folder / "SystemStructure.ssd"
    text = ssd.read_text()
    assert text.count('source="resources/paperA_NCGPC.fmu"') == 1
    ssd.write_text(text.replace('source="resources/paperA_NCGPC.fmu"', 'source="resources/UserPD.fmu"'))
    (folder / "resources" / "UserPD.fmu").write_bytes(fmu.read_bytes())
    run = cli("run", folder, "--stop-time", "0.5", "--out", tmp_path / "run", "--no-plots")
    assert run.returncode == 0, run.stderr
    result = read_csv(tmp_path / "run" / "results.csv")
    namespace = {}
    exec(USER_CONTROLLER, namespace)
    # the torque recorded at t_k is the user's law on the inputs of t_(k-1): the FMU outputs after its step
    names = ("plant.x", "plant.y", "plant.vx", "plant.vy", "trajectory.x_ref", "trajectory.y_ref",
             "trajectory.vx_ref", "trajectory.vy_ref", "trajectory.ax_ref", "trajectory.ay_ref")
    recorded = np.column_stack([result[f"controller.tau[{i}]"] for i in range(1, 5)])
    for k in (1, 100, 499):
        expected = namespace["user_torques"](0.01, *(result[n][k - 1] for n in names))   # the SSD's horizon
        assert np.allclose(recorded[k], expected, rtol=0, atol=1e-12), k
    error = math.hypot(result["plant.x"][-1] - result["trajectory.x_ref"][-1],
                       result["plant.y"][-1] - result["trajectory.y_ref"][-1])
    assert error < 5e-3                     # and it tracks the circle: the loop is closed through it
