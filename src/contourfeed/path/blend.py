"""Smoothing block: a curvature-continuous quintic blend parameterised by its exact arc length.

Choice of curve. A blend must match position, tangent and curvature (G2) of *any* two
neighbours -- lines, and helical arcs in any plane, whose curvature vectors need not lie in
the corner's plane -- and carry the orientation (a, b, c) across with a continuous rate.
Clothoid pairs are curvature-continuous only against zero-curvature neighbours in one plane,
so they cannot meet a helix. A quintic Hermite polynomial q(u), u in [0, 1], in all six
coordinates meets any such end data exactly:

    q(0) = A,  q'(0) = lam x'_A,  q''(0) = lam^2 x''_A,
    q(1) = B,  q'(1) = lam x'_B,  q''(1) = lam^2 x''_B,

where A, B are the trim points on the adjoining blocks, x', x'' their derivatives w.r.t. arc
length (x' has a unit translational part, x'' a translational part normal to it), and
``lam = |B - A|`` (translational chord). With q'' having no tangential component the
derivatives w.r.t. arc length at the ends equal x'_A, x''_A and x'_B, x''_B exactly (G2 in
position, tangent, curvature; orientation rate and its derivative continuous too). The chord
as the parameter speed keeps |q'| close to ``lam`` for every corner up to near-reversals
(between two lines: min |q'| / lam >= 0.97 for turns up to 179.9 degrees, where the other
choices tried, lam = 0.5 d ... 2 d, fall below 0.01 and reach curvatures 50 to 250 times
higher), so the curve never approaches a cusp and its arc length is a well-conditioned
function of u. A blend's feed is the lower of its neighbours' feeds.

The blend's parameter is its arc length: s(u) is tabulated by Gauss-Legendre quadrature and
inverted by Newton's method (``contourfeed.path.arclength``, exact to about 1e-13), and

    x'(s) = q' / |q'_xyz|,   x''(s) = (q'' - q' (q'_xyz . q''_xyz) / |q'_xyz|^2) / |q'_xyz|^2

are analytic given u(s).
"""

from __future__ import annotations

import numpy as np

from contourfeed.errors import GeometryError
from contourfeed.path.arclength import _NODES as _GAUSS_NODES
from contourfeed.path.arclength import _WEIGHTS as _GAUSS_WEIGHTS
from contourfeed.path.arclength import ArcLengthTable
from contourfeed.path.segments import FloatArray, Segment, SegmentInfo

_HERMITE_INVERSE = np.linalg.inv(np.array([[1.0, 1.0, 1.0], [3.0, 4.0, 5.0], [6.0, 12.0, 20.0]]))
_POWERS = np.arange(6)


def quintic_coefficients(
    a: FloatArray, da: FloatArray, dda: FloatArray, b: FloatArray, db: FloatArray, ddb: FloatArray
) -> FloatArray:
    """Coefficients (6, D) of q(u) = sum_k c_k u^k with q, q', q'' given at u = 0 and u = 1."""
    c0, c1, c2 = a, da, 0.5 * dda
    rhs = np.stack([b - c0 - c1 - c2, db - c1 - 2.0 * c2, ddb - 2.0 * c2])
    return np.vstack([c0, c1, c2, _HERMITE_INVERSE @ rhs])


