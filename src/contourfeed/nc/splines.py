"""Splines G5 (cubic), G5.1 (quadratic) and G5.2/G5.3 (NURBS) as LinuxCNC 2.9 executes them.

LinuxCNC's interpreter (``convert_spline``, ``convert_nurbs`` in interp_convert.cc) turns every
spline into one canonical ``NURBS_FEED(control points, order)``: G5 into a cubic (order 4)
with the control points current, current + (I, J), end + (P, Q), end; G5.1 into a quadratic
(order 3) with current, current + (I, J), end; G5.2 collects weighted control points (X Y P,
order L, default 3) until G5.3. The motion that the machine then runs is made by the task's
``NURBS_FEED`` (emccanon.cc): the NURBS of LinuxCNC's clamped integer knot vector is sampled at
``4 * (number of control points)`` equal steps of its parameter, and each step is replaced by a
biarc (two tangent arcs, or a line where an arc degenerates) between consecutive samples with
the curve's tangents there. rs274 in standalone mode only prints ``NURBS_FEED(n, ...)`` (the
number of control points, not the points), so these motions are what the standalone
interpreter leaves out; we emit them as the arcs and lines of that biarc conversion, with the
same formulas (basis functions of closed spans at order 1, tangents by central differences of
1e-5 in the parameter, the biarc of equal ratio r = 1).

The motions keep Z, A, B, C of the current point (splines move in XY only).

G5.2/G5.3 is by default one exact ``Motion`` of kind ``"nurbs"`` (its control points, weights
and order; the path is then :class:`contourfeed.path.nurbs.Nurbs`, the curve itself);
``nurbs="biarcs"`` gives the biarcs of LinuxCNC's task instead (docs/nc_conformance.md says
how far they are from the curve). G5 and G5.1 are always the biarcs, as LinuxCNC runs them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from contourfeed.nc.blocks import Block
from contourfeed.nc.codes import NORMALS
from contourfeed.nc.program import Event, Motion, Program
from contourfeed.nc.records import new_motion

#: How G5.2/G5.3 becomes motions: the exact curve, or the biarcs of LinuxCNC's task.
NURBS_MODES = ("exact", "biarcs")

#: G5.2/G5.3 outside G17: LinuxCNC 2.9 accepts it, but its task gives the control points' X Y
#: to ARC_FEED as the active plane's first and second axes (Z X in G18), not as X Y.
NURBS_PLANE_MESSAGE = ("G5.2/G5.3 NURBS outside the XY plane is not supported (LinuxCNC 2.9's task runs "
                       "its X Y as the active plane's axes): select G17")

#: LinuxCNC's NURBS tangent step in the parameter (``DU``) and its arc/line threshold.
TANGENT_STEP = 1e-5
ARC_THRESHOLD = 0.000001

ControlPoint = tuple[float, float, float]  # x, y, weight


def knot_vector(n: int, k: int) -> list[int]:
    """LinuxCNC's clamped integer knot vector for control points 0..n and order k."""
    return [0 if i < k else (i - k + 1 if i <= n else n - k + 2) for i in range(n + k + 1)]


def _basis(i: int, k: int, u: float, knots: Sequence[int]) -> float:
    """Cox-de Boor basis N_i,k(u), with LinuxCNC's closed spans at order 1."""
    if k == 1:
        return 1.0 if knots[i] <= u <= knots[i + 1] else 0.0
    left = knots[i + k - 1] - knots[i]
    right = knots[i + k] - knots[i + 1]
    if left == 0 and right != 0:
        return (knots[i + k] - u) * _basis(i + 1, k - 1, u, knots) / right
    if right == 0 and left != 0:
        return (u - knots[i]) * _basis(i, k - 1, u, knots) / left
    if left == 0 and right == 0:
        return 0.0
    return ((u - knots[i]) * _basis(i, k - 1, u, knots) / left
            + (knots[i + k] - u) * _basis(i + 1, k - 1, u, knots) / right)


