"""The whole pipeline on a cutter-compensated program: ``contourfeed optimize -o`` writes the
interpreted (compensated) geometry with G40 in force, and ``contourfeed verify`` accepts it."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from contourfeed.cli import main
from contourfeed.nc import interpret

#: a compensated contour in the Hexaglide's working volume (program zero at origin (0, 0, -1000) mm,
#: as examples/paper_path.ngc); G61 keeps the corners exact so the output is the compensated path
PROGRAM = """(a G41.1 contour: a 20 mm tool inside a slot-shaped pocket)
G21 G90 G17 G61
G0 X-60 Y-60 Z0
G41.1 D20
G1 X-50 Y-50 F60000
G1 X50 Y-50
G3 X50 Y50 R50
G1 X-50 Y50
G1 X-50 Y-50
G40
G0 X-60 Y-60
M2
"""


def _on_path(point: tuple[float, ...], motions: list, tol: float = 1e-6) -> bool:
    """Whether ``point`` lies on one of the (line or arc) motions."""
    x, y = point[0], point[1]
    for m in motions:
        (x0, y0), (x1, y1) = m.start[:2], m.end[:2]
        if m.kind == "arc":
            cx, cy = m.center[0], m.center[1]
            if abs(math.hypot(x - cx, y - cy) - math.hypot(x0 - cx, y0 - cy)) < tol:
                return True
        else:
            dx, dy = x1 - x0, y1 - y0
            length2 = dx * dx + dy * dy
            t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((x - x0) * dx + (y - y0) * dy) / length2))
            if math.hypot(x0 + t * dx - x, y0 + t * dy - y) < tol:
                return True
    return False


def test_optimize_and_verify_a_compensated_program(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    source = tmp_path / "pocket.ngc"
    source.write_text(PROGRAM)
    out = tmp_path / "pocket_out.ngc"
    assert main(["optimize", "-q", str(source), "-o", str(out)]) == 0
    assert main(["verify", str(out), "--machine", "hexaglide"]) == 0
    written = out.read_text()
    header = next(line for line in written.splitlines() if line.startswith("G90"))
    assert "G40" in header.split()
    assert not any(word in written for word in ("G41", "G42"))
    compensated = [m for m in interpret(PROGRAM).motions if m.feed is not None]
    assert any(m.kind == "arc" and m.line == 6 for m in compensated)  # the arc about the entry corner
    rewritten = [m for m in interpret(written).motions if m.feed is not None]
    assert rewritten
    # every written feed block ends on the compensated path, and every compensated block end is written
    for motion in rewritten:
        assert _on_path(motion.end, compensated), motion
    ends = [m.end[:2] for m in rewritten]
    for motion in compensated:
        assert min(math.dist(motion.end[:2], end) for end in ends) < 1e-6, motion


@pytest.mark.parametrize(("text", "line", "message"), [
    ("G21 F1000\nG0 X0 Y0\nG41.1 D20\nG1 X5\nM2\n", 4,
     "Length of cutter compensation entry move is not greater than the tool radius"),
    ("G21 F1000\nG0 X-20 Y0\nG42.1 D20\nG1 X0\nG1 X20\nG2 X25 Y-5 R5\nM2\n", 6,
     "Tool radius not less than arc radius with comp"),
    ("G21 F1000\nG41.1\nM2\n", 2, "G41.1 with no D word"),
])
def test_rejected_compensation_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str,
                                              line: int, message: str) -> None:
    source = tmp_path / "bad.ngc"
    source.write_text(text)
    out = tmp_path / "bad_out.ngc"
    assert main(["optimize", "-q", str(source), "-o", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    assert err.startswith(f"{source}:{line}:1: error: {message}"), err
