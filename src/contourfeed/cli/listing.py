"""The motion table of ``contourfeed parse``, formatted for all motions at once.

:func:`table_text` gives exactly the text of formatting each motion with ``%``, row by row
(``ROW``, ``ARC``): on programs of 10^5 motions the row-by-row formatting took about a quarter
of the command's time. Here the fields become characters with whole-array numpy operations
(one 97-character row per motion, the arcs' tail added to theirs); a field that would not
come out the same that way (a number near a rounding tie at the 4th decimal, one wider than
its column, another kind or unit, turns above 9) has its row formatted with ``%`` instead.
Short tables are formatted row by row: importing numpy costs more than it saves there.
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import chain, repeat
from operator import attrgetter, eq, is_

#: One motion's row: line, kind, units, feed, end (x y z a b c); an arc adds centre and normal.
ROW = "%6d %-5s %-4s %10s   " + " ".join(["%10.4f"] * 6)
ARC = "   center " + " ".join(["%10.4f"] * 3) + " normal " + " ".join(["%10.4f"] * 3) + " turns %d"
HEADER = f"{'line':>6} {'kind':<5} {'units':<4} {'feed':>10}   end (x y z a b c)"

#: From this many motions on, the table is formatted with numpy.
VECTOR_MIN = 50_000

_KINDS = {"rapid": b"rapid", "line": b"line ", "arc": b"arc  ", "nurbs": b"nurbs"}
_UNITS = {"inch": b"inch", "mm": b"mm  "}
_KIND_CODES = {kind: code for code, kind in enumerate(_KINDS)}
_UNIT_CODES = {unit: code for code, unit in enumerate(_UNITS)}
_LINE, _KIND, _UNIT, _FEED, _END = map(attrgetter, ("line", "kind", "units", "feed", "end"))
_WHOLE = _FRACTION = None  # see _tables
_KIND_TEXT = _UNIT_TEXT = None  # the same as uint8 arrays, one row per code (the last: another)
_WIDTH = 97  # a row without the arc's tail, with its line end
_ARC_WIDTH = 90  # the arc's tail (turns of one digit)


def row_text(motion) -> str:  # noqa: ANN001 - Motion
    """One motion's row (without line end), formatted with ``%``."""
    feed = "-" if motion.feed is None else "%.4f" % motion.feed
    text = ROW % (motion.line, motion.kind, motion.units, feed, *motion.end)
    if motion.kind == "arc":
        text += ARC % (*motion.center, *motion.normal, motion.turns)
    return text


def table_text(motions: Sequence) -> str:  # noqa: ANN001 - Sequence[Motion]
    """The header and one row per motion, each line ended by a newline."""
    if len(motions) < VECTOR_MIN:
        return "\n".join(chain((HEADER,), map(row_text, motions))) + "\n"
    return HEADER + "\n" + _vector_rows(motions).decode("ascii")


