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
