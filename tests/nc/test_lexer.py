"""Line cleaning: comments, case, white space, block delete, N numbers, columns."""

from __future__ import annotations

import pytest

from contourfeed.nc.lexer import MAX_LINE_LENGTH, LexError, clean_line, raw_column


def test_comments_case_and_spaces() -> None:
    line = clean_line("G1 x 1 . 5 (Move Here) Y-2 ; trailing Note")
    assert line.text == "g1x1.5y-2"
    assert line.comments == ("Move Here", " trailing Note")
    assert not line.block_delete and not line.percent


def test_block_delete_and_line_number() -> None:
    line = clean_line("/ N0120 G0 X1")
    assert line.block_delete
    assert line.text == "g0x1"


def test_percent_line() -> None:
    assert clean_line("  %  ").percent


@pytest.mark.parametrize(
    ("raw", "message", "column"),
    [
        ("G0 X1 (open", "Unclosed comment found", 6),
        ("G0 (a (b) c)", "Nested comment found", 6),
        ("G0 X1 )", "Unmatched ')'", 6),
        ("G0 X\x01", "Bad character", 4),
        ("G0 X1" + " " * MAX_LINE_LENGTH, "Command too long", MAX_LINE_LENGTH),
    ],
)
def test_lexical_errors(raw: str, message: str, column: int) -> None:
    with pytest.raises(LexError) as caught:
        clean_line(raw)
    assert message in caught.value.message
    assert caught.value.column == column


def test_longest_line_is_accepted() -> None:
    raw = "G0 X1" + " " * (MAX_LINE_LENGTH - 5)
    assert len(raw) == MAX_LINE_LENGTH
    assert clean_line(raw).text == "g0x1"


def test_raw_column_maps_back_through_spaces_and_comments() -> None:
    raw = "G1 (c) X 1 Y[1/0]"
    text = clean_line(raw).text  # "g1x1y[1/0]"
    assert raw_column(raw, text.index("y")) == raw.index("Y") + 1
    assert raw_column(raw, text.index("/")) == raw.index("/") + 1
