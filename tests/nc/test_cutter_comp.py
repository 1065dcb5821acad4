"""Cutter radius compensation (G40, G41, G42, G41.1, G42.1) against LinuxCNC's rs274.

Each probe runs through rs274 with one tool table (``-t``, tools 1-20, inch) and through the
built-in interpreter with the same table in mm: the motions must agree (end points, centres,
direction, turns, feeds to 1e-4), and a probe rs274 rejects must be rejected by us on the same
line with its message.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from contourfeed.errors import ContourfeedError
from contourfeed.nc import interpret, interpret_file
from contourfeed.nc.cutter_comp import tool_geometry
from contourfeed.nc.rs274_frontend import parse_canon, rs274_error, run_rs274

from .conformance import first_difference, spline_lines
from .tool_tables import TOOLS_1_20_INCH, mm_table, write_tbl

TOOLS_MM = mm_table(TOOLS_1_20_INCH)

_SQUARE = "G1 X10 Y0\nG1 X10 Y10\nG1 X0 Y10\nG1 X0 Y0\n"
_SLOT = "G1 X10 Y0\nG3 X10 Y10 R5\nG1 X0 Y10\nG3 X0 Y0 R5\n"

PROBES: dict[str, str] = {
    "square_left_inside": f"G21 F100\nG0 X-5 Y-5\nG41 D5\n{_SQUARE}G40\nG0 X-10 Y-10\nM2",
    "square_right_outside": f"G21 F100\nG0 X5 Y5\nG42 D5\nG1 X5 Y0\n{_SQUARE}G40\nG0 X5 Y5\nM2",
    "slot_both_sides": f"G21 F200\nG0 X0 Y-6\nG41 D10\n{_SLOT}G40\nG0 X0 Y-6\nG42 D10\n{_SLOT}G40\nG0 X0 Y-8\nM2",
    "arc_inside_outside": (
        "G21 F150\nG0 X-5 Y-5\nG42.1 D2\nG1 X0 Y0\nG1 X10\nG2 X20 Y0 R5\nG3 X30 Y0 R5\nG1 Y10\n"
        "G3 X20 Y20 I-10 J0\nG2 X10 Y10 I0 J-10\nG1 X0\nG1 Y0\nG40\nG0 X-5 Y-5\nM2"
    ),
    "arc_to_arc_concave": (
        "G21 F100\nG0 X0 Y-5\nG41.1 D2\nG1 X0 Y0\nG3 X10 Y0 R5\nG3 X20 Y0 R5\nG2 X30 Y0 R5\nG1 X30 Y-10\n"
        "G40\nG0 X0 Y-10\nM2"
    ),
    "entry_arc": "G21 F100\nG0 X0 Y0\nG41.1 D2\nG3 X10 Y10 I0 J10\nG1 X0\nG40\nG0 X-5\nM2",
    "entry_arc_r": "G21 F100\nG0 X0 Y0\nG42.1 D2\nG2 X10 Y10 R10\nG1 X20\nG40\nG0 Y0\nM2",
    "z_moves_and_rapids": (
        "G21 F100\nG0 X-5 Y-5 Z5\nG41 D4\nG0 X0 Y0\nG1 Z-1\nG1 X10\nG0 Z5\nG0 Y10\nG1 Z-1\nG1 X0\nG1 Y0 Z-2\n"
        "G40\nG0 Z5\nM2"
    ),
    "inch_with_d": "G20 F10\nG0 X-.2 Y-.2\nG42 D3\nG1 X0 Y0\nG1 Y1\nG3 R.25 X-.25 Y1.25\nG1 X-.5\nG40\nG0 X-1\nM2",
    "xz_plane": (
        "G18 G21 F100\nG0 X-5 Z-5 Y0\nG41 D6\nG1 X0 Z0\nG1 Z10\nG2 R5 X-5 Z15\nG1 X-10\nG3 R5 X-15 Z20\nG1 Z30\n"
        "G40\nG0 X-20\nM2"
    ),
    "negative_diameter": "G21 F100\nG0 X-5 Y-5\nG41.1 D-2\nG1 X0 Y0\nG1 X10\nG1 Y10\nG40\nG0 X20\nM2",
    "units_switch": "G21 F100\nG0 X-5 Y-5\nG41.1 D2\nG1 X0 Y0\nG1 X10\nG20\nG1 Y0.5\nG21\nG1 X0\nG40\nG0 Y-5\nM2",
    "incremental": "G21 F100\nG0 X-5 Y-5\nG41.1 D2\nG91\nG1 X5 Y5\nG1 X10\nG1 Y10\nG3 X-10 Y0 R5\nG90\nG40\nG0 X-5\nM2",
    "events_inside": (
        "G21 F100\nG0 X-5 Y-5\nG41 D3\nG1 X0 Y0\n(a comment)\nF50\nG1 X10\nG4 P0.5\nM0\nG1 Y10\nS1000 M3\nG1 X0\n"
        "G40\nG0 X-5\nM2"
    ),
    "two_sessions_and_exit": (
        "G21 F100\nG0 X-5 Y-5\nG41 D2\nG1 X0 Y0\nG1 X10\nG40\nG1 X20 Y-5\nG42 D7\nG1 X30 Y0\nG1 Y10\nG40\nG0 X40\n"
        "M2"
    ),
    "no_d_uses_loaded_tool": "G21 F100\nT8 M6\nG0 X-5 Y-5\nG41\nG1 X0 Y0\nG1 X10\nG40\nT3 M6\nG0 X0\nM2",
    "tool_change_after_g40": "G21 F100\nT4 M6\nG0 X-5 Y-5\nG41\nG1 X0 Y0\nG1 X10\nG40\nT5 M6\nG0 Z5\nG1 X0\nM2",
    "ccomp_parameter": "G21 F100\nG0 X-5\nG42.1 D1\nG1 X[#<_ccomp>] Y1\nG40\nG0 X[#<_ccomp>]\nM2",
    "inverse_time": "G21 G93\nG0 X-5 Y-5\nG41.1 D2\nG1 X0 Y0 F10\nG1 X10 F5\nG3 X10 Y10 R5 F4\nG1 X0 F2\nG40\nG0 X-5\nG94 F100\nM2",
    "lathe_orientation": "G18 G21 F100\nG0 X10 Z5\nG42.1 D1 L3\nG1 X8 Z0\nG1 Z-10\nG2 X4 Z-14 R4\nG1 X0\nG40\nG0 X10\nM2",
    "rapid_convex_corner": "G21 F100\nG0 X-5 Y-5\nG41 D10\nG0 X0 Y0\nG0 X10\nG0 Y10\nG40\nG0 X-5\nM2",
    "collinear_and_tangent": "G21 F100\nG0 X-5 Y-5\nG41.1 D2\nG1 X0 Y0\nG1 X5\nG1 X10\nG3 X15 Y5 R5\nG1 Y10\nG40\nG0 X-5\nM2",
    "m2_flushes": "G21 F100\nG0 X-5 Y-5\nG41.1 D2\nG1 X0 Y0\nG1 X10\nM2",
    "helix_and_turns": (
        "G21 F100\nG0 X-5 Y-5 Z0\nG41.1 D2\nG1 X0 Y0\nG1 X10\nG3 X10 Y0 Z-5 I0 J5 P2\nG1 X20 Z-6\nG40\nG0 Z5\nM2"
    ),
    "absolute_ijk": "G21 G90.1 F100\nG0 X-5 Y-5\nG42.1 D2\nG1 X0 Y0\nG1 X10\nG3 X20 Y0 I15 J0\nG2 X30 Y0 I25 J0\nG40\nG0 Y-10\nM2",
    "rotary_axes": "G21 F100\nG0 X-5 Y-5 A0\nG41.1 D2\nG1 X0 Y0 A10\nG1 X10 A20\nG1 Y10 A30 C5\nG3 X0 Y10 R5 A40\nG40\nG0 X-5\nM2",
    "subroutine_contour": (
        "o<side> sub\nG1 X[#1] Y[#2]\no<side> endsub\nG21 F100\nG0 X-5 Y-5\nG41 D6\nG1 X0 Y0\n"
        "o<side> call [20] [0]\no<side> call [20] [20]\no<side> call [0] [20]\no<side> call [0] [0]\nG40\nG0 X-5 Y-5\nM2"
    ),
    "polar_words": "G21 F100\nG0 X-5 Y-5\nG41.1 D2\nG1 X0 Y0\nG1 @10 ^0\nG1 @10 ^90\nG40\nG0 X-5\nM2",
    "xz_inch_arcs": (
        "G18 G20 F10\nG0 X-.2 Z-.2\nG42 D9\nG1 X0 Z0\nG1 Z1\nG3 X-.25 Z1.25 R.25\nG1 X-.5\nG2 X-.75 Z1.5 R.25\n"
        "G1 Z1.75\nG40\nG0 X-1\nM2"
    ),
    "g40_same_line_as_move": "G21 F100\nG0 X-5 Y-5\nG41.1 D2\nG1 X0 Y0\nG1 X10\nG40 G0 X20 Y-5\nM2",
    "g41_same_line_as_move": "G21 F100\nG0 X-5 Y-5\nG41.1 D2 G1 X0 Y0\nG1 X10\nG40 G0 X20 Y-5\nM2",
    "zero_diameter_tool": "G21 F100\nG0 X-5 Y-5\nG41.1 D0\nG1 X0 Y0\nG1 X10\nG3 X10 Y10 R5\nG40\nG0 X-5\nM2",
    "line_reversal_gouge": "G21 F100\nG0 X-5 Y0\nG41.1 D4\nG1 X0 Y0\nG1 X10\nG1 X9\nG1 Y10\nM2",
    "arc_entry_inside_too_big": "G21 F100\nG0 X0 Y0\nG41.1 D8\nG3 X6 Y6 I0 J3\nM2",
    # rejections
    "entry_too_short": "G21 F100\nG0 X0 Y0\nG41 D10\nG1 X0.05\nM2",
    "entry_arc_too_short": "G21 F100\nG0 X0 Y0\nG41.1 D4\nG3 X1 Y1 R1\nM2",
    "concave_too_small": "G21 F100\nG0 X-5 Y-5\nG41.1 D4\nG1 X0 Y0\nG1 X10\nG1 Y1\nG1 X20\nM2",
    "tool_bigger_than_arc": "G21 F100\nG0 X-5 Y-5\nG41.1 D6\nG1 X0 Y0\nG1 X10\nG3 X12 Y2 R2\nM2",
    "arc_concave_gouge": "G21 F100\nG0 X-5 Y0\nG41.1 D8\nG1 X0 Y0\nG1 X10\nG2 X11 Y1 R1\nG1 Y20\nM2",
    "arc_after_g40": "G21 F100\nG0 X-5 Y-5\nG41.1 D2\nG1 X0 Y0\nG1 X10\nG40\nG2 X12 Y2 R2\nM2",
    "comp_on_when_on": "G21 F100\nG41 D1\nG42 D2\nM2",
    "comp_in_g19": "G19 G21\nG41 D1\nM2",
    "plane_change": "G21 F100\nG41 D1\nG18\nM2",
    "coordinate_system": "G21 F100\nG41 D1\nG55\nM2",
    "tool_length_offset": "G21 F100\nG41 D1\nG43 H1\nM2",
    "tool_change": "G21 F100\nG41 D1\nT2 M6\nM2",
    "canned_cycle": "G21 F100\nG0 X-5 Y-5 Z5\nG41 D1\nG1 X0 Y0\nG81 X5 Y5 R2 Z-1\nM2",
    "g28": "G21 F100\nG41 D1\nG0 X-5\nG28\nM2",
    "g92": "G21 F100\nG41 D1\nG92 X0\nM2",
    "g53": "G21 F100\nG0 X-5 Y-5\nG41 D1\nG1 X0 Y0\nG53 G1 X5\nM2",
    "control_mode": "G21 F100\nG41 D1\nG61\nM2",
    "unknown_tool": "G21 F100\nG41 D33\nM2",
    "d_not_whole": "G21 F100\nG41 D1.5\nM2",
    "g41_1_without_d": "G21 F100\nG41.1\nM2",
    "l_not_in_g18": "G21 F100\nG41.1 D1 L3\nM2",
    "position_read_with_comp": "G21 F100\nG0 X-5\nG41 D1\nG1 X[#5420+10]\nM2",
    "d_without_comp": "G21 F100\nG1 X1 D1\nM2",
}


@pytest.fixture(scope="module")
def tool_table(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_tbl(tmp_path_factory.mktemp("tools") / "tools.tbl", TOOLS_1_20_INCH)


def compare_with_rs274(
    path: Path, tool_table: Path, tools: dict[int, tuple[float, float, int]], outcome: list[str] | None = None
) -> str | None:
    """None when the built-in interpreter agrees with rs274 on ``path``, else the difference.

    ``outcome`` receives rs274's verdict: ``"accepted"`` or ``"rejected: <message>"``.
    """
    status, canon, messages = run_rs274(path, tool_table=tool_table)
    if outcome is not None:
        outcome.append("accepted" if status == 0 else f"rejected: {rs274_error(messages, str(path)).message}")
    try:
        ours = interpret_file(path, tools=tools)
        our_error: ContourfeedError | None = None
    except ContourfeedError as error:
        ours, our_error = None, error
    if status != 0:
        reference = rs274_error(messages, str(path))
        if our_error is None:
            return f"rs274 rejects ({reference.format()}), we accept"
        assert reference.location is not None and our_error.location is not None
        if reference.location.line != our_error.location.line:
            return f"rs274 rejects line {reference.location.line}, we line {our_error.location.line}"
        theirs = reference.message.removeprefix("rs274: ")
        if theirs != our_error.message:
            return f"messages differ: rs274 {theirs!r}, we {our_error.message!r}"
        return None
    if our_error is not None:
        return f"we reject: {our_error.format()}"
    assert ours is not None
    return first_difference(ours, parse_canon(canon, str(path), skip_splines=True), splines=spline_lines(canon))


@pytest.mark.rs274
@pytest.mark.parametrize("name", sorted(PROBES))
def test_comp_probe_matches_rs274(name: str, tmp_path: Path, tool_table: Path, rs274: str) -> None:
    path = tmp_path / f"{name}.ngc"
    path.write_text(PROBES[name] + "\n", encoding="ascii")
    assert compare_with_rs274(path, tool_table, TOOLS_MM) is None


def test_motions_chain_through_compensation() -> None:
    """Every motion starts where the previous one ended (queue rewrites and the exit after G40)."""
    program = interpret(PROBES["square_right_outside"] + "\n", tools=TOOLS_MM)
    motions = program.motions
    for before, after in zip(motions, motions[1:]):
        assert after.start == pytest.approx(before.end, abs=1e-12)


def test_square_outside_has_corner_arcs() -> None:
    """G42 around a counter-clockwise square: an arc of the tool radius about each corner."""
    program = interpret(PROBES["square_right_outside"] + "\n", tools=TOOLS_MM)
    arcs = [m for m in program.motions if m.kind == "arc"]
    assert len(arcs) == 4  # (5, 0) on the entry, then (10, 0), (10, 10), (0, 10)
    radius = TOOLS_MM[5][1] / 2.0
    corners = {(5.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)}
    for arc in arcs:
        assert arc.center is not None and (round(arc.center[0], 9), round(arc.center[1], 9)) in corners
        assert (arc.end[0] - arc.center[0]) ** 2 + (arc.end[1] - arc.center[1]) ** 2 == pytest.approx(radius ** 2)
    inside = interpret(PROBES["square_left_inside"] + "\n", tools=TOOLS_MM)
    assert all(m.kind == "line" for m in inside.motions if m.feed is not None)


def test_tool_geometry_forms() -> None:
    assert tool_geometry(None) == (0.0, 0.0, 0)
    assert tool_geometry(2.5) == (2.5, 0.0, 0)
    assert tool_geometry((1.0, 6.0)) == (1.0, 6.0, 0)
    assert tool_geometry((1.0, 6.0, 3)) == (1.0, 6.0, 3)

    class Entry:
        z_offset = 4.0
        diameter = 8.0

    assert tool_geometry(Entry()) == (4.0, 8.0, 0)
