"""The audit of LinuxCNC's block checks (``read_g``, ``check_g_codes``, ``check_m_codes``,
``check_other_codes``) and of tool length offsets, one probe per rule, each against ``rs274``.

Both interpreters get the conformance tool table (tools 1-20). A probe rs274 accepts must give
the same motions (end points, centres, feeds to 1e-4; the start points to the rounding); a
probe rs274 rejects must be rejected by us on the same line. docs/nc_conformance.md is the
table of these rules; :data:`DIFFERENT` are the deliberate differences, each with its reason.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from contourfeed.errors import ContourfeedError
from contourfeed.nc import interpret_file
from contourfeed.nc.rs274_frontend import parse_canon, rs274_error, run_rs274
from contourfeed.nc.tool_table import parse_tool_table

from .conformance import CONFORMANCE_TOOL_TABLE, first_difference

TOOLS = parse_tool_table(CONFORMANCE_TOOL_TABLE, "conformance.tbl")

AUDIT: dict[str, str] = {
    "read_g_g80_with_g0": "G0 G17 G21 G40 G49 G80 G90 X1\nG1 X2 F10\nM2",
    "read_g_g0_then_g80": "G80 G0 X1\nG1 G80 X2 F10\nM2",
    "read_g_two_motion": "G0 X1\nG0 G1 X2 F10\nM2",
    "read_g_fraction": "G0 X1\nG1.5 X2\nM2",
    "read_g_unknown": "G0 X1\nG12 X2\nM2",
    "read_g_negative": "G0 X1\nG-1 X2\nM2",
    "read_g_near_integer": "G0.9999 X1\nG1.00001 X2 F10\nM2",
    "read_g_out_of_range": "G0 X1\nG100 X2\nM2",
    "g4_p_missing": "G0 X1\nG4\nM2",
    "g4_with_g2": "G0 X1\nG4 G2 X2 Y0 R1 P1 F10\nM2",
    "g10_bad_l": "G0 X1\nG10 L3 P1 X1\nM2",
    "g10_p_not_integer": "G0 X1\nG10 L2 P1.5 X1\nM2",
    "g10_l2_p_range": "G0 X1\nG10 L2 P10 X1\nM2",
    "g10_l1_p_range": "G0 X1\nG10 L1 P0 Z1\nM2",
    "g53_with_g2": "G0 X1\nG53 G2 X2 Y0 R1 F10\nM2",
    "g53_incremental": "G0 X1\nG91 G53 G0 X1\nM2",
    "g53_incremental_mode": "G91\nG0 X1\nG53 G0 X1\nM2",
    "g53_g90_in_block": "G91\nG0 X1\nG53 G90 G0 X1\nM2",
    "too_many_m": "G0 X1\nM3 M8 M48 M62 P1 M70 M6\nM2",
    "two_m_same_group": "G0 X1\nM3 M4\nM2",
    "a_in_cycle": "G0 X0 Y0 Z1\nG81 X1 Y1 Z-1 R0.5 A10 F10\nM2",
    "d_without_comp": "G0 X1\nG1 X2 D1 F10\nM2",
    "e_unused": "G0 X1\nG1 X2 E1 F10\nM2",
    "h_with_g43": "T1 M6\nG43 H1\nG0 X1\nM2",
    "h_unused": "G0 X1 H1\nM2",
    "i_unused": "G0 X1 I1\nM2",
    "j_unused": "G1 X1 J1 F10\nM2",
    "k_unused": "G0 X1 K1\nM2",
    "l_unused": "G0 X1 L1\nM2",
    "l_with_cycle": "G0 X0 Y0 Z1\nG91 G81 X1 Y0 Z-1 R0.5 L3 F10\nG90 G80\nM2",
    "p_unused": "G0 X1 P1\nM2",
    "p_not_integer_arc": "G0 X1 Y0\nG3 X1 Y0 I-1 J0 P1.5 F10\nM2",
    "p_zero_arc": "G0 X1 Y0\nG3 X1 Y0 I-1 J0 P0 F10\nM2",
    "p_with_g64": "G64 P0.1\nG1 X1 F10\nM2",
    "p_m19_range": "G0 X1\nM19 P3\nM2",
    "q_unused": "G0 X1 Q1\nM2",
    "q_with_g83": "G0 X0 Y0 Z1\nG83 X1 Y1 Z-1 R0.5 Q0.3 F10\nG80\nM2",
    "r_unused": "G0 X1 R1\nM2",
    "r_m19_range": "G0 X1\nM19 R400\nM2",
    "s_missing_g96": "G0 X1\nG96 D100\nM2",
    "g33_unsupported": "G0 X1\nG33 Z-1 K0.1\nM2",
    "g76_unsupported": "G0 X1\nG76 P0.05 Z-1 I-0.1 J0.01 K0.05\nM2",
    "g38_unsupported": "G0 X1\nG38.2 Z-1 F10\nM2",
    "g43_h": "T1 M6\nG43 H2\nG0 X1\nG43 H0\nG0 X2\nG49\nG0 X3\nM2",
    "g43_same_line_m6": "G0 X0 Y0 Z5\nT2 M6 G43 H2\nG0 Z10\nG0 X1\nM2",
    "g43_before_m6": "G0 Z5\nG43 H1\nT2 M6\nG0 X2\nM2",
    "g43_1": "G0 X1\nG43.1 Z2 X0.5\nG0 Y1\nG49\nG0 Y2\nM2",
    "g43_2": "T1 M6 G43\nG0 Z1\nG43.2 H2\nG0 X1\nM2",
    "g43_2_axes": "G0 Z1\nG43.2 Z2\nG0 X1\nM2",
    "g43_unknown_tool": "G0 X1\nG43 H77\nG0 X2\nM2",
    "g53_with_offset": "T2 M6 G43\nG0 X1 Z1\nG53 G0 Z0\nG0 X2\nM2",
    "g28_with_offset": "G28.1\nT1 M6 G43\nG0 X1 Z3\nG28\nM2",
    "g10_l1": "G10 L1 P3 Z1.5\nT3 M6 G43\nG0 X1\nM2",
    "g10_l10": "G0 Z2\nG10 L10 P2 Z0\nT2 M6\nG43\nG0 X1\nM2",
    "g10_l11": "G0 Z2\nG10 L11 P2 Z0.5\nT2 M6\nG43\nG0 X1\nM2",
    "m61": "M61 Q2\nG43\nG0 X1\nG43 H2\nG0 X2\nM2",
    "unknown_tool_t": "G0 X1\nT99\nM2",
    "unknown_tool_m61": "G0 X1\nM61 Q99\nM2",
    "g43_inch": "G20 T1 M6 G43\nG0 X1 Z1\nG21\nG0 X2\nM2",
    "tool_changes_mixed": ("G21 G90\nT1 M6\nG43 H1\nG0 X50 Y0 Z10\nG1 Z0 F3000\nG1 X0 Y50\nT2 M6 G43 H2\nG0 Z20\n"
                           "G1 X0 Y-50 Z0\nG43 H3\nT3 M6\nG1 X5\nG43.1 Z3\nG1 X6\nG49\nG1 X7\nM2"),
    "g43_after_units_change": "G21 T1 M6 G43\nG0 X0 Z0\nG20\nG43 H2\nG0 X1\nM2",
}

#: The offset in force after G20/G21: rs274's canonical interface keeps the number it was given
#: (GET_EXTERNAL_TOOL_LENGTH_ZOFFSET returns it unconverted), a machine's converts it, as we do.
UNITS_QUIRK = ("rs274 keeps the tool length offset's number through G20/G21 (its stand-alone canonical "
               "interface does not convert it); LinuxCNC on a machine converts it, as we do")

#: Probes where we differ on purpose: what rs274 does and why we do not.
DIFFERENT: dict[str, str] = {
    "g43_inch": UNITS_QUIRK + " (the end points agree, the offset in force does not)",
    "g43_after_units_change": UNITS_QUIRK + " (the next G43 moves the program position by the difference)",
    "g38_unsupported": "rs274 prints a STRAIGHT_PROBE to the programmed point; the move ends where the probe "
                       "trips, which no offline planner knows: rejected (so is the rs274 front end's import)",
}


@pytest.mark.rs274
@pytest.mark.parametrize("name", sorted(AUDIT))
def test_rule_matches_rs274(name: str, tmp_path: Path, rs274: str) -> None:
    path = tmp_path / f"{name}.ngc"
    path.write_text(AUDIT[name] + "\n")
    status, canon, messages = run_rs274(path, tools=TOOLS)
    try:
        ours = interpret_file(path, tools=TOOLS)
        our_error = None
    except ContourfeedError as error:
        ours, our_error = None, error
    if name in DIFFERENT:
        # still different (else the entry and docs/nc_conformance.md are out of date)
        assert status == 0
        if our_error is None:
            reference_program = parse_canon(canon, str(path))
            assert ours is not None
            assert first_difference(ours, reference_program) is not None or any(
                a.tool_offset != pytest.approx(b.tool_offset, abs=1e-4)
                for a, b in zip(ours.motions, reference_program.motions, strict=True)), DIFFERENT[name]
        return
    if status != 0:
        reference = rs274_error(messages, str(path))
        assert our_error is not None, f"rs274 rejects: {reference.format()}"
        assert our_error.location is not None and reference.location is not None
        assert our_error.location.line == reference.location.line, (our_error.format(), reference.format())
        return
    assert our_error is None, our_error.format()
    reference_program = parse_canon(canon, str(path))
    assert ours is not None
    assert first_difference(ours, reference_program) is None, first_difference(ours, reference_program)
    for a, b in zip(ours.motions, reference_program.motions, strict=True):
        assert a.start == pytest.approx(b.start, abs=2e-3), (a, b)
        assert a.tool_offset == pytest.approx(b.tool_offset, abs=1e-4), (a, b)


def test_g80_gives_way_to_another_motion_code() -> None:
    from contourfeed.nc import interpret

    program = interpret("G0 G17 G21 G40 G49 G80 G90 X1\nG1 G80 X2 F10\nM2\n")
    assert [m.kind for m in program.motions] == ["rapid", "line"]


@pytest.mark.rs274
def test_parameter_file_against_rs274(tmp_path: Path, rs274: str) -> None:
    from contourfeed.nc.var_file import parse_parameter_file

    params = parse_parameter_file("5161 1.0\n5163 2.0\n5210 1\n5211 0.5\n5220 2\n5221 1.0\n5241 4.0\n5243 -0.5\n")
    path = tmp_path / "offsets.ngc"
    path.write_text("G21 G0 X0 Y0 Z0\nG28\nG54 G0 X1\nG20 G30\nG92.1\nG0 X0\nT2 M6 G43\nG53 G0 Z0\nM2\n")
    status, canon, messages = run_rs274(path, tools=TOOLS, parameters=params)
    assert status == 0, messages
    ours = interpret_file(path, tools=TOOLS, parameters=params)
    reference = parse_canon(canon, str(path))
    assert first_difference(ours, reference) is None, first_difference(ours, reference)


def _assert_continuous(program) -> None:  # noqa: ANN001 - Program
    from contourfeed.path.build import build_path

    path = build_path(program)  # raises GeometryError where two segments do not meet
    for before, after in zip(path.segments[:-1], path.segments[1:], strict=False):
        end = before.evaluate(np.array([before.length]))[0][0]
        start = after.evaluate(np.array([0.0]))[0][0]
        assert np.allclose(end, start, atol=1e-6), (before.info.line, after.info.line, end, start)


def test_tool_changes_keep_the_controlled_point_path_continuous() -> None:
    from contourfeed.nc import interpret

    text = ("G21 G90\nT1 M6\nG43 H1\nG0 X50 Y0 Z10\nG1 Z0 F3000\nG1 X0 Y50\nT2 M6 G43 H2\nG0 Z20\n"
            "G1 X0 Y-50 Z0\nG43 H3\nT3 M6\nG1 X5\nG43.1 Z3\nG1 X6\nG49\nG1 X7\nM2\n")
    program = interpret(text, tools=TOOLS)
    lengths = sorted({round(m.tool_offset[2], 9) for m in program.motions})
    assert lengths == pytest.approx(sorted([0.0, 3.0] + [TOOLS.tools[n].length for n in (1, 2, 3)]))
    _assert_continuous(program)


@pytest.mark.rs274
def test_rs274_front_end_tool_change_path_closes(linuxcnc_ncfiles: Path, rs274: str) -> None:
    """gmoccapy's two tools with G43: the rs274 import used to leave a 19.4 mm gap (block 7/8)."""
    from contourfeed.nc.rs274_frontend import interpret_rs274

    program = interpret_rs274(linuxcnc_ncfiles / "gmoccapy_2_tools_with_cutter_radius_compensation.ngc")
    assert len({m.tool_offset for m in program.motions}) == 2  # tool 3, then tool 1 (rs274's table)
    _assert_continuous(program)
