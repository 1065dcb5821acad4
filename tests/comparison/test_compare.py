"""The comparison: the frictionless gantry (methods coincide), limits shown when exceeded, the CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from contourfeed.comparison import METHODS, compare_program
from contourfeed.conventional import ToolLimits
from tests.conftest import REPO

FRICTIONLESS = REPO / "tests" / "data" / "cartesian_frictionless.toml"
PAPER = REPO / "examples" / "paper_path.ngc"


@pytest.fixture(scope="module")
def gantry():  # noqa: ANN201 - Comparison
    return compare_program(PAPER, str(FRICTIONLESS))


def test_frictionless_gantry_model_based_equals_conventional_actuator(gantry) -> None:  # noqa: ANN001
    # J = I and constant masses: the derived constant actuator accelerations are the force
    # limits over the moving masses, the same set of motions as the model's force rows.
    model = gantry.methods["model_based"].duration
    actuator = gantry.methods["conventional_actuator"].duration
    assert abs(actuator - model) / model < 0.01
    assert abs(actuator - model) / model < 1e-6  # in fact the same problem
    assert set(gantry.methods) == set(METHODS)
    for m in gantry.methods.values():
        assert m.within_limits, (m.name, m.max_utilization)
    # the classical profiles are slower than the time-optimal ones under the same limits
    assert gantry.methods["trapezoid_tool"].duration > gantry.methods["conventional_tool"].duration
    assert gantry.methods["sin2_tool"].duration > gantry.methods["trapezoid_tool"].duration


def test_report_ratios_and_feed_blocks(gantry) -> None:  # noqa: ANN001
    report = json.loads(json.dumps(gantry.report()))  # valid JSON
    methods = report["methods"]
    ref = methods["model_based"]
    for name, entry in methods.items():
        assert entry["model_based_speedup"] == pytest.approx(entry["duration_s"] / ref["duration_s"], rel=1e-12)
        assert entry["feed_duration_s"] < entry["duration_s"]
        assert entry["executed_duration_s"] == pytest.approx(entry["duration_s"], rel=1e-3)
        blocks = entry["block_durations"]
        assert sum(b["duration_s"] for b in blocks) == pytest.approx(entry["duration_s"], rel=1e-6)
        feed = sum(b["duration_s"] for b in blocks if b["kind"] in ("line", "arc"))
        assert entry["feed_duration_s"] == pytest.approx(feed, rel=1e-12)
    assert ref["duration_s"] == pytest.approx(report["optimization"]["duration_s"], rel=1e-6)


def test_unsafe_constant_limits_are_shown_exceeding() -> None:
    # Ten times the safe tool-space acceleration: the comparison must show the excess.
    from contourfeed.machines import load_machine

    machine = load_machine(str(FRICTIONLESS))
    nan = np.full(6, np.nan)
    tool = ToolLimits(np.array([0.5, 0.5, 0.4, 0, 0, 0]), np.array([100.0, 100.0, 100.0, 0, 0, 0]), "test", "XYZ",
                      nan, nan, nan)
    comparison = compare_program(PAPER, machine, tool=tool, methods=("model_based", "conventional_tool"))
    bad = comparison.methods["conventional_tool"]
    assert not bad.within_limits
    assert bad.max_utilization["actuator_force"] > 5.0
    assert "EXCEEDS actuator_force" in comparison.table()
    assert comparison.report()["methods"]["conventional_tool"]["within_limits"] is False
    assert bad.duration < comparison.methods["model_based"].duration  # faster, by breaking the limits


def _run(*args: str, cwd) -> subprocess.CompletedProcess:  # noqa: ANN001
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    return subprocess.run([sys.executable, "-m", "contourfeed", *args], capture_output=True, text=True, env=env,
                          cwd=cwd, check=False)


def test_cli_compare_writes_json_and_html(tmp_path) -> None:  # noqa: ANN001
    done = _run("compare", str(PAPER), "--machine", str(FRICTIONLESS), "--report", "r.json", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    for name in METHODS:
        assert name in done.stdout
    report = json.loads((tmp_path / "r.json").read_text())
    assert set(report["methods"]) == set(METHODS)
    again = _run("compare", str(PAPER), "--machine", str(FRICTIONLESS), "--report", "r.json", cwd=tmp_path)
    assert again.returncode == 2 and "file exists" in again.stderr
    page = _run("compare", str(PAPER), "--machine", str(FRICTIONLESS), "--report", "r.html", "-q", cwd=tmp_path)
    assert page.returncode == 0, page.stderr
    text = (tmp_path / "r.html").read_text()
    assert text.count("data:image/png;base64,") == 2
    assert "http://" not in text and "https://" not in text
