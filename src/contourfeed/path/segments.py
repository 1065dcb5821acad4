"""Path segments: straight lines and helical arcs with analytic x(s), x'(s), x''(s).

A segment maps its local arc length ``s`` in ``[0, length]`` (m) to the pose
``x = (x, y, z, a, b, c)`` in m and rad, and gives the first and second derivatives with
respect to ``s``, vectorised over ``s`` of shape (N,); each result has shape (N, 6).

``s`` is the arc length of the tool centre point. A move without translation that turns only
the rotary axes is parameterised by the rotation instead, ``s = |(a, b, c) change|`` in rad,
because LinuxCNC reads the feed of such a move "in rotary units in the ABC
pseudo-cartesian system" (the feed-rate rules of the LinuxCNC G-code reference: if any of
X Y Z move, F is in length units per minute along X Y Z and the rotary axes follow;
otherwise F is in degrees per minute along the combined A B C motion). Such a segment has
``rotary_only = True`` so that later stages read its feed (then in rad/s) right. Orientation
(a, b, c) is interpolated linearly in ``s`` along every line and arc, as LinuxCNC does.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal, TypeAlias

import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import GeometryError, SourceLocation
from contourfeed.path.arclength import ArcLengthTable

FloatArray: TypeAlias = NDArray[np.float64]
SegmentKind: TypeAlias = Literal["rapid", "line", "arc", "blend", "nurbs"]

ZERO_LENGTH = 1e-12
"""Below this translational length (m) a move has no translation; below it in rad as well,
the block is of zero length and is skipped."""


@dataclass(frozen=True, slots=True)
class Control:
    """The path-control mode in force for a block, in SI.

    Parameters
    ----------
    mode : {"G61", "G61.1", "G64"}
        Exact path, exact stop, or blending.
    tolerance : float or None
        G64 P blend tolerance in m (``None``: G64 without P).
    naive_cam_tolerance : float or None
        G64 Q collinear-merge tolerance in m (``None``: no merging).
    """

    mode: Literal["G61", "G61.1", "G64"] = "G64"
    tolerance: float | None = None
    naive_cam_tolerance: float | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class SegmentInfo:
    """Where a segment comes from and how it is to be fed.

    Parameters
    ----------
    block : int
        Index of the motion in ``Program.motions`` (for a blend: the incoming block).
    line : int
        1-based source line of that block.
    kind : {"rapid", "line", "arc", "blend"}
        What the segment is.
    feed : float or None
        Programmed feed in m/s (rad/s when ``rotary_only``); ``None`` for a rapid.
    rotary_only : bool
        The segment turns only the rotary axes; ``s`` is then in rad.
    last_block : int
        Last block the segment covers (differs from ``block`` after a G64 Q merge or for a
        blend, whose ``last_block`` is the outgoing block).
    control : Control
        Path control in force.
    source : str or None
        Program file, for error messages.
    transition : bool
        A blend at a tangent join whose curvature jumps (a curvature-continuous transition
        made under jerk or force-rate limits), not at a corner.
    """

    block: int
    line: int
    kind: SegmentKind
    feed: float | None
    rotary_only: bool = False
    last_block: int = -1
    control: Control = field(default_factory=Control)
    source: str | None = None
    transition: bool = False

    def __post_init__(self) -> None:
        if self.last_block < 0:
            object.__setattr__(self, "last_block", self.block)


class Segment:
    """Protocol of every segment (line, helical arc, blend).

    Attributes
    ----------
    length : float
        Length in m (rad for a rotary-only segment).
    info : SegmentInfo
        Origin and feed.
    """

    length: float
    info: SegmentInfo

    @property
    def block(self) -> int:
        return self.info.block

    @property
    def line(self) -> int:
        return self.info.line

    @property
    def kind(self) -> SegmentKind:
        return self.info.kind

    @property
    def feed(self) -> float | None:
        return self.info.feed

    @property
    def rotary_only(self) -> bool:
        return self.info.rotary_only

    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Pose and its first and second derivative w.r.t. ``s`` at local ``s`` (N,): 3 x (N, 6)."""
        raise NotImplementedError

    def trimmed(self, s0: float, s1: float) -> Segment:
        """The part ``[s0, s1]`` of this segment as a segment of its own (same kind)."""
        raise NotImplementedError

    def ends(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Pose, x' and x'' at the start (row 0) and end (row 1): 3 x (2, 6)."""
        return self.evaluate(np.array([0.0, self.length]))


def _location(info: SegmentInfo) -> SourceLocation:
    return SourceLocation(info.source, info.line)


class Line(Segment):
    """Straight move from ``start`` to ``end`` with orientation linear in ``s``.

    Parameters
    ----------
    start, end : array_like (6,)
        Poses in m and rad.
    info : SegmentInfo
        Origin and feed; ``rotary_only`` is set here from the geometry.
    """

    __slots__ = ("start", "end", "length", "info", "_rate")

    def __init__(self, start: FloatArray, end: FloatArray, info: SegmentInfo) -> None:
        self.start = np.asarray(start, dtype=float).reshape(6)
        self.end = np.asarray(end, dtype=float).reshape(6)
        delta = self.end - self.start
        translation = float(np.linalg.norm(delta[:3]))
        rotation = float(np.linalg.norm(delta[3:]))
        rotary_only = translation <= ZERO_LENGTH
        length = rotation if rotary_only else translation
        if length <= ZERO_LENGTH:
            raise GeometryError(
                f"zero-length {info.kind} (block {info.block})", location=_location(info)
            )
        self.length = length
        self.info = info if info.rotary_only == rotary_only else replace(info, rotary_only=rotary_only)
        self._rate = delta / length

    @classmethod
    def trusted(cls, start: FloatArray, end: FloatArray, length: float, rate: FloatArray, info: SegmentInfo) -> Line:
        """A line from values computed as ``__init__`` computes them (length > ZERO_LENGTH,
        ``rate = (end - start) / length``, ``info.rotary_only`` set): the batched path build."""
        line = cls.__new__(cls)
        line.start, line.end, line.length, line.info, line._rate = start, end, length, info, rate
        return line

    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        s = np.asarray(s, dtype=float).reshape(-1)
        x = self.start[None, :] + s[:, None] * self._rate[None, :]
        dx = np.broadcast_to(self._rate, x.shape).copy()
        return x, dx, np.zeros_like(x)

    def ends(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        rate = np.stack([self._rate, self._rate])
        return np.stack([self.start, self.start + self.length * self._rate]), rate, np.zeros((2, 6))

    def trimmed(self, s0: float, s1: float) -> Line:
        x, _, _ = self.evaluate(np.array([s0, s1]))
        return Line(x[0], x[1], self.info)


class HelicalArc(Segment):
    """Helical arc about any axis, radius varying linearly with angle if start and end radii differ.

    The arc turns counter-clockwise (right-handed) about the unit ``normal`` through
    ``center`` by ``theta`` (rad) while advancing ``h`` along the normal, with orientation
    (a, b, c) linear in ``s``. With equal radii the length is ``sqrt((r theta)^2 + h^2)`` and
    ``s`` is proportional to the angle; with a radius change (the small mismatch LinuxCNC
    accepts, which its planner turns into a spiral) ``s(phi)`` is tabulated exactly and
    inverted by Newton's method so the segment still ends on the programmed end point.

    Parameters
    ----------
    start, end : array_like (6,)
        Poses in m and rad.
    center : array_like (3,)
        A point on the axis (m).
    normal : array_like (3,)
        Axis direction (normalised here).
    turns : int
        Full extra turns.
    info : SegmentInfo
        Origin and feed.
    """

    __slots__ = (
        "start", "end", "center", "normal", "u", "v", "r0", "r1", "theta", "h", "full_length",
        "offset", "length", "info", "_table",
    )

    def __init__(
        self,
        start: FloatArray,
        end: FloatArray,
        center: FloatArray,
        normal: FloatArray,
        turns: int,
        info: SegmentInfo,
    ) -> None:
        self.start = np.asarray(start, dtype=float).reshape(6)
        self.end = np.asarray(end, dtype=float).reshape(6)
        n = np.asarray(normal, dtype=float).reshape(3)
        n_norm = float(np.linalg.norm(n))
        if not np.isfinite(n_norm) or n_norm == 0.0:
            raise GeometryError(f"arc without a valid axis (block {info.block})", location=_location(info))
        n = n / n_norm
        axis_point = np.asarray(center, dtype=float).reshape(3)
        radial0 = self.start[:3] - axis_point
        radial0 = radial0 - (radial0 @ n) * n
        self.center = axis_point + ((self.start[:3] - axis_point) @ n) * n
        r0 = float(np.linalg.norm(radial0))
        if r0 <= ZERO_LENGTH:
            raise GeometryError(f"arc of zero radius (block {info.block})", location=_location(info))
        self.normal = n
        self.u = radial0 / r0
        self.v = np.cross(n, self.u)
        rel_end = self.end[:3] - self.center
        self.h = float(rel_end @ n)
        radial1 = rel_end - self.h * n
        self.r0 = r0
        self.r1 = float(np.linalg.norm(radial1))
        if self.r1 <= ZERO_LENGTH:
            raise GeometryError(f"arc ends on its axis (block {info.block})", location=_location(info))
        base = float(np.arctan2(radial1 @ self.v, radial1 @ self.u))
        if base <= 1e-12:
            base += 2.0 * np.pi
        self.theta = base + 2.0 * np.pi * int(turns)
        self.info = replace(info, rotary_only=False)
        self.offset = 0.0
        if self.r1 == self.r0:
            self._table = None
            self.full_length = float(np.hypot(self.r0 * self.theta, self.h))
        else:
            self._table = ArcLengthTable(self._speed, 0.0, self.theta)
            self.full_length = self._table.length
        self.length = self.full_length

    # -- geometry in the angle phi -------------------------------------------------------
    def _radius(self, phi: FloatArray) -> FloatArray:
        return self.r0 + (self.r1 - self.r0) * (phi / self.theta)

    def _speed(self, phi: FloatArray) -> FloatArray:
        k = (self.r1 - self.r0) / self.theta
        p = self.h / self.theta
        return np.sqrt(self._radius(phi) ** 2 + k * k + p * p)

    def _phi(self, s: FloatArray) -> FloatArray:
        if self._table is None:
            return s * (self.theta / self.full_length)
        return self._table.t_of_s(s)

    def frame(self, s_full: FloatArray) -> tuple[FloatArray, FloatArray, float, float, FloatArray, FloatArray]:
        """At untrimmed arc length s_full (N,): angle phi (N,), radius (N, 1), radius change
        k and pitch p per rad, radial and tangential unit vectors e_r, e_t (N, 3)."""
        phi = self._phi(s_full)
        cos, sin = np.cos(phi)[:, None], np.sin(phi)[:, None]
        radius = self._radius(phi)[:, None]
        k = (self.r1 - self.r0) / self.theta
        p = self.h / self.theta
        return phi, radius, k, p, cos * self.u + sin * self.v, -sin * self.u + cos * self.v

    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        s_full = np.asarray(s, dtype=float).reshape(-1) + self.offset
        phi, radius, k, p, e_r, e_t = self.frame(s_full)
        pos = self.center + radius * e_r + (p * phi)[:, None] * self.normal
        d_phi = k * e_r + radius * e_t + p * self.normal
        dd_phi = 2.0 * k * e_t - radius * e_r
        speed2 = radius[:, 0] ** 2 + k * k + p * p
        if self._table is None:
            scale = self.theta / self.full_length
            d_xyz, dd_xyz = d_phi * scale, dd_phi * scale**2
        else:
            speed = np.sqrt(speed2)[:, None]
            along = np.einsum("ij,ij->i", d_phi, dd_phi)[:, None] / speed2[:, None]
            d_xyz = d_phi / speed
            dd_xyz = (dd_phi - d_phi * along) / speed2[:, None]
        rate = (self.end[3:] - self.start[3:]) / self.full_length
        n = len(s_full)
        x = np.empty((n, 6))
        dx = np.empty((n, 6))
        ddx = np.zeros((n, 6))
        x[:, :3] = pos
        x[:, 3:] = self.start[3:] + s_full[:, None] * rate
        dx[:, :3] = d_xyz
        dx[:, 3:] = rate
        ddx[:, :3] = dd_xyz
        return x, dx, ddx

    def trimmed(self, s0: float, s1: float) -> HelicalArc:
        part = object.__new__(HelicalArc)
        for name in HelicalArc.__slots__:
            setattr(part, name, getattr(self, name))
        part.offset = self.offset + s0
        part.length = s1 - s0
        return part
