"""Canned drilling cycles G73, G81, G82, G83, G85, G89 as LinuxCNC's ``convert_cycle_*``.

Coordinates are in the cycle's plane order (aa, bb along the plane, cc along its axis;
G17: X Y Z, G18: Z X Y, G19: Y Z X). The cycle calls ``traverse(aa, bb, cc)``,
``feed(aa, bb, cc)`` and ``dwell(seconds)``; the caller turns those into motions.
G84, G86, G87 and G88 need spindle synchronisation or orientation: they are rejected upstream.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from contourfeed.nc.blocks import Block
from contourfeed.nc.codes import AXES, PLANE_AXES, PLANE_OFFSETS
from contourfeed.nc.control_flow import MAX_ITEMS
from contourfeed.nc.program import Event, PathControl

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


class CannedCycleMixin:
    """The canned-cycle method of :class:`contourfeed.nc.interpreter.Interpreter`."""

    def _cycle(self, code: int, block: Block) -> None:
        words = block.words
        first, second, axis = PLANE_AXES[self.plane]
        if self.inverse_time:
            raise self.error("Cannot use inverse time feed with canned cycle", 0)
        if self.feed <= 0.0:
            raise self.error("Cannot do g1 with zero feed rate", 0)
        cc_letter = AXES[axis]
        if "l" in words:
            repeat = words["l"]
            if repeat != int(repeat) or repeat < 0:
                raise self.error("Non-integer or negative L word with canned cycle", block.where["l"])
            repeat = int(repeat)
        else:
            repeat = 1
        if len(self.items) + 4 * repeat > MAX_ITEMS:
            raise self.error(f"canned cycle L{repeat} would make more than {MAX_ITEMS} motions "
                             "(bound on the program's size)", block.where["l"], resource=True)
        if self.previous_motion != code:
            # entering this cycle: R and the depth must be given (they are sticky only within it)
            if "r" not in words:
                raise self.error("R clearance plane unspecified in cycle", 0)
            if cc_letter not in words:
                plane_name = PLANE_OFFSETS[self.plane][3]
                raise self.error(f"{cc_letter.upper()} value unspecified in {plane_name} plane canned cycle", 0)
        r = words.get("r", self.cycle_r)
        cc = words.get(cc_letter, self.cycle_cc)
        pos = self.pos
        old_cc = pos[axis]
        if self.cycle_initial is None:
            self.cycle_initial = old_cc
        initial = self.cycle_initial
        a_letter, b_letter = AXES[first], AXES[second]
        polar = "@" in words or "^" in words
        if polar and self.plane != 170:
            raise self.error("Polar coordinates in a canned cycle need the XY plane (G17)", 0)
        if self.absolute:
            aa_inc = bb_inc = 0.0
            rr = r
            bottom = cc
            aa = words.get(a_letter, pos[first])
            bb = words.get(b_letter, pos[second])
            if polar:
                aa, bb = self._target(words)[0:2]
        else:
            aa_inc = words.get(a_letter, 0.0)
            bb_inc = words.get(b_letter, 0.0)
            rr = r + initial  # G91: R is relative to the cycle's initial level, Z to R
            bottom = rr + cc
            aa = pos[first]
            bb = pos[second]
        if rr < bottom:
            raise self.error(f"R less than {cc_letter.upper()} in cycle in {PLANE_OFFSETS[self.plane][3]} plane", 0)
        q = words.get("q")
        p = words.get("p")
        if code in (730, 830) and "q" not in words:
            q = self._cycle_q
        self._cycle_q = q
        saved_control = self.path_control
        self.path_control = PathControl("G61", None, None)

        def move(a: float, b: float, c: float, rapid: bool) -> None:
            target = list(self.pos)
            target[first] = a
            target[second] = b
            target[axis] = c
            self._straight(block, target, rapid=rapid)

        def traverse(a: float, b: float, c: float) -> None:
            move(a, b, c, True)

        def feed(a: float, b: float, c: float) -> None:
            move(a, b, c, False)

        def dwell(seconds: float) -> None:
            self.items.append(Event(self._line(), "dwell", seconds=seconds, text=f"G{code / 10:g} dwell"))

        # LinuxCNC: rise to the R plane first when the initial level is below it; G98 retracts
        # to the initial level (at least R), G99 to R
        if initial < rr:
            traverse(pos[first], pos[second], rr)
            old_cc = rr
        # first hole starts from max(height, R) under G99, from the initial level under G98
        old_cc = max(old_cc, rr) if self.retract_r else max(initial, rr)
        clear_cc = rr if self.retract_r else max(initial, rr)
        try:
            for _ in range(repeat):
                if polar and not self.absolute:
                    radius = math.hypot(aa, bb) + words.get("@", 0.0)
                    theta = math.radians(math.degrees(math.atan2(bb, aa)) + words.get("^", 0.0))
                    aa, bb = radius * math.cos(theta), radius * math.sin(theta)
                else:
                    aa += aa_inc
                    bb += bb_inc
                traverse(aa, bb, old_cc)
                if old_cc != rr:
                    traverse(aa, bb, rr)
                drill_cycle(code, aa, bb, rr, clear_cc, bottom, q=q, p=p, inch=self.inch,
                            traverse=traverse, feed=feed, dwell=dwell)
                old_cc = clear_cc
        except CycleError as error:
            raise self.error(str(error), 0) from None
        finally:
            self.path_control = saved_control
        self.cycle_r = r
        self.cycle_cc = cc
