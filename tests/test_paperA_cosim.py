"""Paper A's closed loop run through the built FMUs and SSPs, as a user runs it."""
import itertools

import numpy as np
import pytest

from helpers.commands import CIRCLE, ncgpc_as_ctc_gains
from orchestrator import simulate
from orchestrator.analyses.reference_loops import point_mass_loop
from orchestrator.results import metrics
from orchestrator.testing import assert_no_saturation, assert_tracks

SATURATION_TIME = 0.669   # s, where the circle's speed first asks for more than 10 N m


def _reference(model, horizon, delay, n_steps=1000):
    kp, kd = ncgpc_as_ctc_gains(horizon)
    return point_mass_loop(model, model, kp, kd, (0.01, 10.0), CIRCLE, (0.0, 0.2165, 0.0, 0.0), 1e-3,
                           n_steps, delay=delay)


@pytest.mark.parametrize("horizon", [0.01, 0.03])
def test_ncgpc_equals_ctc_with_matched_gains(ncgpc_ssp, ctc_ssp, horizon):
    kp, kd = ncgpc_as_ctc_gains(horizon)
    ncgpc, _ = simulate(ncgpc_ssp, overrides={"controller.horizon": horizon})
    ctc, _ = simulate(ctc_ssp, overrides={"controller.Kp[1]": kp[0], "controller.Kp[2]": kp[1],
                                          "controller.Kd[1]": kd[0], "controller.Kd[2]": kd[1]})
    assert kp[0] == pytest.approx(10 / (3 * horizon ** 2)) and kd[0] == pytest.approx(10 / (4 * horizon))
    for name in ("plant.x", "plant.y", "plant.vx", "plant.vy", "controller.tau[1]", "controller.tau[3]"):
        assert np.array_equal(ncgpc[name], ctc[name]), name
    # and the hand-tuned CTC of the shipped SSP is a different controller
    assert not np.array_equal(simulate(ctc_ssp)[0]["plant.x"], ncgpc["plant.x"])


def test_ordered_cosimulation_equals_the_in_process_loop(ncgpc_ssp, paper_a_model):
    result, info = simulate(ncgpc_ssp, scheme="ordered")
    reference = _reference(paper_a_model, 0.01, delay=0)
    assert info["scheme"] == "ordered" and len(result) == 1001
    for i, name in enumerate(("plant.x", "plant.y", "plant.vx", "plant.vy")):
        assert np.max(np.abs(result[name] - reference["state"][:, i])) <= 1e-12, name
    assert np.max(np.abs(result["controller.tau[2]"] - reference["tau"][:, 1])) <= 1e-12
    assert np.array_equal(result["controller.saturated"] > 0.5, reference["saturated"])


def test_jacobi_cosimulation_equals_the_loop_with_one_step_delay(ncgpc_ssp, paper_a_model):
    result, info = simulate(ncgpc_ssp, scheme="jacobi")
    delayed, undelayed = _reference(paper_a_model, 0.01, delay=1), _reference(paper_a_model, 0.01, delay=0)
    assert info["scheme"] == "jacobi"
    assert np.max(np.abs(result["plant.x"] - delayed["state"][:, 0])) <= 1e-12
    assert np.max(np.abs(result["plant.y"] - delayed["state"][:, 1])) <= 1e-12
    # the delay is real: it changes the trajectory measurably before saturation
    assert np.max(np.abs(result["plant.x"][:600] - undelayed["state"][:600, 0])) > 1e-7


def test_ncgpc_tracks_within_1e_4_m_until_torque_saturation(ncgpc_ssp, cosim):
    result = cosim(ncgpc_ssp)
    saturated = result["controller.saturated"] > 0.5
    first = result.metrics["first_saturation_time"]
    assert first == pytest.approx(SATURATION_TIME, abs=0.002)
    assert result["time"][np.argmax(saturated)] == first
    assert_no_saturation(result, before=first)
    with pytest.raises(AssertionError, match=f"^controller.saturated is set at t = {first:g} s"):
        assert_no_saturation(result, before=first + 1e-3)
    assert_tracks(result, within=1e-4, window=(0.0, first - 1e-3))
    before = result["time"] < first
    error = np.hypot(result["trajectory.x_ref"] - result["plant.x"], result["trajectory.y_ref"] - result["plant.y"])
    assert np.max(error[before]) < 1e-4
    # once saturated the torques sit on their bounds and the error grows past a centimetre
    assert np.max(error) > 1e-2
    torques = np.column_stack([result[f"controller.tau[{i}]"] for i in range(1, 5)])
    assert torques.min() >= 0.01 and torques.max() <= 10.0
    assert np.any(np.isclose(torques[saturated], 10.0))


def test_longer_horizon_slows_the_transient_and_grows_the_error(ncgpc_ssp):
    rms = []
    for horizon in (0.005, 0.01, 0.02, 0.05):
        result, info = simulate(ncgpc_ssp, overrides={"controller.horizon": horizon}, stop_time=0.3)
        rms.append(metrics(result, info)["tracking_error"]["y"]["rms"])
    assert all(a < b for a, b in itertools.pairwise(rms)), rms
    # the error of a computed-torque loop under a ZOH scales about as T^2 (Kp ~ 1/T^2)
    assert 10 < rms[-1] / rms[1] < 60


def test_table4_uncertain_plant_ncgpc_beats_the_hand_tuned_ctc(ncgpc_ssp, ctc_ssp):
    errors = {}
    for name, ssp in (("ncgpc", ncgpc_ssp), ("ctc", ctc_ssp)):
        for variant in ("Lb-5", "Lb+10"):
            result, info = simulate(ssp, ssv=[("plant", f"resources/paperA_plant_table4_{variant}.ssv")],
                                    stop_time=0.3)
            assert result["time"][-1] == pytest.approx(0.3)
            errors[name, variant] = metrics(result, info)["tracking_error"]["y"]["rms"]
    nominal, info = simulate(ncgpc_ssp, stop_time=0.3)
    nominal_rms = metrics(nominal, info)["tracking_error"]["y"]["rms"]
    for variant in ("Lb-5", "Lb+10"):
        assert errors["ncgpc", variant] > 2 * nominal_rms          # the uncertainty is felt
        assert errors["ncgpc", variant] < 0.2 * errors["ctc", variant]   # > 80 % better, paper: ~90 %
