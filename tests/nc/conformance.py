"""Shared helpers of the LinuxCNC conformance test: compare two Programs' motions."""

from __future__ import annotations

import math
import re

from contourfeed.nc.program import Motion, Program

#: The tool table both interpreters get in the conformance test: tools 1-20 with non-zero
#: lengths and diameters (inch, as rs274 reads its table).
CONFORMANCE_TOOL_TABLE = "".join(
    f"T{n} P{n} Z{0.1 * n + 0.05:.3f} D{0.01 * n + 0.1:.3f} ;tool {n}\n" for n in range(1, 21)
)

TOLERANCE = 1e-4  # program units (rs274 prints 4 decimals)
NC_SUFFIXES = {".ngc", ".nc", ".tap", ".gcode", ".cnc", ".gcmc"}


def _close(a: tuple[float, ...] | None, b: tuple[float, ...] | None, tol: float) -> bool:
    if a is None or b is None:
        return a is b
    return all(abs(x - y) <= tol for x, y in zip(a, b, strict=True))


_NURBS = re.compile(r"^\s*\d+\s+N(\d+)\S*\s+NURBS_FEED\((\d+)", re.MULTILINE)


def spline_lines(canon: str) -> set[int]:
    """Source lines where rs274 printed a NURBS_FEED (a spline, printed without its points)."""
    return {int(match.group(1)) for match in _NURBS.finditer(canon)}


def first_difference(ours: Program, reference: Program, tol: float = TOLERANCE,
                     splines: set[int] = frozenset()) -> str | None:  # type: ignore[assignment]
    """None when the motion sequences agree, else a description of the first difference.

    ``splines``: lines whose spline rs274 did not print (:func:`spline_lines`); our motions of
    those lines are left out of the comparison (their end is checked by the next motion's).
    """
    mine = tuple(m for m in ours.motions if m.line not in splines)
    theirs = reference.motions
    for k, (a, b) in enumerate(zip(mine, theirs)):
        problem = _motion_difference(a, b, tol)
        if problem:
            return f"motion {k} (our line {a.line}, rs274 line {b.line}): {problem}"
    if len(mine) != len(theirs):
        return f"{len(mine)} motions, rs274 has {len(theirs)}"
    return None


def _motion_difference(a: Motion, b: Motion, tol: float) -> str | None:
    if a.kind != b.kind:
        return f"kind {a.kind} != {b.kind}"
    # rs274 rounds to 4 decimals; allow that rounding on top of the tolerance
    slack = tol + 0.5e-4 + 1e-9
    if not _close(a.end, b.end, slack):
        return f"end {a.end} != {b.end}"
    if (a.feed is None) != (b.feed is None) or (a.feed is not None and abs(a.feed - b.feed) > slack):  # type: ignore[operator]
        return f"feed {a.feed} != {b.feed}"
    if a.kind == "arc":
        if not _close(a.center, b.center, slack):
            return f"center {a.center} != {b.center}"
        if not _close(a.normal, b.normal, 1e-12):
            return f"normal {a.normal} != {b.normal}"
        if a.turns != b.turns:
            return f"turns {a.turns} != {b.turns}"
    if a.units != b.units:
        return f"units {a.units} != {b.units}"
    if not _close(a.work_offset, b.work_offset, slack):
        return f"work offset {a.work_offset} != {b.work_offset}"
    return None
