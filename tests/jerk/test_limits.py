"""Jerk and force-rate limits: definition files, the CLI, high limits, infeasible limits."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from contourfeed.errors import InfeasibleError, MachineDefinitionError
from contourfeed.machines import load_machine
from contourfeed.planning.optimize import optimize_program
from tests.conftest import REPO

PAPER = REPO / "examples" / "paper_path.ngc"
CARTESIAN = REPO / "tests" / "data" / "cartesian_frictionless.toml"


@pytest.fixture(scope="module")
def today():
    return optimize_program(PAPER, "hexaglide")


def test_without_limits_nothing_changes(today) -> None:
    assert today.third_order is None and "third_order" not in today.report()
    assert "third_order_s" not in today.timing


def test_very_high_limits_return_todays_optimum(today) -> None:
    high = optimize_program(PAPER, "hexaglide", jerk=1e12, force_rate=1e15)
    assert high.third_order["unchanged"] is True
    # the two curvature jumps became transitions sized for the limit (8 F^3 dk / J = 3e-9 m),
    # but as long as the written digits need (transition_floor: 1.4 um at F200000 mm/min)
    from contourfeed.path.corners import transition_floor

    transitions = high.report()["third_order"]["curvature_joins"]["transitions"]
    assert len(transitions) == 2
    floor = transition_floor(200.0 / 60.0, 1e12)
    assert floor == pytest.approx(1.4e-6, rel=0.02)
    assert all(t["s_end_m"] - t["s_start_m"] == pytest.approx(2 * floor, rel=1e-9) for t in transitions)
    assert abs(high.duration - today.duration) <= 1e-6 * today.duration
    assert high.status == today.status


def test_limits_slow_the_feed_and_hold(today) -> None:
    result = optimize_program(PAPER, "hexaglide", jerk=500.0, force_rate=3e5)
    third = result.third_order
    assert result.success and not third["unchanged"]
    assert today.duration < result.duration < 1.5 * today.duration
    assert third["max_utilization"] <= 1.0 + 1e-12
    # the gap is bounded by the second-order optimum on the same path (a relaxation; here the
    # path with the two curvature transitions), weakened by its own gap
    second = third["second_order_duration_s"]
    assert today.duration < second < today.duration * (1 + 1e-3)
    gap, total = result.profile.optimality_gap, result.profile.duration
    assert 1 - second / total <= gap <= 1 - second * (1 - 1e-5) / total  # its own gap: about 1e-6
    # the Coulomb steps: every slider starts and stops (100 N each), reversals step by 200 N
    steps = third["coulomb_steps"]
    assert {abs(x["step_N"]) for x in steps} <= {100.0, 200.0}
    assert sum(1 for x in steps if x["grid_point"] == 0) == 6


def test_definition_file_limits(tmp_path: Path) -> None:
    text = CARTESIAN.read_text() + "\n[limits]\njerk = [300.0, 400.0, 500.0, 90.0, 180.0, 360.0]\nforce_rate = 2e5\n"
    path = tmp_path / "m.toml"
    path.write_text(text)
    machine = load_machine(str(path))
    assert np.allclose(machine.limits.jerk, [300, 400, 500, math.pi / 2, math.pi, 2 * math.pi])
    assert np.array_equal(machine.limits.force_rate, [2e5, 2e5, 2e5])
    three = tmp_path / "three.toml"
    three.write_text(CARTESIAN.read_text() + "\n[limits]\njerk = 250.0\n")
    assert np.array_equal(load_machine(str(three)).limits.jerk, [250, 250, 250, np.inf, np.inf, np.inf])
    bad = tmp_path / "bad.toml"
    bad.write_text(CARTESIAN.read_text() + "\n[limits]\njerk = [1.0, -2.0, 3.0]\n")
    with pytest.raises(MachineDefinitionError, match="must be positive") as error:
        load_machine(str(bad))
    assert "limits.jerk" in str(error.value.key)


def test_the_machine_files_limits_equal_the_arguments(tmp_path: Path) -> None:
    path = tmp_path / "m.toml"
    path.write_text(CARTESIAN.read_text() + "\n[limits]\njerk = 200.0\nforce_rate = 5e4\n")
    program = "G21 G90 G64 P0\nG1 X0 Y0 F30000\nG1 X40\nG3 X60 Y20 I0 J20\nM2\n"
    from contourfeed.nc import interpret

    prog = interpret(program, filename="p.ngc")
    by_file = optimize_program(prog, str(path), origin=(0, 0, 0))
    by_args = optimize_program(prog, str(CARTESIAN), origin=(0, 0, 0), jerk=200.0, force_rate=5e4)
    assert by_file.duration == by_args.duration and not by_file.third_order["unchanged"]


def test_an_unreachable_limit_is_infeasible_with_the_place() -> None:
    result = optimize_program(PAPER, "hexaglide", jerk=1e-9)
    assert result.status == "infeasible"
    assert result.profile.location is not None and result.profile.location.row.startswith("jerk[")
    with pytest.raises(InfeasibleError, match=r"jerk\[.\]"):
        result.raise_for_status()


def _cli(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    return subprocess.run([sys.executable, "-m", "contourfeed", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, check=False, timeout=300)


def test_cli_options_and_errors(tmp_path: Path) -> None:
    report = tmp_path / "r.json"
    done = _cli(["optimize", str(PAPER), "--jerk", "500", "--force-rate", "300000", "--report", str(report)], tmp_path)
    assert done.returncode == 0, done.stderr
    third = json.loads(report.read_text())["third_order"]
    assert third["jerk_limit"] == [500.0, 500.0, 500.0, None, None, None]
    assert third["force_rate_limit"] == [300000.0] * 6
    for args, message in ((["--jerk", "5,a"], "--jerk '5,a'"), (["--jerk", "1,2"], "--jerk '1,2'"),
                          (["--force-rate", "1,2"], "force rate: expected 1 or 6 positive values (N/s), one per "
                                                    "actuator of hexaglide (slider 1,"),
                          (["--force-rate", "1,2"], "from --force-rate or limits.force_rate; got [1.0, 2.0]"),
                          (["--force-rate", "-3"], "--force-rate '-3'")):
        out = tmp_path / "out.ngc"
        bad = _cli(["optimize", str(PAPER), *args, "-o", str(out)], tmp_path)
        assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "error: " in bad.stderr, bad.stderr
        assert message in bad.stderr and "Traceback" not in bad.stderr and not out.exists()
