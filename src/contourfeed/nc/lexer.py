"""Line cleaning as LinuxCNC does it before reading words.

LinuxCNC (``close_and_downcase``) removes spaces and tabs outside comments, lower-cases
everything outside comments, takes ``( ... )`` and ``;`` comments out of the line, and
notes a leading ``/`` (block delete) and a leading ``N`` line number. This module does the
same and keeps the comments, so that the reader only sees words.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Longest line rs274 2.9 accepts (measured: 253 characters are "Command too long").
MAX_LINE_LENGTH = 252


class LexError(Exception):
    """A cleaning failure at a 0-based column of the raw line (turned into NCError upstream)."""

    def __init__(self, message: str, column: int) -> None:
        super().__init__(message)
        self.message = message
        self.column = column


@dataclass(slots=True)
class CleanLine:
    """One source line, cleaned.

    Parameters
    ----------
    text : str
        Lower-case words without white space, comments, block delete and N number.
    comments : tuple of str
        Text of the comments in order (``(...)`` without brackets, ``;`` without the mark).
    block_delete : bool
        The line started with ``/``.
    percent : bool
        The line is a ``%`` program delimiter.
    offsets : list of int or None
        Raw column (0-based) of every character of ``text``; only built on demand for errors.
    """

    text: str
    comments: tuple[str, ...]
    block_delete: bool
    percent: bool
    offsets: list[int] | None = None


_EMPTY: tuple[str, ...] = ()


def clean_line(raw: str, *, with_offsets: bool = False) -> CleanLine:
    """Clean one raw line (without its line terminator).

    Parameters
    ----------
    raw : str
        The line as read from the file.
    with_offsets : bool
        Also return the raw column of every kept character (for error columns).

    Raises
    ------
    LexError
        Unclosed or nested comment, a character that is not printable ASCII.
    """
    if len(raw) > MAX_LINE_LENGTH:
        raise LexError("Command too long", MAX_LINE_LENGTH)
    if not with_offsets and raw.isascii():
        quick = _clean_quick(raw)
        if quick is not None:
            return quick
    out: list[str] = []
    offsets: list[int] | None = [] if with_offsets else None
    comments: list[str] = []
    i = 0
    n = len(raw)
    while i < n:
        ch = raw[i]
        if ch == "(":
            end = raw.find(")", i + 1)
            if end < 0:
                raise LexError("Unclosed comment found", i)
            nested = raw.find("(", i + 1, end)
            if nested >= 0:
                raise LexError("Nested comment found", nested)
            comments.append(raw[i + 1 : end])
            i = end + 1
            continue
        if ch == ";":
            comments.append(raw[i + 1 :])
            break
        if ch == ")":
            raise LexError("Unmatched ')' outside a comment", i)
        if ch in " \t":
            i += 1
            continue
        if not (" " < ch < "\x7f"):
            raise LexError(f"Bad character {ch!r} used (not printable ASCII)", i)
        out.append(ch.lower())
        if offsets is not None:
            offsets.append(i)
        i += 1
    return _finish("".join(out), tuple(comments), offsets, raw)


def _clean_quick(raw: str) -> CleanLine | None:
    """Clean a well-formed ASCII line by slicing; None to use the checking loop instead."""
    parts: list[str] = []
    comments: list[str] = []
    i = 0
    while True:
        paren = raw.find("(", i)
        semi = raw.find(";", i)
        if paren < 0 and semi < 0:
            parts.append(raw[i:])
            break
        if semi >= 0 and (paren < 0 or semi < paren):
            parts.append(raw[i:semi])
            comments.append(raw[semi + 1 :])
            break
        end = raw.find(")", paren + 1)
        if end < 0 or raw.find("(", paren + 1, end) >= 0:
            return None  # unclosed or nested: the loop reports it with its column
        parts.append(raw[i:paren])
        comments.append(raw[paren + 1 : end])
        i = end + 1
    text = "".join(parts).replace(" ", "").replace("\t", "")
    if ")" in text or not text.isprintable():
        return None
    return _finish(text.lower(), tuple(comments) if comments else _EMPTY, None, raw)


def _finish(text: str, comments: tuple[str, ...], offsets: list[int] | None, raw: str) -> CleanLine:
    block_delete = False
    percent = False
    start = 0
    if text.startswith("/"):
        block_delete = True
        start = 1
    if text.startswith("%", start):
        percent = True
    if text.startswith("n", start):
        k = start + 1
        while k < len(text) and (text[k].isdigit() or text[k] == "."):
            k += 1
        if k == start + 1:
            raise LexError("Bad format of line number", _raw_col(offsets, start, raw))
        start = k
    if start:
        text = text[start:]
        if offsets is not None:
            offsets = offsets[start:]
    if not text.isascii():
        bad = next(c for c in text if not c.isascii())
        raise LexError(f"Bad character {bad!r} used (not printable ASCII)", raw.find(bad))
    return CleanLine(text, comments, block_delete, percent, offsets)


def _raw_col(offsets: list[int] | None, index: int, raw: str) -> int:
    if offsets is not None and index < len(offsets):
        return offsets[index]
    return 0


def raw_column(raw: str, clean_index: int) -> int:
    """1-based column in ``raw`` of character ``clean_index`` of the cleaned line's text."""
    try:
        line = clean_line(raw, with_offsets=True)
    except LexError as error:
        return error.column + 1
    offsets = line.offsets or []
    if not offsets:
        return 1
    if clean_index >= len(offsets):
        return offsets[-1] + 2
    return offsets[max(clean_index, 0)] + 1
