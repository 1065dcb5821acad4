"""The motion table of ``contourfeed parse``, formatted for all motions at once.

:func:`table_text` gives exactly the text of formatting each motion with ``%``, row by row
(``ROW``, ``ARC``): on programs of 10^5 motions the row-by-row formatting took about a quarter
of the command's time. Here no row is formatted: the rows are joined from pieces that are
each formatted once, in blocks of rows. A coordinate's piece (``" %10.4f"``) is looked up by
its value (CAM programs have a few thousand distinct coordinates for 10^5 motions), or by the
bits of the float in a block that holds a -0.0 (``0.0 == -0.0``, but their texts differ); an
axis that does not move in a block has its piece repeated; the kind, units and feed of a row
make one piece looked up by their values; only the line number and the arcs' tails are
formatted per row. Python's own iterators do the per-row work (``map``, ``zip``, slice
assignment, ``str.join``); numpy, which did it before, costs more to import (0.15-0.2 s CPU on
the benchmark machine) than the whole table takes now.
"""

from __future__ import annotations

import struct
import sys
from array import array
from collections.abc import Iterator, Sequence
from itertools import chain, compress, repeat
from operator import attrgetter, eq

#: One motion's row: line, kind, units, feed, end (x y z a b c); an arc adds centre and normal.
ROW = "%6d %-5s %-4s %10s   " + " ".join(["%10.4f"] * 6)
ARC = "   center " + " ".join(["%10.4f"] * 3) + " normal " + " ".join(["%10.4f"] * 3) + " turns %d"
HEADER = f"{'line':>6} {'kind':<5} {'units':<4} {'feed':>10}   end (x y z a b c)"

_LINE, _KIND, _UNIT, _FEED, _END = map(attrgetter, ("line", "kind", "units", "feed", "end"))
# native byte order and sizes, as array's "d" and "q"
_NEGATIVE_ZERO = struct.pack("=d", -0.0)
_FLOAT_OF_BITS = struct.Struct("=d").unpack
_BITS = struct.Struct("=q").pack
#: Pieces of a row: line, head (kind units feed), six coordinates, tail (an arc's, newline).
_PIECES = 9


class _Coordinates(dict):  # type: ignore[type-arg]
    """A coordinate -> ``" %10.4f"`` of it, formatted on first use (no key may be -0.0)."""

    def __missing__(self, value: float) -> str:
        text = self[value] = " %10.4f" % value
        return text


class _CoordinateBits(dict):  # type: ignore[type-arg]
    """The bits of a coordinate (an int64) -> ``" %10.4f"`` of the float, formatted on first use."""

    def __missing__(self, bits: int) -> str:
        text = self[bits] = " %10.4f" % _FLOAT_OF_BITS(_BITS(bits))[0]
        return text


class _Heads(dict):  # type: ignore[type-arg]
    """(kind, units, feed) -> the row's text between the line number and the end pose."""

    def __missing__(self, key: tuple[str, str, float | None]) -> str:
        kind, units, feed = key
        text = self[key] = " %-5s %-4s %10s  " % (kind, units, "-" if feed is None else "%.4f" % feed)
        return text


def row_text(motion) -> str:  # noqa: ANN001 - Motion
    """One motion's row (without line end), formatted with ``%``."""
    feed = "-" if motion.feed is None else "%.4f" % motion.feed
    text = ROW % (motion.line, motion.kind, motion.units, feed, *motion.end)
    if motion.kind == "arc":
        text += ARC % (*motion.center, *motion.normal, motion.turns)
    return text


def table_text(motions: Sequence) -> str:  # noqa: ANN001 - Sequence[Motion]
    """The header and one row per motion, each line ended by a newline."""
    return "".join(table_pieces(motions))


def table_pieces(motions: Sequence, rows: int = 4096) -> Iterator[str]:  # noqa: ANN001 - Sequence[Motion]
    """:func:`table_text` in pieces of ``rows`` rows (the header first), to be written one by one.

    Pieces of a few hundred kilobytes: the memory of one is reused for the next, where the
    whole text of a long program (10^7 bytes, twice: text and its encoding) would be new
    memory, and the page faults of new memory cost about as much as formatting it here.
    """
    yield HEADER + "\n"
    caches = (_Coordinates(), _CoordinateBits(), _Heads())
    for first in range(0, len(motions), rows):
        yield _rows(motions[first:first + rows], *caches)


def _rows(motions: Sequence, coordinates: _Coordinates, coordinate_bits: _CoordinateBits,  # noqa: ANN001
          heads: _Heads) -> str:
    """Each motion's :func:`row_text` and a newline, joined (the pieces looked up in the caches)."""
    count = len(motions)
    if not count:
        return ""
    ends = list(map(_END, motions))
    feeds = list(map(_FEED, motions))
    lines = list(map(_LINE, motions))
    if ends and set(map(len, ends)) != {6} or set(map(type, lines)) - {int} or 0.0 in feeds:
        # not six coordinates each (reported row by row), a line number that is not an int
        # (formatted by "%6d"), or a zero feed (0.0 == -0.0: its value cannot be its key)
        return "".join(row_text(motion) + "\n" for motion in motions)
    values = list(chain.from_iterable(ends))
    try:
        bits = array("d", values).tobytes()
    except (TypeError, ValueError, OverflowError):  # not numbers: formatted (and reported) row by row
        return "".join(row_text(motion) + "\n" for motion in motions)
    signed = _negative_zero_axes(bits)  # these columns keyed by the bits instead: slower, exact
    whole = array("q", bits) if signed else None
    kinds = list(map(_KIND, motions))
    tails = ["\n"] * count
    for k in compress(range(count), map(eq, kinds, repeat("arc"))):
        motion = motions[k]
        tails[k] = ARC % (*motion.center, *motion.normal, motion.turns) + "\n"
    pieces: list[str | None] = [None] * (_PIECES * count)
    pieces[0::_PIECES] = map(str.rjust, map(str, lines), repeat(6))  # "%6d" of an int
    pieces[1::_PIECES] = map(heads.__getitem__, zip(kinds, map(_UNIT, motions), feeds))
    for axis in range(6):
        if axis in signed:
            column: list[float] | list[int] = list(whole[axis::6])  # type: ignore[index]
            texts: dict[float, str] | dict[int, str] = coordinate_bits
        else:
            column = values[axis::6]
            texts = coordinates
        if column == [column[0]] * count:  # an axis that does not move (A B C, Y in a G18 program)
            pieces[2 + axis::_PIECES] = [texts[column[0]]] * count
        else:
            pieces[2 + axis::_PIECES] = map(texts.__getitem__, column)
    pieces[_PIECES - 1::_PIECES] = tails
    return "".join(pieces)  # type: ignore[arg-type]


def _negative_zero_axes(bits: bytes) -> set[int]:
    """The columns (axes) of the packed rows of six doubles ``bits`` that hold a -0.0.

    Its sign-and-exponent byte (0x80) is looked for among those bytes of the column only: found
    in few other doubles (negative ones below 2**-1007 in magnitude), and a search of all the
    bytes was slow on the many zero bytes of 0.0.
    """
    high = 7 if sys.byteorder == "little" else 0
    axes = set()
    for axis in range(6):
        tops = bits[high + 8 * axis::48]
        at = tops.find(0x80)
        while at >= 0:
            start = 48 * at + 8 * axis
            if bits[start:start + 8] == _NEGATIVE_ZERO:
                axes.add(axis)
                break
            at = tops.find(0x80, at + 1)
    return axes
