"""The annotated output of the paper's example: written, verified, read back by rs274.

References: LinuxCNC's rs274 (geometry, validity), the machine model evaluated independently of
the fit (constant-feed check of the F words), and the optimiser's own duration.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO, run_cli as _cli

sys.path.insert(0, str(REPO / "scripts"))
from output_geometry import output_deviation  # noqa: E402

PAPER = REPO / "examples" / "paper_path.ngc"
MOTION = re.compile(r"^\s*G[0-3]\b")


@pytest.fixture(scope="module")
def paper(tmp_path_factory: pytest.TempPathFactory):  # noqa: ANN201
    from contourfeed.output.emit import emit_program
    from contourfeed.planning.optimize import optimize_program

    folder = tmp_path_factory.mktemp("paper")
    result = optimize_program(PAPER).raise_for_status()
    out = folder / "paper_cf.ngc"
    emitted = emit_program(result, out)
    return result, emitted, out


def test_verified_and_close_to_the_optimum(paper) -> None:  # noqa: ANN001
    result, emitted, _ = paper
    v = emitted.verification
    assert v.ok
    assert set(v.max_utilization) >= {"tool_feed", "actuator_speed", "actuator_force"}
    assert max(v.max_utilization.values()) <= 1.001
    # the executed feed is at most 1 % (the fit allows 0.5 % per part) slower than the optimum
    assert result.duration <= v.duration_s <= 1.01 * result.duration
    # and a limit is active: the feed is not just safe but time-optimal
    assert max(v.max_utilization.values()) >= 0.999


def test_every_motion_block_has_exactly_one_cfpoly(paper) -> None:  # noqa: ANN001
    _, emitted, out = paper
    lines = out.read_text().splitlines()
    motions = [k for k, text in enumerate(lines, start=1) if MOTION.match(text)]
    assert motions == [b.line for b in emitted.annotated.blocks]
    for k in motions:
        assert lines[k - 1].count("(CFPOLY") == 1, lines[k - 1]
    assert all(len(text) <= 252 for text in lines)


def test_f_word_is_a_constant_feed_the_machine_holds(paper) -> None:  # noqa: ANN001
    """At F (constant, sdd = 0) every limit holds along the whole block, and F is at most the
    programmed feed: checked with the machine model on 200 points per block."""
    result, emitted, out = paper
    lines = out.read_text().splitlines()
    checker = emitted.feed.checker
    for block in emitted.annotated.blocks:
        match = re.search(r"\bF([0-9.]+)", lines[block.line - 1])
        seg = result.path.segments[block.segment]
        if seg.feed is None:
            assert match is None
            continue
        f = float(match.group(1)) * 1e-3 / 60.0  # mm/min -> m/s
        assert f <= seg.feed * (1 + 1e-12)
        s = np.linspace(block.s_start, block.s_end, 202)[1:-1]
        util = checker(s, np.full(s.size, f * f), np.zeros(s.size))
        assert util.max() <= 1.0 + 1e-6, (block.line, util.max())


def test_rs274_reads_the_same_geometry(paper, rs274: str) -> None:  # noqa: ANN001
    result, emitted, out = paper
    check = output_deviation(result.program, result, emitted.annotated, out, original=PAPER)
    assert check["rs274_ok"], check
    assert check["motions"] == len(emitted.annotated.blocks)
    assert check["max_deviation"] <= 1e-4, check
    assert check["max_input_deviation"] <= 1e-4, check


@pytest.mark.parametrize("name", ["paper_path.ngc", "nurbs_path.ngc"])  # lines and arcs; a G5.2 NURBS
def test_round_trip_through_the_cli(name: str, tmp_path: Path) -> None:
    out, report = tmp_path / "out.ngc", tmp_path / "report.json"
    run = _cli("optimize", str(REPO / "examples" / name), "-o", str(out), "--report", str(report), "-q")
    assert run.returncode == 0, run.stderr
    data = json.loads(report.read_text())
    assert data["verification"]["ok"] is True
    assert set(data["verification"]["max_utilization"]) >= {"tool_feed", "actuator_speed", "actuator_force"}
    checked = _cli("verify", str(out), "--machine", "hexaglide", "--json")
    assert checked.returncode == 0, checked.stderr + checked.stdout
    verified = json.loads(checked.stdout)
    assert abs(verified["duration_s"] / data["duration_s"] - 1.0) <= 1e-3
    assert verified["duration_s"] == pytest.approx(data["verification"]["duration_s"], rel=1e-12)
    # the origin comes from the header; giving it explicitly is the same
    again = _cli("verify", str(out), "--origin", "0,0,-1000", "--json")
    assert json.loads(again.stdout)["duration_s"] == pytest.approx(verified["duration_s"], rel=1e-12)


def test_a_faster_polynomial_fails_and_is_named(paper, tmp_path: Path) -> None:  # noqa: ANN001
    """One block's feed 5 % faster (P scaled by 1.05^2) at the place where a limit binds."""
    from contourfeed.execution.cfpoly import format_cfpoly, parse_cfpoly_line

    _, emitted, out = paper
    v = emitted.verification
    line = v.peaks["actuator_speed"].line
    lines = out.read_text().splitlines()
    comment = parse_cfpoly_line(lines[line - 1], line=line)
    faster = format_cfpoly(np.asarray(comment.coefficients) * 1.05**2)
    lines[line - 1] = re.sub(r"\(CFPOLY[^)]*\)", faster, lines[line - 1])
    edited = tmp_path / "edited.ngc"
    edited.write_text("\n".join(lines) + "\n")
    run = _cli("verify", str(edited), "--machine", "hexaglide")
    assert run.returncode == 1, run.stdout + run.stderr
    assert re.search(rf"actuator_speed\s+1\.0[45]\d*\s+\(line {line},", run.stdout), run.stdout
    assert "FAILED" in run.stdout
    # the JSON names it too, with the utilisation of the faster feed (1.05 within the step)
    data = json.loads(_cli("verify", str(edited), "--json").stdout)
    assert data["peaks"]["actuator_speed"]["line"] == line
    assert data["peaks"]["actuator_speed"]["value"] == pytest.approx(1.05, abs=2e-3)


def test_missing_cfpoly_names_the_line(paper, tmp_path: Path) -> None:  # noqa: ANN001
    _, emitted, out = paper
    lines = out.read_text().splitlines()
    line = emitted.annotated.blocks[3].line
    lines[line - 1] = re.sub(r"\s*\(CFPOLY[^)]*\)", "", lines[line - 1])
    edited = tmp_path / "nopoly.ngc"
    edited.write_text("\n".join(lines) + "\n")
    run = _cli("verify", str(edited))
    assert run.returncode == 2
    assert re.search(rf"nopoly\.ngc:{line}:1: error: motion block without a \(CFPOLY", run.stderr), run.stderr
