"""Sweeps on dask.distributed: the shipped Table 4 Monte Carlo (20 runs here; the 200-sample one is run
by ``cdpr-cosim sweep sweeps/paperA_table4_montecarlo.toml``), runs equal to direct runs, resuming,
grids, and bad input refused before any run."""
import csv
import json
import os
import time

import numpy as np
import pytest

from helpers.commands import cli
from orchestrator import simulate
from orchestrator.parallel import as_finished, engine
from orchestrator.results import read_csv
from orchestrator.sweep import SweepError, load_sweep, run_sweep, samples, statistics

SWEEPS = os.path.join(os.path.dirname(__file__), "..", "sweeps")
MONTE_CARLO_SAMPLES = 10


def _resolver(built):
    return lambda name: built["ssps"][name]


@pytest.fixture(scope="module")
def montecarlo(built, tmp_path_factory):
    """The shipped Table 4 Monte Carlo, cut to 10 samples (each on NCGPC and CTC), on 2 workers."""
    sweep = load_sweep(os.path.join(SWEEPS, "paperA_table4_montecarlo.toml"))
    sweep["samples"] = MONTE_CARLO_SAMPLES
    out = tmp_path_factory.mktemp("montecarlo")
    rows = run_sweep(sweep, out, _resolver(built), workers=2)
    return sweep, out, rows


@pytest.mark.slow
def test_monte_carlo_runs_every_sample_on_both_controllers(montecarlo):
    sweep, out, rows = montecarlo
    assert len(rows) == 2 * MONTE_CARLO_SAMPLES and all(r["status"] == "completed" for r in rows)
    with open(out / "summary.csv") as handle:
        table = list(csv.DictReader(handle))
    assert [t["run"] for t in table] == [r["run"] for r in rows]
    box = {p["name"]: p["range"] for p in sweep["parameters"]}
    by_system = {}
    for row in table:
        metrics = json.loads((out / "runs" / row["run"] / "metrics.json").read_text())
        assert float(row["x_rms"]) == metrics["tracking_error"]["x"]["rms"]
        assert float(row["y_max_abs"]) == metrics["tracking_error"]["y"]["max_abs"]
        assert metrics["stop_time"] == 0.3 and metrics["steps_completed"] == 300
        applied = json.loads((out / "runs" / row["run"] / "parameters.json").read_text())
        sample = applied["sample"]
        assert all(box[name][0] <= value <= box[name][1] for name, value in sample.items())
        # Table 4's relative changes applied to the plant's nominal values (paperA_plant_nominal.ssv)
        assert applied["overrides"]["plant.r"] == pytest.approx(0.01 * (1 + sample["dr"]), rel=1e-15)
        assert applied["overrides"]["plant.J[3]"] == pytest.approx(0.0008 * (1 + sample["dJ"]), rel=1e-15)
        assert applied["overrides"]["plant.A_y[1]"] == pytest.approx(-0.325 * (1 + sample["dLb"]), rel=1e-15)
        assert applied["overrides"]["plant.m"] == pytest.approx(0.01 * (1 + sample["dm"]), rel=1e-15)
        by_system.setdefault(row["system"], []).append(sample)
    # paired: the same samples for both controllers
    assert by_system["paperA_ncgpc_circle"] == by_system["paperA_ctc_circle"]


def test_monte_carlo_error_distributions_favour_ncgpc(montecarlo):
    """NCGPC's gains (T = 0.01 s: Kp = 33 333, Kd = 250) are much higher than our CTC's (1000, 60), so the
    uncertain plant moves it far less off the circle: over the same samples, every quantile is lower."""
    _, out, rows = montecarlo
    stats = json.loads((out / "statistics.json").read_text())
    assert stats == json.loads(json.dumps(statistics(rows)))
    for axis in ("x", "y"):
        ncgpc, ctc = (stats[s][f"{axis}_max_abs"] for s in ("paperA_ncgpc_circle", "paperA_ctc_circle"))
        assert ncgpc["p95"] < 0.2 * ctc["median"]
        errors = {s: np.array([r[f"{axis}_max_abs"] for r in rows if r["system"] == s]) for s in stats}
        assert ncgpc["median"] == pytest.approx(np.median(errors["paperA_ncgpc_circle"]))
        assert ctc["p95"] == pytest.approx(np.percentile(errors["paperA_ctc_circle"], 95))
        assert np.all(errors["paperA_ncgpc_circle"] < errors["paperA_ctc_circle"])   # sample by sample
    assert (out / "summary.png").stat().st_size > 10_000