def polynomial_derivatives(coefficients: FloatArray, u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """q(u), q'(u), q''(u) for coefficients (6, D) at u (N,): 3 x (N, D)."""
    u = np.asarray(u, dtype=float).reshape(-1)[:, None]
    k = _POWERS
    q = (u ** k) @ coefficients
    dq = (k * u ** np.maximum(k - 1, 0)) @ coefficients
    ddq = (k * (k - 1) * u ** np.maximum(k - 2, 0)) @ coefficients
    return q, dq, ddq


_BATCH_PANELS = 4
"""Batched tables compare 4 and 8 Gauss-Legendre panels; a blend whose totals differ by more
than 1e-15 relative gets an adaptive table of its own."""
_BATCH_CHUNK = 512


def _horner_speed(velocity: FloatArray, u: FloatArray) -> FloatArray:
    """|q'_xyz(u)| for K curves with velocity coefficients (K, 5, 3) (highest power first) at u (N,): (K, N)."""
    c = velocity[:, :, :, None]
    xyz = c[:, 0] * u + c[:, 1]
    for k in range(2, 5):
        xyz = xyz * u + c[:, k]
    return np.sqrt(np.einsum("kdn,kdn->kn", xyz, xyz))


class Blend(Segment):
    """Quintic G2 smoothing block between two trim points.

    Parameters
    ----------
    start_state, end_state : tuple of 3 arrays (6,)
        (x, x', x'') w.r.t. arc length of the adjoining blocks at the trim points A and B.
    info : SegmentInfo
        ``kind`` must be ``"blend"``.
    trim : tuple of 2 floats
        Length (m) taken from the end of the block before and the start of the block after.
    """

    __slots__ = ("coefficients", "chord", "length", "info", "trim", "_table", "_offset", "_ends", "_velocity")

    def __init__(
        self,
        start_state: tuple[FloatArray, FloatArray, FloatArray],
        end_state: tuple[FloatArray, FloatArray, FloatArray],
        info: SegmentInfo,
        trim: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        a, da, dda = (np.asarray(v, dtype=float).reshape(6) for v in start_state)
        b, db, ddb = (np.asarray(v, dtype=float).reshape(6) for v in end_state)
        chord = float(np.linalg.norm(b[:3] - a[:3]))
        if chord <= 0.0:
            raise GeometryError(f"blend between coincident points (block {info.block})")
        self.chord = chord
        self.coefficients = quintic_coefficients(a, chord * da, chord**2 * dda, b, chord * db, chord**2 * ddb)
        # coefficients of q'_xyz(u), highest power first, for Horner's scheme in _speed
        self._velocity = (np.arange(1, 6)[:, None] * self.coefficients[1:, :3])[::-1].copy()
        self._table = ArcLengthTable(self._speed, 0.0, 1.0)
        self.length = self._table.length
        self.info = info
        self.trim = trim
        self._offset = 0.0
        # the end states are the neighbours' own (G2 by construction): no Newton solve needed
        self._ends = (np.stack([a, b]), np.stack([da, db]), np.stack([dda, ddb]))

    @classmethod
    def many(
        cls,
        start_states: tuple[FloatArray, FloatArray, FloatArray],
        end_states: tuple[FloatArray, FloatArray, FloatArray],
        infos: list[SegmentInfo],
        trims: FloatArray,
    ) -> list[Blend]:
        """Blends for K corners at once (same result as K constructor calls, vectorised).

        Parameters
        ----------
        start_states, end_states : tuple of 3 arrays (K, 6)
            (x, x', x'') at the trim points A and B of every corner.
        infos : list of K SegmentInfo
        trims : ndarray (K, 2)
            Trim lengths before and after each corner (m).
        """
        a, da, dda = (np.asarray(v, dtype=float).reshape(-1, 6) for v in start_states)
        b, db, ddb = (np.asarray(v, dtype=float).reshape(-1, 6) for v in end_states)
        k = len(a)
        chord = np.linalg.norm(b[:, :3] - a[:, :3], axis=1)
        if np.any(chord <= 0.0):
            raise GeometryError(f"blend between coincident points (block {infos[int(np.argmin(chord))].block})")
        lam = chord[:, None]
        rhs = np.stack([b - a - lam * da - 0.5 * lam**2 * dda, lam * db - lam * da - lam**2 * dda,
                        lam**2 * ddb - lam**2 * dda], axis=1)  # (K, 3, 6)
        coefficients = np.concatenate(
            [a[:, None], (lam * da)[:, None], (0.5 * lam**2 * dda)[:, None], np.einsum("ij,kjd->kid", _HERMITE_INVERSE, rhs)],
            axis=1,
        )
        velocity = (np.arange(1, 6)[None, :, None] * coefficients[:, 1:, :3])[:, ::-1].copy()
        # arc-length tables of 8 and 16 panels for all at once; the few whose totals disagree get
        # the adaptive table of their own
        coarse_panels, fine_panels = _BATCH_PANELS, 2 * _BATCH_PANELS
        fine = np.empty((k, fine_panels))
        coarse_total = np.empty(k)
        node_sets = {}
        for panels in (coarse_panels, fine_panels):
            edges = np.linspace(0.0, 1.0, panels + 1)
            node_sets[panels] = ((0.5 * (edges[:-1] + edges[1:]))[:, None] + (0.5 / panels) * _GAUSS_NODES).reshape(-1)
        for lo in range(0, k, _BATCH_CHUNK):  # chunks keep the node arrays in cache
            hi = min(k, lo + _BATCH_CHUNK)
            for panels, nodes in node_sets.items():
                speed = _horner_speed(velocity[lo:hi], nodes).reshape(hi - lo, panels, -1)
                lengths = (0.5 / panels) * (speed @ _GAUSS_WEIGHTS)
                if panels == fine_panels:
                    fine[lo:hi] = lengths
                else:
                    coarse_total[lo:hi] = lengths.sum(axis=1)
        total_fine = fine.sum(axis=1)
        converged = (np.abs(total_fine - coarse_total) <= 1e-15 * total_fine) & np.all(fine > 0.0, axis=1)
        breaks = np.linspace(0.0, 1.0, fine_panels + 1)
        cumulative = np.concatenate([np.zeros((k, 1)), np.cumsum(fine, axis=1)], axis=1)
        end_x, end_dx, end_ddx = np.stack([a, b], axis=1), np.stack([da, db], axis=1), np.stack([dda, ddb], axis=1)
        blends = []
        for j in range(k):
            blend = object.__new__(cls)
            blend.coefficients = coefficients[j]
            blend.chord = float(chord[j])
            blend._velocity = velocity[j]
            if converged[j]:
                blend._table = ArcLengthTable.from_table(blend._speed, breaks, cumulative[j])
            else:
                blend._table = ArcLengthTable(blend._speed, 0.0, 1.0)
            blend.length = blend._table.length
            blend.info = infos[j]
            blend.trim = (float(trims[j, 0]), float(trims[j, 1]))
            blend._offset = 0.0
            blend._ends = (end_x[j], end_dx[j], end_ddx[j])
            blends.append(blend)
        return blends

    def _speed(self, u: FloatArray) -> FloatArray:
        u = np.asarray(u, dtype=float)
        c = self._velocity
        x = c[0, 0] * u + c[1, 0]
        y = c[0, 1] * u + c[1, 1]
        z = c[0, 2] * u + c[1, 2]
        for k in range(2, 5):
            x = x * u + c[k, 0]
            y = y * u + c[k, 1]
            z = z * u + c[k, 2]
        return np.sqrt(x * x + y * y + z * z)

    def parameter(self, s: FloatArray) -> FloatArray:
        """Polynomial parameter u (N,) at local arc length s (N,)."""
        return self._table.t_of_s(np.asarray(s, dtype=float).reshape(-1) + self._offset)

    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        q, dq, ddq = polynomial_derivatives(self.coefficients, self.parameter(s))
        speed2 = np.einsum("ij,ij->i", dq[:, :3], dq[:, :3])[:, None]
        along = np.einsum("ij,ij->i", dq[:, :3], ddq[:, :3])[:, None] / speed2
        return q, dq / np.sqrt(speed2), (ddq - dq * along) / speed2

    def ends(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        if self._ends is not None:
            return self._ends
        return self.evaluate(np.array([0.0, self.length]))

    def polynomial(self, u: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """q(u), q'(u), q''(u) in the polynomial parameter (for deviation checks)."""
        return polynomial_derivatives(self.coefficients, u)

    def trimmed(self, s0: float, s1: float) -> Blend:
        part = object.__new__(Blend)
        for name in Blend.__slots__:
            setattr(part, name, getattr(self, name))
        part._offset = self._offset + s0
        part.length = s1 - s0
        part._ends = None
        return part
