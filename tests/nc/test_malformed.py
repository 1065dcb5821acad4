"""Malformed programs through the CLI: one clear located error, exit 2, no traceback, no output."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

# (name, program bytes, expected line, fragment of the message)
CASES: list[tuple[str, bytes, int, str]] = [
    ("unknown_letter", b"G0 X1 E2 $\nM2\n", 1, "Bad character"),
    ("unknown_g", b"G0 X1\nG12 X2\nM2\n", 2, "Unknown g code"),
    ("unknown_m", b"M123\nM2\n", 1, "Unknown m code"),
    ("bad_number_two_points", b"G0 X1.2.3\nM2\n", 1, "bad number format"),
    ("bad_number_empty", b"G0 X\nM2\n", 1, "bad number format"),
    ("bad_number_sign_only", b"G1 F100 X-\nM2\n", 1, "bad number format"),
    ("u_axis", b"G0 U1\nM2\n", 1, "U, V and W"),
    ("w_axis", b"G0 X0\nG1 W1 F10\nM2\n", 2, "U, V and W"),
    ("two_words", b"G0 X1 X2\nM2\n", 1, "Multiple x words"),
    ("two_motion_codes", b"G0 G1 X1\nM2\n", 1, "same modal group"),
    ("missing_ijkr", b"G1 F100 X0\nG2 X1 Y1\nM2\n", 2, "R i j k words all missing"),
    ("k_in_xy", b"G17 G2 X1 K1 F10\nM2\n", 1, "K word given for arc in xy plane"),
    ("mixed_r_ijk", b"G2 X1 Y1 R1 I1 F10\nM2\n", 1, "Mixed radius-ijk"),
    ("radius_mismatch", b"G21 F10\nG2 X2.1 Y0 I1 J0\nM2\n", 2, "Radius to end of arc differs"),
    ("r_too_small", b"G2 X1 Y1 R0.5 F10\nM2\n", 1, "Arc radius too small"),
    ("r_same_point", b"G2 X0 Y0 R1 F10\nM2\n", 1, "Current point same as end point"),
    ("zero_radius", b"G2 X0 Y0 I0.0001 J0 F10\nM2\n", 1, "Zero-radius arc"),
    ("no_feed_g1", b"G1 X1\nM2\n", 1, "zero feed rate"),
    ("no_feed_arc", b"G0 X0\nG3 X1 Y1 I0.5 J0.5\nM2\n", 2, "zero feed rate"),
    ("inverse_time_no_f", b"G93 G1 X1 F1\nG1 X2\nM2\n", 2, "F word missing with inverse time"),
    ("divide_by_zero", b"#1=0\nG0 X[1/#1]\nM2\n", 2, "divide by zero"),
    ("mod_by_zero", b"G0 X[1 MOD 0]\nM2\n", 1, "divide by zero"),
    ("undefined_named", b"G0 X#<nowhere>\nM2\n", 1, "Named parameter #<nowhere> not defined"),
    ("parameter_range", b"G0 X#6000\nM2\n", 1, "Parameter number out of range"),
    ("sqrt_negative", b"G0 X[SQRT[-1]]\nM2\n", 1, "Negative argument to SQRT"),
    ("ln_zero", b"G0 X[LN[0]]\nM2\n", 1, "LN"),
    ("acos_range", b"G0 X[ACOS[2]]\nM2\n", 1, "ACOS out of range"),
    ("negative_power", b"G0 X[-8 ** 0.5]\nM2\n", 1, "negative to non integer power"),
    ("unclosed_bracket", b"G0 X[1+2\nM2\n", 1, "Unclosed expression"),
    ("unknown_operator", b"G0 X[1 FOO 2]\nM2\n", 1, "Unknown operation"),
    ("unclosed_comment", b"G0 X1 (no end\nM2\n", 1, "Unclosed comment"),
    ("nested_comment", b"G0 X1 (a (b) c)\nM2\n", 1, "Nested comment"),
    ("missing_equal", b"#1 5\nM2\n", 1, "Equal sign missing"),
    ("unbalanced_if", b"o100 if [0]\nG0 X1\nM2\n", 1, "without matching"),
    ("endif_without_if", b"G0 X1\no100 endif\nM2\n", 2, "endif without a matching if"),
    ("endwhile_without_while", b"o7 endwhile\nM2\n", 1, "endwhile without a matching while"),
    ("unbalanced_sub", b"o<s> sub\nG0 X1\nM2\n", 1, "without matching endsub"),
    ("call_undefined", b"o<nowhere> call\nM2\n", 1, "Unknown subroutine"),
    ("runaway_while", b"#1=0\no1 while [1]\n#1=[#1+1]\no1 endwhile\nM2\n", 2, "iterations"),
    ("no_program_end", b"G0 X1\nG0 X2\n", 2, "File ended with no percent sign or program end"),
    ("non_utf8", b"G0 X1\n(caf\xe9)\nM2\n", 2, "invalid UTF-8"),
    ("binary_nul", b"\x00\x01\x02\x03G0\nM2\n", 1, "Bad character"),
    ("binary_random", bytes(range(128, 256)) + b"\n", 1, "invalid UTF-8"),
    ("empty_file", b"", 1, "empty program"),
    ("only_blank_lines", b"\n\n  \n", 3, "File ended with no percent sign"),
    ("line_too_long", b"G0 X1" + b" " * 300 + b"\nM2\n", 1, "Command too long"),
    ("g53_incremental", b"G91 G53 G0 X1\nM2\n", 1, "G53 incremental"),
    ("comp_without_d", b"G41.1 F10\nM2\n", 1, "G41.1 with no D word"),
    ("comp_d_not_whole", b"G42 D1.5\nM2\n", 1, "G42 requires D word to be a whole number"),
    ("comp_entry_short", b"G0 X0 Y0\nG41.1 D4 F100\nG1 X1.5\nM2\n", 3,
     "Length of cutter compensation entry move is not greater than the tool radius"),
    ("comp_radius_too_big", b"G0 X0 Y0\nG41.1 D4 F100\nG1 X10\nG3 X12 Y2 I0 J2\nM2\n", 4,
     "Tool radius not less than arc radius with comp"),
    ("comp_concave_gouge", b"G0 X0 Y0\nG41.1 D4 F100\nG1 X10\nG1 Y1\nG1 X20\nM2\n", 5,
     "Straight feed in concave corner cannot be reached by the tool without gouging"),
    ("comp_without_tool_table", b"G0 X-5\nG42 D3\nM2\n", 2, "G42 needs the diameter of tool 3, and there is no tool table"),
    ("comp_twice", b"G41.1 D1\nG42.1 D1\nM2\n", 2, "Cannot turn cutter radius comp on when on"),
    ("comp_in_g19", b"G19 G41.1 D1\nM2\n", 1, "Cutter radius compensation allowed only in XY, XZ planes"),
    ("comp_arc_after_g40", b"G0 X0 Y0\nG41.1 D2 F100\nG1 X10\nG40\nG2 X12 Y2 R2\nM2\n", 5,
     "must be straight, not an arc"),
    ("probe", b"G38.2 Z-1 F10\nM2\n", 1, "G38.2 probing is not supported: the end point of a probing move"),
    ("dwell_without_p", b"G4\nM2\n", 1, "Dwell time P word missing"),
    ("cycle_r_below_z", b"G0 Z1\nG81 X1 Y1 R-1 Z0 F10\nM2\n", 2, "R less than Z"),
    ("deep_expression", b"G0 X" + b"[" * 80 + b"1" + b"]" * 80 + b"\nM2\n", 1, "nested deeper"),
    ("return_outside_sub", b"o1 return\nM2\n", 1, "return outside a subroutine"),
    ("axis_without_motion", b"G80 X1\nM2\n", 1, "Cannot use axis values"),
]

LOCATED = re.compile(r"^(?P<file>[^\n]+):(?P<line>\d+):(?P<col>\d+): error: (?P<message>.+)$")


def test_enough_cases() -> None:
    assert len(CASES) >= 40


@pytest.mark.parametrize(("name", "content", "line", "fragment"), CASES, ids=[case[0] for case in CASES])
def test_malformed_program(tmp_path: Path, name: str, content: bytes, line: int, fragment: str) -> None:
    program = tmp_path / f"{name}.ngc"
    program.write_bytes(content)
    before = set(tmp_path.iterdir())
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    done = subprocess.run(
        [sys.executable, "-m", "contourfeed", "parse", str(program), "--json"],
        capture_output=True, text=True, errors="replace", env=env, cwd=tmp_path, check=False, timeout=120,
    )
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert '"kind"' not in done.stdout and done.stdout.strip() == ""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    match = LOCATED.match(lines[0])
    assert match is not None, lines[0]
    assert match.group("file") == str(program)
    assert int(match.group("line")) == line, lines[0]
    assert int(match.group("col")) >= 1
    assert fragment in match.group("message"), lines[0]
    assert set(tmp_path.iterdir()) == before, "an output file was created"