def _bases(count: int, k: int, u: float, knots: Sequence[int]) -> list[float]:
    """``[_basis(i, k, u, knots) for i in range(count)]`` bottom-up: each N_i,j(u) once, by the
    same expression as the recursion (so the same values to the bit), not once per path of the
    recursion that reaches it."""
    basis = [1.0 if knots[i] <= u <= knots[i + 1] else 0.0 for i in range(count + k - 1)]
    for j in range(2, k + 1):
        lower = basis
        basis = []
        for i in range(count + k - j):
            left = knots[i + j - 1] - knots[i]
            right = knots[i + j] - knots[i + 1]
            if left == 0 and right != 0:
                basis.append((knots[i + j] - u) * lower[i + 1] / right)
            elif right == 0 and left != 0:
                basis.append((u - knots[i]) * lower[i] / left)
            elif left == 0 and right == 0:
                basis.append(0.0)
            else:
                basis.append((u - knots[i]) * lower[i] / left + (knots[i + j] - u) * lower[i + 1] / right)
    return basis


def nurbs_point(u: float, k: int, points: Sequence[ControlPoint], knots: Sequence[int]) -> tuple[float, float]:
    """The rational curve at parameter u (LinuxCNC's ``nurbs_point``)."""
    basis = _bases(len(points), k, u, knots) if k > 1 else [_basis(i, k, u, knots) for i in range(len(points))]
    den = sum(b * p[2] for b, p in zip(basis, points))
    x = y = 0.0
    for b, (px, py, w) in zip(basis, points):
        x += px * b * w / den if den else math.nan
        y += py * b * w / den if den else math.nan
    return x, y


def nurbs_tangent(u: float, k: int, points: Sequence[ControlPoint], knots: Sequence[int]) -> tuple[float, float]:
    """Unit tangent by a central difference of TANGENT_STEP (LinuxCNC's ``nurbs_tangent``)."""
    umax = len(points) - 1 - k + 2
    lo, hi = max(0.0, u - TANGENT_STEP), min(float(umax), u + TANGENT_STEP)
    x1, y1 = nurbs_point(lo, k, points, knots)
    x3, y3 = nurbs_point(hi, k, points, knots)
    return _unit((x3 - x1) / (hi - lo), (y3 - y1) / (hi - lo))


def _unit(x: float, y: float) -> tuple[float, float]:
    h = math.hypot(x, y)
    return (x / h, y / h) if h != 0 else (x, y)


def _ieee_div(a: float, b: float) -> float:
    """a / b with IEEE 754 results for b == 0 (inf or nan), as LinuxCNC's C code computes."""
    if b != 0.0:
        return a / b
    if a == 0.0 or math.isnan(a):
        return math.nan
    return math.copysign(math.inf, a) * math.copysign(1.0, b)


Piece = tuple[str, tuple[float, float], tuple[float, float] | None, int]  # kind, end, centre, turn


def _arc_piece(x0: float, y0: float, x1: float, y1: float, dx: float, dy: float) -> Piece:
    """The arc from (x0, y0) to (x1, y1) leaving in direction (dx, dy) (a line when it is straight)."""
    x, y = x1 - x0, y1 - y0
    den = 2.0 * (y * dx - x * dy)
    if abs(den) > ARC_THRESHOLD:
        r = -(x * x + y * y) / den
        return "arc", (x1, y1), (x0 + dy * r, y0 - dx * r), 1 if r < 0 else -1
    return "line", (x1, y1), None, 0


def biarc(p0: tuple[float, float], ts: tuple[float, float], p4: tuple[float, float],
          te: tuple[float, float]) -> list[Piece]:
    """Two tangent arcs from p0 (tangent ts) to p4 (tangent te), ratio 1; [] where none exists."""
    tsx, tsy = _unit(*ts)
    tex, tey = _unit(*te)
    vx, vy = p0[0] - p4[0], p0[1] - p4[1]
    c = vx * vx + vy * vy
    b = 2.0 * (vx * (tsx + tex) + vy * (tsy + tey))
    a = 2.0 * (tsx * tex + tsy * tey - 1.0)
    discr = b * b - 4.0 * a * c
    if discr < 0:
        return []
    root = math.sqrt(discr)
    beta1 = _ieee_div(_ieee_div(-b - root, 2.0), a)
    beta2 = _ieee_div(_ieee_div(-b + root, 2.0), a)
    if beta1 > 0 and beta2 > 0:
        return []
    beta = beta2 if beta1 < beta2 else beta1  # LinuxCNC's max (the first on a tie or nan)
    alpha = beta
    ab = alpha + beta
    p1x, p1y = p0[0] + alpha * tsx, p0[1] + alpha * tsy
    p3x, p3y = p4[0] - beta * tex, p4[1] - beta * tey
    p2x = _ieee_div(p1x * beta + p3x * alpha, ab)
    p2y = _ieee_div(p1y * beta + p3y * alpha, ab)
    tmx, tmy = _unit(p3x - p2x, p3y - p2y)
    return [_arc_piece(p0[0], p0[1], p2x, p2y, tsx, tsy), _arc_piece(p2x, p2y, p4[0], p4[1], tmx, tmy)]


