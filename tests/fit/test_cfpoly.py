"""The (CFPOLY c0 .. c5) comment: writing, reading back, errors with line and column, units."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from contourfeed.errors import NCError
from contourfeed.execution.feedpoly import PiecewiseFeed
from contourfeed.execution.cfpoly import (
    blocks_to_feed,
    feed_scale,
    find_cfpoly,
    format_cfpoly,
    from_program_units,
    parse_cfpoly_line,
    to_program_units,
)

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)


@given(st.lists(finite, min_size=6, max_size=6))
def test_round_trip_is_exact(values: list[float]) -> None:
    text = "G1 X1 Y2 " + format_cfpoly(values)
    comment = parse_cfpoly_line(text, line=7)
    assert comment is not None
    assert comment.coefficients == tuple(values)  # bit for bit
    assert comment.line == 7 and comment.col == text.index("(") + 1


def test_at_least_ten_significant_digits() -> None:
    c = [1234.56789012345, -0.000123456789012, 3.0, 1e-20, -7.123456789012e8, 0.1]
    text = format_cfpoly(c)
    assert text.startswith("(CFPOLY ") and text.endswith(")")
    assert text.count("(") == 1 and text.count(")") == 1
    tokens = text[1:-1].split()[1:]
    assert [float(tok) for tok in tokens] == c  # every digit needed to round-trip is written
    mantissa = tokens[0].replace(".", "")
    assert len(mantissa) >= 10 and len(tokens[4].split("e")[0].lstrip("-").replace(".", "")) >= 10


@pytest.mark.parametrize(
    "text",
    [
        "G1 X1 (CFPOLY 1 2 3 4 5 6)",
        "G1 X1 (cfpoly 1 2 3 4 5 6)",
        "G1 X1 (  CfPoly\t1   2 3 4 5   6  )",
        "G1 X1 (CFPOLY +1.0 2. .3e1 4E0 5.000 6e+0)",
    ],
)
def test_spacing_and_case(text: str) -> None:
    comment = parse_cfpoly_line(text)
    assert comment is not None
    assert comment.coefficients == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)


def test_lines_without_cfpoly() -> None:
    assert parse_cfpoly_line("G1 X1 (a comment) F100") is None
    assert parse_cfpoly_line("(CFPOLYGON 1 2 3 4 5 6)") is None


@pytest.mark.parametrize(
    ("text", "col", "message"),
    [
        ("G1 X1 (CFPOLY 1 2 3 4 5)", 7, "found 5"),
        ("G1 X1 (CFPOLY 1 2 3 4 5 6 7)", 7, "found 7"),
        ("G1 X1 (CFPOLY 1 2 x3 4 5 6)", 19, "coefficient 2 is not a number: 'x3'"),
        ("G1 X1 (CFPOLY 1 2 3 4 5 nan)", 25, "not a number"),
        ("G1 X1 (CFPOLY 1 2 3 4 5 6", 7, "unterminated"),
        ("(CFPOLY 1 2 3 4 5 6) G1 (CFPOLY 1 2 3 4 5 6)", 25, "more than one"),
    ],
)
def test_malformed_comments_name_line_and_column(text: str, col: int, message: str) -> None:
    with pytest.raises(NCError, match=message) as info:
        parse_cfpoly_line(text, line=12, file="part.ngc")
    assert info.value.location is not None
    assert (info.value.location.file, info.value.location.line, info.value.location.col) == ("part.ngc", 12, col)
    assert info.value.format().startswith(f"part.ngc:12:{col}: error: ")


def test_find_in_program() -> None:
    program = "%\nG21 G90\nG1 X10 F600 (CFPOLY 0 1 0 0 0 0)\n\nG1 X20 (cfpoly 1 -1 0 0 0 0)\nM2\n%\n"
    found = find_cfpoly(program, file="p.ngc")
    assert [c.line for c in found] == [3, 5]
    assert found[1].coefficients == (1.0, -1.0, 0.0, 0.0, 0.0, 0.0)


def test_format_rejects_bad_coefficients() -> None:
    with pytest.raises(NCError, match="6 coefficients"):
        format_cfpoly([1.0, 2.0])
    with pytest.raises(NCError, match="finite"):
        format_cfpoly([1.0, 2.0, 3.0, 4.0, 5.0, np.inf])


def test_unit_conversion() -> None:
    # 1 m/s = 60000 mm/min = 60000 / 25.4 in/min; 1 rad/s = 60 * 180 / pi deg/min
    assert feed_scale("mm") == pytest.approx(60000.0, rel=1e-15)
    assert feed_scale("inch") == pytest.approx(60000.0 / 25.4, rel=1e-15)
    assert feed_scale("deg") == pytest.approx(60.0 * 180.0 / np.pi, rel=1e-15)
    c = np.array([0.0, 0.01, -0.002, 0.0003, 0.0, 1e-5])  # (m/s)^2
    nc = to_program_units(c, "mm")
    np.testing.assert_allclose(nc, c * 60000.0**2, rtol=1e-15)
    np.testing.assert_allclose(from_program_units(nc, "mm"), c, rtol=1e-15)
    # the feed at sigma = 1 in mm/min equals the SI feed times 60000
    assert np.sqrt(nc.sum()) == pytest.approx(np.sqrt(c.sum()) * 60000.0, rel=1e-14)
    with pytest.raises(NCError, match="unknown feed units"):
        feed_scale("furlong")  # type: ignore[arg-type]


def test_blocks_to_feed_and_back_through_text() -> None:
    si = PiecewiseFeed([0.0, 0.01, 0.03], [[0.0, 0.02, 0.0, 0.0, 0.0, 0.0], [0.02, -0.01, 0.001, 0.0, 0.0, -0.011]])
    lines = [f"G1 X{i} " + format_cfpoly(to_program_units(c, "inch")) for i, c in enumerate(si.coefficients)]
    comments = find_cfpoly("\n".join(lines))
    back = blocks_to_feed([c.coefficients for c in comments], si.lengths, "inch")
    np.testing.assert_allclose(back.coefficients, si.coefficients, rtol=1e-15, atol=1e-20)
    np.testing.assert_array_equal(back.breaks, si.breaks)
    with pytest.raises(NCError, match="as many lengths"):
        blocks_to_feed(si.coefficients, [0.01], "mm")


@given(st.text(alphabet=st.sampled_from(list("(CFPOLYcfpoly )0123456789.eE+-x;\t")), max_size=60))
def test_any_line_parses_or_raises_ncerror(text: str) -> None:
    try:
        comment = parse_cfpoly_line(text, line=3)
    except NCError as err:
        assert err.location is not None and err.location.line == 3
        assert 1 <= (err.location.col or 0) <= len(text) + 1
    else:
        assert comment is None or len(comment.coefficients) == 6


def _line_by_line(text: str):  # noqa: ANN202
    """The reference of find_cfpoly: parse_cfpoly_line on every line (its result or its error)."""
    found = []
    for number, content in enumerate(text.splitlines(), start=1):
        try:
            comment = parse_cfpoly_line(content, line=number, file="p.ngc")
        except NCError as err:
            return err.format()
        if comment is not None:
            found.append(comment)
    return found


@given(st.lists(st.text(alphabet=st.sampled_from(list("(CFPOLYcfpoly )0123456789.eE+-x;\t")), max_size=50)
                | st.sampled_from(["G1 X1 (CFPOLY 1 2 3 4 5 6)", "(cfpoly  -1.5e3 2 .3 4. +5 6e-7 )",
                                   "(CFPOLY 1 2 3 4 5 6) G1 (CFPOLY 1 2 3 4 5 6)", "(CFPOLY 1 2 3 4 5 6",
                                   "(CFPOLY+1 2 3 4 5 6)", "(CFPOLY 1 2 3 4 5 6x)", "(CFPOLY 1 2 3 4 5 1e5.3)"]),
                max_size=6))
def test_find_in_program_is_the_line_by_line_parse(lines: list[str]) -> None:
    """The fast path for well-formed comments finds what the per-line parse finds, and raises
    the same error at the same place where a line is malformed."""
    text = "\n".join(lines)
    try:
        found = find_cfpoly(text, file="p.ngc")
    except NCError as err:
        found = err.format()  # type: ignore[assignment]
    assert found == _line_by_line(text)


def test_format_rows_is_format_row_by_row() -> None:
    from contourfeed.execution.cfpoly import format_cfpoly_rows

    rng = np.random.default_rng(2)
    c = rng.normal(size=(500, 6)) * 10.0 ** rng.uniform(-20, 20, (500, 6))
    c[::7, 3], c[::11, 2] = 0.0, -0.0
    assert format_cfpoly_rows(c) == [format_cfpoly(row) for row in c]
    c[17, 4] = np.nan
    with pytest.raises(NCError, match="must be finite"):
        format_cfpoly_rows(c)
