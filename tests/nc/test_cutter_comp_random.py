"""Acceptance: generated closed contours of lines and arcs with cutter compensation (both sides,
several radii, XY and XZ planes, mm and inch) against rs274: end points, arc centres, feeds to
1e-4, and the same rejections on the same line with the same message. Deterministic: the "ci"
hypothesis profile derandomizes; ``--hypothesis-show-statistics`` lists rs274's verdicts."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from .test_cutter_comp import TOOLS_MM, compare_with_rs274
from .tool_tables import TOOLS_1_20_INCH, write_tbl

EXAMPLES = 150

_coord = st.integers(min_value=-80, max_value=80).map(lambda k: k * 0.5)


@st.composite
def contour_programs(draw: st.DrawFn) -> str:
    """A closed contour (3-7 segments: lines, R arcs, centre arcs) with G41/G42 entry and G40 exit,
    in G17 or G18 (plane coordinates a, b: X Y or Z X; centre words I J or K I), mm or inch."""
    inch = draw(st.integers(0, 4)) == 0
    scale = 1.0 / 25.4 if inch else 1.0
    xz = draw(st.integers(0, 3)) == 0
    a_, b_, i_, j_ = ("Z", "X", "K", "I") if xz else ("X", "Y", "I", "J")
    start = (draw(_coord), draw(_coord))
    points = [start]
    lines = []
    count = draw(st.integers(3, 7))
    for k in range(count):
        last = k == count - 1
        end = start if last else (draw(_coord), draw(_coord))
        if end == points[-1]:
            end = (end[0] + 3.0, end[1])
        kind = draw(st.sampled_from(["line", "line", "arc_r", "arc_ij"]))
        code = draw(st.sampled_from(["G2", "G3"]))
        x0, y0 = points[-1]
        if kind == "line":
            lines.append(f"G1 {a_}{end[0] * scale:.4f} {b_}{end[1] * scale:.4f}")
        elif kind == "arc_r":
            half = math.hypot(end[0] - x0, end[1] - y0) / 2.0
            radius = half * draw(st.sampled_from([1.0, 1.05, 1.3, 2.0, 4.0])) * draw(st.sampled_from([1, -1]))
            lines.append(f"{code} {a_}{end[0] * scale:.4f} {b_}{end[1] * scale:.4f} R{radius * scale:.4f}")
        else:
            # centre on the chord's bisector: the end lies on the circle exactly
            mx, my = (x0 + end[0]) / 2.0, (y0 + end[1]) / 2.0
            nx, ny = -(end[1] - y0), end[0] - x0
            t = draw(st.sampled_from([-1.5, -0.5, -0.2, 0.0, 0.2, 0.5, 1.5]))
            i, j = mx + t * nx - x0, my + t * ny - y0
            lines.append(f"{code} {a_}{end[0] * scale:.4f} {b_}{end[1] * scale:.4f} {i_}{i * scale:.4f} {j_}{j * scale:.4f}")
        points.append(end)
    side = draw(st.sampled_from(["G41", "G42"]))
    if draw(st.booleans()):
        comp = f"{side} D{draw(st.sampled_from([1, 3, 5, 8, 12, 20]))}"
    else:
        comp = f"{side}.1 D{draw(st.sampled_from([0.5, 2.0, 4.0, 7.5])) * scale:.4f}"
    entry = (start[0] + draw(st.sampled_from([-12.0, -6.0, 6.0, 12.0])), start[1] + draw(st.sampled_from([-9.0, 0.0, 9.0])))
    program = [
        f"{'G20' if inch else 'G21'} {'G18' if xz else 'G17'} G90 F{draw(st.sampled_from([100, 250, 1200])) * scale:.4f}",
        f"G0 {a_}{entry[0] * scale:.4f} {b_}{entry[1] * scale:.4f} {'Y' if xz else 'Z'}0",
        comp,
        f"G1 {a_}{start[0] * scale:.4f} {b_}{start[1] * scale:.4f}",
        *lines,
        "G40",
        f"G0 {a_}{entry[0] * scale:.4f} {b_}{entry[1] * scale:.4f}",
        "M2",
    ]
    return "\n".join(program) + "\n"


@pytest.fixture(scope="module")
def tool_table(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_tbl(tmp_path_factory.mktemp("tools") / "tools.tbl", TOOLS_1_20_INCH)


@pytest.mark.rs274
@settings(max_examples=EXAMPLES)
@given(program=contour_programs())
def test_random_compensated_contours_match_rs274(program: str, tool_table: Path, rs274: str) -> None:
    with tempfile.TemporaryDirectory(prefix="contourfeed-comp-") as tmp:
        path = Path(tmp) / "contour.ngc"
        path.write_text(program, encoding="ascii")
        outcome: list[str] = []
        problem = compare_with_rs274(path, tool_table, TOOLS_MM, outcome)
    event(outcome[0].split(":")[0] if outcome[0].startswith("rejected: rs274: BUG") else outcome[0])
    assert problem is None, f"{problem}\n{program}"
