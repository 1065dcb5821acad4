"""Canned drilling cycles G73, G81, G82, G83, G85, G89 as LinuxCNC's ``convert_cycle_*``.

Coordinates are in the cycle's plane order (aa, bb along the plane, cc along its axis;
G17: X Y Z, G18: Z X Y, G19: Y Z X). The cycle calls ``traverse(aa, bb, cc)``,
``feed(aa, bb, cc)`` and ``dwell(seconds)``; the caller turns those into motions.
G84, G86, G87 and G88 need spindle synchronisation or orientation: they are rejected upstream.
"""

from __future__ import annotations

from collections.abc import Callable

#: G73/G83 retract distance above the previous depth, inch (LinuxCNC G83_RAPID_DELTA).
RAPID_DELTA_INCH = 0.010

Move = Callable[[float, float, float], None]


class CycleError(Exception):
    """A canned cycle LinuxCNC would reject."""


def drill_cycle(
    code: int,
    aa: float,
    bb: float,
    r: float,
    clear_cc: float,
    bottom: float,
    *,
    q: float | None,
    p: float | None,
    inch: bool,
    traverse: Move,
    feed: Move,
    dwell: Callable[[float], None],
) -> None:
    """One repetition of a cycle at (aa, bb), after the move to the R plane.

    Parameters
    ----------
    code : int
        G code in tenths (730, 810, 820, 830, 850, 890).
    aa, bb : float
        Hole position in the plane.
    r, clear_cc, bottom : float
        R plane, retract height (R or the old height, G99/G98) and hole bottom (program units).
    q, p : float or None
        Peck increment (G73/G83) and dwell in s (G82/G89).
    inch : bool
        Units in force (for the peck retract distance).
    """
    if code == 810:
        feed(aa, bb, bottom)
        traverse(aa, bb, clear_cc)
    elif code == 820:
        feed(aa, bb, bottom)
        dwell(p or 0.0)
        traverse(aa, bb, clear_cc)
    elif code in (730, 830):
        if q is None or q <= 0.0:
            raise CycleError("Q word missing with G73 or G83" if q is None else "Negative Q value used")
        delta = RAPID_DELTA_INCH if inch else RAPID_DELTA_INCH * 25.4
        depth = r - q
        while depth > bottom:
            feed(aa, bb, depth)
            if code == 830:
                traverse(aa, bb, r)
                traverse(aa, bb, depth + delta)
            else:
                traverse(aa, bb, depth + delta)
            depth -= q
        feed(aa, bb, bottom)
        traverse(aa, bb, clear_cc)
    elif code == 850:
        feed(aa, bb, bottom)
        feed(aa, bb, r)
        if clear_cc > r:
            traverse(aa, bb, clear_cc)
    elif code == 890:
        feed(aa, bb, bottom)
        dwell(p or 0.0)
        feed(aa, bb, r)
        if clear_cc > r:
            traverse(aa, bb, clear_cc)
    else:  # pragma: no cover - filtered upstream
        raise CycleError(f"cycle G{code / 10:g} not supported")
