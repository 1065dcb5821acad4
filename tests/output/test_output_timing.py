"""``optimize -o --report``: the output stages' times in the report's timing."""

from __future__ import annotations

import json
from pathlib import Path

from contourfeed.cli import main

PROGRAM = "G21 G90 G64 P0.01 F3000\nG1 X20 Y0\nG1 X20 Y20\nG1 X0 Y20\nM2\n"


def test_report_timing_has_the_output_stages(tmp_path: Path) -> None:
    program = tmp_path / "part.ngc"
    program.write_text(PROGRAM)
    report = tmp_path / "r.json"
    assert main(["optimize", "-q", str(program), "-o", str(tmp_path / "out.ngc"), "--report", str(report)]) == 0
    timing = json.loads(report.read_text())["timing"]
    assert {"total_s", "solve_s", "fit_s", "write_s", "verify_s"} <= set(timing)
    assert all(timing[k] >= 0 for k in ("fit_s", "write_s", "verify_s"))

