"""The segments and setpoints formats, and the output rules (atomic, no overwrite, failed
verification) on the paper's example."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import REPO

PAPER = REPO / "examples" / "paper_path.ngc"


@pytest.fixture(scope="module")
def result():  # noqa: ANN201
    from contourfeed.planning.optimize import optimize_program

    return optimize_program(PAPER).raise_for_status()


def test_segments_constant_feed_within_ten_percent(result, tmp_path: Path, rs274: str) -> None:  # noqa: ANN001
    from contourfeed.output.emit import emit_program
    from contourfeed.execution.feedpoly import polyval_sigma
    from contourfeed.nc.rs274_frontend import interpret_rs274

    out = tmp_path / "seg.ngc"
    emitted = emit_program(result, out, fmt="segments")
    text = out.read_text()
    assert "CFPOLY" not in text
    fit = emitted.feed.fit
    path = result.path
    lines = text.splitlines()
    motions = interpret_rs274(out, filename=str(out)).motions  # valid RS274 for LinuxCNC
    feeds = [m for m in motions if m.kind != "rapid"]
    assert len(feeds) > sum(1 for j in emitted.feed.part_segment if path.segments[j].feed is not None)
    # every written block is one canonical motion of rs274, with its own F
    written = [k for k, text_line in enumerate(lines, start=1) if re.match(r"^G[0-3]\b", text_line)]
    assert [m.line for m in motions] == written
    assert all(re.search(r"\bF[0-9.]+", lines[m.line - 1]) for m in feeds)
    # the same rule on the writer's own cut, with the fitted feed sampled independently
    from contourfeed.output.writer import constant_feed_blocks

    position = 0.0
    for part in fit.parts:
        for s0, s1, value in constant_feed_blocks(part.s_start, part.s_end, part.coefficients):
            sig = (np.linspace(s0, s1, 101) - part.s_start) / (part.s_end - part.s_start)
            f = np.sqrt(np.maximum(polyval_sigma(part.coefficients, np.clip(sig, 0, 1)), 0))
            stop = f.min() <= 1e-9 * f.max()
            if stop:
                assert value <= f.max() * (1 + 1e-9)
                assert value == pytest.approx(f[0] if f[-1] <= 1e-9 * f.max() else f[-1], rel=1e-2)
            else:
                assert f.max() <= 1.1 * f.min() * (1 + 2e-3)
                assert value <= f.min() * (1 + 2e-3)
            position += s1 - s0
    assert position == pytest.approx(path.length, rel=1e-9)


def test_segments_rapids_run_at_their_optimised_feed(result, tmp_path: Path, rs274: str) -> None:  # noqa: ANN001
    """A controller runs G0 at its own rapid rate: the segments format writes the rapid's pieces
    as G1 with F, and rs274 reads feed moves at exactly those feeds where the program had a rapid."""
    from contourfeed.output.emit import emit_program
    from contourfeed.output.writer import RAPIDS_AS_FEED, constant_feed_blocks
    from contourfeed.nc.rs274_frontend import interpret_rs274

    path = result.path
    rapids = [j for j, seg in enumerate(path.segments) if seg.kind == "rapid"]
    assert rapids, "the paper's example starts with a rapid"
    out = tmp_path / "seg.ngc"
    emitted = emit_program(result, out, fmt="segments")
    text = out.read_text()
    assert f"({RAPIDS_AS_FEED})" in text.splitlines()[:5]
    motions = interpret_rs274(out, filename=str(out)).motions
    assert not [m for m in motions if m.kind == "rapid"], "no G0 is left"
    # the pieces of the rapid, in order, with the writer's constant feeds (mm/min, rounded down)
    fit = emitted.feed.fit
    expected = [value * 60e3 for j in rapids for p in emitted.feed.segment_parts(j)
                for _, _, value in constant_feed_blocks(fit.parts[int(p)].s_start, fit.parts[int(p)].s_end,
                                                        fit.parts[int(p)].coefficients)]
    assert len(expected) > 1
    written = [m.feed for m in motions[: len(expected)]]
    assert written == pytest.approx(expected, rel=1e-6, abs=1e-3)
    assert all(f > 0 for f in written)
    # the first feed block's feed follows the rapid's pieces (not a G0 at the controller's rate)
    assert motions[len(expected)].feed is not None


def test_setpoints_csv_and_npz(result, tmp_path: Path) -> None:  # noqa: ANN001
    from contourfeed.output.emit import emit_program

    out = tmp_path / "sp.csv"
    emitted = emit_program(result, out, fmt="setpoints", period=1e-3)
    data = np.load(tmp_path / "sp.npz")
    t, s, pose, q = data["t"], data["s"], data["pose"], data["q"]
    assert np.allclose(np.diff(t[:-1]), 1e-3, rtol=0, atol=1e-12)
    assert t[-1] == pytest.approx(emitted.verification.motion_duration_s, rel=1e-12)
    assert np.all(np.diff(s) >= 0) and s[-1] == pytest.approx(result.path.length, rel=1e-12)
    # q are the machine's inverse kinematics of the poses (recomputed)
    assert np.allclose(result.machine.inverse_kinematics(pose), q, rtol=0, atol=1e-12)
    # and the poses lie on the path at s
    x = result.path.evaluate(s)[0]
    assert np.abs(x - pose).max() <= 1e-9
    # the actuator speeds from finite differences stay within the limits (+ the 1e-3 margin)
    qd = np.diff(q, axis=0)[:-1] / 1e-3
    assert np.max(np.abs(qd) / result.machine.limits.speed) <= 1.001
    rows = [line for line in out.read_text().splitlines() if not line.startswith("#")]
    header = rows[0].split(",")
    assert header[:3] == ["t_s", "s_m", "x_m"] and header[-1] == "q_6"
    table = np.array([[float(v) for v in line.split(",")] for line in rows[1:]])
    assert np.array_equal(table[:, 0], t) and np.array_equal(table[:, -1], q[:, 5])


def test_no_overwrite_and_input_never_written(result, tmp_path: Path) -> None:  # noqa: ANN001
    from contourfeed.output.emit import emit_program
    from contourfeed.errors import OutputError

    out = tmp_path / "o.ngc"
    out.write_text("keep me\n")
    with pytest.raises(OutputError, match="exists"):
        emit_program(result, out)
    assert out.read_text() == "keep me\n"
    emit_program(result, out, force=True)
    assert "CFPOLY" in out.read_text()
    before = PAPER.read_bytes()
    with pytest.raises(OutputError, match="input"):
        emit_program(result, PAPER, force=True)
    assert PAPER.read_bytes() == before


def test_failed_verification_is_not_written_unless_forced(result, tmp_path: Path,  # noqa: ANN001
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    import contourfeed.execution.verify as verify
    from contourfeed.output.emit import emit_program
    from contourfeed.errors import OutputError

    monkeypatch.setattr(verify, "TOLERANCE", 0.9)  # the optimum uses its limits fully: fails
    out = tmp_path / "bad.ngc"
    with pytest.raises(OutputError, match="fails verification"):
        emit_program(result, out)
    assert not out.exists() and not list(tmp_path.iterdir())
    emitted = emit_program(result, out, force=True)
    assert not emitted.verification.ok
    assert "(verification: FAILED" in out.read_text().splitlines()[3]


def test_cli_setpoints_and_no_overwrite(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))

    def cli(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "contourfeed", *args], capture_output=True, text=True,
                              env=env, timeout=600)

    out = tmp_path / "sp.csv"
    run = cli("optimize", str(PAPER), "-o", str(out), "--format", "setpoints", "--period", "2", "-q")
    assert run.returncode == 0, run.stderr
    data = np.load(tmp_path / "sp.npz")
    assert np.allclose(np.diff(data["t"][:-1]), 2e-3, rtol=0, atol=1e-12)
    before = out.read_bytes()
    again = cli("optimize", str(PAPER), "-o", str(out), "--format", "setpoints", "-q")
    assert again.returncode == 2 and "exists" in again.stderr
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sp.csv", "sp.npz"]  # no temporary left
