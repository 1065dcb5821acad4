"""Programs outside the reachable workspace fail naming block, line and pose (API and CLI)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from contourfeed.errors import KinematicsError
from contourfeed.nc import interpret
from contourfeed.planning.optimize import optimize_program
from tests.conftest import REPO

PROGRAM = "G21 G90 G64\nG0 X0 Y0 Z0\nG1 X100 F3000\nG1 X2000 Y0\nM2\n"


def test_api_names_block_line_and_pose() -> None:
    with pytest.raises(KinematicsError) as caught:
        optimize_program(interpret(PROGRAM, filename="far.ngc"), "hexaglide")
    error = caught.value
    assert error.location is not None and error.location.line == 4 and error.location.col == 1
    assert "block 2" in error.message and "line 4" in error.message
    assert "pose (x, y, z) = (" in error.message and "unreachable" in error.message


def test_cli_exit_2_with_location_and_no_report(tmp_path) -> None:  # noqa: ANN001
    program = tmp_path / "far.ngc"
    program.write_text(PROGRAM)
    report = tmp_path / "far.json"
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    done = subprocess.run([sys.executable, "-m", "contourfeed", "optimize", str(program), "--machine", "hexaglide",
                           "--report", str(report)], capture_output=True, text=True, env=env, check=False)
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith(f"{program}:4:1: error: block 2, line 4, s = ")
    assert "pose (x, y, z)" in done.stderr and "Traceback" not in done.stderr
    assert not report.exists()
    assert list(tmp_path.iterdir()) == [program]


def test_cli_writes_the_report_once(tmp_path) -> None:  # noqa: ANN001
    import json

    program = tmp_path / "ok.ngc"
    program.write_text("G21 G90 G64 P0.05\nG1 X0 Y0 F3000\nG1 X20\nG1 Y20\nG4 P0.5\nG0 X0\nM2\n")
    report = tmp_path / "ok.json"
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    command = [sys.executable, "-m", "contourfeed", "optimize", str(program), "--machine", "hexaglide",
               "--report", str(report), "--quiet"]
    done = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    assert done.returncode == 0, done.stderr
    data = json.loads(report.read_text())
    for key in ("program", "machine", "blocks", "grid_points", "duration_s", "feed_duration_s", "block_durations"):
        assert key in data
    assert set(data["timing"]) >= {"total_s", "parse_s", "path_s", "grid_s", "dynamics_s", "solve_s"}
    assert data["blocks"] == 4 and data["machine"] == "hexaglide"
    assert [b["line"] for b in data["block_durations"]] == [2, 3, 4, 6, 5]
    assert sum(b["duration_s"] for b in data["block_durations"]) == pytest.approx(data["duration_s"], rel=1e-12)
    again = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    assert again.returncode == 2 and "file exists" in again.stderr
    assert json.loads(report.read_text()) == data


def test_near_singular_pose_names_block_line_and_pose() -> None:
    # With a condition bound below the Hexaglide's value at the working-volume centre every
    # pose counts as near-singular: the first sample of the first moving block is named.
    text = "G21 G90\nG1 X0 Y0 Z0 F3000\nG1 X10\nM2\n"
    with pytest.raises(KinematicsError) as caught:
        optimize_program(interpret(text, filename="sing.ngc"), "hexaglide", jacobian_condition_limit=1.0)
    error = caught.value
    assert "near-singular" in error.message and "block 1, line 3" in error.message
    assert error.location is not None and (error.location.file, error.location.line, error.location.col) == ("sing.ngc", 3, 1)


def test_infeasible_feed_is_a_status_with_the_place_and_a_cli_error(tmp_path) -> None:  # noqa: ANN001
    from contourfeed.errors import InfeasibleError

    # TCP at z = -0.4 m: reachable, but gravity alone needs more than the sliders' 1500 N.
    text = "G21 G90\nG1 X0 F3000\nG1 X20\nG1 Y20\nM2\n"
    result = optimize_program(interpret(text, filename="inf.ngc"), "hexaglide", origin=(0.0, 0.0, -0.4))
    assert result.status == "infeasible" and not result.success
    assert result.location is not None and result.location.line == 3 and result.location.col == 1
    assert "block 1 (line, line 3)" in result.message and "s = 0 m" in result.message
    assert np.all(np.isfinite(result.profile.sd))
    with pytest.raises(InfeasibleError):
        result.raise_for_status()
    program = tmp_path / "inf.ngc"
    program.write_text(text)
    report = tmp_path / "inf.json"
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    done = subprocess.run([sys.executable, "-m", "contourfeed", "optimize", str(program), "--origin", "0,0,-400",
                           "--report", str(report)], capture_output=True, text=True, env=env, check=False)
    assert done.returncode == 2 and done.stderr.startswith(f"{program}:3:1: error: no feasible feed: block 1")
    assert not report.exists()