def nurbs_pieces(points: Sequence[ControlPoint], k: int) -> list[Piece]:
    """The arcs and lines LinuxCNC's task runs for NURBS_FEED(points, order k)."""
    n = len(points) - 1
    umax = n - k + 2
    div = len(points) * 4
    knots = knot_vector(n, k)
    p0 = nurbs_point(0.0, k, points, knots)
    t0 = nurbs_tangent(0.0, k, points, knots)
    pieces: list[Piece] = []
    for step in range(1, div + 1):
        u = umax * step / div
        p1 = nurbs_point(u, k, points, knots)
        t1 = nurbs_tangent(u, k, points, knots)
        pieces.extend(biarc(p0, t0, p1, t1))
        p0, t0 = p1, t1
    return pieces


class SplineMixin:
    """G5, G5.1, G5.2, G5.3 of :class:`~contourfeed.nc.interpreter.Interpreter`."""

    _spline_ij = (0.0, 0.0)  # LinuxCNC's cycle_i, cycle_j: G5 without I J continues smoothly
    _nurbs_points: list[ControlPoint] | None = None
    _nurbs_order = 3
    nurbs_mode = "exact"

    def _spline_checks(self, block: Block) -> None:
        if self.comp_side:
            raise self.error("Cannot convert spline with cutter radius compensation", block.g_where.get(1, 0))
        if not self.inverse_time and self.feed == 0.0:
            raise self.error("Cannot make arc with zero feed rate", 0)
        if self.inverse_time and "f" not in block.words:
            raise self.error("F word missing with inverse time arc move", 0)
        if self.plane != 170:
            raise self.error("Splines must be in the XY plane", 0)
        if any(letter in block.words for letter in "zabc"):
            raise self.error("Splines may not have motion in Z, A, B, or C", 0)

    def _spline(self, code: int, block: Block) -> None:
        """G5 or G5.1: one NURBS_FEED of 4 or 3 control points."""
        self._spline_checks(block)
        words = block.words
        x0, y0 = self.pos[0], self.pos[1]
        if code == 51:
            if "i" not in words or "j" not in words:
                raise self.error("Must specify both I and J with G5.1", 0)
            target = self._target(words)
            points = [(x0, y0, 1.0), (x0 + words["i"], y0 + words["j"], 1.0), (target[0], target[1], 1.0)]
            order = 3
        else:
            if "i" in words and "j" in words:
                i, j = words["i"], words["j"]
            elif "i" in words or "j" in words:
                raise self.error("Must specify both I and J, or neither", 0)
            else:
                i, j = self._spline_ij
            target = self._target(words)
            if "p" not in words or "q" not in words:
                raise self.error("Must specify both P and Q with G5", 0)
            x3, y3 = target[0], target[1]
            points = [(x0, y0, 1.0), (x0 + i, y0 + j, 1.0), (x3 + words["p"], y3 + words["q"], 1.0), (x3, y3, 1.0)]
            order = 4
            self._spline_ij = (-words["p"], -words["q"])
        self._nurbs_feed(points, order)
        self.pos[0], self.pos[1] = target[0], target[1]

    def _nurbs(self, code: int, block: Block) -> None:
        """G5.2 (a control point, X Y P, order L) or G5.3 (the end: one NURBS_FEED)."""
        words = block.words
        if code == 52:
            has_x, has_y = "x" in words, "y" in words
            points = self._nurbs_points if self.previous_motion == 52 else None
            p = words.get("p", -1.0)
            if has_x != has_y:
                raise self.error("You must specify both X and Y coordinates for Control Points", 0)
            if not has_x and p > 0 and points:
                raise self.error("Can specify P without X and Y only for the first control point", 0)
            if p <= 0 and points:
                raise self.error("Must specify positive weight P for every Control Point", 0)
            if not self.inverse_time and self.feed == 0.0:
                raise self.error("Cannot make a NURBS with 0 feedrate", 0)
            if not points:
                points = [(self.pos[0], self.pos[1], p if (not has_x and p > 0) else 1.0)]
                self._nurbs_order = 3
            if "l" in words and words["l"] > 3:
                self._nurbs_order = int(words["l"])
            if has_x:
                target = self._target(words)
                points.append((target[0], target[1], p))
            self._nurbs_points = points
            return
        points = self._nurbs_points if self.previous_motion == 52 else None
        if self.previous_motion != 52:
            raise self.error("Cannot use G5.3 without G5.2 first", block.g_where.get(1, 0))
        if points is None or len(points) < self._nurbs_order:
            raise self.error(
                f"You must specify a number of control points at least equal to the order L = {self._nurbs_order}", 0)
        if self.plane != 170:
            raise self.error(NURBS_PLANE_MESSAGE, block.g_where.get(1, 0))
        if self.nurbs_mode == "exact":
            self._nurbs_exact(points, self._nurbs_order)
        else:
            self._nurbs_feed(points, self._nurbs_order)
        self.pos[0], self.pos[1] = points[-1][0], points[-1][1]
        self._nurbs_points = None
        self.motion_mode = 800

    def _nurbs_exact(self, points: Sequence[ControlPoint], order: int) -> None:
        """Append NURBS_FEED(points, order) as one exact motion (LinuxCNC's line: the G5.3 block)."""
        if self.inverse_time:
            # LinuxCNC's task gives each of its biarcs the inverse time: no feed of the curve itself
            raise self.error("G5.2/G5.3 in inverse time mode (G93) has no feed for the exact curve "
                             "(LinuxCNC gives every biarc the inverse time): use --nurbs biarcs", 0)
        start = self.comp_motion_start()
        end = (points[-1][0], points[-1][1], *start[2:])
        self.items.append(Motion(self._line(), "nurbs", start, end, self.feed,  # type: ignore[arg-type]
                                 "inch" if self.inch else "mm", normal=(0.0, 0.0, 1.0),
                                 path_control=self.path_control, inverse_time=self.inverse_time,
                                 tool_offset=self.tool_offset_tuple,  # type: ignore[arg-type]
                                 work_offset=self.work_offset_tuple,  # type: ignore[arg-type]
                                 control_points=tuple((float(x), float(y), float(w)) for x, y, w in points),
                                 order=int(order)))

    def _nurbs_feed(self, points: Sequence[ControlPoint], order: int) -> None:
        """Append the biarc motions of NURBS_FEED(points, order), as LinuxCNC's task makes them."""
        template = Motion(self._line(), "nurbs", self.comp_motion_start(), tuple(self.pos), self.feed,  # type: ignore[arg-type]
                          "inch" if self.inch else "mm", path_control=self.path_control,
                          inverse_time=self.inverse_time, tool_offset=self.tool_offset_tuple,  # type: ignore[arg-type]
                          work_offset=self.work_offset_tuple,  # type: ignore[arg-type]
                          control_points=tuple(points), order=order)
        self.items.extend(biarc_motions(template))


