"""A program with a G5.2 NURBS through the whole pipeline: build_path, optimize, the written
G5.2/G5.3 blocks (the same curve, exactly), verify, rs274 reading the output, and the CLI.

References: the recorded optimum of examples/nurbs_path.ngc (0.75094 s on the Hexaglide with
the default grid, relative tolerance 1e-3: grid and solver changes move it by less), the biarc
version of the same program (LinuxCNC's task motions, within 0.5 %), the exact curve the
written Bezier pieces must reproduce (1e-9 m), and LinuxCNC's rs274."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from contourfeed.nc import interpret, interpret_file
from contourfeed.nc.rs274_frontend import run_rs274
from contourfeed.path import build_path, classify_joins, smooth_corners
from contourfeed.path.corners import DEFAULT_BLEND_TOLERANCE
from tests.conftest import REPO, run_cli as _cli

PROGRAM = REPO / "examples" / "nurbs_path.ngc"
RECORDED_DURATION = 0.75094  # s, optimum on the hexaglide, default options


@pytest.fixture(scope="module")
def emitted(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    from contourfeed.output.emit import emit_program
    from contourfeed.planning.optimize import optimize_program

    folder = tmp_path_factory.mktemp("nurbs")
    result = optimize_program(PROGRAM).raise_for_status()
    out = folder / "nurbs_cf.ngc"
    return result, emit_program(result, out), out


def test_path_has_one_exact_nurbs_with_smooth_joins() -> None:
    path = build_path(interpret_file(PROGRAM))
    assert [s.kind for s in path.segments] == ["rapid", "line", "nurbs", "line"]
    joins = classify_joins(path)
    # the curve leaves tangent to -X (first control leg) and ends along (-1, -2): a corner
    # into the last line (-X), which G64 smooths with a blend (within 0.02 mm)
    assert joins[1].kind in ("smooth", "c2") and joins[1].angle < 1e-9
    assert joins[2].kind == "corner"
    np.testing.assert_allclose(path.end_tangent[2, :2], np.array([-0.5, -1.0]) / np.sqrt(1.25), atol=1e-12)
    smoothed = smooth_corners(path, DEFAULT_BLEND_TOLERANCE)
    assert [s.kind for s in smoothed.segments] == ["rapid", "line", "nurbs", "blend", "line"]
    assert all(j.kind != "corner" for j in classify_joins(smoothed)[1:])
    # the trimmed NURBS is the same curve up to the trim point
    nurbs, trimmed = path.segments[2], smoothed.segments[2]
    s = np.linspace(0.0, trimmed.length, 7)
    np.testing.assert_allclose(trimmed.evaluate(s)[0], nurbs.evaluate(s)[0], atol=1e-12)


def test_optimum_is_the_recorded_one_and_close_to_the_biarcs(emitted) -> None:  # noqa: ANN001
    from contourfeed.planning.optimize import optimize_program

    result, _, _ = emitted
    assert result.duration == pytest.approx(RECORDED_DURATION, rel=1e-3)
    biarcs = optimize_program(interpret_file(PROGRAM, nurbs="biarcs")).raise_for_status()
    # LinuxCNC's biarcs lie within a few micrometres of the curve: nearly the same optimum
    assert abs(biarcs.duration / result.duration - 1.0) <= 5e-3
    assert result.feed_duration > 0.5 * result.duration  # the NURBS counts as a feed block


def test_output_is_verified_and_has_one_cfpoly_per_g5_3(emitted) -> None:  # noqa: ANN001
    result, program, out = emitted
    v = program.verification
    assert v.ok and max(v.max_utilization.values()) >= 0.999
    assert result.duration <= v.duration_s <= 1.01 * result.duration
    lines = out.read_text().splitlines()
    nurbs = [b for b in program.annotated.blocks if b.kind == "nurbs"]
    assert len(nurbs) > 1  # the feed's parts split the curve
    for block in nurbs:
        assert lines[block.line - 1].startswith("G5.3") and lines[block.line - 1].count("(CFPOLY") == 1
    assert sum(text.startswith("G5.2 ") for text in lines) == len(nurbs)


def test_written_pieces_are_the_same_curve(emitted) -> None:  # noqa: ANN001
    result, program, out = emitted
    written = build_path(interpret(out.read_text()), result.path.origin)
    blocks = program.annotated.blocks
    assert len(written.segments) == len(blocks)
    sigma = np.linspace(0.0, 1.0, 9)
    for seg, block in zip(written.segments, blocks):
        if block.kind != "nurbs":
            continue
        assert seg.length == pytest.approx(block.s_end - block.s_start, rel=1e-9, abs=1e-12)
        mine = seg.evaluate(sigma * seg.length)
        s = block.s_start + sigma * (block.s_end - block.s_start)
        theirs = result.path.evaluate(s, np.full(s.size, block.segment))
        np.testing.assert_allclose(mine[0], theirs[0], atol=1e-9)
        np.testing.assert_allclose(mine[1], theirs[1], atol=1e-7)


@pytest.mark.rs274
@pytest.mark.parametrize("fmt", ["annotated", "segments"])
def test_rs274_reads_the_output(emitted, fmt: str, tmp_path: Path, rs274: str) -> None:  # noqa: ANN001
    from contourfeed.output.emit import emit_program

    result, program, out = emitted
    if fmt == "segments":
        out = tmp_path / "segments.ngc"
        emit_program(result, out, fmt="segments")
    status, canon, messages = run_rs274(out)
    assert status == 0, messages
    counts = [int(n) for n in re.findall(r"NURBS_FEED\((\d+)", canon)]
    written = [b for b in interpret_file(out).motions if b.kind == "nurbs"]
    assert counts == [len(m.control_points) for m in written]


def test_linuxcnc_biarcs_run_is_reported(emitted) -> None:  # noqa: ANN001
    """The exact-curve feed along LinuxCNC's biarcs: reported (header, report), not hidden.
    Recorded: the force limit is exceeded by 2.75 % (tolerance 0.5 %) where the biarcs'
    curvature jumps; ``verify --nurbs biarcs`` is the same run."""
    from contourfeed.execution.verify import verify_program
    from contourfeed.nc.setup import NCSetup

    result, program, out = emitted
    biarcs = program.biarc_verification
    assert biarcs is not None and not biarcs.ok
    assert biarcs.max_utilization["actuator_force"] == pytest.approx(1.0275, abs=5e-3)
    assert program.report()["verification_on_linuxcnc_biarcs"]["ok"] is False
    lines = out.read_text().splitlines()
    assert any(text.startswith("(on LinuxCNC's biarcs of G5.2: FAILED") for text in lines[:8])
    assert all(len(text) <= 252 for text in lines)
    again = verify_program(out, result.machine, nc_setup=NCSetup(nurbs="biarcs"))
    assert again.max_utilization == pytest.approx(biarcs.max_utilization, rel=1e-12)


def test_biarcs_option_gives_an_output_linuxcnc_runs_as_verified(tmp_path: Path) -> None:
    out = tmp_path / "biarcs.ngc"
    run = _cli("optimize", str(PROGRAM), "--nurbs", "biarcs", "-o", str(out), "-q")
    assert run.returncode == 0 and "warning: LinuxCNC" not in run.stderr, run.stderr
    text = out.read_text()
    assert "G5.2" not in text and "biarcs of G5.2" not in text  # plain G1/G2/G3, run as written
    checked = _cli("verify", str(out), "--json")
    assert checked.returncode == 0 and json.loads(checked.stdout)["ok"] is True


#: A quadratic NURBS (L3) whose first knot span is straight (control points on Y = 100):
#: LinuxCNC's task builds its biarcs from tangents that are equal there, and its biarc formula
#: divides 0 by 0 (``nc.splines.biarc``), so the task gets no finite point.
STRAIGHT_START = PROGRAM.read_text().replace("L4", "L3")


@pytest.mark.rs274
def test_a_nurbs_linuxcncs_task_cannot_run_still_gets_its_output(tmp_path: Path, rs274: str) -> None:
    """The biarc run is information only: where LinuxCNC's task cannot run the G5.2 at all, the
    output verified on the exact curve is still written, and the header, the report and a
    warning say why the biarcs cannot run (the error names the output's line)."""
    source = tmp_path / "straight.ngc"
    source.write_text(STRAIGHT_START)
    assert _cli("parse", "--nurbs", "biarcs", str(source)).returncode != 0  # the program itself, too
    out, report = tmp_path / "straight_cf.ngc", tmp_path / "report.json"
    run = _cli("optimize", str(source), "-o", str(out), "--report", str(report), "-q")
    assert run.returncode == 0, run.stderr
    assert "cannot run this G5.2 as biarcs" in run.stderr
    error = json.loads(report.read_text())["linuxcnc_biarcs_error"]
    assert re.match(rf"{re.escape(str(out))}:\d+:1: error: .*not finite", error), error
    header = [text for text in out.read_text().splitlines()[:8] if "biarcs of G5.2" in text]
    assert len(header) == 1 and header[0].startswith("(on LinuxCNC's biarcs of G5.2: not runnable, ")
    assert header[0].count("(") == 1 and header[0].count(")") == 1  # one comment, rs274 reads it
    assert run_rs274(out)[0] == 0
    checked = _cli("verify", str(out), "--json")
    assert checked.returncode == 0 and json.loads(checked.stdout)["ok"] is True
