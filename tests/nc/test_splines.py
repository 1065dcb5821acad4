"""Splines G5, G5.1, G5.2/G5.3: LinuxCNC's interpretation (control points, checks, messages)
against rs274, and the arcs and lines its task runs for them (the biarcs of emccanon.cc's
NURBS_FEED) against the exact curves.

rs274 prints a spline only as ``NURBS_FEED(n, ...)`` (no points): the comparison leaves those
blocks out and checks everything else (what follows a spline starts where it ended, the same
rejections on the same lines with the same messages)."""

from __future__ import annotations

import math
import re
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from contourfeed.nc import interpret, interpret_file
from contourfeed.nc.rs274_frontend import run_rs274
from contourfeed.nc.splines import knot_vector, nurbs_pieces, nurbs_point

from .test_cutter_comp import compare_with_rs274
from .tool_tables import TOOLS_1_20_INCH, mm_table, write_tbl

PROBES: dict[str, str] = {
    "g5_1_quadratic": "G21 F100\nG0 X0 Y0\nG5.1 X10 Y0 I5 J5\nG1 X20\nG5.1 X30 Y10 I0 J10\nG2 X40 Y0 R10\nM2",
    "g5_cubic": "G21 F100\nG0 X0 Y0\nG5 X10 Y10 I5 J0 P0 Q-5\nG5 X20 Y0 P0 Q-5\nG1 X30\nM2",
    "g5_incremental": "G21 G91 F100\nG0 X1 Y1\nG5 X10 Y10 I5 J0 P0 Q-5\nG5 X10 Y-10 P0 Q-5\nG1 X5\nG90\nM2",
    "g5_2_nurbs": "G21 F100\nG0 X0 Y0\nG5.2 P1 L3\nX10 Y10 P1\nX20 Y0 P2\nX30 Y10 P1\nG5.3\nG1 X40\nM2",
    "g5_2_order_4": "G21 F100\nG0 X0 Y0\nG5.2 X5 Y10 P1 L4\nX15 Y10 P0.5\nX20 Y0 P1\nX30 Y5 P1\nG5.3\nG1 Y20\nM2",
    "inch": "G20 F10\nG0 X0 Y0\nG5.1 X1 Y0 I.5 J.5\nG1 X2\nM2",
    # rejections
    "g5_1_without_j": "G21 F100\nG5.1 X10 Y0 I5\nM2",
    "g5_without_pq": "G21 F100\nG5 X10 Y0 I5 J5\nM2",
    "g5_i_without_j": "G21 F100\nG5 X10 Y0 I5 P1 Q1\nM2",
    "g5_in_g18": "G18 G21 F100\nG5.1 X10 Z0 I5 J5\nM2",
    "g5_with_z": "G21 F100\nG5.1 X10 Y0 Z1 I5 J5\nM2",
    "g5_zero_feed": "G21\nG5.1 X10 Y0 I5 J5\nM2",
    "g5_with_comp": "G21 F100\nG0 X-5\nG41.1 D1\nG1 X0\nG5.1 X10 Y0 I5 J5\nM2",
    "g5_3_without_g5_2": "G21 F100\nG5.3\nM2",
    "g5_2_too_few_points": "G21 F100\nG5.2 X10 Y10 P1 L4\nX20 Y0 P1\nG5.3\nM2",
    "g5_2_missing_weight": "G21 F100\nG5.2 X10 Y10 P1\nX20 Y0\nG5.3\nM2",
    "g5_2_x_without_y": "G21 F100\nG5.2 X10 P1\nM2",
}


@pytest.fixture(scope="module")
def tool_table(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_tbl(tmp_path_factory.mktemp("tools") / "tools.tbl", TOOLS_1_20_INCH)


@pytest.mark.rs274
@pytest.mark.parametrize("name", sorted(PROBES))
def test_spline_probe_matches_rs274(name: str, tmp_path: Path, tool_table: Path, rs274: str) -> None:
    path = tmp_path / f"{name}.ngc"
    path.write_text(PROBES[name] + "\n", encoding="ascii")
    tools = mm_table(TOOLS_1_20_INCH)
    assert compare_with_rs274(path, tool_table, tools) is None
    status, canon, _ = run_rs274(path, tool_table=tool_table)
    if status == 0:
        # rs274 prints the number of control points: we run 2 arcs per step, 4 steps per point
        counts = {int(line): int(n) for line, n in re.findall(r"N(\d+)\S*\s+NURBS_FEED\((\d+)", canon)}
        ours = Counter(m.line for m in interpret_file(path, tools=tools, nurbs="biarcs").motions)
        assert counts and all(ours[line] == 8 * n for line, n in counts.items()), (counts, ours)


def _bezier(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Bernstein form of a Bezier curve (control points (m, 2)) at t (N,)."""
    m = len(points) - 1
    basis = np.array([math.comb(m, i) * t ** i * (1 - t) ** (m - i) for i in range(m + 1)])
    return basis.T @ points


@pytest.mark.parametrize("points", [
    [(0.0, 0.0, 1.0), (5.0, 5.0, 1.0), (10.0, 0.0, 1.0)],
    [(0.0, 0.0, 1.0), (5.0, 0.0, 1.0), (10.0, 5.0, 1.0), (10.0, 10.0, 1.0)],
])
def test_g5_curves_are_bezier_curves(points: list[tuple[float, float, float]]) -> None:
    """With LinuxCNC's knots, G5.1 (order 3) and G5 (order 4) are the Bezier curves of their points."""
    k = len(points)
    knots = knot_vector(k - 1, k)
    t = np.linspace(0.0, 1.0, 17)
    exact = _bezier(np.array(points)[:, :2], t)
    ours = np.array([nurbs_point(float(u), k, points, knots) for u in t])
    np.testing.assert_allclose(ours, exact, atol=1e-12)


def test_biarcs_follow_the_curve() -> None:
    """The pieces join end to end, are tangent to each other, and every second end is on the curve."""
    points = [(0.0, 0.0, 1.0), (10.0, 10.0, 1.0), (20.0, 0.0, 2.0), (30.0, 10.0, 1.0)]
    k = 3
    knots = knot_vector(len(points) - 1, k)
    pieces = nurbs_pieces(points, k)
    assert len(pieces) == 2 * 4 * len(points)
    umax = len(points) - 1 - k + 2
    for step in range(1, 4 * len(points) + 1):
        end = pieces[2 * step - 1][1]
        expected = nurbs_point(umax * step / (4 * len(points)), k, points, knots)
        assert math.dist(end, expected) < 1e-12
    start = (0.0, 0.0)
    for kind, end, center, _ in pieces:
        if kind == "arc":
            assert center is not None
            assert math.dist(start, center) == pytest.approx(math.dist(end, center), rel=1e-9)
        start = end
    assert pieces[-1][1] == pytest.approx((30.0, 10.0))


def test_spline_motions_carry_the_block_line_and_chain() -> None:
    program = interpret("G21 F100\nG0 X0 Y0 Z3\nG5.1 X10 Y0 I5 J5\nG1 X20\nM2\n")
    spline = [m for m in program.motions if m.line == 3]
    assert len(spline) == 24 and all(m.kind == "arc" for m in spline)
    assert all(m.end[2] == 3.0 and m.feed == 100.0 for m in spline)
    motions = program.motions
    for before, after in zip(motions, motions[1:]):
        assert after.start == pytest.approx(before.end, abs=1e-12)
    assert spline[-1].end[:2] == pytest.approx((10.0, 0.0))
