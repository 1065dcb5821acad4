"""Fit the optimal squared feed by 5th-order polynomials that stay safe (the NC interface).

Input is the solver's optimum on its grid: ``s`` (N+1,) in m and ``v = sdot^2`` (N+1,) in
(m/s)^2, piecewise linear in s (constant ``sddot = u_k`` on each interval). The path is divided
into *parts* at block boundaries, stops (v = 0), local extrema of v (sddot changes sign), kinks
(a jump of sddot larger than ``kink_tol`` times the largest |sddot|) and where v starts or stops
touching the step-1 boundary curve. Each part gets one polynomial

    P(sigma) = sum_{k=0}^{5} c_k sigma^k,   sigma = (s - s_start) / (s_end - s_start),

approximating the squared feed; the feed is sqrt(max(P, 0)). Fitting the squared feed instead
of the feed (as the paper does) is deliberate: at a stop the feed grows like sqrt(s), which no
polynomial follows (and ds/dt = p(s) with p(0) = 0 never leaves the stop), while sdot^2 grows
linearly and is the solver's own state.

Each part is a weighted, damped least-squares fit (weights grow where the feed is low, where
the time is spent, and where it changes fast; Tikhonov damping keeps the coefficients
conditioned) subject to

* P = v_opt at both ends of the part (so P is continuous from part to part, 0 at stops),
* P <= v_opt on a dense sample (``samples_per_interval`` per grid interval), then exactly: the
  maximum of P - v_opt on every grid interval is located by Newton's method and any excess
  becomes a new constraint (cutting planes) -- slower is allowed, faster never,
* P >= ``min_fraction`` * v_opt inside the part (no stall),
* the limits: ``check(s, P, P'/2)`` on the dense sample may not exceed the optimum's own
  utilisation there (or 1, whichever is larger) by more than ``util_tol``. A sample that breaks
  it is *probed*: the admissible sddot at (s, P) is bracketed by bisection between the current
  sddot and a known admissible one (the optimum's sddot scaled by P / v_opt, admissible when the
  limits are convex in (sddot, sdot^2) and standstill is admissible), and the bound becomes a
  linear constraint on P' there. Between samples, the gaps next to samples within 1e-3 of their
  limit are checked at three more points each, and a point that breaks it joins the sample.

Each part's problem has 4 unknowns (P minus the chord through its end values is
sigma (1 - sigma) times a cubic in a Chebyshev basis) and is solved by the dual active-set QP of
:mod:`contourfeed.output.qp`, resumed from the previous solution after each round of added rows.

A part that cannot be fitted so, or that loses more than ``max_time_loss`` of its time against
the optimum, is split at an interior grid node (its largest kink, else its middle node). A part
of a single grid interval is the optimum itself (linear), so the refinement always ends.

Grids may repeat a point (s_k = s_k+1, e.g. at a block join): the repeated point is merged
(the smaller v kept) and becomes a part boundary. A block boundary between grid nodes becomes a
node (v interpolated linearly, so the optimum is unchanged).

The limits are kept as well as the optimum keeps them between its grid nodes: the solver
enforces them at the nodes only, and where the piecewise-linear optimum itself exceeds 1
slightly between nodes, the fit may too (never by more than ``util_tol`` beyond it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contourfeed.errors import FeedProfileError
from contourfeed.execution.feedpoly import PiecewiseFeed, part_duration, polyder_sigma, polyval_sigma
from contourfeed.output.fit_kernels import interval_excess
from contourfeed.output.fit_round_kernel import DONE, fit_rounds
from contourfeed.output.fit_chunks import default_jobs, fit_chunks
from contourfeed.output.fit_grid import FitGrid, prepare_fit_grid
from contourfeed.output.qp import DualActiveSetQP

#: ``check(s, v, u) -> utilisation``, all (M,): <= 1 where every limit holds with sdot^2 = v
#: and sddot = u at s.
Checker = Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]

DEGREE = 5


@dataclass(frozen=True, slots=True)
class FitOptions:
    """Tuning of :func:`fit_feed` (defaults are the issue's requirements).

    Parameters
    ----------
    max_time_loss : float
        Largest relative time a part may lose against the optimum (0.005 = 0.5 %).
    samples_per_interval : int
        Dense samples per grid interval for P <= v_opt, P >= 0 and the limit check.
    damping : float
        Tikhonov weight relative to the trace of the normal matrix.
    util_tol : float
        Allowed excess of the fitted utilisation over max(1, optimum's utilisation).
    kink_tol : float
        A jump of sddot at a node larger than this times max |sddot| starts a new part.
    touch_tol : float
        v >= (1 - touch_tol) * boundary counts as touching the step-1 curve.
    min_fraction : float
        P >= min_fraction * v_opt inside a part.
    max_rounds : int
        Cutting-plane rounds per part before it is split.
    jobs : int
        Worker processes for the chunks of a long path (0: every core this process may use;
        1: none). The result is the same with any number (:mod:`contourfeed.output.fit_chunks`).
    compiled_round : bool
        With the machine's limit checker, try each part's first round compiled
        (:mod:`contourfeed.output.fit_round_kernel`; the parts it cannot finish take the
        rounds here). False: every part in the Python rounds (the reference's numbers to the
        last bit).
    """

    max_time_loss: float = 0.005
    samples_per_interval: int = 20
    damping: float = 1e-7
    util_tol: float = 1e-6
    kink_tol: float = 0.1
    touch_tol: float = 1e-6
    min_fraction: float = 0.01
    max_rounds: int = 30
    jobs: int = 0
    compiled_round: bool = True


@dataclass(frozen=True)
class FeedPart:
    """One fitted part.

    Parameters
    ----------
    s_start, s_end : float
        Extent in m.
    coefficients : (6,) array
        Ascending coefficients of P(sigma) in (m/s)^2 (read-only).
    block : int or None
        Index of the block the part lies in (None when no blocks were given).
    time : float
        Traversal time of the fitted feed in s.
    time_optimal : float
        Traversal time of the optimum over the same s range in s.
    max_utilization : float
        Largest ``check`` value of the fitted profile on the part's dense sample (nan without
        a checker).
    """

    s_start: float
    s_end: float
    coefficients: NDArray[np.float64]
    block: int | None
    time: float
    time_optimal: float
    max_utilization: float

    @property
    def time_loss(self) -> float:
        """Relative time lost against the optimum, (time - time_optimal) / time_optimal."""
        return self.time / self.time_optimal - 1.0


@dataclass(frozen=True)
class FeedFit:
    """The fitted squared feed over the whole path.

    Parameters
    ----------
    parts : tuple of FeedPart
        In path order; consecutive parts share their boundary.
    feed : PiecewiseFeed
        The same polynomials for evaluation and execution.
    duration : float
        Time of the fitted feed in s.
    duration_optimal : float
        Time of the optimum in s (exact for piecewise linear v).
    max_utilization : float
        Largest ``check`` value of the fitted profile (nan without a checker).
    """

    parts: tuple[FeedPart, ...]
    feed: PiecewiseFeed
    duration: float
    duration_optimal: float
    max_utilization: float

    @property
    def breaks(self) -> NDArray[np.float64]:
        """Part boundaries (K+1,) in m."""
        return self.feed.breaks

    @property
    def coefficients(self) -> NDArray[np.float64]:
        """Coefficients (K, 6) of P(sigma) in (m/s)^2."""
        return self.feed.coefficients

    @property
    def time_loss(self) -> float:
        """Relative time lost against the optimum over the whole path."""
        return self.duration / self.duration_optimal - 1.0

    def evaluate(self, s: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """P and dP/ds at s (M,), see :meth:`PiecewiseFeed.evaluate`."""
        return self.feed.evaluate(s)


# ---------------------------------------------------------------------------------------------
# the per-part basis: P = vs * (v0 (1 - sigma) + v1 sigma + sigma (1 - sigma) sum_m y_m T_m(2 sigma - 1))


def _bubble_basis() -> NDArray[np.float64]:
    """(4, 6) monomial coefficients of sigma (1 - sigma) T_m(2 sigma - 1), m = 0..3."""
    P = np.polynomial
    out = np.zeros((DEGREE - 1, DEGREE + 1))
    for m in range(DEGREE - 1):
        cheb = P.Chebyshev.basis(m, domain=[0.0, 1.0]).convert(kind=P.Polynomial).coef
        row = P.polynomial.polymul([0.0, 1.0, -1.0], cheb)
        out[m, : row.size] = row
    return out


_BUBBLE = _bubble_basis()
_BUBBLE_D = polyder_sigma(_BUBBLE)  # (4, 5)
_BUBBLE_DD = polyder_sigma(_BUBBLE_D)  # (4, 4)


def _vander(sigma: NDArray[np.float64], degree: int) -> NDArray[np.float64]:
    return sigma[:, None] ** np.arange(degree + 1)


def _phi(sigma: NDArray[np.float64]) -> NDArray[np.float64]:
    return _vander(sigma, DEGREE) @ _BUBBLE.T


def _dphi(sigma: NDArray[np.float64]) -> NDArray[np.float64]:
    return _vander(sigma, DEGREE - 1) @ _BUBBLE_D.T


def _part_duration(c: NDArray[np.float64], length: float) -> float:
    return part_duration(c, length)


def _pin_end(c: NDArray[np.float64], value: float, free: tuple[int, ...] = (1, 2, 3, 4, 5)) -> NDArray[np.float64]:
    """Adjust the coefficients ``free`` (by a few ulps) so that P(1) by Horner's rule is
    ``value`` to the last bit: the next part starts with c0 = value, so the feed is continuous
    exactly. When no float sum reaches it, P(1) ends just below (and the next part starts there)."""
    c = c.copy()

    def residual() -> float:
        return value - float(polyval_sigma(c, np.float64(1.0)))

    order = sorted(free, key=lambda k: abs(c[k]))  # smallest ulp first
    for k in order:
        for _ in range(4):
            r = residual()
            if r == 0.0:
                return c
            c[k] += r
        for _ in range(16):
            r = residual()
            if r == 0.0:
                return c
            c[k] = np.nextafter(c[k], np.inf if r > 0 else -np.inf)
    k = order[-1]
    step = float(np.spacing(abs(value))) if value != 0.0 else float(np.spacing(abs(c[k])))
    for _ in range(64):
        if residual() >= 0.0:
            break
        c[k] -= step
        step *= 2.0
    return c


#: A fitted part: first and last node, coefficients (6,), time in s, largest utilisation.
Done = tuple[int, int, NDArray[np.float64], float, float]


# ---------------------------------------------------------------------------------------------


class _Fitter:
    """Holds the prepared grid, the checker and the optimum's utilisation on the dense sample."""

    def __init__(self, grid: FitGrid, check: Checker | None, options: FitOptions,
                 progress: Callable[[float], None] | None = None) -> None:
        self.g = grid
        self.progress = progress
        self.check = check
        self.o = options
        ns = options.samples_per_interval
        frac = (np.arange(ns) + 0.5) / ns
        h = np.diff(grid.s)
        # interior sub-samples of every interval, (N, ns)
        self.sub_s = grid.s[:-1, None] + h[:, None] * frac[None, :]
        self.sub_v = grid.v[:-1, None] + (grid.v[1:] - grid.v[:-1])[:, None] * frac[None, :]
        self.vmax = float(grid.v.max())
        self._part = (grid.s[0], grid.s[-1])
        # a checker that can evaluate many samples at once gets the gap points of a window of
        # parts in one batch (see _prefetch)
        self._prefetch_to = -1
        if check is not None and callable(getattr(check, "prefetch", None)):
            n = grid.s.size - 1
            lattice = np.empty(n * (ns + 1) + 1)  # node k, its interval's sub-samples, node k+1, ...
            lattice[:: ns + 1] = grid.s
            lattice[np.arange(n)[:, None] * (ns + 1) + 1 + np.arange(ns)[None, :]] = self.sub_s
            self._lattice = lattice
        if check is not None:
            # the optimum's own utilisation, the allowed one of the fit: filled chunk by chunk
            # (:meth:`_allow`), where the checker has the chunk's samples loaded
            self.sub_allowed = np.full(self.sub_s.shape, np.nan)
            self.node_right = np.full(grid.u.shape, np.nan)
            self.node_left = np.full(grid.u.shape, np.nan)

    def _allow(self, k0: int, k1: int) -> None:
        """The optimum's utilisation on intervals k0..k1-1 (at least 1): what the fit may use."""
        g = self.g
        load = getattr(self.check, "load", None)
        if load is not None:
            load(float(g.s[k0]), float(g.s[k1]))
        part = slice(k0, k1)
        sub_s = self.sub_s[part]
        sub_u = np.broadcast_to(g.u[part, None], sub_s.shape)
        util = self._check(sub_s.ravel(), self.sub_v[part].ravel(), sub_u.ravel(), side=0).reshape(sub_s.shape)
        self.sub_allowed[part] = np.maximum(util, 1.0)
        right = self._check(g.s[k0:k1], g.v[k0:k1], g.u[part], side=1)  # node k with interval k
        left = self._check(g.s[k0 + 1:k1 + 1], g.v[k0 + 1:k1 + 1], g.u[part], side=-1)  # node k+1 with interval k
        self.node_right[part] = np.maximum(right, 1.0)
        self.node_left[part] = np.maximum(left, 1.0)

    def _check(self, s: NDArray[np.float64], v: NDArray[np.float64], u: NDArray[np.float64],
               side: int | None = None) -> NDArray[np.float64]:
        assert self.check is not None
        if getattr(self.check, "accepts_side", False):
            out = np.asarray(self.check(s, v, u, side=self._sides(s, side)), dtype=float)
        else:
            out = np.asarray(self.check(s, v, u), dtype=float)
        return self._valid(s, out)

    def _sides(self, s: NDArray[np.float64], side: int | None) -> NDArray[np.int_]:
        # a one-sided checker learns which interval a grid point belongs to: +1 the one to
        # its right (a part's first node), -1 the one to its left (its last node), 0 either
        if side is None:
            a, b = self._part
            return np.where(s == a, 1, np.where(s == b, -1, 0))
        return np.full(s.shape, side)

    def _bound(self, s: NDArray[np.float64]) -> Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]:
        """``check(v, u)`` at the fixed samples s of the current part (the checker's ``bind``
        where it has one: the samples are located once for many calls)."""
        assert self.check is not None
        bind = getattr(self.check, "bind", None)
        if bind is None or not getattr(self.check, "accepts_side", False):
            return lambda v, u: self._check(s, v, u)
        bound = bind(s, self._sides(s, None))
        return lambda v, u: self._valid(s, np.asarray(bound(v, u), dtype=float))

    def _valid(self, s: NDArray[np.float64], out: NDArray[np.float64]) -> NDArray[np.float64]:
        if out.shape != s.shape:
            raise FeedProfileError(f"check returned shape {out.shape} for {s.shape} samples")
        if not np.all(np.isfinite(out)):
            k = int(np.flatnonzero(~np.isfinite(out))[0])
            raise FeedProfileError(f"check returned a non-finite utilisation at s = {float(s[k])!r} m")
        return out

    # -- one part --------------------------------------------------------------------------

    def linear_part(self, i0: int, i1: int, v0: float) -> tuple[NDArray[np.float64], float]:
        g = self.g
        self._part = (g.s[i0], g.s[i1])
        c = np.zeros(DEGREE + 1)
        c[0], c[1] = v0, g.v[i1] - v0
        c = _pin_end(c, g.v[i1], free=(1,))
        util = np.nan
        if self.check is not None:
            L = g.s[i1] - g.s[i0]
            s_d, sig_d, _, allowed = self._samples(i0, i1)
            P = polyval_sigma(c, sig_d)
            u = np.full_like(P, c[1] / (2 * L))
            util = float(np.max(self._check(s_d, P, u)))
        return c, util

    def _samples(self, i0: int, i1: int):
        """Dense sample of a part: s, sigma, v_opt, allowed utilisation (nodes then sub-samples)."""
        g = self.g
        a, L = g.s[i0], g.s[i1] - g.s[i0]
        s_n = g.s[i0 : i1 + 1]
        v_n = g.v[i0 : i1 + 1]
        s_sub = self.sub_s[i0:i1].ravel()
        v_sub = self.sub_v[i0:i1].ravel()
        s_d = np.concatenate([s_n, s_sub])
        v_d = np.concatenate([v_n, v_sub])
        sig = (s_d - a) / L
        sig[0], sig[i1 - i0] = 0.0, 1.0
        allowed = None
        if self.check is not None:
            al_n = np.full(s_n.size, 1.0)
            al_n[:-1] = self.node_right[i0:i1]
            al_n[1:] = np.maximum(al_n[1:], self.node_left[i0:i1])
            allowed = np.concatenate([al_n, self.sub_allowed[i0:i1].ravel()])
        return s_d, sig, v_d, allowed

    def fit_part(self, i0: int, i1: int, v0: float) -> tuple[NDArray[np.float64], float, float] | None:
        """Fit nodes i0..i1 starting from v0 (the previous part's end value, v_opt there to the
        last bit or just below); None when the part must be split."""
        g, o = self.g, self.o
        a, L = g.s[i0], g.s[i1] - g.s[i0]
        self._part = (g.s[i0], g.s[i1])
        v1 = g.v[i1]
        vs = float(max(g.v[i0 : i1 + 1].max(), 1e-300))
        s_d, sig, v_d, allowed = self._samples(i0, i1)
        n_nodes = i1 - i0 + 1
        # optimal sddot at each sample (interval's own; nodes take the interval to their right)
        k_of = np.concatenate([np.minimum(np.arange(i0, i1 + 1), i1 - 1),
                               np.repeat(np.arange(i0, i1), o.samples_per_interval)])
        u_opt = g.u[k_of]

        lin = (v0 * (1 - sig) + v1 * sig) / vs
        dlin = (v1 - v0) / vs  # dP/dsigma of the linear part, scaled
        Phi = _phi(sig)
        target = v_d / vs

        # weights: time is spent where the feed is low (dt ~ v^-3/2 dv); changing fast
        quad = np.zeros(sig.size)
        quad[n_nodes:] = 1.0
        low = np.maximum(target, 1e-3) ** -1.5
        fast = 1.0 + 2.0 * np.abs(u_opt) * L / vs
        w = quad * low * fast
        w /= w.sum()
        Hm = (Phi * w[:, None]).T @ Phi
        Hm += o.damping * np.trace(Hm) / Hm.shape[0] * np.eye(Hm.shape[0]) + 1e-14 * np.eye(Hm.shape[0])
        fv = (Phi * w[:, None]).T @ (lin - target)

        interior = (sig > 0) & (sig < 1)
        margin = 1e-12
        qp = DualActiveSetQP(Hm, fv)
        qp.add(np.vstack([Phi[interior], -Phi[interior]]),
               np.concatenate([target[interior] - lin[interior] - margin,
                               lin[interior] - o.min_fraction * target[interior]]))
        sig_nodes = sig[:n_nodes]
        xs: tuple[NDArray[np.float64], ...] = tuple(np.empty(0) for _ in range(5))  # s, sigma, v, u, allowed
        bound = None
        for _round in range(o.max_rounds):
            res = qp.solve()  # resumes from the previous round's solution
            if res.y is None:
                return None
            y = res.y
            c = vs * (np.array([v0 / vs, dlin] + [0.0] * (DEGREE - 1)) + _BUBBLE.T @ y)
            c[0] = v0
            c = _pin_end(c, v1)
            # exact P <= v_opt: Newton on each interval from its best sample
            extra = self._excess(c, sig, sig_nodes, g.v[i0 : i1 + 1], vs)
            if extra.size:
                lin_e = (v0 * (1 - extra) + v1 * extra) / vs
                v_e = np.interp(extra, sig_nodes, g.v[i0 : i1 + 1]) / vs
                qp.add(_phi(extra), v_e - lin_e - margin)
                continue
            util_max = np.nan
            if self.check is not None:
                # the dense sample plus the points added by gap refinement
                cs, csig, cv, cu, cal = (np.concatenate([s_d, xs[0]]), np.concatenate([sig, xs[1]]),
                                         np.concatenate([v_d, xs[2]]), np.concatenate([u_opt, xs[3]]),
                                         np.concatenate([allowed, xs[4]]))
                P = polyval_sigma(c, csig)
                u_fit = polyval_sigma(polyder_sigma(c), csig) / (2 * L)
                if bound is None or bound[0] != cs.size:
                    bound = (cs.size, self._bound(cs))  # the sample grows only by gap points
                util = bound[1](P, u_fit)
                bad = np.flatnonzero(util > cal + o.util_tol)
                util_max = float(util.max())
                if bad.size == 0:
                    # between samples: where the fit is near its limit, check 3 more points in
                    # each neighbouring gap; points that break it join the sample
                    gap = self._gap_points(c, csig, util, cal, i0, i1)
                    if gap is not None:
                        xs = tuple(np.concatenate([x, gx]) for x, gx in zip(xs, gap))
                        continue
                else:
                    rows = self._probe(cs[bad], P[bad], u_fit[bad], cv[bad], cu[bad], cal[bad])
                    if rows is None:
                        return None
                    sign, bound = rows
                    dphi = _dphi(csig[bad])
                    # sign * P'/(2L) <= sign * bound  <=>  sign * dphi y <= sign * (2 L bound / vs - dlin)
                    qp.add(sign[:, None] * dphi, sign * (2 * L * bound / vs - dlin))
                    continue
            time = _part_duration(c, L)
            return c, time, util_max
        return None

    def _gap_points(self, c, sig, util, allowed, i0, i1):
        """Points in the gaps next to near-active samples whose utilisation breaks the limit:
        (s, sigma, v_opt, u_opt, allowed) arrays, or None when there are none."""
        g = self.g
        order = np.argsort(sig, kind="stable")
        ss = sig[order]
        near = np.flatnonzero(util[order] > allowed[order] - 1e-3)
        if near.size == 0:
            return None
        # the gaps on both sides of every near sample (sorted, each once), between distinct samples
        side = np.zeros(ss.size + 1, dtype=bool)
        side[near] = True
        side[near + 1] = True
        gaps = np.flatnonzero(side[1:-1])
        gaps = gaps[ss[gaps + 1] > ss[gaps]]
        if gaps.size == 0:
            return None
        frac = np.array([0.25, 0.5, 0.75])
        gs = (ss[gaps, None] + (ss[gaps + 1] - ss[gaps])[:, None] * frac[None, :]).ravel()
        a, L = g.s[i0], g.s[i1] - g.s[i0]
        s = a + gs * L
        check = self._bound(s)
        P = polyval_sigma(c, gs)
        u_fit = polyval_sigma(polyder_sigma(c), gs) / (2 * L)
        util_fit = check(P, u_fit)
        tol = self.o.util_tol
        # the allowed utilisation is at least 1: only points above 1 + tol can break it, and
        # the optimum's own utilisation is needed at those alone
        over = np.flatnonzero(util_fit > 1.0 + tol)
        if over.size == 0:
            return None
        s, gs, util_fit = s[over], gs[over], util_fit[over]
        k = np.clip(np.searchsorted(g.s, s, side="right") - 1, i0, i1 - 1)
        v_opt = np.interp(s, g.s[i0 : i1 + 1], g.v[i0 : i1 + 1])
        u_opt = g.u[k]
        allowed_g = np.maximum(self._bound(s)(v_opt, u_opt), 1.0)
        bad = util_fit > allowed_g + tol
        if not np.any(bad):
            return None
        return s[bad], gs[bad], v_opt[bad], u_opt[bad], allowed_g[bad]

    def _excess(self, c, sig, sig_nodes, v_nodes, vs) -> NDArray[np.float64]:
        """sigma of interval maxima of P - v_opt that exceed zero (after Newton polishing)."""
        ns = self.o.samples_per_interval
        n_int = sig_nodes.size - 1
        sub = sig[sig_nodes.size :].reshape(n_int, ns)
        return interval_excess(np.ascontiguousarray(c, dtype=float), np.ascontiguousarray(sub), sig_nodes,
                               np.ascontiguousarray(v_nodes, dtype=float), float(vs))

    def _probe(self, s, P, u_cur, v_opt, u_opt, allowed):
        """Bracket the admissible sddot at (s, P) between u_cur (bad) and a known good one."""
        tol = self.o.util_tol
        u_good = np.where(v_opt > 0, np.clip(P / np.where(v_opt > 0, v_opt, 1.0), 0.0, 1.0) * u_opt, 0.0)
        check = self._bound(s)
        ok = check(P, u_good) <= allowed + 0.5 * tol
        if not np.all(ok):
            u_zero = np.zeros_like(u_good)
            ok0 = check(P, u_zero) <= allowed + 0.5 * tol
            u_good = np.where(ok, u_good, u_zero)
            if not np.all(ok | ok0):
                return None
        lo, hi = u_good.copy(), u_cur.copy()  # lo admissible, hi not
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            good = check(P, mid) <= allowed + 0.5 * tol
            lo = np.where(good, mid, lo)
            hi = np.where(good, hi, mid)
        sign = np.where(u_cur > u_good, 1.0, -1.0)
        return sign, lo

    def _compiled_part(self, i0: int, i1: int, v0: float) -> tuple[NDArray[np.float64], float, float] | None:
        """:meth:`fit_part` when its first round finishes the part, compiled
        (:func:`contourfeed.output.fit_round_kernel.fit_rounds`); None when the part needs the
        Python rounds (or the checker is not the machine's)."""
        view = getattr(self.check, "kernel_view", None)
        if view is None or not self.o.compiled_round:
            return None
        g, o = self.g, self.o
        try:
            status, c, util = fit_rounds(i0, i1, float(v0), g.s, g.v, g.u, self.sub_s, self.sub_v, self.node_right,
                                         self.node_left, self.sub_allowed, _BUBBLE, float(o.damping),
                                         float(o.min_fraction), float(o.util_tol), int(o.max_rounds), view())
        except np.linalg.LinAlgError:  # not positive definite: the Python round says so
            return None
        if status != DONE:
            return None
        return c, _part_duration(c, float(g.s[i1] - g.s[i0])), float(util)

    # -- gap points of many parts in one batch -------------------------------------------

    #: Gap points per batch of :meth:`_prefetch`.
    PREFETCH_POINTS = 8192

    def _prefetch(self, parts: NDArray[np.int64], first: int) -> None:
        """Give the checker the first round's candidate gap points of the parts from ``first``
        on (rows (i0, i1) of ``parts``), up to about PREFETCH_POINTS: 3 points in every gap
        between consecutive samples, computed as :meth:`_gap_points` computes them, so the
        fit finds their dynamics evaluated."""
        g, ns = self.g, self.o.samples_per_interval
        width = parts[first:, 1] - parts[first:, 0]
        count = width * (ns + 1) + 1
        take = max(1, int(np.searchsorted(np.cumsum(3 * count), self.PREFETCH_POINTS)))
        chosen = parts[first : first + take]
        self._prefetch_to = int(chosen[-1, 1])
        chosen = chosen[chosen[:, 1] - chosen[:, 0] > 1]  # single intervals have no gap points
        if chosen.size == 0:
            return
        i0, i1 = chosen[:, 0], chosen[:, 1]
        count = (i1 - i0) * (ns + 1) + 1
        pid = np.repeat(np.arange(chosen.shape[0]), count)
        ends = np.cumsum(count)
        idx = np.arange(ends[-1]) - np.repeat(ends - count, count) + np.repeat(i0 * (ns + 1), count)
        a, L = g.s[i0], g.s[i1] - g.s[i0]
        sig = (self._lattice[idx] - a[pid]) / L[pid]
        sig[ends - count] = 0.0
        sig[ends - 1] = 1.0
        order = np.lexsort((sig, pid))
        ss, pid = sig[order], pid[order]
        gap = np.flatnonzero((pid[1:] == pid[:-1]) & (ss[1:] > ss[:-1]))
        frac = np.array([0.25, 0.5, 0.75])
        gs = ss[gap, None] + (ss[gap + 1] - ss[gap])[:, None] * frac[None, :]
        p = pid[gap]
        s = (a[p][:, None] + gs * L[p][:, None]).ravel()
        self.check.prefetch(s)  # type: ignore[union-attr]

    # -- the whole path ----------------------------------------------------------------------

    #: Grid intervals per chunk of :meth:`run` (a chunk's parts are fitted as a unit, so the
    #: chunks are the pieces the workers share; a fixed size keeps the result independent of
    #: how many workers there are).
    CHUNK_INTERVALS = 512

    def chunks(self) -> list[NDArray[np.int64]]:
        """The initial parts (between forced nodes), rows (i0, i1), cut into chunks of about
        :data:`CHUNK_INTERVALS` grid intervals (whole parts)."""
        nodes = np.flatnonzero(self.g.forced)
        initial = np.column_stack([nodes[:-1], nodes[1:]]).astype(np.int64)
        chunk_of = initial[:, 0] // self.CHUNK_INTERVALS
        cuts = np.flatnonzero(np.diff(chunk_of)) + 1
        return np.split(initial, cuts)

    def fit_chunk(self, initial: NDArray[np.int64], start_value: float,
                  report: Callable[[int], None] | None = None) -> list[Done]:
        """Fit the parts ``initial`` (rows (i0, i1), consecutive) from ``start_value``, the
        squared feed the part before ends with; parts that must be split are split here.

        The result depends on the chunk and the start value alone: the checker's samples kept
        from earlier calls are dropped first (a batch of samples may round differently from
        another one), so a chunk fitted in a worker equals the chunk fitted here. The
        checker's dense samples of the chunk are loaded, and the optimum's utilisation there
        computed, at the start (in the worker that fits it).
        """
        g = self.g
        forget = getattr(self.check, "forget", None)
        if forget is not None:
            forget()
        if self.check is not None:
            self._allow(int(initial[0, 0]), int(initial[-1, 1]))
        self._prefetch_to = -1
        stack = [(int(a), int(b)) for a, b in initial[::-1]]
        done: list[Done] = []
        # parts complete in path order (the leftmost pending part is always on top), so each
        # starts from the exact end value of the one before
        while stack:
            i0, i1 = stack.pop()
            if report is not None:
                report(i0)
            if i1 > self._prefetch_to and i1 - i0 > 1 and hasattr(self, "_lattice"):
                self._prefetch(initial, int(np.searchsorted(initial[:, 1], i1)))
            if i1 - i0 == 1:
                c, util = self.linear_part(i0, i1, start_value)
                L = g.s[i1] - g.s[i0]
                done.append((i0, i1, c, _part_duration(c, L), util))
                start_value = float(polyval_sigma(c, np.float64(1.0)))
                continue
            result = self._compiled_part(i0, i1, start_value)
            if result is None:
                result = self.fit_part(i0, i1, start_value)
            if result is not None:
                c, time, util = result
                t_opt = self._time_optimal(i0, i1)
                if time <= (1.0 + self.o.max_time_loss) * t_opt:
                    done.append((i0, i1, c, time, util))
                    start_value = float(polyval_sigma(c, np.float64(1.0)))
                    continue
            mid = self._split_node(i0, i1)
            stack.append((mid, i1))
            stack.append((i0, mid))
        return done

    def run(self, block_s: NDArray[np.float64] | None, jobs: int = 1) -> FeedFit:
        """Fit every chunk (on ``jobs`` worker processes where there are several chunks; the
        result is the same with any number), then assemble the parts."""
        g = self.g
        done = fit_chunks(self, jobs)
        if self.progress is not None:
            self.progress(1.0)
        done.sort(key=lambda r: r[0])
        parts = []
        interior_blocks = None
        if block_s is not None:
            interior_blocks = block_s[(block_s > g.s[0]) & (block_s < g.s[-1])]
        for i0, i1, c, time, util in done:
            c = np.array(c)
            c.flags.writeable = False
            block = None
            if interior_blocks is not None:
                block = int(np.searchsorted(interior_blocks, 0.5 * (g.s[i0] + g.s[i1]), side="right"))
            parts.append(FeedPart(float(g.s[i0]), float(g.s[i1]), c, block, float(time),
                                  self._time_optimal(i0, i1), float(util)))
        breaks = np.array([p.s_start for p in parts] + [parts[-1].s_end])
        feed = PiecewiseFeed(breaks, np.array([p.coefficients for p in parts]))
        utils = [p.max_utilization for p in parts]
        return FeedFit(
            parts=tuple(parts),
            feed=feed,
            duration=float(sum(p.time for p in parts)),
            duration_optimal=self._time_optimal(0, g.s.size - 1),
            max_utilization=float(np.max(utils)) if self.check is not None else float("nan"),
        )

    def _time_optimal(self, i0: int, i1: int) -> float:
        g = self.g
        h = np.diff(g.s[i0 : i1 + 1])
        r = np.sqrt(g.v[i0 : i1 + 1])
        return float(np.sum(2.0 * h / (r[:-1] + r[1:])))

    def _split_node(self, i0: int, i1: int) -> int:
        g = self.g
        inner = np.arange(i0 + 1, i1)
        jump = np.abs(g.u[inner] - g.u[inner - 1])
        u_part = float(np.max(np.abs(g.u[i0:i1])))
        j = int(np.argmax(jump))
        if u_part > 0 and jump[j] > 0.25 * u_part:
            return int(inner[j])
        return (i0 + i1) // 2


