"""Small probe programs, each interpreted by us and by LinuxCNC's rs274: the motions must agree.

Every feature the built-in interpreter implements is exercised here against the oracle, with
the conformance tolerance (1e-4 program units on end points, centres and feeds; exact
direction and turns). A probe rs274 rejects must be rejected by us on the same line.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from contourfeed.errors import ContourfeedError
from contourfeed.nc import interpret_file
from contourfeed.nc.interpreter import RS274_DEFAULT_TOOLS_MM
from contourfeed.nc.rs274_frontend import parse_canon, rs274_error, run_rs274

from .conformance import first_difference

PROBES: dict[str, str] = {
    "units_switch": "G21 G0 X10 Y5 Z2\nG20\nG1 X1 F10\nG21\nG1 Y3\nM2",
    "incremental": "G91 G0 X1 Y1\nG1 X1 F100\nG1 Y-2 Z0.5\nG90 G1 X0\nM2",
    "g17_arcs": "G17 G0 X1 Y0\nG3 X0 Y1 I-1 J0 F100\nG2 X1 Y0 R1\nG3 X1 Y0 I-1 J0\nM2",
    "g18_arcs": "G18 G0 X1 Z0\nG3 X0 Z1 I-1 K0 F100\nG2 X1 Z0 R1\nG2 X1 Z0 I-1 K0 Y2\nM2",
    "g19_arcs": "G19 G0 Y1 Z0\nG3 Y0 Z1 J-1 K0 F100\nG2 Y1 Z0 R-1\nG3 Y1 Z0 J-1 P3 X1\nM2",
    "negative_r": "G0 X0 Y0\nG2 X2 Y0 R-1.5 F50\nG3 X0 Y0 R-1.5\nM2",
    "semicircle_r": "G0 X0 Y0\nG2 X2 Y0 R1 F50\nG3 X0 Y0 R1\nM2",
    "helix_turns": "G0 X1 Y0 Z0\nG3 X1 Y0 Z-3 I-1 J0 P4 F100\nM2",
    "absolute_ijk": "G90.1 G0 X2 Y0\nG3 X0 Y2 I0 J0 F100\nG91.1\nG3 X-2 Y0 I0 J-2\nM2",
    "arc_in_inch": "G20 G0 X1 Y0\nG3 X0 Y1 I-1 J0.001 F10\nM2",
    "arc_near_tolerance": "G21 G0 X0 Y0\nG2 X2.02 Y0 I1 J0 F10\nM2",
    "rotary_axes": "G0 A10 B20 C30\nG1 X1 A90 F100\nG1 C-45\nM2",
    "g53": "G10 L2 P1 X5 Y6 Z7\nG0 X1 Y1\nG53 G0 X0 Y0\nG53 G1 Z1 F10\nG1 X0\nM2",
    "g54_to_g59": "G10 L2 P2 X10\nG10 L2 P3 Y10\nG10 L2 P9 Z3\nG0 X1\nG55 G0 Y1\nG56 G0 X2\nG59.3 G0 Z0\nG54 G0 X0\nM2",
    "g10_l20": "G0 X3 Y4\nG10 L20 P1 X0 Y0\nG0 X1\nG10 L20 P2 X1\nG55 G0 Y1\nM2",
    "g10_active_system": "G0 X3\nG10 L2 P1 X1\nG0 Y1\nG10 L2 P0 X2\nG0 Y2\nM2",
    "g92_family": "G0 X5 Y5\nG92 X0 Y0\nG0 X1\nG92.2\nG0 Y1\nG92.3\nG0 Y2\nG92.1\nG0 X0\nM2",
    "g92_units": "G21 G0 X10\nG92 X0\nG20\nG0 X1\nG21\nG0 Y1\nM2",
    "g28_g30": "G28.1\nG0 X5 Y5\nG28\nG0 X2\nG30 X3\nG28 Z1\nM2",
    "inverse_time": "G0 X0 Y0\nG93 G1 X10 F2\nG2 X20 Y0 I5 J0 F1\nG1 A90 F3\nG94 F100\nG1 X0\nM2",
    "feed_persistence": "G1 X1 F100\nG0 X2\nG1 X3\nF50\nG1 X4\nM2",
    "g0_without_axes": "G1 X1 F10\nG0\nG1\nG1 F20\nM2",
    "dwell_and_stops": "G0 X1\nG4 P0.5\nM0\nG1 X2 F10\nM1\nG4 P1\nM2",
    "path_control": "G64 P0.01 Q0.02\nG1 X1 F10\nG61\nG1 X2\nG61.1\nG1 X3\nG64\nG1 X4\nM2",
    "planes_with_p": "G18 G0 X0 Z1\nG2 X0 Z-1 I0 K-1 P2 F10\nG19 G3 Y0 Z1 J0 K1 F10\nM2",
    "expressions": (
        "#1=2 #2=3\nG0 X[#1+#2*2] Y[[#1+#2]*2] Z[2**3**2/100]\n"
        "G0 X[-2**2] Y[7 MOD -3] Z[-7 MOD 3]\nG0 X[ABS[-1]+SQRT[16]+EXP[0]+LN[1]]\n"
        "G0 X[SIN[30]] Y[COS[60]] Z[TAN[45]]\nG0 X[ASIN[0.5]] Y[ACOS[0.5]] Z[ATAN[1]/[-1]]\n"
        "G0 X[FIX[-2.5]] Y[FUP[-2.5]] Z[ROUND[-2.5]]\nG0 X[ROUND[2.5]] Y[FIX[2.7]] Z[FUP[2.1]]\n"
        "G0 X[1 EQ 1.00001] Y[1 NE 2] Z[2 GT 1]\nG0 X[1 GE 1] Y[1 LT 1] Z[1 LE 1]\n"
        "G0 X[1 AND 0] Y[0 OR 3] Z[1 XOR 1]\nG0 X[1 + 2 LT 4 AND 3 - 3 EQ 0]\nM2"
    ),
    "parameters": (
        "#1=5\n#2=#1 #1=7\nG0 X#2 Y#1\n##1=9 (sets #7)\nG0 Z#7\n#<depth>=-1.5\n#<_global>=2\n"
        "G0 Z#<depth> X#<_global>\nG0 Y[EXISTS[#<depth>]+EXISTS[#<nope>]]\n#[10+1]=4\nG0 X#11\nM2"
    ),
    "predefined": "G20 G0 X1 Y2 Z3\nG0 X[#<_x>+#<_imperial>] Y[#<_metric>] Z[#5420]\nG21\nG0 X#<_x>\nM2",
    "named_spaces": "#<my value> = 3\nG0 X#<myvalue> Y # <my value>\nM2",
    "spaces_in_words": "G 0 X 1 . 5 Y - 2\ng1 x 2 f 1 0 0\nN 10 G1 Y1\nM2",
    "comments": "(plain) G0 X1 ; trailing\nG0 (inside) Y2 (MSG, hello)\n; whole line\nG0 X0\nM2",
    "block_delete": "G0 X1\n/G0 X5\nG0 Y1\nM2",
    "percent_wrapper": "%\nG0 X1\nG1 X2 F10\n%\nG0 X9\n",
    "sub_call": (
        "o<square> sub\nG1 X#1 F100\nG1 Y#1\nG1 X0\nG1 Y0\no<square> endsub\n"
        "o<square> call [2]\no<square> call [3]\nM2"
    ),
    "sub_return_value": (
        "o<twice> sub\no<twice> return [#1*2]\no<twice> endsub\n"
        "o<twice> call [4]\nG0 X#<_value>\nM2"
    ),
    "numbered_sub_locals": (
        "#1=9\no100 sub\n#1=1\n#<loc>=5\nG0 X#1 Y#<loc>\no100 endsub\no100 call\nG0 Z#1\nM2"
    ),
    "nested_calls": (
        "o<inner> sub\nG1 X[#1+1] F10\no<inner> endsub\n"
        "o<outer> sub\no<inner> call [#1]\nG1 Y#1\no<outer> endsub\no<outer> call [2]\nM2"
    ),
    "if_elseif_else": (
        "#1=2\no1 if [#1 EQ 1]\nG0 X1\no1 elseif [#1 EQ 2]\nG0 X2\no1 elseif [#1 EQ 2]\nG0 X3\n"
        "o1 else\nG0 X4\no1 endif\no2 if [0]\nG0 Y1\no2 else\nG0 Y2\no2 endif\nM2"
    ),
    "while_loop": "#1=0\no10 while [#1 LT 5]\nG1 X#1 F10\n#1=[#1+1]\no10 endwhile\nM2",
    "do_while": "#1=0\no11 do\nG1 Y#1 F10\n#1=[#1+1]\no11 while [#1 LT 3]\nM2",
    "repeat": "o12 repeat [3]\nG91 G1 X1 F10\no12 endrepeat\nG90\nM2",
    "break_continue": (
        "#1=0\no13 while [1]\n#1=[#1+1]\no14 if [#1 EQ 2]\no13 continue\no14 endif\n"
        "G1 X#1 F10\no15 if [#1 GE 4]\no13 break\no15 endif\no13 endwhile\nM2"
    ),
    "do_continue_break": (
        "#1=0\no30 do\n#1=[#1+1]\no31 if [#1 EQ 2]\no30 continue\no31 endif\nG1 X#1 F10\n"
        "o32 if [#1 GE 5]\no30 break\no32 endif\no30 while [#1 LT 9]\nG0 Y1\nM2"
    ),
    "reject_repeat_continue": "#1=0\no33 repeat [4]\n#1=[#1+1]\no34 if [#1 EQ 3]\no33 continue\no34 endif\nG1 X#1 F10\no33 endrepeat\nM2",
    "do_continue": (
        "#1=0\no30 do\n#1=[#1+1]\no31 if [#1 EQ 2]\no30 continue\no31 endif\nG1 X#1 F10\n"
        "o30 while [#1 LT 4]\nG0 Y1\nM2"
    ),
    "reject_repeat_break": "#1=0\no33 repeat [4]\n#1=[#1+1]\no34 if [#1 EQ 3]\no33 break\no34 endif\nG1 X#1 F10\no33 endrepeat\nM2",
    "nested_loops": (
        "#1=0\no20 while [#1 LT 3]\n#2=0\no21 while [#2 LT 2]\nG1 X#1 Y#2 F10\n#2=[#2+1]\n"
        "o21 endwhile\n#1=[#1+1]\no20 endwhile\nM2"
    ),
    "recursion": (
        "o<down> sub\no1 if [#1 GT 0]\nG1 X#1 F10\no<down> call [#1-1]\no1 endif\no<down> endsub\n"
        "o<down> call [5]\nM2"
    ),
    "polar": "G0 X1 Y1\nG90 G0 ^90\nG0 @2\nG91 G0 @1 ^90\nG90 G0 @1 ^30 Z1\nM2",
    "g81_absolute": "G0 X0 Y0 Z1\nG81 X1 Y1 R0.5 Z-1 F10\nX2\nY2 Z-2\nG80\nG0 Z3\nM2",
    "g81_g99": "G0 Z1\nG99 G81 X1 Y1 R0.5 Z-1 F10\nX2\nG98 X3\nG80\nM2",
    "g81_incremental_l": "G0 X0 Y0 Z1\nG91 G81 X1 Y0.5 R-0.5 Z-1 L3 F10\nX1 R-0.2 Z-0.5\nG90 G80\nM2",
    "cycle_mode_mix": "G0 X1 Y0 Z0\nG81 R.1 Z-0.5 F60\nG91 G81 X1 R.1 Z-0.5 L3\nG90 G98 X0 Y0\nG80\nM2",
    "cycle_polar": "G20 G0 X2.5 Y0 Z0\nG81 R.1 Z-0.5 F60\n^120\nG90 @1 ^33\nG91 G81 @1 R.1 Z-0.5 L3\nG90 G80\nM2",
    "g82_dwell": "G0 Z1\nG82 X1 Y1 R0.5 Z-1 P0.5 F10\nG80\nM2",
    "g83_peck": "G0 Z1\nG83 X1 Y1 R0.5 Z-1 Q0.4 F10\nG80\nM2",
    "g73_chip_break": "G0 Z1\nG73 X1 Y1 R0.5 Z-1 Q0.3 F10\nG80\nM2",
    "g85_g89": "G0 Z1\nG85 X1 Y1 R0.5 Z-1 F10\nG89 X2 P0.2\nG80\nM2",
    "cycle_g18": "G18 G0 Y1\nG81 X1 Z1 R0.5 Y-1 F10\nG80\nM2",
    "cycle_inch": "G20 G0 Z1\nG83 X1 Y1 R0.5 Z-0.2 Q0.1 F10\nG80\nM2",
    "tool_length": "G21\nT1 M6\nG43\nG0 X1\nG43 H2\nG0 X2\nG53 G0 Z0\nG28\nG49\nG0 X3\nM2",
    "tool_length_same_block": "G20 G0 Z1\nT3 M6 G43\nG0 X1\nG53 G0 Z0\nG10 L20 P1 Z2\nG0 X2\nM2",
    "diameter_mode": "G7 G0 X4\nG1 X2 F10\nG8 G0 X4\nM2",
    "m70_m72": "G21 G90\nM70\nG20 G91\nG0 X1\nM72\nG0 X1\nM2",
    "external_sub": "G0 X1\no<helper> call [3]\nG0 X0\no<helper> call [4]\nM2",
    # rejections (same line as rs274)
    "reject_radius": "G0 X0 Y0\nG2 X2.1 Y0 I1 J0 F10\nM2",
    "reject_r_small": "G0 X0\nG1 X0 F10\nG3 X2 Y2 R1\nM2",
    "reject_no_feed": "G0 X1\nG2 X2 Y1 R1\nM2",
    "reject_undefined": "G0 X0\n#1 = #<undefined>\nM2",
    "reject_no_end": "G0 X1\n",
    "reject_unknown_g": "G0 X1\nG12\nM2",
    "reject_unused_e": "G0 X1\nG0 X1 E2\nM2",
    "reject_unused_h": "G0 X1\nG1 X2 F1 H2\nM2",
    "reject_unused_q": "G0 X1\nG0 X1 Q2\nM2",
    "reject_unused_p": "G0 X1\nG0 X1 P2\nM2",
    "reject_unused_i": "G0 X1\nG1 X1 F10 I1\nM2",
    "reject_unused_r": "G0 X1\nG0 X1 R2\nM2",
    "reject_unused_l": "G0 X1\nG0 X1 L2\nM2",
    "reject_unused_k": "G0 X1\nG0 X1 K1\nM2",
    "sticky_arc_words": "G0 X0 Y0\nG2 X2 Y0 R1 F10\nX0 Y0 R-1\nG3 X2 I1 J0\nM2",
}


#: A subroutine file next to the probes (LinuxCNC opens name.ngc for an undefined o<name>).
HELPER = "o<helper> sub\nG1 X#1 Y[#1*2] F10\nG2 X[#1+1] Y[#1*2] I0.5 J0\no<helper> endsub\nM2\n"


@pytest.fixture(scope="module")
def probe_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    directory = tmp_path_factory.mktemp("probes")
    (directory / "helper.ngc").write_text(HELPER)
    return directory


@pytest.mark.rs274
@pytest.mark.parametrize("name", sorted(PROBES))
def test_probe_matches_rs274(name: str, probe_dir: Path, rs274: str) -> None:
    path = probe_dir / f"{name}.ngc"
    text = PROBES[name]
    path.write_text(text if text.endswith("\n") else text + "\n")
    status, canon, messages = run_rs274(path)
    try:
        ours = interpret_file(path, tools=RS274_DEFAULT_TOOLS_MM)
        our_error = None
    except ContourfeedError as error:
        ours = None
        our_error = error
    if status != 0:
        reference_error = rs274_error(messages, str(path))
        assert our_error is not None, f"rs274 rejects: {reference_error.format()}"
        assert our_error.location is not None
        assert our_error.location.line == reference_error.location.line, (our_error.format(), reference_error.format())
        return
    assert our_error is None, our_error.format()
    reference = parse_canon(canon, str(path))
    assert len(reference.motions) > 0 or name.startswith("reject")
    assert first_difference(ours, reference) is None, first_difference(ours, reference)
    # the front end's start points (rebuilt from offsets, tool lengths and units) agree too,
    # to the rounding of rs274's 4 decimals carried through a change of units
    for a, b in zip(ours.motions, reference.motions, strict=True):
        assert a.start == pytest.approx(b.start, abs=2e-3), (a, b)
