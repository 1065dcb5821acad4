"""``contourfeed demo`` end to end: the report's claims and the data behind every figure."""

from __future__ import annotations

import base64
import csv
import json
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from contourfeed.cli import cli
from contourfeed.comparison import METHODS, TOLERANCE
from tests.conftest import REPO


@pytest.fixture(scope="module")
def demo(tmp_path_factory) -> tuple[Path, str, dict]:  # noqa: ANN001
    out = tmp_path_factory.mktemp("demo") / "out"
    result = CliRunner().invoke(cli, ["demo", "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out, result.output, json.loads((out / "report.json").read_text())


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def test_demo_prints_the_table_and_the_model_based_method_wins_within_limits(demo) -> None:  # noqa: ANN001
    _, output, report = demo
    assert "method" in output and "speed-up" in output
    methods = report["methods"]
    assert set(methods) == set(METHODS)
    ref = methods["model_based"]["duration_s"]
    for name in ("conventional_tool", "conventional_actuator", "trapezoid_tool", "sin2_tool"):
        assert methods[name]["duration_s"] > ref
        assert methods[name]["model_based_speedup"] == pytest.approx(methods[name]["duration_s"] / ref, rel=1e-12)
        assert re.search(rf"^{name}\s", output, re.MULTILINE)
    for name, entry in methods.items():
        assert entry["within_limits"], (name, entry["max_utilization"])
        assert max(entry["max_utilization"].values()) <= 1.0 + TOLERANCE
    # the model-based feed uses the limits it optimises against
    assert methods["model_based"]["max_utilization"]["actuator_force"] == pytest.approx(1.0, abs=TOLERANCE)
    # the written program (fitted polynomials) verifies and is at most 0.5 % slower than the optimum
    verification = report["optimized_program"]["verification"]
    assert verification["ok"]
    assert ref <= verification["duration_s"] <= ref * 1.005 + 1e-9


def test_demo_feed_blocks_are_the_paper_path(demo) -> None:  # noqa: ANN001
    _, _, report = demo
    entry = report["methods"]["model_based"]
    kinds = [b["kind"] for b in entry["block_durations"]]
    assert kinds == ["rapid", "line", "arc", "line"]
    feed = sum(b["duration_s"] for b in entry["block_durations"][1:])
    assert entry["feed_duration_s"] == pytest.approx(feed, rel=1e-12)
    assert entry["duration_s"] == pytest.approx(feed + entry["block_durations"][0]["duration_s"], rel=1e-9)


def test_feed_plot_csv(demo) -> None:  # noqa: ANN001
    out, _, report = demo
    rows = _rows(out / "feed_plot.csv")
    s = np.array([float(r["s_m"]) for r in rows])
    optimal = np.array([float(r["optimal_feed_m_per_min"]) for r in rows]) / 60.0
    boundary = np.array([float(r["boundary_feed_m_per_min"]) for r in rows]) / 60.0
    top = np.array([float(r["max_velocity_m_per_min"]) for r in rows]) / 60.0
    lines = np.array([int(r["line"]) for r in rows])
    # time from the data: v = sd^2 linear per interval, dt = 2 ds / (sd0 + sd1)
    s0, s1, f0, f1 = s[0::2], s[1::2], optimal[0::2], optimal[1::2]
    time = np.sum(2.0 * (s1 - s0) / (f0 + f1))
    assert time == pytest.approx(report["methods"]["model_based"]["duration_s"], rel=1e-9)
    assert np.all(optimal <= top * (1 + 1e-9) + 1e-12)
    assert optimal[0] == 0.0 and optimal[-1] == 0.0
    rapid_end = np.flatnonzero(np.diff(lines) != 0)[0]
    assert optimal[rapid_end] == pytest.approx(0.0, abs=1e-12)  # the rapid ends at rest
    # along the -X line (N4) the boundary feed is the actuator speed limit along X: 90 m/min
    along_x = boundary[lines == 4]
    assert np.median(along_x) * 60.0 == pytest.approx(90.0, rel=0.02)


def test_comparison_csv(demo) -> None:  # noqa: ANN001
    out, _, report = demo
    rows = _rows(out / "comparison.csv")
    by_method: dict[str, list[tuple[float, float, float]]] = {}
    for r in rows:
        by_method.setdefault(r["method"], []).append((float(r["t_s"]), float(r["s_m"]), float(r["feed_m_per_min"])))
    assert set(by_method) == set(METHODS)
    length = report["optimization"]["path_length_m"]
    for name, samples in by_method.items():
        t, s, f = (np.array(v) for v in zip(*samples))
        assert np.all(np.diff(t) > 0) and np.all(np.diff(s) >= 0)
        assert t[-1] == pytest.approx(report["methods"][name]["executed_duration_s"], rel=1e-9)
        assert s[-1] == pytest.approx(length, rel=1e-12)
        # the path length from the feed samples (trapezoidal rule over the servo steps)
        assert np.trapezoid(f / 60.0, t) == pytest.approx(length, rel=5e-3)
        # no method exceeds the programmed feed (200 m/min) on the feed blocks
        assert f.max() <= 200.0 * (1 + 1e-9)


def test_polar_and_accel_map_csv(demo) -> None:  # noqa: ANN001
    out, _, _ = demo
    rows = _rows(out / "polar_yz.csv")
    angle = np.array([float(r["angle_deg"]) for r in rows])
    feed = np.array([float(r["feed_m_per_min"]) for r in rows])
    along_y = feed[np.argmin(np.abs(angle - 0.0))]
    assert along_y == pytest.approx(298.0, rel=0.02)  # ../shared/hexaglide.md: about 298 m/min along Y
    conventional = np.array([float(r["conventional_m_per_min"]) for r in rows])
    assert np.all(conventional <= feed + 1e-9)  # the safe constants never promise more than the model
    grid = _rows(out / "accel_map_py_yz.csv")
    keys = list(grid[0])
    values = {(float(r[keys[0]]), float(r[keys[1]])): r[keys[2]] for r in grid}
    centre = float(values[(0.0, -1000.0)])
    assert centre == pytest.approx(12.4, rel=0.02)  # about 12.4 m/s^2 at the centre
    finite = [float(v) for v in values.values() if v not in ("", "nan")]
    # hexaglide.md quotes "about 26"; this model gives 22.88 m/s^2 on the demo's 91 x 91 grid
    # (22.94 on the accel-map default grid, tests/analysis): recorded, 0.1 %
    assert max(finite) == pytest.approx(22.879, rel=1e-3)
    assert min(finite) == pytest.approx(0.0, abs=0.5)


def test_html_report_is_self_contained(demo) -> None:  # noqa: ANN001
    out, _, _ = demo
    text = (out / "report.html").read_text()
    images = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', text)
    assert len(images) == 5
    for data in images:
        assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"
    assert not re.search(r'(src|href)="(?!data:)', text)
    # outside the embedded images (whose base64 may spell anything, "http" included)
    markup = re.sub(r'base64,[A-Za-z0-9+/=]+', "base64,", text)
    assert "<script" not in markup and "<link" not in markup and "http" not in markup.replace("http-equiv", "")
    for name in METHODS:
        assert name in text


def test_demo_refuses_a_used_folder_without_force(demo) -> None:  # noqa: ANN001
    out, _, _ = demo
    result = CliRunner().invoke(cli, ["demo", "--out", str(out)])
    assert result.exit_code == 2
    assert "--force" in result.output


def test_packaged_program_is_the_example() -> None:
    from contourfeed.report.demo import paper_program_text

    assert paper_program_text() == (REPO / "examples" / "paper_path.ngc").read_text()


def test_smoothness_table_and_forces(demo) -> None:  # noqa: ANN001
    out, _, _ = demo
    report = json.loads((out / "report.json").read_text())
    table = _rows(out / "smoothness.csv")
    rows = report["smoothness"]["rows"]
    assert len(table) == len(rows) == 10
    for row, line in zip(rows, table):
        assert float(line["duration_s"]) == row["duration_s"]
    assert rows[0]["jerk"] is None and rows[0]["force_rate"] is None
    assert rows[0]["duration_s"] == report["methods"]["model_based"]["duration_s"]
    forces = _rows(out / "forces_smoothness.csv")
    curves = {}
    for method in ("unlimited", "limited"):
        t = np.array([float(r["t_s"]) for r in forces if r["method"] == method])
        tau = np.array([[float(v) for k, v in r.items() if k.startswith("tau_")] for r in forces if r["method"] == method])
        curves[method] = (t, tau)
    # the optimum without limits: the force rows hold at the grid points (1500 N), and it uses them
    tau = curves["unlimited"][1]
    assert 1500.0 * (1 - 1e-6) <= np.abs(tau).max() <= 1500.0 * (1 + 1e-9)
    # the output under 500 m/s^3 and 3e5 N/s, executed at 0.1 ms: within the force limit (as
    # verify judges it), and between any two steps the force changes at most at the force-rate
    # limit, but where Coulomb friction reverses (2 x 100 N)
    t, tau = curves["limited"]
    assert 1500.0 * (1 - 1e-3) <= np.abs(tau).max() <= 1500.0 * 1.001
    change = np.abs(np.diff(tau, axis=0))
    reversal = np.abs(change - 200.0) < 3e5 * np.diff(t)[:, None] * 1.001 + 1e-6
    allowed = 3e5 * np.diff(t)[:, None] * 1.001 + 1e-6
    assert np.all((change <= allowed) | reversal)
    assert 1 <= reversal.sum() <= 40