def fit_feed(
    s: ArrayLike,
    v: ArrayLike,
    check: Checker | None = None,
    *,
    boundary: ArrayLike | None = None,
    blocks: ArrayLike | None = None,
    options: FitOptions | None = None,
    progress: Callable[[float], None] | None = None,
) -> FeedFit:
    """Fit the optimal squared feed by safe 5th-order polynomial parts.

    Parameters
    ----------
    s : (N+1,) array
        Grid in m, non-decreasing (a repeated point is a part boundary, see the module notes).
    v : (N+1,) array
        Optimal squared feed sdot^2 in (m/s)^2 at the grid points (piecewise linear in s).
    check : callable, optional
        ``check(s, v, u) -> utilisation`` over (M,) arrays; <= 1 where every limit holds with
        sdot^2 = v and sddot = u. Without it only P <= v_opt is guaranteed. A checker with the
        attribute ``accepts_side = True`` is called ``check(s, v, u, side=side)`` with ``side``
        (M,) of int: +1 where s is a grid point taken as the start of the interval to its
        right, -1 as the end of the interval to its left, 0 otherwise (so that a one-sided
        checker evaluates a join point with the geometry of the part it belongs to).
    boundary : (N+1,) array, optional
        The step-1 boundary curve (largest admissible sdot^2); where v touches it starts/ends
        a part.
    blocks : array, optional
        Block boundaries: grid indices (integer array) or s values in m. Parts never straddle
        one, and each part records the index of its block.
    options : FitOptions, optional
    progress : callable, optional
        ``progress(fraction)``: the share of the path fitted so far (0..1), about every 1 %
        and 1.0 at the end.

    Returns
    -------
    FeedFit
    """
    opts = options or FitOptions()
    grid, block_s = prepare_fit_grid(s, v, boundary, blocks, opts.kink_tol, opts.touch_tol)
    return _Fitter(grid, check, opts, progress).run(block_s, jobs=opts.jobs or default_jobs())
