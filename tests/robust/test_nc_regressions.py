"""Inputs the fuzzers found: each once gave a result marked ok with a non-finite value."""

from __future__ import annotations

import math

import pytest

from contourfeed.errors import NCError
from contourfeed.nc import interpret


@pytest.mark.parametrize(
    ("text", "message", "line"),
    [
        # a bracket whose product overflows: LinuxCNC's rs274 says "Calculation resulted in 'infinity'"
        ("G1 X[10**200*10**200] F100\nM2\n", "Calculation resulted in 'infinity'", 1),
        ("#1=[10**200*10**200]\nG1 X#1 F1\nM2\n", "Calculation resulted in 'infinity'", 1),
        ("#1=[10**200]\n#2=[#1*#1]\nG1 X#2 F1\nM2\n", "Calculation resulted in 'infinity'", 2),
        ("G1 X[[10**200*10**200]-[10**200*10**200]] F1\nM2\n", "Calculation resulted in 'infinity'", 1),
        ("G1 X[1/10**-200/10**-200] F1\nM2\n", "Calculation resulted in 'infinity'", 1),
        # incremental steps that sum past the largest float
        ("G91 G1 X[10**308] F1\nX[10**308]\nM2\n", "not finite", 2),
    ],
)
def test_overflow_is_an_error_with_its_line(text: str, message: str, line: int) -> None:
    with pytest.raises(NCError, match=message) as caught:
        interpret(text, filename="overflow.ngc")
    assert caught.value.location is not None
    assert caught.value.location.file == "overflow.ngc"
    assert caught.value.location.line == line


def test_overflow_inside_a_loop_body_is_reported_by_the_compiled_reader_too() -> None:
    # A loop body is compiled into closures from its second pass on: the overflow on pass 3
    # must be reported as by the reference reader, not stored as infinity.
    text = "#1=1\no1 repeat [5]\n#1=[#1*10**150]\no1 endrepeat\nG1 X#1 F1\nM2\n"
    with pytest.raises(NCError, match="infinity") as caught:
        interpret(text)
    assert caught.value.location.line == 3


def test_large_finite_values_stay_accepted() -> None:
    program = interpret("G1 X[10**300] F1\nG1 X[10**200*10**100*0.5] F1\nM2\n")
    assert [m.end[0] for m in program.motions] == [1e300, 0.5e300]
    assert all(math.isfinite(v) for m in program.motions for v in m.end)


@pytest.mark.parametrize("character", ["\r", "\x0b", "\x0c", "\x1c", "\x1d", "\x1e", "\x85", "\u2028", "\u2029"])
def test_text_and_file_count_lines_alike(character: str, tmp_path) -> None:  # noqa: ANN001
    # Text was split with str.splitlines (which also breaks at these characters), a file at
    # "\n" only: the same program reported different lines. rs274 says "Bad character" on line 1.
    from contourfeed.nc import interpret_file

    text = f"G1 X1 F1{character}G1 X[\nM2\n"
    path = tmp_path / "p.ngc"
    path.write_bytes(text.encode("utf-8"))
    with pytest.raises(NCError) as from_text:
        interpret(text, filename="p.ngc")
    with pytest.raises(NCError) as from_file:
        interpret_file(path, filename="p.ngc")
    assert from_text.value.format() == from_file.value.format()
    assert from_text.value.location.line == 1
    assert "Bad character" in from_text.value.message


def test_zero_radius_within_tolerance_is_an_error_not_a_division() -> None:
    # The end point is within LinuxCNC's radius tolerance of the start, so "radius too small"
    # does not apply; rs274 then prints a NaN centre. Found by the text/file agreement fuzz.
    with pytest.raises(NCError, match="R0") as caught:
        interpret("G21 G90 G17 F1000\nG2 X0.000100 R0.000000\nM2\n")
    assert caught.value.location.line == 2
