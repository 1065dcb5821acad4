"""Block transitions: classify every join, merge nearly collinear lines, smooth corners.

Classification (:func:`classify_joins`), at the join of segments j and j+1, one-sided with
each neighbour's own geometry:

- ``"corner"``: the translational tangent turns by more than ``angle_tolerance``
  (default 1e-5 rad), or the orientation rate d(a, b, c)/ds jumps by more than
  ``rate_tolerance`` (default 1e-5 rad/m), or one neighbour is rotary-only and the other is not
  (the path parameter changes from m to rad: always a stop, reported with angle pi);
- ``"c2"``: tangent continuous, but the curvature vector x'' (translational part) jumps by
  more than ``curvature_rtol`` * max(|x''|) + ``curvature_atol`` (defaults 1e-6 and
  1e-9 1/m);
- ``"smooth"`` otherwise.

Smoothing (:func:`smooth_corners`, G64 P): each corner whose tolerance is given is replaced
by a :class:`~contourfeed.path.blend.Blend` between trim points at distance ``d`` before and
after the corner, chosen as large as the tolerance allows, measured as the two-sided
(Hausdorff) distance between the blend and the programmed path it replaces, kept below
``0.98 * tol`` (the 2 % margin covers the sampling of that measure). Between two lines the
deviation is d times a closed-form function of the turn angle (:func:`line_blend_deviation`),
so those blends are sized and built for all corners at once; next to an arc, d shrinks
from that estimate until the sampled deviation fits. The deviation bound is on the tool
centre point (x, y, z); the orientation follows the same blend. Safe shares of short
blocks: a blend takes at most half of an adjoining line and a quarter of an adjoining arc or
NURBS (so with blends at both ends a line may be used up, an arc keeps at least half of itself
and stays an arc). Next to a NURBS (G5.2) the blend is sized as next to an arc. Joins turning by more than ``max_blend_angle`` (default pi - 2e-3 rad,
179.89 degrees) stay corners: a blend within tol there would need a curvature above about
3000 / tol, which forces the same stop. Joins with a rapid stay corners unless
``blend_rapids``; joins with a rotary-only segment always stay corners.

Merging (:func:`merge_collinear`, G64 Q, LinuxCNC's "naive CAM detector"; Q defaults to P
as in LinuxCNC): runs of consecutive feed lines with the same feed and fixed orientation
whose intermediate vertices lie within Q of the chord from the run's first start to its last
end (and project onto it in order) become one line, at most MAX_MERGED_BLOCKS (100) at a time.

Curvature jumps (``smooth_curvature_jumps``, under jerk or force-rate limits): a join of kind
``"c2"`` at non-zero feed is a step of the tool acceleration (Delta x'' sd^2), an infinite
jerk. With that flag such joins whose tolerance is given (G64) get the same G2 blend within
the tolerance (marked ``info.transition``); the others are left to the caller, which stops
the feed there (G61, G61.1).

G64 without P blends with :data:`DEFAULT_BLEND_TOLERANCE`. G61 and G61.1 never blend; their
corners, and every corner left unblended, are the joins of kind ``"corner"`` that
:func:`classify_joins` reports on the smoothed path (with their s and angle), where the
solver limits the feed (0 by default).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from contourfeed.errors import GeometryError
from contourfeed.path.blend import Blend, polynomial_derivatives
from contourfeed.path.collinear_runs import collinear_runs
from contourfeed.path.nurbs import Nurbs
from contourfeed.path.path import Path
from contourfeed.path.segments import FloatArray, HelicalArc, Line, Segment, SegmentInfo

DEFAULT_BLEND_TOLERANCE = 0.02e-3
"""Blend tolerance (m) for G64 without P: 0.02 mm, a common finishing tolerance."""

MAX_MERGED_BLOCKS = 100
"""A G64 Q run merges at most this many blocks (keeps the all-vertices check linear overall)."""

LINE_SHARE = 0.5
ARC_SHARE = 0.25
MAX_BLEND_ANGLE = np.pi - 2e-3
TOLERANCE_MARGIN = 0.98
_SAMPLES = 257
_MIN_TRIM = 1e-12
TRANSITION_MARGIN = 8.0
"""A transition sized for a jerk limit J takes 8 F^3 dk / J from each neighbour (average jerk J / 16 at F)."""
WRITTEN_ROUNDING = 0.5e-10 * 0.0254
"""Half the last digit of a written coordinate in m (the output writes 1e-10 program units;
inches are the coarser unit). A transition rebuilt from written neighbours has its end points
moved by this, which moves its x''' by up to 60 e / L^3 (the quintic's end shape functions)."""
ROUNDING_SHARE = 1e-3
"""The share of the jerk limit that this rounding may take at the programmed feed."""


def transition_floor(feed: float, jerk: float) -> float:
    """The shortest trim (m) of a curvature-jump transition at programmed feed ``feed`` (m/s)
    under the jerk limit ``jerk`` (m/s^3): 60 WRITTEN_ROUNDING F^3 / L^3 <= ROUNDING_SHARE J.
    Shorter transitions (a spiral of arcs at F24 in/min got 58 nm ones) are only as exact as
    the output's last digit: their rebuilt x''' broke the limit 18 to 46 times."""
    return feed * (60.0 * WRITTEN_ROUNDING / (ROUNDING_SHARE * jerk)) ** (1.0 / 3.0)

JoinKind = Literal["smooth", "c2", "corner"]


@dataclass(frozen=True, slots=True)
class Join:
    """The transition between segment ``index`` and ``index + 1``.

    Parameters
    ----------
    index : int
        Index of the segment before the join.
    s : float
        Global path parameter of the join (m).
    kind : {"smooth", "c2", "corner"}
        Classification.
    angle : float
        Turn of the translational tangent (rad, 0..pi); pi for a rotary-only neighbour change.
    curvature_jump : float
        |x''_after - x''_before| of the translational part (1/m).
    rate_jump : float
        |d(a,b,c)/ds after - before| (rad/m).
    position : ndarray (3,)
        Machine coordinates of the join (m).
    block_before, block_after : int
        Program blocks on either side; ``line_before``, ``line_after`` their source lines.
    """

    index: int
    s: float
    kind: JoinKind
    angle: float
    curvature_jump: float
    rate_jump: float
    position: FloatArray
    block_before: int
    block_after: int
    line_before: int
    line_after: int


def turn_angle(t0: FloatArray, t1: FloatArray) -> FloatArray:
    """Angle (rad) between direction vectors t0, t1 (..., 3), robust near 0 and pi."""
    t0, t1 = np.asarray(t0, dtype=float), np.asarray(t1, dtype=float)
    cross = np.sqrt(
        (t0[..., 1] * t1[..., 2] - t0[..., 2] * t1[..., 1]) ** 2
        + (t0[..., 2] * t1[..., 0] - t0[..., 0] * t1[..., 2]) ** 2
        + (t0[..., 0] * t1[..., 1] - t0[..., 1] * t1[..., 0]) ** 2
    )
    return np.arctan2(cross, np.einsum("...i,...i->...", t0, t1))


def classify_joins(
    path: Path,
    *,
    angle_tolerance: float = 1e-5,
    rate_tolerance: float = 1e-5,
    curvature_rtol: float = 1e-6,
    curvature_atol: float = 1e-9,
) -> tuple[Join, ...]:
    """Classify every join of ``path`` as smooth, C2 discontinuity, or corner (see module doc)."""
    m = len(path)
    if m < 2:
        return ()
    t_in, t_out = path.end_tangent[:-1], path.start_tangent[1:]
    k_in, k_out = path.end_curvature[:-1, :3], path.start_curvature[1:, :3]
    rotary = np.array([seg.rotary_only for seg in path.segments])
    angle = turn_angle(t_in[:, :3], t_out[:, :3])
    rate_jump = np.linalg.norm(t_out[:, 3:] - t_in[:, 3:], axis=1)
    curvature_jump = np.linalg.norm(k_out - k_in, axis=1)
    scale = np.maximum(np.linalg.norm(k_in, axis=1), np.linalg.norm(k_out, axis=1))
    both_rotary = rotary[:-1] & rotary[1:]
    mixed = rotary[:-1] != rotary[1:]
    angle = np.where(both_rotary, turn_angle(t_in[:, 3:], t_out[:, 3:]), angle)
    angle = np.where(mixed, np.pi, angle)
    corner = mixed | (angle > angle_tolerance) | (~both_rotary & (rate_jump > rate_tolerance))
    c2 = ~corner & ~both_rotary & (curvature_jump > curvature_rtol * scale + curvature_atol)
    joins = []
    for j in range(m - 1):
        kind: JoinKind = "corner" if corner[j] else ("c2" if c2[j] else "smooth")
        before, after = path.segments[j], path.segments[j + 1]
        joins.append(
            Join(
                index=j,
                s=float(path.offsets[j + 1]),
                kind=kind,
                angle=float(angle[j]),
                curvature_jump=float(curvature_jump[j]),
                rate_jump=float(rate_jump[j]),
                position=path.end_pose[j, :3].copy(),
                block_before=before.info.last_block,
                block_after=after.block,
                line_before=before.line,
                line_after=after.line,
            )
        )
    return tuple(joins)


def corner_joins(path: Path, **tolerances: float) -> tuple[Join, ...]:
    """The joins of kind ``"corner"`` (positions, s and angles) where the feed must be bounded:
    every corner under G61 / G61.1, and those :func:`smooth_corners` left (rapids, reversals)."""
    return tuple(join for join in classify_joins(path, **tolerances) if join.kind == "corner")


# -- G64 Q: naive CAM merging ---------------------------------------------------------------
def _mergeable(seg: Segment) -> bool:
    return (
        isinstance(seg, Line)
        and seg.kind == "line"
        and not seg.rotary_only
        and seg.info.control.mode == "G64"
        and seg.info.control.naive_cam_tolerance is not None
        and bool(np.all(seg.start[3:] == seg.end[3:]))
    )


def merge_collinear(path: Path) -> Path:
    """Merge runs of nearly collinear feed lines within each block's G64 Q tolerance.

    Returns a new Path; a merged line keeps the first block (``block``) and records the last
    (``info.last_block``). The runs are found in one compiled sweep
    (:func:`contourfeed.path.collinear_runs.collinear_runs`).
    """
    segments = path.segments
    m = len(segments)
    if m == 0:
        return Path(segments, path.origin, path.skipped, path.source)
    mergeable = np.fromiter((_mergeable(seg) for seg in segments), bool, m)
    lines = np.flatnonzero(mergeable)
    start = np.zeros((m, 6))
    end = np.zeros((m, 6))
    feed = np.full(m, np.nan)
    tolerance = np.zeros(m)
    for k in lines:
        seg = segments[k]
        start[k], end[k], feed[k] = seg.start, seg.end, seg.feed
        tolerance[k] = seg.info.control.naive_cam_tolerance
    joinable = np.zeros(m, bool)
    joinable[1:] = (feed[1:] == feed[:-1]) & np.all(start[1:, 3:] == start[:-1, 3:], axis=1)
    last = collinear_runs(np.ascontiguousarray(start[:, :3]), np.ascontiguousarray(end[:, :3]), mergeable,
                          joinable, tolerance, MAX_MERGED_BLOCKS)
    out: list[Segment] = []
    for i in np.flatnonzero(last >= 0):
        seg, j = segments[i], int(last[i])
        if j == i:
            out.append(seg)
            continue
        tail = segments[j]
        assert isinstance(seg, Line) and isinstance(tail, Line)
        out.append(Line(seg.start, tail.end, replace(seg.info, last_block=tail.info.last_block)))
    return Path(out, path.origin, path.skipped, path.source)


# -- G64 P: smoothing blocks ----------------------------------------------------------------
def tolerance_from_program(join: Join, before: Segment, after: Segment, *, blend_rapids: bool = False) -> float | None:
    """The blend tolerance (m) the program asks for at a join, or ``None`` for no blending.

    The path control of the block *before* the join decides, as in LinuxCNC (a block's
    termination condition): G64 P tol -> tol; G64 without P -> DEFAULT_BLEND_TOLERANCE;
    G64 P0 -> None (zero tolerance: the corner is kept); G61 / G61.1 -> None. Joins with a
    rapid get None unless ``blend_rapids``.
    """
    if not blend_rapids and (before.kind == "rapid" or after.kind == "rapid"):
        return None
    control = before.info.control
    if control.mode != "G64":
        return None
    if control.tolerance is None:
        return DEFAULT_BLEND_TOLERANCE
    return control.tolerance if control.tolerance > 0.0 else None


def _point_polyline_distance(points: FloatArray, polyline: FloatArray) -> FloatArray:
    """Distance of points (P, 3) to a polyline (K, 3) with K >= 2: (P,).

    Exact projection onto the edges next to each point's 4 nearest vertices (a k-d tree);
    for the densely sampled, smooth polylines used here the nearest edge is always among them.
    """
    from scipy.spatial import cKDTree  # here: scipy.spatial takes about 0.5 s to import

    if len(polyline) == 2:
        candidates = np.zeros((len(points), 1), dtype=np.int64)
    else:
        _, nearest = cKDTree(polyline).query(points, k=min(4, len(polyline)))
        candidates = np.concatenate([nearest - 1, nearest], axis=1)
    edge = np.clip(candidates, 0, len(polyline) - 2)
    a, b = polyline[edge], polyline[edge + 1]  # (P, C, 3)
    ab = b - a
    t = np.einsum("pcj,pcj->pc", points[:, None, :] - a, ab) / np.maximum(np.einsum("pcj,pcj->pc", ab, ab), 1e-300)
    foot = a + np.clip(t, 0.0, 1.0)[..., None] * ab
    return np.min(np.linalg.norm(points[:, None, :] - foot, axis=2), axis=1)


def _programmed_samples(seg: Segment, s0: float, s1: float) -> FloatArray:
    """Points (K, 3) along seg on [s0, s1]: the two ends for a line, dense for an arc."""
    count = 2 if isinstance(seg, Line) else _SAMPLES
    x, _, _ = seg.evaluate(np.linspace(s0, s1, count))
    return x[:, :3]


def _nearest_on_blend(blend: Blend, points: FloatArray, u_grid: FloatArray, q_grid: FloatArray) -> FloatArray:
    """Exact distance (Newton-refined) from points (P, 3) to the blend curve."""
    from scipy.spatial import cKDTree

    nearest_distance, nearest = cKDTree(q_grid).query(points)
    u = u_grid[nearest]
    coefficients = blend.coefficients[:, :3]
    for _ in range(8):
        q, dq, ddq = polynomial_derivatives(coefficients, u)
        r = q - points
        g = np.einsum("ij,ij->i", r, dq)
        h = np.einsum("ij,ij->i", dq, dq) + np.einsum("ij,ij->i", r, ddq)
        u = np.clip(u - g / np.where(h > 0, h, np.inf), 0.0, 1.0)
    q, _, _ = polynomial_derivatives(coefficients, u)
    return np.minimum(np.linalg.norm(q - points, axis=1), nearest_distance)


def blend_deviation(blend: Blend, before: Segment, s_before: float, after: Segment, s_after: float) -> float:
    """Two-sided distance (m) between a blend and the programmed path it replaces.

    The programmed path is ``before`` on [s_before, end] and ``after`` on [0, s_after].
    """
    u = np.linspace(0.0, 1.0, _SAMPLES)
    q, _, _ = blend.polynomial(u)
    q = q[:, :3]
    prog_in = _programmed_samples(before, s_before, before.length)
    prog_out = _programmed_samples(after, 0.0, s_after)
    polyline = np.vstack([prog_in, prog_out[1:]])
    blend_to_prog = float(np.max(_point_polyline_distance(q, polyline)))
    prog_to_blend = float(np.max(_nearest_on_blend(blend, polyline, u, q)))
    return max(blend_to_prog, prog_to_blend)


def line_blend_deviation(angle: float | FloatArray) -> float | FloatArray:
    """Deviation of the blend between two lines per unit trim length d, for a turn ``angle`` (rad).

    With A = C - d t0, B = C + d t1, lam = |B - A| = 2 d cos(angle/2) and zero end curvature,
    the quintic's midpoint is q(1/2) = (A + B)/2 + (5/32) lam (t0 - t1), so

        |q(1/2) - C| / d = 2 sin(angle/2) (1/2 - (5/16) cos(angle/2)),

    and by the blend's mirror symmetry about the corner's bisector this is the two-sided
    distance to the corner (checked against the sampled measure in the tests).
    """
    half = np.asarray(angle, dtype=float) / 2.0
    return 2.0 * np.sin(half) * (0.5 - (5.0 / 16.0) * np.cos(half))


def _share(seg: Segment) -> float:
    return seg.length * (ARC_SHARE if isinstance(seg, (HelicalArc, Nurbs)) else LINE_SHARE)


def _blend_info(before: Segment, after: Segment, transition: bool = False) -> SegmentInfo:
    feeds = [f for f in (before.feed, after.feed) if f is not None]
    return replace(
        before.info,
        kind="blend",
        feed=min(feeds) if feeds else None,
        last_block=after.block,
        rotary_only=False,
        transition=transition,
    )


def design_blend(before: Segment, after: Segment, tolerance: float,
                 transition: bool = False, max_trim: float = np.inf) -> tuple[Blend, float] | None:
    """The largest blend within ``tolerance`` at the join of ``before`` and ``after``
    (``transition``: the join is tangent, only its curvature jumps), trimming at most
    ``max_trim`` (m) from each.

    Returns the blend and its trim length d (m, taken from both neighbours), or ``None``
    when no valid blend exists (then the join stays a corner).
    """
    d_max = min(_share(before), _share(after), max_trim)
    d = d_max
    if isinstance(before, Line) and isinstance(after, Line):
        # Scale-invariant: the blend between two lines is d times a shape that depends only on
        # the turn angle, and its largest deviation is at the midpoint (see line_blend_deviation).
        angle = float(turn_angle(before.end[:3] - before.start[:3], after.end[:3] - after.start[:3]))
        ratio = line_blend_deviation(angle)
        if ratio > 0.0:
            d = min(d_max, TOLERANCE_MARGIN * tolerance / ratio)
        if d <= _MIN_TRIM:
            return None
        start = before.evaluate(np.array([before.length - d]))
        end = after.evaluate(np.array([d]))
        try:
            blend = Blend(tuple(v[0] for v in start), tuple(v[0] for v in end), _blend_info(before, after), (d, d))
        except GeometryError:
            return None
        return blend, d
    # start from the size a corner of the same turn between lines would get
    _, t_in, _ = before.evaluate(np.array([before.length]))
    _, t_out, _ = after.evaluate(np.array([0.0]))
    ratio = float(line_blend_deviation(float(turn_angle(t_in[0, :3], t_out[0, :3]))))
    if ratio > 0.0:
        d = min(d_max, TOLERANCE_MARGIN * tolerance / ratio)
    for _ in range(60):
        if d <= _MIN_TRIM:
            return None
        start = before.evaluate(np.array([before.length - d]))
        end = after.evaluate(np.array([d]))
        try:
            blend = Blend(
                tuple(v[0] for v in start), tuple(v[0] for v in end), _blend_info(before, after, transition), (d, d)
            )
        except GeometryError:  # a stationary point: shrink and retry
            d *= 0.5
            continue
        deviation = blend_deviation(blend, before, before.length - d, after, d)
        if deviation <= TOLERANCE_MARGIN * tolerance:
            return blend, d
        d *= min(0.95, max(0.1, TOLERANCE_MARGIN * tolerance / deviation * 0.999))
    return None


def _line_line_blends(segments: tuple[Segment, ...], corners: list[tuple[int, float, float]]) -> dict[int, Blend]:
    """Blends for corners between two lines, sized by the exact deviation formula, all at once.

    ``corners`` holds (index of the line before, turn angle, tolerance) per corner.
    """
    if not corners:
        return {}
    index = np.array([c[0] for c in corners], dtype=np.int64)
    angle = np.array([c[1] for c in corners])
    tol = np.array([c[2] for c in corners])
    before = [segments[i] for i in index]
    after = [segments[i + 1] for i in index]
    length_in = np.array([seg.length for seg in before])
    length_out = np.array([seg.length for seg in after])
    ratio = line_blend_deviation(angle)
    d = np.minimum(LINE_SHARE * length_in, LINE_SHARE * length_out)
    d = np.where(ratio > 0.0, np.minimum(d, TOLERANCE_MARGIN * tol / np.where(ratio > 0.0, ratio, 1.0)), d)
    keep = d > _MIN_TRIM
    start_in = np.array([seg.start for seg in before])
    rate_in = np.array([seg._rate for seg in before])  # type: ignore[attr-defined]
    start_out = np.array([seg.start for seg in after])
    rate_out = np.array([seg._rate for seg in after])  # type: ignore[attr-defined]
    a = start_in + (length_in - d)[:, None] * rate_in
    b = start_out + d[:, None] * rate_out
    chord = np.linalg.norm(b[:, :3] - a[:, :3], axis=1)
    keep &= chord > 0.0
    chosen = np.flatnonzero(keep)
    if chosen.size == 0:
        return {}
    zeros = np.zeros((chosen.size, 6))
    infos = [_blend_info(before[k], after[k]) for k in chosen]
    blends = Blend.many(
        (a[chosen], rate_in[chosen], zeros), (b[chosen], rate_out[chosen], zeros), infos,
        np.stack([d[chosen], d[chosen]], axis=1),
    )
    return {int(index[k]): blend for k, blend in zip(chosen, blends)}


ToleranceForJoin = Callable[[Join, Segment, Segment], "float | None"]


def smooth_corners(
    path: Path,
    tolerance_for_join: ToleranceForJoin | float | None = None,
    *,
    blend_rapids: bool = False,
    max_blend_angle: float = MAX_BLEND_ANGLE,
    merge: bool = True,
    smooth_curvature_jumps: bool = False,
    transition_jerk: float | None = None,
) -> Path:
    """Replace corners by G2 smoothing blocks within their tolerance (G64 P).

    Parameters
    ----------
    path : Path
        Path from :func:`~contourfeed.path.build.build_path`.
    tolerance_for_join : callable or float, optional
        ``f(join, before, after) -> tol (m) or None`` (no blend); a float applies one
        tolerance at every corner (``--blend-tolerance``); default: the program's own
        path control (:func:`tolerance_from_program`).
    blend_rapids : bool
        Also blend joins with a rapid (default: rapids stop at their ends).
    max_blend_angle : float
        Corners turning by more (rad) stay corners.
    merge : bool
        First merge collinear lines per G64 Q (:func:`merge_collinear`).
    smooth_curvature_jumps : bool
        Also replace tangent joins whose curvature jumps (kind ``"c2"``) by G2 blends within
        their tolerance (under jerk or force-rate limits).
    transition_jerk : float, optional
        Tool jerk (m/s^3) to size those transitions for: each trims at most
        ``TRANSITION_MARGIN F^3 dk / transition_jerk`` from each neighbour (F the lower
        programmed feed in m/s, dk the curvature jump in 1/m; a curvature ramped over a
        length 2 d at feed F makes a jerk of about F^3 dk / (2 d) on average, a few times that
        at the quintic's steepest), so that a high limit barely changes the path, but at
        least :func:`transition_floor` (a shorter one would be only as exact as the output's
        last digit; where the neighbours or the tolerance do not allow that, no transition:
        the caller stops there); default (or for rapids): as long as the tolerance allows.

    Returns
    -------
    Path
        New path with blends (kind ``"blend"``) and trimmed neighbours; the joins it still has
        of kind ``"corner"`` (see :func:`classify_joins`) are where the feed must be limited.
    """
    if merge:
        path = merge_collinear(path)
    if tolerance_for_join is None:

        def tolerance_for_join(join: Join, before: Segment, after: Segment) -> float | None:
            return tolerance_from_program(join, before, after, blend_rapids=blend_rapids)

    elif not callable(tolerance_for_join):
        constant = float(tolerance_for_join)

        def tolerance_for_join(join: Join, before: Segment, after: Segment) -> float | None:
            if not blend_rapids and (before.kind == "rapid" or after.kind == "rapid"):
                return None
            return constant

    segments = path.segments
    m = len(segments)
    trim_start = np.zeros(m)
    trim_end = np.zeros(m)
    blends: dict[int, Blend] = {}
    line_corners: list[tuple[int, float, float]] = []
    for join in classify_joins(path):
        transition = join.kind == "c2" and smooth_curvature_jumps
        if not (join.kind == "corner" or transition) or join.angle > max_blend_angle:
            continue
        before, after = segments[join.index], segments[join.index + 1]
        if before.rotary_only or after.rotary_only:
            continue
        if not isinstance(before, (Line, HelicalArc, Nurbs)) or not isinstance(after, (Line, HelicalArc, Nurbs)):
            continue
        tol = tolerance_for_join(join, before, after)
        if tol is None or not tol > 0.0:
            continue
        if type(before) is Line and type(after) is Line:
            line_corners.append((join.index, join.angle, tol))
            continue
        cap = np.inf
        floor = 0.0
        feeds = [f for f in (before.feed, after.feed) if f is not None]
        if transition and transition_jerk is not None and feeds:
            floor = transition_floor(min(feeds), transition_jerk)
            cap = max(TRANSITION_MARGIN * min(feeds) ** 3 * join.curvature_jump / transition_jerk, floor,
                      10.0 * _MIN_TRIM)
        designed = design_blend(before, after, tol, transition, cap)
        if designed is None:
            continue
        blend, d = designed
        if d < floor:  # the neighbours or the tolerance allow only a transition too short to write: stop
            continue
        blends[join.index] = blend
        trim_end[join.index] = d
        trim_start[join.index + 1] = d
    for index, blend in _line_line_blends(segments, line_corners).items():
        d = blend.trim[0]
        blends[index] = blend
        trim_end[index] = d
        trim_start[index + 1] = d
    out: list[Segment] = []
    for i, seg in enumerate(segments):
        s0, s1 = trim_start[i], seg.length - trim_end[i]
        if s1 - s0 > _MIN_TRIM:
            out.append(seg if (s0 == 0.0 and trim_end[i] == 0.0) else seg.trimmed(s0, s1))
        if i in blends:
            out.append(blends[i])
    return Path(out, path.origin, path.skipped, path.source)
