"""NURBS path segment: an exact rational B-spline with analytic x(s), x'(s), x''(s) in arc length.

A NURBS of degree p with control poses P_i (M, 6), weights w_i (M,) and a clamped knot vector
U (M + p + 1,) is evaluated exactly in homogeneous coordinates: A(t) = sum N_i,p(t) w_i P_i and
W(t) = sum N_i,p(t) w_i form one B-spline of 7 components, converted once to its piecewise
polynomials per knot span (scipy's ``PPoly.from_spline``; exact to rounding), whose values and
parameter derivatives scipy evaluates in compiled code, vectorised over the samples. The curve
C = A / W and its parameter derivatives follow by the quotient rule,

    C' = (A' - W' C) / W,        C'' = (A'' - 2 W' C' - W'' C) / W,

and, for the tool jerk, C''' = (A''' - 3 W' C'' - 3 W'' C' - W''' C) / W,

and the arc-length parameterisation is the blend's (:mod:`contourfeed.path.arclength`): a table
of the cumulative length by Gauss-Legendre quadrature of |C'_xyz| on panels that end on the
knots, and Newton's method for t(s); then x' = C' / |C'_xyz| and
x'' = (C'' - C' (C'.C''_xyz) / |C'_xyz|^2) / |C'_xyz|^2.

Why scipy and not geomdl: geomdl evaluates point by point in pure Python (slow for grids of
thousands of samples); scipy's BSpline has no rational form, but the homogeneous parts are
plain B-splines and the quotient rule is three lines. The tests compare the curve with
scipy's BSpline, LinuxCNC's ``nurbs_point`` formula and an exact circle.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from contourfeed.errors import GeometryError, SourceLocation
from contourfeed.path.arclength import ArcLengthTable
from contourfeed.path.segments import ZERO_LENGTH, FloatArray, Segment, SegmentInfo

if TYPE_CHECKING:
    from scipy.interpolate import PPoly


def piecewise_polynomial(knots: FloatArray, control: FloatArray, degree: int) -> PPoly:
    """The B-spline of ``control`` (M, D) on ``knots`` (M + degree + 1,) as one PPoly of D
    components (scipy converts one component at a time)."""
    # imported here: scipy.interpolate takes about 0.5 s to import, and only NURBS need it
    from scipy.interpolate import BSpline, PPoly

    parts = [PPoly.from_spline(BSpline(knots, control[:, j], degree)) for j in range(control.shape[1])]
    return PPoly(np.stack([part.c for part in parts], axis=-1), parts[0].x)


class Nurbs(Segment):
    """An exact NURBS segment (G5.2/G5.3) parameterised by its arc length.

    Parameters
    ----------
    control : ndarray (M, 6)
        Control poses (x, y, z in m, a, b, c in rad).
    weights : ndarray (M,)
        Positive weights.
    knots : ndarray (M + degree + 1,)
        Non-decreasing knot vector; the curve runs over [knots[degree], knots[M]].
    degree : int
        Polynomial degree p >= 1 (LinuxCNC's order L is p + 1).
    info : SegmentInfo
    """

    __slots__ = ("control", "weights", "knots", "degree", "info", "length", "_table", "_offset", "_span", "_derivs",
                 "_speed_terms")

    def __init__(self, control: FloatArray, weights: FloatArray, knots: FloatArray, degree: int,
                 info: SegmentInfo) -> None:
        control = np.asarray(control, dtype=float).reshape(-1, 6)
        weights = np.asarray(weights, dtype=float).reshape(-1)
        knots = np.asarray(knots, dtype=float).reshape(-1)
        if degree < 1 or len(weights) != len(control) or len(knots) != len(control) + degree + 1:
            raise GeometryError(f"NURBS with {len(control)} control points, {len(weights)} weights, "
                                f"{len(knots)} knots and degree {degree} (block {info.block})")
        if np.any(weights <= 0.0) or np.any(np.diff(knots) < 0.0):
            raise GeometryError(f"NURBS with a weight <= 0 or decreasing knots (block {info.block})")
        self.control, self.weights, self.knots, self.degree, self.info = control, weights, knots, degree, info
        t0, t1 = float(knots[degree]), float(knots[len(control)])
        if not t1 > t0:
            raise GeometryError(f"NURBS with an empty parameter range (block {info.block})")
        homogeneous = np.concatenate([control * weights[:, None], weights[:, None]], axis=1)  # (M, 7)
        curve = piecewise_polynomial(knots, homogeneous, degree)
        self._derivs = (curve, curve.derivative(1), curve.derivative(2))
        xyzw = type(curve)(curve.c[..., [0, 1, 2, 6]], curve.x)  # what the speed needs
        self._speed_terms = (xyzw, xyzw.derivative(1))
        where = SourceLocation(info.source, info.line)
        stationary = GeometryError(
            f"G5.2 NURBS with a stationary point (dx/dt = 0, e.g. repeated control points; block "
            f"{info.block}): its arc length cannot parameterise it; use --nurbs biarcs", location=where)
        try:
            self._table = ArcLengthTable(self._speed, t0, t1, knots)
        except GeometryError:
            raise stationary from None
        self.length = self._table.length
        # a zero speed at a table break or an end (the quadrature nodes lie inside the panels)
        speed = self._speed(np.concatenate([[t0, t1], self._table.breaks]))
        if not float(speed.min()) > 1e-9 * self.length / (t1 - t0):
            raise stationary
        self._offset = 0.0
        self._span = (-np.inf, np.inf)  # the parameter range of a knot span's part

    def derivatives(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """C(t), C'(t), C''(t) in the NURBS parameter: 3 x (N, 6)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        a, da, dda = (polynomial(t) for polynomial in self._derivs)
        w, dw, ddw = a[:, 6:], da[:, 6:], dda[:, 6:]
        x = a[:, :6] / w
        dx = (da[:, :6] - dw * x) / w
        ddx = (dda[:, :6] - 2.0 * dw * dx - ddw * x) / w
        return x, dx, ddx

    def third_derivative(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """C'(t), C''(t) and C'''(t) in the NURBS parameter, 3 x (N, 6): the quotient rule once
        more, C''' = (A''' - 3 W' C'' - 3 W'' C' - W''' C) / W, with A''' the homogeneous
        spline's third derivative (exact like the others; zero below degree 3)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        x, dx, ddx = self.derivatives(t)
        ddda = self._derivs[0].derivative(3)(t) if self.degree >= 3 else np.zeros((t.size, 7))
        w, dw, ddw = (polynomial(t)[:, 6:] for polynomial in self._derivs)
        dddx = (ddda[:, :6] - 3.0 * dw * ddx - 3.0 * ddw * dx - ddda[:, 6:] * x) / w
        return dx, ddx, dddx

    def _speed(self, t: FloatArray) -> FloatArray:
        """|C'_xyz| at t (any shape): C' from A and A' alone (C'' is not needed here)."""
        t = np.asarray(t, dtype=float)
        a, da = (polynomial(t.reshape(-1)) for polynomial in self._speed_terms)
        w, dw = a[:, 3:], da[:, 3:]
        dx = (da[:, :3] - dw * a[:, :3] / w) / w
        return np.sqrt(np.einsum("ij,ij->i", dx, dx)).reshape(t.shape)

    def parameter(self, s: FloatArray) -> FloatArray:
        """The NURBS parameter t (N,) at local arc length s (N,)."""
        t = self._table.t_of_s(np.asarray(s, dtype=float).reshape(-1) + self._offset)
        return np.clip(t, *self._span)

    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        x, dx, ddx = self.derivatives(self.parameter(s))
        speed2 = np.einsum("ij,ij->i", dx[:, :3], dx[:, :3])[:, None]
        along = np.einsum("ij,ij->i", dx[:, :3], ddx[:, :3])[:, None] / speed2
        return x, dx / np.sqrt(speed2), (ddx - dx * along) / speed2

    @property
    def whole(self) -> bool:
        """Whether this is the whole curve of its control points (not a trimmed part)."""
        return self._offset == 0.0 and self.length == self._table.length

    @classmethod
    def bezier(cls, control: FloatArray, weights: FloatArray, info: SegmentInfo) -> Nurbs:
        """The rational Bezier curve of ``control`` (M, 6) and ``weights`` (M,): LinuxCNC's
        NURBS of order M (knots 0 .. 0, 1 .. 1)."""
        count = len(weights)
        return cls(control, weights, linuxcnc_knots(count, count), count - 1, info)

    def trimmed(self, s0: float, s1: float) -> Nurbs:
        part = object.__new__(Nurbs)
        for name in Nurbs.__slots__:
            setattr(part, name, getattr(self, name))
        part._offset = self._offset + s0
        part.length = s1 - s0
        return part

    def knot_spans(self) -> list[Nurbs]:
        """This curve cut at its inner knots: one part per knot span it covers (itself when it
        covers one). Inside a span the curve is one rational polynomial; at a knot of
        multiplicity m it is only C^(degree - m), so a quadratic's curvature (and any degree's
        x''') may jump there: a join that a jerk-limited path must see. Each part evaluates its
        own span's polynomial up to both its ends (one-sided at the knots) and keeps its
        parameter inside the span."""
        t0, t1 = (float(t) for t in self.parameter(np.array([0.0, self.length])))
        inner = np.unique(self.knots)
        inner = inner[(inner > t0) & (inner < t1)]
        if inner.size == 0:
            return [self]
        bounds = np.concatenate([[t0], inner, [t1]])
        cuts = np.concatenate([[0.0], self._table.s_of_t(inner) - self._offset, [self.length]])
        parts = []
        for k in range(inner.size + 1):
            if not cuts[k + 1] - cuts[k] > ZERO_LENGTH:
                continue
            part = self.trimmed(float(cuts[k]), float(cuts[k + 1]))
            middle = 0.5 * (bounds[k] + bounds[k + 1])
            part._derivs = tuple(_one_span(polynomial, middle) for polynomial in self._derivs)
            part._speed_terms = tuple(_one_span(polynomial, middle) for polynomial in self._speed_terms)
            part._span = (float(bounds[k]), float(bounds[k + 1]))
            parts.append(part)
        return parts

def _one_span(polynomial: PPoly, t: float) -> PPoly:
    """The piece of ``polynomial`` on the interval that holds ``t``, extrapolated beyond it."""
    k = int(np.clip(np.searchsorted(polynomial.x, t, side="right") - 1, 0, polynomial.c.shape[1] - 1))
    return type(polynomial)(polynomial.c[:, k : k + 1], polynomial.x[k : k + 2])


def insert_knot(knots: FloatArray, control: FloatArray, degree: int, u: float) -> tuple[FloatArray, FloatArray]:
    """Boehm's knot insertion: the same B-spline with the knot ``u`` added once.

    ``control`` (M, D) (homogeneous for a NURBS) on ``knots`` (M + degree + 1,); returns the
    knots (M + degree + 2,) and control points (M + 1, D).
    """
    k = int(np.clip(np.searchsorted(knots, u, side="right") - 1, degree, len(control) - 1))
    i = np.arange(k - degree + 1, k + 1)
    width = knots[i + degree] - knots[i]
    alpha = np.where(width > 0.0, (u - knots[i]) / np.where(width > 0.0, width, 1.0), 0.0)[:, None]
    middle = (1.0 - alpha) * control[i - 1] + alpha * control[i]
    new = np.concatenate([control[: k - degree + 1], middle, control[k:]])
    return np.insert(knots, k + 1, u), new


def bezier_pieces(nurbs: Nurbs, s0: float, s1: float) -> list[tuple[FloatArray, FloatArray]]:
    """The part [s0, s1] (local arc length, m) of a NURBS as rational Bezier curves, exactly.

    One piece per knot span the part covers: each is the same curve over its parameter range
    (knots inserted to full multiplicity at the ends and at the inner knots), returned as
    (control poses (degree + 1, 6), weights (degree + 1,)), so that it is a LinuxCNC G5.2
    NURBS of order degree + 1 (whose knots 0 .. 0, 1 .. 1 make it a Bezier curve).
    """
    t0, t1 = (float(t) for t in nurbs.parameter(np.array([s0, s1])))
    p = nurbs.degree
    inner = [float(k) for k in np.unique(nurbs.knots) if t0 < k < t1]
    cuts = [t0, *inner, t1]
    knots = nurbs.knots
    w = nurbs.weights[:, None]
    control = np.concatenate([nurbs.control * w, w], axis=1)
    for u in cuts:
        for _ in range(p - int(np.count_nonzero(knots == u))):
            knots, control = insert_knot(knots, control, p, u)
    pieces = []
    for a in cuts[:-1]:
        first = int(np.searchsorted(knots, a, side="left"))  # the first of its p (or p + 1) copies
        start = first - 1 if first > 0 and np.count_nonzero(knots == a) <= p else first
        block = control[start : start + p + 1]
        pieces.append((block[:, :6] / block[:, 6:], block[:, 6].copy()))
    return pieces


def linuxcnc_knots(count: int, order: int) -> FloatArray:
    """LinuxCNC's knot vector for ``count`` control points of order L (degree L - 1): clamped,
    integer, uniform (``knot_vector_creator``)."""
    n, k = count - 1, order
    return np.array([0 if i < k else (i - k + 1 if i <= n else n - k + 2) for i in range(n + k + 1)], dtype=float)