def biarc_motions(nurbs: Motion) -> list[Motion]:
    """The arcs and lines LinuxCNC's task runs for a motion of kind ``"nurbs"`` (same line,
    feed, units, path control, tool offset; Z, A, B, C of its start)."""
    start = nurbs.start
    out = []
    for kind, (x, y), center, turn in nurbs_pieces(nurbs.control_points or (), nurbs.order):
        end = (x, y, *start[2:])
        # as dataclasses.replace(nurbs, kind=..., start=, end=, [center=, normal=,] control_points=None,
        # order=0), without the frozen __init__
        if kind == "arc":
            assert center is not None
            motion = new_motion(nurbs.line, "arc", start, end, nurbs.feed, nurbs.units,  # type: ignore[arg-type]
                                (center[0], center[1], start[2]), NORMALS[170, turn < 0], nurbs.turns,
                                nurbs.path_control, nurbs.inverse_time, nurbs.tool_offset, nurbs.work_offset)
        else:
            motion = new_motion(nurbs.line, "line", start, end, nurbs.feed, nurbs.units, nurbs.center,  # type: ignore[arg-type]
                                None, nurbs.turns, nurbs.path_control, nurbs.inverse_time, nurbs.tool_offset,
                                nurbs.work_offset)
        out.append(motion)
        start = end
    return out


def as_biarcs(program: Program) -> Program:
    """The program with every exact NURBS motion replaced by LinuxCNC's biarcs."""
    items: list[Motion | Event] = []
    for item in program.items:
        if isinstance(item, Motion) and item.kind == "nurbs":
            items.extend(biarc_motions(item))
        else:
            items.append(item)
    return Program(program.source, tuple(items))