def _tables(np):  # noqa: ANN001, ANN202
    """Characters of the integer part (sign, 4 digits, right-aligned) of 0..9999 and -0..-9999,
    and of the 4 decimals 0000..9999, one row each."""
    value = np.arange(10_000)
    digits = np.stack([48 + (value // 10**j) % 10 for j in (3, 2, 1, 0)], axis=1).astype(np.uint8)
    fraction = digits.copy()
    count = 1 + (value >= 10) + (value >= 100) + (value >= 1000)
    whole = np.full((2, 10_000, 5), ord(" "), np.uint8)
    position = np.arange(4)
    shown = position[None, :] >= 4 - count[:, None]
    whole[:, :, 1:] = np.where(shown, digits, ord(" "))
    whole[1, np.arange(10_000), 4 - count] = ord("-")
    return whole.reshape(20_000, 5), fraction


def _fixed(values, np):  # noqa: ANN001, ANN202 - float array (..., k) -> uint8 (..., k, 11), bool (...)
    """``" " + "%10.4f"`` of each value as characters, and where that is exact.

    Exact: the value times 10^4 rounds (``rint``) to the integer that ``%.4f`` gives (its
    correctly rounded decimal), unless the product lies within two ulps of a half-integer
    (where the rounding of the product itself may decide; two ulps of the products below 10^8
    are less than 3e-8, so a distance to the nearest integer of 0.5 - 3e-8 or more counts as
    near); below 10^4 in magnitude (then the
    text fits 10 characters; larger values are rare and formatted with ``%``).
    """
    global _WHOLE, _FRACTION  # noqa: PLW0603 - made on first use
    if _WHOLE is None:
        _WHOLE, _FRACTION = _tables(np)
    negative = np.signbit(values)
    scaled = np.abs(values) * 1e4
    fits = scaled < 99_999_999.0  # also false for NaN
    if not fits.all():
        scaled[~fits] = 0.0
    rounded = np.rint(scaled)
    # two ulps of numbers below 10^8 are less than 3e-8
    exact = fits & (np.abs(scaled - rounded) < 0.49999997)
    number = rounded.astype(np.int32)
    whole = number // 10_000
    fraction = number - whole * 10_000
    out = np.empty(values.shape + (11,), np.uint8)
    out[..., 0] = ord(" ")
    out[..., 1:6] = _WHOLE[whole + 10_000 * negative]
    out[..., 6] = ord(".")
    out[..., 7:] = _FRACTION[fraction]
    return out, exact & (whole < 10_000)


def _vector_rows(motions: Sequence) -> bytes:  # noqa: ANN001
    import numpy as np

    global _KIND_TEXT, _UNIT_TEXT  # noqa: PLW0603 - made on first use (numpy is imported here)
    if _KIND_TEXT is None:
        _KIND_TEXT = np.frombuffer(b"".join(_KINDS.values()) + b"?????", np.uint8).reshape(-1, 5)
        _UNIT_TEXT = np.frombuffer(b"".join(_UNITS.values()) + b"????", np.uint8).reshape(-1, 4)

    count = len(motions)
    kinds = list(map(_KIND, motions))
    units = list(map(_UNIT, motions))
    feeds = list(map(_FEED, motions))
    lines = np.fromiter(map(_LINE, motions), np.int64, count)
    exact = (lines >= 0) & (lines < 1_000_000)
    lines = np.where(exact, lines, 0).astype(np.int32)
    rows = np.empty((count, _WIDTH), np.uint8)
    try:
        ends = np.fromiter(chain.from_iterable(map(_END, motions)), float, 6 * count).reshape(count, 6)
    except (TypeError, ValueError):  # not six numbers each: formatted (and reported) row by row
        return ("\n".join(map(row_text, motions)) + "\n").encode("ascii")
    # line (%6d), kind, units
    for j in range(6):
        place = (48 + (lines // 10**j) % 10).astype(np.uint8)
        rows[:, 5 - j] = np.where((lines >= 10**j) | (j == 0), place, ord(" "))
    codes = np.fromiter(map(_KIND_CODES.get, kinds, repeat(len(_KINDS))), np.int64, count)
    rows[:, 7:12] = _KIND_TEXT[codes]
    exact &= codes < len(_KINDS)
    codes = np.fromiter(map(_UNIT_CODES.get, units, repeat(len(_UNITS))), np.int64, count)
    rows[:, 13:17] = _UNIT_TEXT[codes]
    exact &= codes < len(_UNITS)
    rows[:, [6, 12, 28, 29]] = ord(" ")
    rows[:, 96] = ord("\n")
    # feed ("%10s" of "-" or "%.4f": the same as "%10.4f" for a number)
    rapid = np.fromiter(map(is_, feeds, repeat(None)), bool, count)
    try:
        values = np.array(feeds, float)  # None: NaN
    except (TypeError, ValueError):
        return ("\n".join(map(row_text, motions)) + "\n").encode("ascii")
    text, ok = _fixed(values, np)
    text[rapid] = np.frombuffer(b"%11s" % b"-", np.uint8)
    ok |= rapid
    rows[:, 17:28] = text
    exact &= ok
    # end
    text, ok = _fixed(ends, np)
    rows[:, 30:96] = text.reshape(count, 66)
    exact &= ok.all(axis=1)
    # arcs: the tail after the row
    arcs = np.flatnonzero(np.fromiter(map(eq, kinds, repeat("arc")), bool, count))
    special = {int(k): None for k in np.flatnonzero(~exact)}
    if len(arcs):
        arc_motions = [motions[k] for k in arcs.tolist()]
        try:
            centers = np.array([m.center for m in arc_motions], float).reshape(len(arcs), 3)
            normals = np.array([m.normal for m in arc_motions], float).reshape(len(arcs), 3)
            turns = np.array([m.turns for m in arc_motions])
            if turns.dtype.kind not in "iu":
                raise TypeError
        except (TypeError, ValueError):
            centers = normals = None
        tails = np.empty((len(arcs), _ARC_WIDTH + _WIDTH), np.uint8)
        tails[:, :96] = rows[arcs, :96]
        tails[:, -1] = ord("\n")
        if centers is None:
            good = np.zeros(len(arcs), bool)
        else:
            tails[:, 96:] = np.frombuffer(
                (" " * 3 + "center " + " " * 32 + " normal " + " " * 32 + " turns 0\n").encode(), np.uint8)
            text, ok = _fixed(centers, np)
            tails[:, 105:138] = text.reshape(len(arcs), 33)
            good = ok.all(axis=1)
            text, ok = _fixed(normals, np)
            tails[:, 145:178] = text.reshape(len(arcs), 33)
            good &= ok.all(axis=1) & (turns >= 0) & (turns <= 9)
            tails[:, 185] = 48 + np.clip(turns, 0, 9)
        good &= exact[arcs]
        tails_bytes = tails.tobytes()
        size = _ARC_WIDTH + _WIDTH
        for n, (k, fine) in enumerate(zip(arcs.tolist(), good.tolist(), strict=True)):
            special[k] = tails_bytes[n * size:(n + 1) * size] if fine else None
    body = rows.tobytes()
    if not special:
        return body
    pieces = []
    previous = 0
    for k in sorted(special):
        pieces.append(body[previous * _WIDTH:k * _WIDTH])
        piece = special[k]
        pieces.append(piece if piece is not None else (row_text(motions[k]) + "\n").encode("ascii"))
        previous = k + 1
    pieces.append(body[previous * _WIDTH:])
    return b"".join(pieces)