def test_a_sweep_run_is_the_direct_run_with_its_overrides(montecarlo, built):
    _, out, rows = montecarlo
    run = rows[3]
    applied = json.loads((out / "runs" / run["run"] / "parameters.json").read_text())
    # the file holds every parameter as the run set it (the overrides among them) and the sweep's sample
    for name, value in applied["overrides"].items():
        component, _, variable = name.partition(".")
        assert applied["components"][component][variable] == value, name
    assert applied["components"]["controller"]["m"] == 0.01      # the controller keeps the nominal model
    assert set(applied["sample"]) == {"dr", "dJ", "dLb", "dC", "dm"}
    direct, _ = simulate(built["ssps"][run["system"]], stop_time=0.3, scheme="ordered",
                         overrides=applied["overrides"])
    swept = read_csv(out / "runs" / run["run"] / "results.csv")
    assert swept.dtype.names == direct.dtype.names
    for name in direct.dtype.names:
        assert np.array_equal(swept[name], direct[name]), name


def test_an_interrupted_sweep_resumes_with_the_unfinished_runs_only(montecarlo, built):
    sweep, out, rows = montecarlo
    runs = out / "runs"
    lost, failed = runs / rows[1]["run"], runs / rows[12]["run"]
    (lost / "metrics.json").unlink()                       # killed before its metrics were written
    metrics = json.loads((failed / "metrics.json").read_text())
    (failed / "metrics.json").write_text(json.dumps(dict(metrics, status="failed")))
    kept = {r["run"]: (runs / r["run"] / "metrics.json").stat().st_mtime_ns
            for r in rows if r["run"] not in (rows[1]["run"], rows[12]["run"])}
    time.sleep(0.01)
    again = run_sweep(sweep, out, _resolver(built), workers=1)

    def results(rows):       # what the runs computed, which the wall time is not
        return [{k: v for k, v in row.items() if k != "wall_time"} for row in rows]
    assert results(again) == results(rows)
    assert {run: (runs / run / "metrics.json").stat().st_mtime_ns for run in kept} == kept
    for folder in (lost, failed):
        assert json.loads((folder / "metrics.json").read_text())["status"] == "completed"


def test_another_sweep_is_not_resumed_into_the_same_folder(montecarlo, built):
    sweep, out, _ = montecarlo
    other = dict(sweep, seed=sweep["seed"] + 1)
    with pytest.raises(SweepError, match="holds another sweep"):
        run_sweep(other, out, _resolver(built), workers=1)


def test_samples_grid_and_random():
    grid = {"samples": None, "seed": 0, "parameters": [{"name": "a", "values": [1.0, 2.0]},
                                                       {"name": "b", "values": [10.0, 20.0, 30.0]}]}
    assert samples(grid) == [{"a": a, "b": b} for a in (1.0, 2.0) for b in (10.0, 20.0, 30.0)]
    random = {"samples": 500, "seed": 7, "parameters": [{"name": "a", "range": [0.0, 1.0]},
                                                        {"name": "b", "range": [-2.0, -1.0]}]}
    draws = samples(random)
    assert draws == samples(random) and draws != samples(dict(random, seed=8))
    values = np.array([[d["a"], d["b"]] for d in draws])
    assert values[:, 0].min() >= 0.0 and values[:, 0].max() <= 1.0 and values[:, 1].max() <= -1.0
    assert abs(values[:, 0].mean() - 0.5) < 0.05 and abs(values[:, 1].mean() + 1.5) < 0.05


def _sweep_file(tmp_path, built, body, systems=("paperA_ncgpc_circle",)):
    paths = ", ".join(json.dumps(str(built["ssps"][s])) for s in systems)
    path = tmp_path / "sweep.toml"
    path.write_text(f'[sweep]\nname = "trial"\nsystems = [{paths}]\nstop_time = 0.2\n{body}')
    return path


def test_grid_sweep_from_the_command_line(tmp_path, built):
    """The NCGPC horizon moves its error as T^2 (README): a grid over T, one worker."""
    path = _sweep_file(tmp_path, built, '[[parameters]]\nname = "horizon"\nset = ["controller.horizon"]\n'
                                        'values = [0.005, 0.02]\n')
    done = cli("sweep", path, "--workers", "1", "--out", tmp_path / "out")
    assert done.returncode == 0, done.stderr
    assert "trial: 2 of 2 runs completed" in done.stdout
    with open(tmp_path / "out" / "summary.csv") as handle:
        rows = {float(r["horizon"]): r for r in csv.DictReader(handle)}
    assert 8 < float(rows[0.02]["x_max_abs"]) / float(rows[0.005]["x_max_abs"]) < 32


def test_a_run_its_fmu_refuses_is_recorded_with_the_reason_and_the_others_complete(tmp_path, built):
    """A sample the plant refuses at initialization (m = -1 kg) has no rows: its metrics.json says why, the
    summary lists it as failed, the command names it and exits 1; the other sample runs as usual."""
    path = _sweep_file(tmp_path, built, '[[parameters]]\nname = "m"\nset = ["plant.m"]\nvalues = [0.01, -1.0]\n')
    done = cli("sweep", path, "--workers", "1", "--out", tmp_path / "out")
    assert done.returncode == 1, done.stderr
    assert "trial: 1 of 2 runs completed" in done.stdout
    refusal = "plant (paperA_PointMassCDPR.fmu): initialization refused: parameter m = -1 kg must be > 0"
    with open(tmp_path / "out" / "summary.csv") as handle:
        rows = {float(r["m"]): r for r in csv.DictReader(handle)}
    assert rows[0.01]["status"] == "completed" and float(rows[0.01]["x_max_abs"]) < 1e-3
    assert rows[-1.0]["status"] == "failed" and rows[-1.0]["x_max_abs"] == ""
    assert f"failed {rows[-1.0]['run']}: {refusal}" in done.stdout
    recorded = json.loads((tmp_path / "out" / "runs" / rows[-1.0]["run"] / "metrics.json").read_text())
    assert recorded == {"status": "failed", "error": refusal, "tracking_error": {}}


