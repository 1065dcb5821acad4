"""Classical per-block velocity profiles: trapezoidal and sin^2, as conventional controllers plan.

Every path segment (program block, smoothing block) is planned on its own with the constant
tool-space limits (:func:`contourfeed.conventional.tool_limits`: V_i, A_i per axis) projected
on the block's direction, sampled at ``SAMPLES`` points along it:

- tangential acceleration ``a = min_i A_i / |x'_i|`` on a straight block; on a curved block
  half of it (LinuxCNC's split of the acceleration budget between tangential and normal
  acceleration on arcs), so that the normal acceleration keeps the rest;
- block feed limit ``F = min(programmed feed, min_i V_i / |x'_i|,
  sqrt(min_i (A_i - |x'_i| a) / |x''_i|))``, so that ``|x'_i| sdd + |x''_i| sd^2 <= A_i`` and
  ``|x'_i| sd <= V_i`` hold at every sample for any ``|sdd| <= a``, ``sd <= F``.

The feed at a join is at most the smaller block feed limit of its two sides and the corner
policy's bound (0 where the model-based method stops: rapids' ends, exact stops, stopping
events); a backward and a forward pass make every block's entry and exit feeds reachable. Each
block then accelerates from its entry feed towards F, cruises, and decelerates to its exit feed:

``trapezoid``
    constant path acceleration +-a (sd^2 linear in s: exact degree-1 parts);
``sin2``
    the velocity follows sin^2 between the two feeds, ``sd(t) = v0 + (v1 - v0)
    sin^2(pi t / (2 T))`` with ``T = pi |v1 - v0| / (2 a)``, so the peak path acceleration is
    a (the ramp is pi/2 times longer than the trapezoid's). Each ramp is represented by
    ``SIN2_PIECES`` cubic Hermite pieces of sd^2 over s (value and slope exact at the piece
    ends, clustered in time towards the ramp's ends); a piece that starts or ends at rest is a quadratic through the rest point, since sd^2
    grows like s^(4/3) there, which no polynomial with zero slope can follow. The represented
    ramp's time is within 1e-4 (relative) of the ideal sin^2 ramp's (tests: closed form).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.conventional import ToolLimits
from contourfeed.planning.corner_policy import CornerBound
from contourfeed.errors import InfeasibleError, SourceLocation
from contourfeed.execution.feedpoly import PiecewiseFeed
from contourfeed.path import Path

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

SHAPES = ("trapezoid", "sin2")
#: Samples along a block for the projection of the axis limits.
SAMPLES = 257
#: Hermite pieces per sin^2 ramp.
SIN2_PIECES = 32
#: LinuxCNC's tangential share of the acceleration on a curved block.
TANGENTIAL_SHARE = 0.5
#: Parts shorter than this (m) are dropped (only what rounding leaves: a sin^2 piece at rest is short).
SHORTEST_PART = 1e-14


@dataclass(frozen=True)
class BlockPlan:
    """The per-block figures of a classical profile.

    Attributes
    ----------
    feed_limit : ndarray (M,)
        F per segment (m/s).
    acceleration : ndarray (M,)
        Tangential acceleration a per segment (m/s^2).
    join_feed : ndarray (M + 1,)
        Planned feed at every join (segment starts, then the path's end), m/s.
    """

    feed_limit: FloatArray
    acceleration: FloatArray
    join_feed: FloatArray


@dataclass(frozen=True)
class ClassicalProfile:
    """A classical profile as a piecewise squared feed.

    Attributes
    ----------
    feed : PiecewiseFeed
        sd^2 over global s.
    part_segment : ndarray of int (K,)
        Path segment of every part.
    plan : BlockPlan
    shape : str
    """

    feed: PiecewiseFeed
    part_segment: IntArray
    plan: BlockPlan
    shape: str


def block_limits(path: Path, limits: ToolLimits, source: str | None = None) -> tuple[FloatArray, FloatArray]:
    """Feed limit F (M,) and tangential acceleration a (M,) of every segment (m/s, m/s^2)."""
    m = len(path)
    sigma = np.linspace(0.0, 1.0, SAMPLES)
    index = np.repeat(np.arange(m), SAMPLES)
    s = path.offsets[index] + np.tile(sigma, m) * path.lengths[index]
    _, dx, ddx = path.evaluate(s, index)
    dx, ddx = np.abs(dx).reshape(m, SAMPLES, 6), np.abs(ddx).reshape(m, SAMPLES, 6)
    tiny = 1e-12
    velocity, acceleration = np.asarray(limits.velocity, float), np.asarray(limits.acceleration, float)
    moves = (dx > tiny) | (ddx > tiny)
    unprotected = moves & ((velocity <= 0) | (acceleration <= 0))
    if np.any(unprotected):
        k, _, axis = (int(v[0]) for v in np.nonzero(unprotected))
        seg = path.segments[k]
        raise InfeasibleError(
            f"block {seg.info.block} (line {seg.line}) moves axis {'XYZABC'[axis]}, which has no conventional "
            "limit (0): the classical profiles cannot move it", location=SourceLocation(source, seg.line, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        tangential = np.where(dx > tiny, acceleration / dx, np.inf).min(axis=(1, 2))
        curved = np.any(ddx > tiny, axis=(1, 2))
        a = np.where(curved, TANGENTIAL_SHARE * tangential, tangential)
        by_velocity = np.where(dx > tiny, velocity / dx, np.inf).min(axis=(1, 2))
        rest = acceleration - dx * a[:, None, None]
        by_normal = np.sqrt(np.where(ddx > tiny, rest / ddx, np.inf).min(axis=(1, 2)))
    programmed = path.segment_feeds
    feed = np.minimum(np.minimum(programmed, by_velocity), by_normal)
    return feed, a


def plan_joins(path: Path, feed: FloatArray, a_eff: FloatArray, corners: tuple[CornerBound, ...]) -> FloatArray:
    """Feed at every join (M + 1,): bounded by both blocks and the corners, reachable both ways."""
    m = len(path)
    v = np.empty(m + 1)
    v[0] = v[-1] = 0.0
    v[1:-1] = np.minimum(feed[:-1], feed[1:])
    for corner in corners:
        v[corner.point] = min(v[corner.point], corner.sd_max)
    lengths = path.lengths
    for k in range(m - 1, -1, -1):  # backward: able to slow down to the next join
        v[k] = min(v[k], np.sqrt(v[k + 1] ** 2 + 2.0 * a_eff[k] * lengths[k]))
    for k in range(m):  # forward: able to speed up from the previous join
        v[k + 1] = min(v[k + 1], np.sqrt(v[k] ** 2 + 2.0 * a_eff[k] * lengths[k]))
    return v


def _sin2_ramp(v0: float, v1: float, a: float, s0: float) -> tuple[FloatArray, FloatArray]:
    """Breaks (P+1,) and cubic coefficients (P, 4) of sd^2 over a sin^2 ramp from v0 to v1."""
    period = np.pi * abs(v1 - v0) / (2.0 * a)
    # pieces cluster towards both ends (Chebyshev nodes), where sd^2 bends most over s
    tau = 0.5 * period * (1.0 - np.cos(np.pi * np.arange(SIN2_PIECES + 1) / SIN2_PIECES))
    phase = np.pi * tau / period
    sd = v0 + (v1 - v0) * np.sin(0.5 * phase) ** 2
    sdd = (v1 - v0) * np.pi / (2.0 * period) * np.sin(phase)
    s = s0 + v0 * tau + (v1 - v0) * (0.5 * tau - period / (2.0 * np.pi) * np.sin(phase))
    length = np.diff(s)
    p0, p1 = sd[:-1] ** 2, sd[1:] ** 2
    d0, d1 = 2.0 * sdd[:-1] * length, 2.0 * sdd[1:] * length  # dP/dsigma
    c = np.stack([p0, d0, 3.0 * (p1 - p0) - 2.0 * d0 - d1, 2.0 * (p0 - p1) + d0 + d1], axis=1)
    if v0 == 0.0:  # from rest: P = (2 P1 - D1) sigma + (D1 - P1) sigma^2
        c[0] = [0.0, 2.0 * p1[0] - d1[0], d1[0] - p1[0], 0.0]
    if v1 == 0.0:  # to rest: P = P0 + D0 sigma - (P0 + D0) sigma^2
        c[-1] = [p0[-1], d0[-1], -p0[-1] - d0[-1], 0.0]
    return s, c


def _ramp(v0: float, v1: float, a: float, s0: float, s1: float, shape: str) -> tuple[FloatArray, FloatArray]:
    if shape == "trapezoid" or v0 == v1:
        return np.array([s0, s1]), np.array([[v0**2, v1**2 - v0**2, 0.0, 0.0]])
    s, c = _sin2_ramp(v0, v1, a, s0)
    s[-1] = s1  # the exact end (rounding)
    return s, c


def classical_profile(path: Path, limits: ToolLimits, corners: tuple[CornerBound, ...], shape: str = "trapezoid",
                      source: str | None = None) -> ClassicalProfile:
    """The per-block trapezoidal or sin^2 profile along ``path`` (see the module docstring).

    Parameters
    ----------
    path : Path
        The smoothed path (the model-based method's).
    limits : ToolLimits
        The conventional tool-space axis limits.
    corners : tuple of CornerBound
        Where the feed is bounded (stops: 0), from :func:`contourfeed.planning.corner_policy.corner_bounds`.
    shape : {"trapezoid", "sin2"}
    source : str, optional
        Program file, for errors.

    Raises
    ------
    InfeasibleError
        A block moves an axis the conventional limits do not cover.
    """
    if shape not in SHAPES:
        raise ValueError(f"shape must be one of {SHAPES}, got {shape!r}")
    feed, a = block_limits(path, limits, source)
    a_eff = a if shape == "trapezoid" else 2.0 * a / np.pi
    v = plan_joins(path, feed, a_eff, corners)
    breaks: list[FloatArray] = []
    coefficients: list[FloatArray] = []
    part_segment: list[IntArray] = []
    for k in range(len(path)):
        start, length = float(path.offsets[k]), float(path.lengths[k])
        v_in, v_out = float(v[k]), float(v[k + 1])
        peak = float(np.sqrt(min(feed[k] ** 2, a_eff[k] * length + 0.5 * (v_in**2 + v_out**2))))
        peak = max(peak, v_in, v_out)
        up = (peak**2 - v_in**2) / (2.0 * a_eff[k])
        down = (peak**2 - v_out**2) / (2.0 * a_eff[k])
        scale = min(1.0, length / (up + down)) if up + down > 0 else 1.0  # rounding of the passes
        up, down = up * scale, down * scale
        cuts = [start, start + up, start + length - down, start + length]
        pieces = [_ramp(v_in, peak, a[k], cuts[0], cuts[1], shape) if up > SHORTEST_PART else None,
                  (np.array(cuts[1:3]), np.array([[peak**2, 0.0, 0.0, 0.0]]))
                  if cuts[2] - cuts[1] > SHORTEST_PART else None,
                  _ramp(peak, v_out, a[k], cuts[2], cuts[3], shape) if down > SHORTEST_PART else None]
        for piece in pieces:
            if piece is None:
                continue
            s, c = piece
            keep = np.diff(s) > SHORTEST_PART
            breaks.append(s[:-1][keep])
            coefficients.append(c[keep])
            part_segment.append(np.full(int(keep.sum()), k, np.int64))
    all_breaks = np.concatenate(breaks + [np.array([path.offsets[-1]])])
    all_breaks[0] = path.offsets[0]  # a dropped first piece: the next one starts the path
    profile = PiecewiseFeed(all_breaks, np.concatenate(coefficients))
    return ClassicalProfile(profile, np.concatenate(part_segment), BlockPlan(feed, a, v), shape)
