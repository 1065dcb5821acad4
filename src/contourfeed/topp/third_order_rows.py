"""Third-order rows (jerk, force rate) of the discretised feed problem and their builder.

Variables are ``v_k = sd(s_k)^2`` at the grid points; the path acceleration on interval k is
``a_k = (v_k+1 - v_k) / (2 h_k)`` (``h_k = s_k+1 - s_k``), as in :mod:`contourfeed.topp.solver`.
A third-order quantity of the standard form (per grid point, per side of the point, per row)::

    y = P sddd + Q sd sdd + R sd^3 + S sd + U sdd + W sd^2

(tool jerk: ``P = x'``, ``Q = 3 x''``, ``R = x'''``; actuator force rate ``d tau / dt`` of
``tau = m sdd + b sd^2 + c sd + g``: ``P = m``, ``Q = m' + 2 b``, ``R = b'``, ``S = g'``,
``U = c``, ``W = c'``) is discretised at grid point k as

    y_k = sqrt(v_p) * (L . v[cols] + l0) + M . v[cols]

a *product row*: with ``sddd = sd * d(sdd)/ds``,

- at an inner point (p = k, cols = k-1, k, k+1): ``d(sdd)/ds ~ (a_k - a_k-1) / hbar``,
  ``hbar = (h_k-1 + h_k) / 2``, and ``sdd ~ (h_k a_k-1 + h_k-1 a_k) / (h_k-1 + h_k)`` (the
  second-order interpolation to the point), so ``L = P D + Q sdd + R e_k``, ``l0 = S``,
  ``M = U sdd + W e_k``;
- at a point where the feed is at rest (v_k fixed to 0: the start, the end, a stop) the
  formula above is 0; the interval next to it is the motion at constant jerk from rest,
  ``s = j t^3 / 6`` (``v = v_k+1 (d / h_k)^(4/3)``, d the distance from the point, traversed
  in ``3 h_k / sqrt(v_k+1)``, the time model of :func:`contourfeed.topp.third_order.profile_time`
  there), whose jerk is ``j = 2 v_k+1^(3/2) / (9 h_k^2)`` and whose sdd at the interval's far
  end is ``2 v_k+1 / (3 h_k)``: the forward row ``sqrt(v_k+1) 2 P v_k+1 / (9 h_k^2) +
  2 U v_k+1 / (3 h_k)`` (p = k+1), and the backward row ``sqrt(v_k-1) 2 P v_k-1 / (9 h_k-1^2)
  - 2 U v_k-1 / (3 h_k-1)`` (p = k-1) into the stop (exact for the jerk-limited start);
- near a rest point the inner stencils are scaled to be exact for ``v ~ d^(4/3)``, the
  constant-jerk start (:func:`_rest_scaled`): a_k is the mean of sdd over interval k whatever
  the motion, so the rows at the first inner points then hold the jerk-limited start exactly.

The rows bound ``|y_k| <= limit``.  The builder is blind to the physics: it receives P..W.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import ConfigurationError

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

__all__ = ["ProductRows", "third_order_rows"]


@dataclass(frozen=True)
class ProductRows:
    """Rows ``|sqrt(v[p]) (L . v[cols] + l0) + M . v[cols]| <= limit``.

    Attributes
    ----------
    p : ndarray of int (K,)
        Grid point whose ``sqrt(v)`` multiplies.
    cols : ndarray of int (K, 3)
        Grid points of the linear parts.
    L, M : ndarray (K, 3)
        Coefficients on ``v[cols]``.
    l0 : ndarray (K,)
        Constant of the multiplied part.
    limit : ndarray (K,)
        Positive bound.
    node : ndarray of int (K,)
        Grid point the row belongs to (for reports).
    kind : ndarray of int (K,)
        Index into ``names``.
    names : tuple of str
        E.g. ``"jerk[X]"``, ``"force_rate[s1]"``.
    rest_intervals : ndarray of int (Q,)
        Intervals next to a rest point under a rest row (sorted, unique): their motion is
        the constant-jerk start from rest (or its mirror into rest), ``v = v_e (d / h)^(4/3)``
        with d the distance from the rest point and v_e the other end's v, traversed in
        ``3 h / sqrt(v_e)`` (see :func:`third_order_rows`).
    """

    p: IntArray
    cols: IntArray
    L: FloatArray
    l0: FloatArray
    M: FloatArray
    limit: FloatArray
    node: IntArray
    kind: IntArray
    names: tuple[str, ...]
    rest_intervals: IntArray = field(default_factory=lambda: np.zeros(0, np.int64))

    @property
    def size(self) -> int:
        return int(self.p.size)

    def evaluate(self, v: FloatArray) -> FloatArray:
        """The rows' values y (K,) at v (N+1,) (exact: sqrt, not linearised)."""
        vc = v[self.cols]
        return np.sqrt(np.maximum(v[self.p], 0.0)) * (np.einsum("kj,kj->k", self.L, vc) + self.l0) \
            + np.einsum("kj,kj->k", self.M, vc)

    def utilisation(self, v: FloatArray) -> FloatArray:
        """|y| / limit per row (K,)."""
        return np.abs(self.evaluate(v)) / self.limit

    @staticmethod
    def stack(parts: list[ProductRows]) -> ProductRows:
        """One set of rows from several (names concatenated, kinds renumbered)."""
        parts = [p for p in parts if p is not None]
        if not parts:
            return empty_rows()
        offsets = np.cumsum([0] + [len(p.names) for p in parts[:-1]])
        cat = lambda name: np.concatenate([getattr(p, name) for p in parts])  # noqa: E731
        return ProductRows(cat("p"), cat("cols"), cat("L"), cat("l0"), cat("M"), cat("limit"),
                           cat("node"), np.concatenate([p.kind + o for p, o in zip(parts, offsets)]),
                           tuple(n for p in parts for n in p.names), np.unique(cat("rest_intervals")))


