"""The ``(CFPOLY c0 c1 c2 c3 c4 c5)`` comment: a block's squared-feed polynomial in NC units.

In an annotated program every motion block carries one such comment. With sigma in [0, 1] the
normalised arc length along that block (the angle for a rotary-only block), the squared feed in
(program units per minute)^2 is ``P(sigma) = sum_k c_k sigma^k`` and the feed is
``sqrt(max(P, 0))``. Coefficients are written with Python's shortest round-trip representation
(up to 17 significant digits), so a written polynomial reads back bit for bit.

Inside the library the squared feed is in (m/s)^2 (rad/s for rotary-only blocks); the factor
between the two is applied to every coefficient at the edge (:func:`to_program_units`,
:func:`from_program_units`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contourfeed.errors import NCError, SourceLocation

N_COEFFICIENTS = 6

FeedUnits = Literal["mm", "inch", "deg"]

#: Metres (or radians) per program unit.
_UNIT_SI = {"mm": 1e-3, "inch": 25.4e-3, "deg": math.pi / 180.0}

_COMMENT = re.compile(r"\(\s*cfpoly\b([^)]*)\)?", re.IGNORECASE)
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
#: A well-formed comment: six numbers (the writer's own form), read without the token loop.
_WELL_FORMED = re.compile(r"\(\s*cfpoly\s+" + r"\s+".join([f"({_NUMBER.pattern})"] * N_COEFFICIENTS) + r"\s*\)",
                          re.IGNORECASE)


@dataclass(frozen=True, slots=True)
class CfpolyComment:
    """One CFPOLY comment found in NC text.

    Parameters
    ----------
    line : int
        1-based line.
    col : int
        1-based column of the opening parenthesis.
    coefficients : (6,) tuple of float
        c0..c5 in (program units per minute)^2.
    """

    line: int
    col: int
    coefficients: tuple[float, ...]


def format_cfpoly(coefficients: ArrayLike) -> str:
    """The comment text ``(CFPOLY c0 c1 c2 c3 c4 c5)`` for coefficients in NC units.

    Raises
    ------
    NCError
        Unless there are exactly 6 finite coefficients.
    """
    c = np.asarray(coefficients, dtype=float).ravel()
    if c.size != N_COEFFICIENTS:
        raise NCError(f"CFPOLY needs {N_COEFFICIENTS} coefficients, got {c.size}")
    if not np.all(np.isfinite(c)):
        raise NCError(f"CFPOLY coefficients must be finite, got {c.tolist()}")
    return "(CFPOLY " + " ".join(repr(float(x)) for x in c) + ")"


def format_cfpoly_rows(coefficients: ArrayLike) -> list[str]:
    """:func:`format_cfpoly` of every row of coefficients (M, 6) in NC units."""
    c = np.asarray(coefficients, dtype=float).reshape(-1, N_COEFFICIENTS)
    if not np.all(np.isfinite(c)):
        bad = c[np.flatnonzero(~np.all(np.isfinite(c), axis=1))[0]]
        raise NCError(f"CFPOLY coefficients must be finite, got {bad.tolist()}")
    return ["(CFPOLY " + " ".join(repr(x) for x in row) + ")" for row in c.tolist()]


def parse_cfpoly_line(text: str, *, line: int = 1, file: str | None = None) -> CfpolyComment | None:
    """The CFPOLY comment of one NC line, or None when it has none.

    The keyword is case-insensitive and may be surrounded by any spacing; the six numbers are
    separated by white space.

    Raises
    ------
    NCError
        With file:line:col for an unterminated comment, a wrong number of coefficients, a token
        that is not a number, or a second CFPOLY comment on the line.
    """
    matches = list(_COMMENT.finditer(text))
    if not matches:
        return None
    if len(matches) > 1:
        raise NCError("more than one CFPOLY comment on the line",
                      location=SourceLocation(file, line, matches[1].start() + 1))
    m = matches[0]
    col = m.start() + 1
    if not m.group(0).endswith(")"):
        raise NCError("unterminated CFPOLY comment (missing ')')", location=SourceLocation(file, line, col))
    body_start = m.start(1)
    values: list[float] = []
    for tok in re.finditer(r"\S+", m.group(1)):
        tok_col = body_start + tok.start() + 1
        if not _NUMBER.fullmatch(tok.group(0)):
            raise NCError(f"CFPOLY coefficient {len(values)} is not a number: {tok.group(0)!r}",
                          location=SourceLocation(file, line, tok_col))
        values.append(float(tok.group(0)))
    if len(values) != N_COEFFICIENTS:
        raise NCError(f"CFPOLY needs {N_COEFFICIENTS} coefficients, found {len(values)}",
                      location=SourceLocation(file, line, col))
    return CfpolyComment(line=line, col=col, coefficients=tuple(values))


def find_cfpoly(text: str, *, file: str | None = None) -> list[CfpolyComment]:
    """Every CFPOLY comment of an NC program, in line order (see :func:`parse_cfpoly_line`)."""
    found = []
    for number, content in enumerate(text.splitlines(), start=1):
        if "(" not in content:
            continue
        well = _WELL_FORMED.search(content)
        if well is not None:
            # the same comment as parse_cfpoly_line finds, if it is the line's only one
            first = _COMMENT.search(content)
            if first is not None and first.start() == well.start() and _COMMENT.search(content, first.end()) is None:
                found.append(CfpolyComment(line=number, col=well.start() + 1,
                                           coefficients=tuple(float(x) for x in well.groups())))
                continue
        comment = parse_cfpoly_line(content, line=number, file=file)
        if comment is not None:
            found.append(comment)
    return found


def feed_scale(units: FeedUnits) -> float:
    """Program units per minute per m/s (per rad/s for ``"deg"``)."""
    try:
        return 60.0 / _UNIT_SI[units]
    except KeyError:
        raise NCError(f"unknown feed units {units!r} (expected one of {sorted(_UNIT_SI)})") from None


def to_program_units(coefficients_si: ArrayLike, units: FeedUnits) -> NDArray[np.float64]:
    """Coefficients of P in (m/s)^2 (or (rad/s)^2) -> (program units per minute)^2.

    Both are over the same normalised parameter sigma of the block, so only the squared feed
    scale changes: c_nc = c_si * (60 / unit)^2.
    """
    return np.asarray(coefficients_si, dtype=float) * feed_scale(units) ** 2


def from_program_units(coefficients_nc: ArrayLike, units: FeedUnits) -> NDArray[np.float64]:
    """Inverse of :func:`to_program_units`."""
    return np.asarray(coefficients_nc, dtype=float) / feed_scale(units) ** 2


def blocks_to_feed(
    coefficients_nc: Sequence[ArrayLike] | NDArray[np.float64],
    lengths_si: ArrayLike,
    units: FeedUnits | Sequence[FeedUnits],
    *,
    s_start: float = 0.0,
):
    """A :class:`~contourfeed.execution.feedpoly.PiecewiseFeed` from the CFPOLY polynomials of consecutive
    blocks.

    Parameters
    ----------
    coefficients_nc : (K, 6) array
        Each block's coefficients in (program units per minute)^2.
    lengths_si : (K,) array
        Block lengths along the path in m (rad for rotary-only blocks).
    units : str or sequence of str
        Units of each block ("mm", "inch", "deg").
    s_start : float
        Path parameter at the start of the first block in m.
    """
    from contourfeed.execution.feedpoly import PiecewiseFeed

    c = np.asarray(coefficients_nc, dtype=float)
    lengths = np.asarray(lengths_si, dtype=float)
    unit_list = [units] * c.shape[0] if isinstance(units, str) else list(units)
    if len(unit_list) != c.shape[0] or lengths.shape != (c.shape[0],):
        raise NCError(f"{c.shape[0]} polynomials need as many lengths and units")
    scale = np.array([feed_scale(u) ** 2 for u in unit_list])
    breaks = s_start + np.concatenate([[0.0], np.cumsum(lengths)])
    return PiecewiseFeed(breaks, c / scale[:, None])
