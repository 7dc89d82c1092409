"""``cdpr-cosim reproduce`` on paper A (a 4-sample Monte Carlo): every number of the report's tables that
names a file is the value in that file (a run's metrics.json, the Monte Carlo's statistics.json), the
computed ones agree with the runs' results, and the HTML carries the same tables and figures."""
import json
import re

import numpy as np
import pytest
from PIL import Image

from helpers.commands import cli
from orchestrator.results import read_csv
from orchestrator.studies.report import lookup

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    done = cli("reproduce", "--paper", "A", "--montecarlo-samples", "4", "--workers", "2", "--out", out)
    assert done.returncode == 0, done.stderr
    return out


def _rows(markdown):
    """The rows of the report's number tables: (quantity, paper, ours, source, note)."""
    rows = []
    for line in markdown.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if line.startswith("| ") and len(cells) == 5 and cells[0] != "quantity":
            rows.append(cells)
    return rows


def test_every_number_from_a_file_is_the_value_in_that_file(report):
    rows = _rows((report / "report.md").read_text())
    sourced = [r for r in rows if re.match(r"[\w/.+-]+\.json: ", r[3])]
    assert len(sourced) >= 35
    for quantity, _, ours, source, _ in sourced:
        file, _, rest = source.partition(": ")
        path, _, scale = rest.partition(" x ")
        value = json.loads((report / file).read_text())
        for key in path.split("/"):
            value = value[key]
        assert ours == f"{value * float(scale or 1):.4g}", quantity
    # the headline ones, by name: paper A's least-squares averages beside ours
    by_quantity = {r[0]: r for r in rows}
    metrics = json.loads((report / "runs/A/ncgpc/metrics.json").read_text())
    assert by_quantity["NCGPC: RMS x error 0-0.3 s (cm)"][1:3] == [
        "0.04", f"{metrics['tracking_error']['x']['intervals']['0-0.3']['rms'] * 100:.4g}"]
    assert by_quantity["torque saturation from (s)"][2] == f"{metrics['first_saturation_time']:.4g}"
    stats = json.loads((report / "montecarlo/statistics.json").read_text())
    assert stats["paperA_ncgpc_circle"]["completed"] == 4
    assert by_quantity["paperA_ctc_circle: y_max_abs p95 (cm)"][2] == \
        f"{stats['paperA_ctc_circle']['y_max_abs']['p95'] * 100:.4g}"
    assert lookup(report, "runs/A/ctc/metrics.json: tension/min x 2") == 2 * json.loads(
        (report / "runs/A/ctc/metrics.json").read_text())["tension"]["min"]


def test_computed_numbers_agree_with_the_runs(report):
    rows = {r[0]: r for r in _rows((report / "report.md").read_text())}
    assert rows["largest difference NCGPC vs CTC with NCGPC's gains (m)"][2] == "0"
    result = read_csv(report / "runs/A/ctc_Lb-5/results.csv")
    at = int(np.argmin(np.abs(result["time"] - 0.25)))
    assert rows["CTC, Table 4 Lb-5: y error at t = 0.25 s (cm)"][2] == \
        f"{(result['trajectory.y_ref'][at] - result['plant.y'][at]) * 100:.4g}"
    better = float(rows["Table 4 Lb+10: NCGPC better than CTC, RMS x 0-0.3 s (%)"][2])
    assert 80.0 < better < 100.0
    assert rows["x error at t = 4 s (cm), NCGPC / CTC"][2] == "—"
    assert "cannot be reproduced" in rows["x error at t = 4 s (cm), NCGPC / CTC"][4]


def test_html_report_carries_the_tables_and_figures(report):
    page = (report / "report.html").read_text()
    markdown = (report / "report.md").read_text()
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", markdown)
    assert len(figures) == 6
    for figure in figures:
        assert f'<img src="{figure}"' in page
        assert (report / figure).read_bytes().startswith(b"GIF89a" if figure.endswith(".gif") else b"\x89PNG")
    assert page.count("<tr>") == markdown.count("\n| ")     # header and body rows
    assert "Paper B" not in markdown        # --paper A only


def test_the_circle_is_animated_from_its_run_at_the_stated_speed_up(report):
    markdown = (report / "report.md").read_text()
    assert ("*NCGPC (T = 0.01 s) on the accelerating circle, drawn from runs/A/ncgpc: t = 0-1 s at 0.25x real "
            "time, 101 frames at 25 fps; cables coloured by tension*") in markdown
    gif = Image.open(report / "paperA_circle.gif")
    assert gif.n_frames == 101 and gif.info["duration"] == 40 and gif.size[0] == 360     # 1 s / (0.25 / 25 fps)