def empty_rows() -> ProductRows:
    """No rows."""
    z = np.zeros(0)
    zi = np.zeros(0, np.int64)
    return ProductRows(zi, np.zeros((0, 3), np.int64), np.zeros((0, 3)), z, np.zeros((0, 3)), z, zi, zi, ())


def _node_weights(s: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Coefficients on (v_k-1, v_k, v_k+1) of sdd and of d(sdd)/ds at inner points: 2 x (N-1, 3)."""
    h_l = s[1:-1] - s[:-2]
    h_r = s[2:] - s[1:-1]
    w_l = h_r / (h_l + h_r)
    w_r = h_l / (h_l + h_r)
    sdd = np.stack([-w_l / (2 * h_l), w_l / (2 * h_l) - w_r / (2 * h_r), w_r / (2 * h_r)], axis=1)
    hbar = 0.5 * (h_l + h_r)
    d = np.stack([1 / (2 * h_l * hbar), -(1 / (2 * h_l) + 1 / (2 * h_r)) / hbar, 1 / (2 * h_r * hbar)], axis=1)
    return sdd, d


def _cubic_rest(e: FloatArray) -> FloatArray:
    """``(1 + e)^(4/3) - (1 + 4 e / 3 + 2 e^2 / 9)`` (e >= -1) without cancellation: by its
    series (terms e^3 .. e^7, error < 1e-10 of it) where |e| <= 0.01."""
    small = np.abs(e) <= 1e-2
    direct = np.maximum(1.0 + e, 0.0) ** (4.0 / 3.0) - (1.0 + 4.0 * e / 3.0 + 2.0 * e * e / 9.0)
    series = np.zeros_like(e)
    term = np.full_like(e, 2.0 / 9.0) * e * e  # binom(4/3, n) e^n from n = 2
    for n in range(3, 8):
        term = term * (4.0 / 3.0 - (n - 1)) / n * e
        series += term
    return np.where(small, series, direct)


def _rest_scaled(s: FloatArray, rest: NDArray[np.bool_], sdd: FloatArray,
                 dsdd: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The inner stencils (N-1, 3) of :func:`_node_weights` made exact for ``v = d^(4/3)``.

    Next to a rest point the feed starts at constant jerk, ``v ~ d^(4/3)`` (d the distance
    from the nearest rest point r), where the three-point stencils, exact for quadratics, are
    off by O(1) at the first points (the jerk row at the first inner point overstates the
    jerk by 17 % on a grid growing by 1.02).  Each stencil is divided by its ratio on
    ``d^(4/3)`` to that function's exact sdd (``(2/3) d^(1/3)``, signed) or d(sdd)/ds
    (``(2/9) d^(-2/3)``); far from r the ratio is ``1 + O((h / d)^2)``.  The ratio is
    ``1 + (stencil . remainder) / exact`` with the remainder of d^(4/3) beyond its quadratic
    about s_k (the stencils are exact for quadratics), free of the cancellation of the
    stencil on d^(4/3) itself where h << d.
    """
    stops = np.flatnonzero(rest)
    if not stops.size:
        return sdd, dsdd
    k = np.arange(1, s.size - 1)
    right = np.searchsorted(stops, k)
    left = stops[np.clip(right - 1, 0, stops.size - 1)]
    right = stops[np.clip(right, 0, stops.size - 1)]
    dl = np.where(left < k, s[k] - s[left], np.inf)
    dr = np.where(right > k, s[right] - s[k], np.inf)
    before = dl <= dr  # the nearest rest point is before s_k
    valid = np.isfinite(np.minimum(dl, dr)) & ~rest[k]
    dk = np.where(valid, np.minimum(dl, dr), 1.0)
    sign = np.where(before, 1.0, -1.0)
    # d_j / d_k - 1 at the stencil's points (differences of neighbouring points: exact)
    e = sign[:, None] * (s[np.stack([k - 1, k, k + 1], axis=1)] - s[k][:, None]) / dk[:, None]
    rem = dk[:, None] ** (4.0 / 3.0) * _cubic_rest(np.maximum(e, -1.0))
    ratio_d = 1.0 + np.einsum("kj,kj->k", dsdd, rem) / ((2.0 / 9.0) * dk ** (-2.0 / 3.0))
    ratio_s = 1.0 + np.einsum("kj,kj->k", sdd, rem) / (sign * (2.0 / 3.0) * dk ** (1.0 / 3.0))
    ratio_d = np.where(valid, ratio_d, 1.0)
    ratio_s = np.where(valid, ratio_s, 1.0)
    return sdd / ratio_s[:, None], dsdd / ratio_d[:, None]


def third_order_rows(
    s: FloatArray,
    terms: dict[str, FloatArray],
    limit: FloatArray,
    rest: NDArray[np.bool_],
    two_sided: NDArray[np.bool_],
    names: tuple[str, ...],
) -> ProductRows:
    """Product rows of a third-order quantity ``|y| <= limit`` at every grid point.

    Parameters
    ----------
    s : ndarray (N+1,)
        Grid (m).
    terms : dict of ndarray (N+1, 2, R)
        ``"P", "Q", "R", "S", "U", "W"`` at every grid point, side 0 with the geometry of the
        interval before the point, side 1 with that after it (at the path's ends the missing
        side is ignored).
    limit : ndarray (R,)
        Bound per row (``inf``: no row).
    rest : ndarray of bool (N+1,)
        Points where v is fixed to 0 (start, end and stops at rest).
    two_sided : ndarray of bool (N+1,)
        Points where the sides differ (joins of segments): rows for both sides there.
    names : tuple of str (R,)
    """
    s = np.asarray(s, dtype=float)
    n1 = s.size
    limit = np.asarray(limit, dtype=float).reshape(-1)
    if np.any(~(limit > 0)):
        raise ConfigurationError(f"third-order limits must be positive (got {limit.tolist()})")
    shape = (n1, 2, limit.size)
    t = {key: np.broadcast_to(np.asarray(terms.get(key, 0.0), dtype=float), shape) for key in "PQRSUW"}
    finite = np.isfinite(limit)
    sdd, dsdd = _rest_scaled(s, rest, *_node_weights(s))
    parts: list[dict[str, np.ndarray]] = []
    inner = np.arange(1, n1 - 1)
    for side in (0, 1):
        keep = inner[~rest[inner] & (two_sided[inner] | (side == 1))]
        w_s, w_d = sdd[keep - 1], dsdd[keep - 1]
        for r in np.flatnonzero(finite):
            g = {key: t[key][keep, side, r][:, None] for key in "PQRSUW"}
            e_k = np.zeros_like(w_s)
            e_k[:, 1] = 1.0
            parts.append(dict(p=keep, cols=np.stack([keep - 1, keep, keep + 1], axis=1),
                              L=g["P"] * w_d + g["Q"] * w_s + g["R"] * e_k, l0=g["S"][:, 0],
                              M=g["U"] * w_s + g["W"] * e_k, kind=np.full(keep.size, r), node=keep))
    stops = np.flatnonzero(rest)
    jerk_limited = []
    for step, side in ((1, 1), (-1, 0)):
        at = stops[(stops + step >= 0) & (stops + step < n1)]
        at = at[~rest[at + step]]
        h = np.abs(s[at + step] - s[at])
        for r in np.flatnonzero(finite):
            lin = np.zeros((at.size, 3))
            mlin = np.zeros((at.size, 3))
            lin[:, 1] = 2.0 * t["P"][at, side, r] / (9.0 * h**2)
            mlin[:, 1] = step * 2.0 * t["U"][at, side, r] / (3.0 * h)
            parts.append(dict(p=at + step, cols=np.stack([at + step] * 3, axis=1), L=lin,
                              l0=np.zeros(at.size), M=mlin, kind=np.full(at.size, r), node=at))
        # the interval's motion is the constant-jerk start where a row bounds that jerk
        bounded = np.any(t["P"][at, side][:, finite] != 0.0, axis=1)
        jerk_limited.append(np.minimum(at, at + step)[bounded])
    if not parts:
        return ProductRows.stack([])
    cat = {key: np.concatenate([q[key] for q in parts]) for key in parts[0]}
    kind = cat["kind"].astype(np.int64)
    return ProductRows(cat["p"].astype(np.int64), cat["cols"].astype(np.int64), cat["L"], cat["l0"], cat["M"],
                       limit[kind], cat["node"].astype(np.int64), kind, tuple(names),
                       np.unique(np.concatenate(jerk_limited)).astype(np.int64))