@pytest.mark.parametrize("body, message", [
    ('[[parameters]]\nname = "dm"\nrelative = ["plant.mass"]\nvalues = [0.1]\n',
     "parameter 'dm': plant.mass is not a variable of paperA_PointMassCDPR.fmu"),
    ('[[parameters]]\nname = "dm"\nrelative = ["plnat.m"]\nvalues = [0.1]\n',
     "parameter 'dm': plnat.m names no component of system 'paperA_ncgpc_circle' (trajectory, controller, plant)"),
    ('[[parameters]]\nname = "x"\nset = ["plant.x"]\nvalues = [0.1]\n',
     "parameter 'x': plant.x is not a parameter (its causality is output)"),
    ('samples = 5\n[[parameters]]\nname = "dm"\nrelative = ["plant.m"]\nrange = [0.2, 0.1]\n',
     "parameters[0] ('dm').range = [0.2, 0.1] must be [low, high] with low < high"),
    ('[[parameters]]\nname = "dm"\nrelative = ["plant.m"]\nrange = [0.0, 0.1]\n',
     "parameters[0] ('dm').values = None must be a list of numbers"),
    ('[[parameters]]\nname = "dm"\nrelative = ["plant.m"]\nset = ["plant.m"]\nvalues = [0.1]\n',
     "parameters[0] ('dm') needs exactly one of set"),
    ('', "[[parameters]] is missing"),
])
def test_bad_sweeps_are_refused_naming_the_culprit_before_any_run(tmp_path, built, body, message):
    path = _sweep_file(tmp_path, built, body)
    done = cli("sweep", path, "--workers", "1", "--out", tmp_path / "out")
    assert done.returncode == 1
    assert f"error: {path}: " in done.stderr and message in done.stderr
    assert not (tmp_path / "out").exists()


def test_unknown_system_is_refused(tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text('[sweep]\nsystems = ["paperZ_circle"]\n[[parameters]]\nname = "h"\n'
                    'set = ["controller.horizon"]\nvalues = [0.01]\n')
    done = cli("sweep", path, "--out", tmp_path / "out")
    assert done.returncode == 1
    assert f"{path}: sweep.systems: paperZ_circle: no such file, and not a shipped system" in done.stderr


def test_a_scheduler_that_does_not_answer_is_refused_quickly(tmp_path, built):
    path = _sweep_file(tmp_path, built, '[[parameters]]\nname = "h"\nset = ["controller.horizon"]\n'
                                        'values = [0.01]\n')
    start = time.monotonic()
    done = cli("sweep", path, "--scheduler", "tcp://127.0.0.1:9", "--out", tmp_path / "out")
    assert done.returncode == 1
    assert "--scheduler tcp://127.0.0.1:9: no dask scheduler answered within 5 s" in done.stderr
    assert time.monotonic() - start < 60
    assert not (tmp_path / "out").exists()


def test_shipped_sweeps_are_valid():
    for name in ("paperA_table4_montecarlo", "paperA_horizons"):
        sweep = load_sweep(os.path.join(SWEEPS, f"{name}.toml"))
        assert sweep["name"] == name
    montecarlo = load_sweep(os.path.join(SWEEPS, "paperA_table4_montecarlo.toml"))
    assert montecarlo["samples"] == 200 and montecarlo["options"]["stop_time"] == 0.3
    assert {p["name"]: p["range"] for p in montecarlo["parameters"]} == {
        "dr": [0.0, 0.05], "dJ": [-0.1, 0.0], "dLb": [-0.05, 0.1], "dC": [0.0, 0.1], "dm": [0.0, 0.2]}
    assert [len(p["variables"]) for p in montecarlo["parameters"]] == [1, 4, 8, 4, 1]


def _kill_own_worker(run_id):
    os._exit(1)


def test_a_run_that_kills_its_workers_is_one_clear_error_naming_it():
    import dask

    with (dask.config.set({"distributed.scheduler.allowed-failures": 0}), engine(workers=1) as client,
          pytest.raises(SweepError) as refused):
        list(as_finished(client, _kill_own_worker, [("0007",)], "killer"))
    assert str(refused.value) == ("killer: run 0007 killed every worker it ran on, 0 runs left unfinished; "
                                  "what finished is kept, and the same command resumes the rest")
