"""The time-optimal feed on a grid: the paper's two steps, exact on the discretised problem.

Problem
-------
Grid s_0 < ... < s_N, Δ_k = s_k+1 - s_k; unknowns v_k = sd(s_k)^2 >= 0 and u_k = sdd on
interval k, v_k+1 = v_k + 2 Δ_k u_k.  Every row of :class:`ConstraintRows` holds at both ends
of every interval (with v_k, v_k+1 and the same u_k).  Minimise
T = sum_k 2 Δ_k / (sqrt(v_k) + sqrt(v_k+1)) (exact for constant sdd on an interval), with
v_0 = sd_start^2, v_N = sd_end^2 and v_k <= sd_max_k^2.

Algorithm
---------
Each interval is a set P_k of admissible pairs (v_k, v_k+1) (:mod:`halfplanes`).

1. Step 1 (:mod:`curves`): the boundary feed (sdd = 0) and the maximum-velocity curve, for
   reports; they are implied by step 2's sets and not needed to bound it.
2. Backward pass: controllable sets K_N = {v_end}, K_k = {v <= cap_k : exists v' in K_k+1 with
   (v, v') in P_k} (exact projections, :func:`kernels.backward_pass`).  Empty K_k: infeasible.
3. Forward pass: v_0 = v_start (must be in K_0), v_k+1 = max{v' in K_k+1 : (v_k, v') in P_k}.

Why the greedy forward pass is the exact optimum
------------------------------------------------
T decreases in every v_k, so a feasible sequence that is largest in *every* component is
optimal.  It exists when every P_k is a lattice: closed under componentwise max (and min).
A linear constraint ``alpha v + beta v' <= gamma`` keeps that property iff alpha * beta <= 0:
then both max and min of two admissible pairs are admissible.  For a row with sdd coefficient
a and sd^2 coefficient b this means, at end 0, 2 Δ b / a <= 1 and, at end 1, 2 Δ b / a >= -1:
it holds whenever |a| >= 2 Δ |b| -- everywhere except within about one interval of a dynamic
singularity (a = m_j crossing zero, where the row turns into a bound on v alone; exactly at
a = 0 it is one again).  With lattices, by induction the greedy v_k is the largest v_k of any
feasible sequence: if w is feasible, w_k <= v_k and (w_k, w_k+1) in P_k, (v_k, v_k+1) in P_k
give (v_k, max(v_k+1, w_k+1)) in P_k with max(...) in K_k+1 (K_k+1 is closed under max), so
greedy takes v_k+1 >= w_k+1.  Rows that violate the condition are reported by
:func:`lattice_defects` (the tests measure the effect against a convex solver).

Viscous friction (c sqrt(v)) is kept exactly: the one-step maps solve the row in closed form
(a quadratic in sd, :func:`kernels.quad_clip`).  Monotone coupling holds there too, except for
sd below about viscous q' 2 Δ / m next to standstill; the projections of such intervals are
found by scan and bisection on the exact rows (:func:`kernels.sqrt_projections`), assuming the
admissible speeds of one interval form one interval.  Every result is checked against every
row by the tests.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contourfeed.errors import ConfigurationError
from contourfeed.topp import kernels
from contourfeed.topp.constraints import ConstraintRows
from contourfeed.topp.curves import boundary_feed, max_velocity_curve
from contourfeed.topp.halfplanes import HalfPlanes, half_planes, linear_projection
from contourfeed.topp.result import FeedProfile, Location

FloatArray = NDArray[np.float64]

__all__ = ["BoundaryConditions", "solve", "lattice_defects"]

#: Rows within this relative slack of their bound are reported as active.
ACTIVE_TOL = 1e-7


@dataclass(frozen=True)
class BoundaryConditions:
    """Speeds at the ends and upper bounds at given grid points.

    Parameters
    ----------
    sd_start, sd_end : float
        Path speed at s_0 and s_N (m/s), default 0 (start and stop at rest).
    sd_max : mapping of int to float, optional
        Upper bounds on sd at grid indices (corner feeds; 0 for an exact stop).
    """

    sd_start: float = 0.0
    sd_end: float = 0.0
    sd_max: Mapping[int, float] = field(default_factory=dict)

    def caps(self, n_points: int) -> FloatArray:
        """Upper bounds on v = sd^2 at every grid point, shape (n_points,)."""
        cap = np.full(n_points, np.inf)
        for index, value in self.sd_max.items():
            k = int(index)
            if not -n_points <= k < n_points:
                raise ConfigurationError(
                    f"boundary: sd_max at grid index {index} outside 0..{n_points - 1}"
                )
            if not value >= 0:
                raise ConfigurationError(f"boundary: sd_max at grid index {index} is {value!r}")
            cap[k] = min(cap[k], float(value) ** 2)
        return cap


def _check_grid(s: ArrayLike, rows: ConstraintRows) -> FloatArray:
    s = np.ascontiguousarray(s, dtype=float)
    if s.ndim != 1 or s.size < 2:
        raise ConfigurationError(f"grid s must have shape (N + 1,) with N >= 1, got {s.shape}")
    if s.size != rows.n_intervals + 1:
        raise ConfigurationError(
            f"grid has {s.size} points but the rows have {rows.n_intervals} intervals"
        )
    if not np.all(np.isfinite(s)):
        raise ConfigurationError("grid s is not finite")
    delta = np.diff(s)
    if np.any(delta <= 0):
        k = int(np.flatnonzero(delta <= 0)[0])
        raise ConfigurationError(f"grid s not increasing at index {k} (s = {s[k]!r})")
    return s


def lattice_defects(s: ArrayLike, rows: ConstraintRows) -> NDArray[np.bool_]:
    """Intervals with a linear constraint coupling v and v' with the same sign, shape (N,).

    The greedy pass is provably optimal where this is all False (see the module docstring).
    """
    hp = half_planes(rows, np.diff(np.asarray(s, float)))
    return np.any(_defect_mask(hp), axis=1)


def _defect_mask(hp: HalfPlanes) -> NDArray[np.bool_]:
    """Constraints ``alpha v + beta v' <= gamma`` with alpha > 0 and beta > 0, shape (N, M).

    Only these break closure under componentwise max (a lower bound on a positive combination,
    alpha < 0 and beta < 0, keeps it).
    """
    return (hp.alpha > 0) & (hp.beta > 0) & np.isfinite(hp.gamma) & ~hp.has_sqrt[:, None]


def _sub(hp: HalfPlanes, k: int, drop_row: int = -2) -> HalfPlanes:
    keep = hp.row != drop_row
    al, be, cs, ga = (x[k : k + 1].copy() for x in (hp.alpha, hp.beta, hp.csq, hp.gamma))
    al[:, ~keep] = be[:, ~keep] = cs[:, ~keep] = 0.0
    ga[:, ~keep] = np.inf
    return HalfPlanes(al, be, cs, ga, hp.end, hp.row, np.any(cs != 0, axis=1))


def _stage_ok(hp: HalfPlanes, lo_n: float, hi_n: float, cap: float) -> bool:
    plo, phi = linear_projection(hp)
    plo, phi, qlo, qhi = kernels.sqrt_projections(
        hp.alpha, hp.beta, hp.csq, hp.gamma, hp.end, hp.has_sqrt, plo, phi
    )
    *_, code, _ = kernels.backward_pass(
        hp.alpha, hp.beta, hp.csq, hp.gamma, hp.end, hp.has_sqrt, plo, phi, qlo, qhi,
        np.array([cap, np.inf]), lo_n, hi_n,
    )
    return code == kernels.OK


def _culprit(hp: HalfPlanes, rows: ConstraintRows, k: int, lo_n: float, hi_n: float,
             cap: float) -> str:
    """Name of the row whose removal makes stage k admissible (first such), or a summary."""
    for r in range(rows.n_rows):
        if _stage_ok(_sub(hp, k, r), lo_n, hi_n, cap):
            return rows.names[r]
    if np.isfinite(cap) and _stage_ok(_sub(hp, k), lo_n, hi_n, np.inf):
        return "sd_max"
    return "+".join(rows.names) if rows.n_rows <= 3 else "several rows"


def _active(rows: ConstraintRows, u, v, cap) -> tuple[str, ...]:
    idx, best = kernels.tightest_rows(rows.a, rows.b, rows.c, rows.d, rows.lower, rows.upper, u, v)
    names = [rows.names[i] if i >= 0 and b <= ACTIVE_TOL else "" for i, b in zip(idx, best)]
    at_cap = np.isfinite(cap) & (v >= cap * (1 - ACTIVE_TOL))
    for k in np.flatnonzero(at_cap):
        names[k] = "sd_max"
    names[0] = names[0] or "sd_start"
    names[-1] = names[-1] or "sd_end"
    return tuple(names)


def _passes(hp, plo, phi, qlo, qhi, cap, v_start, v_end):
    """Backward then forward pass; returns klo, khi, code, where, v."""
    klo, khi, code, where = kernels.backward_pass(
        hp.alpha, hp.beta, hp.csq, hp.gamma, hp.end, hp.has_sqrt, plo, phi, qlo, qhi,
        cap, v_end, v_end,
    )
    if code != kernels.OK:
        return klo, khi, code, where, np.zeros(cap.size)
    v, code = kernels.forward_pass(hp.alpha, hp.beta, hp.csq, hp.gamma, hp.end, klo, khi, v_start)
    return klo, khi, code, 0 if code != kernels.OK else -1, v


def _duration(v: FloatArray, delta: FloatArray) -> float:
    sd = np.sqrt(np.maximum(v, 0.0))
    total = sd[:-1] + sd[1:]
    if np.any(total <= 0):
        return np.inf
    return float(np.sum(2.0 * delta / total))


def _golden(f, lo: float, hi: float, iterations: int) -> tuple[float, float]:
    """Minimise a convex function on [lo, hi] by golden-section search; (argmin, min)."""
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    f1, f2 = f(x1), f(x2)
    best = min((f(hi), hi), (f(lo), lo), (f1, x1), (f2, x2))
    for _ in range(iterations):
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - ratio * (hi - lo)
            f1 = f(x1)
            best = min(best, (f1, x1))
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + ratio * (hi - lo)
            f2 = f(x2)
            best = min(best, (f2, x2))
    return best[1], best[0]


#: Golden-section steps per defect and the largest number of sweeps over all defects.
DEFECT_ITERATIONS = 40
DEFECT_SWEEPS = 6


def caps_for(cap, theta, al, be, ga) -> FloatArray:
    """The caps with the box of every defect (k, i) at its theta."""
    c = cap.copy()
    for (k, i), th in theta.items():
        c[k] = min(c[k], th)
        c[k + 1] = min(c[k + 1], max((ga[k, i] - al[k, i] * th) / be[k, i], 0.0))
    return c


def _caps_at(cap, theta, al, be, ga, k: int) -> tuple[float, float]:
    """Caps at grid points k and k + 1 from the user's caps and the boxes in theta."""
    c_low, c_high = float(cap[k]), float(cap[k + 1])
    for (j, i), th in theta.items():
        y = max((ga[j, i] - al[j, i] * th) / be[j, i], 0.0)
        for point, value in ((j, th), (j + 1, y)):
            if point == k:
                c_low = min(c_low, value)
            elif point == k + 1:
                c_high = min(c_high, value)
    return c_low, c_high


def _resolve_defects(hp, plo, phi, qlo, qhi, cap, v_start, v_end, delta, v_greedy, khi_greedy):
    """Exact optimum where some interval breaks the lattice property.

    A defect ``alpha v_k + beta v_k+1 <= gamma`` (alpha, beta > 0; next to a dynamic
    singularity) is the union over theta of the boxes ``v_k <= theta``,
    ``v_k+1 <= (gamma - alpha theta) / beta``; with the box the problem is a lattice again, so
    the greedy passes give its exact optimum g(theta), and g is convex in theta (the optimal
    value of a convex problem whose constraints are jointly convex in (v, theta)).  The defects
    that are active in the greedy solution are resolved by golden-section search on their
    theta, in sweeps (block coordinate descent) until the duration stops improving.
    """
    mask = _defect_mask(hp)
    v = v_greedy
    if not mask.any():
        return v, khi_greedy
    al, be, ga = hp.alpha, hp.beta, hp.gamma
    n = delta.size
    k_idx, i_idx = np.nonzero(mask)
    lhs = al[k_idx, i_idx] * v[k_idx] + be[k_idx, i_idx] * v[k_idx + 1]
    scale = np.abs(al[k_idx, i_idx] * v[k_idx]) + np.abs(be[k_idx, i_idx] * v[k_idx + 1]) + np.abs(ga[k_idx, i_idx])
    tight = lhs >= ga[k_idx, i_idx] - 1e-9 * scale - 1e-300
    if not tight.any():
        return v, khi_greedy
    defects = list(zip(k_idx[tight].tolist(), i_idx[tight].tolist()))
    theta = {d: float(v[d[0]]) for d in defects}
    klo, khi, _, _, _ = _passes(hp, plo, phi, qlo, qhi, cap, v_start, v_end)
    base_caps = caps_for(cap, theta, al, be, ga)
    klo, khi, code, _, v = _passes(hp, plo, phi, qlo, qhi, base_caps, v_start, v_end)
    if code != kernels.OK:  # cannot happen: the greedy solution meets these caps
        return v_greedy, khi_greedy
    scratch = [np.empty(n + 1) for _ in range(3)]
    best_t = _duration(v, delta)
    for _ in range(DEFECT_SWEEPS):
        start_t = best_t
        for d in defects:
            k, i = d
            top = min(float(khi_greedy[k]), ga[k, i] / al[k, i])
            bottom = max(0.0, (ga[k, i] - be[k, i] * float(khi_greedy[k + 1])) / al[k, i])
            if not top > bottom:
                continue

            others = {e: th for e, th in theta.items() if e != d and e[0] in (k - 1, k, k + 1)}

            def change(th: float, d=d, others=others) -> float:
                trial = dict(others)
                trial[d] = th
                c_low, c_high = _caps_at(cap, trial, al, be, ga, k)
                return kernels.window_trial(
                    al, be, hp.csq, ga, hp.end, hp.has_sqrt, plo, phi, qlo, qhi, base_caps,
                    klo, khi, v, delta, v_start, k, c_low, c_high, *scratch)

            here = min(max(theta[d], bottom), top)
            step = 1e-7 * (top - bottom)
            if change(max(here - step, bottom)) >= 0.0 and change(min(here + step, top)) >= 0.0:
                continue  # g is convex: a local minimum within the step
            th, value = _golden(change, bottom, top, DEFECT_ITERATIONS)
            if value < -1e-15 * best_t:
                theta[d] = th
                base_caps = caps_for(cap, theta, al, be, ga)
                klo, khi, code, _, v = _passes(hp, plo, phi, qlo, qhi, base_caps, v_start, v_end)
                best_t = _duration(v, delta)
        if best_t >= start_t * (1 - 1e-13):
            break
    return v, khi


def _infeasible(s, bf, mvc, message: str, location: Location) -> FeedProfile:
    n = s.size - 1
    return FeedProfile(
        s=s, sd=np.zeros(n + 1), sdd=np.zeros(n), t=np.zeros(n + 1), duration=np.inf,
        boundary_feed=bf, max_velocity=mvc, controllable=np.zeros(n + 1),
        active=tuple("" for _ in range(n + 1)), status="infeasible",
        message=f"{message} at {location}", location=location,
    )


def solve(
    s: ArrayLike,
    rows: ConstraintRows,
    boundary: BoundaryConditions | None = None,
    *,
    curves: bool = True,
) -> FeedProfile:
    """Time-optimal feed of the discretised problem.

    Parameters
    ----------
    s : array_like, shape (N + 1,)
        Increasing grid (m).
    rows : ConstraintRows
        Rows of shape (N, 2, R).
    boundary : BoundaryConditions, optional
        Default: start and stop at rest, no bounds at inner points.
    curves : bool
        Compute the step-1 curves (boundary feed, maximum-velocity curve); zeros when False.

    Returns
    -------
    FeedProfile
        ``status == "optimal"`` with the optimum, or ``"infeasible"`` with the location.

    Raises
    ------
    ConfigurationError
        Malformed input (shapes, non-increasing grid, negative boundary speeds).
    """
    s = _check_grid(s, rows)
    boundary = boundary or BoundaryConditions()
    for name in ("sd_start", "sd_end"):
        value = getattr(boundary, name)
        if not (np.isfinite(value) and value >= 0):
            raise ConfigurationError(f"boundary: {name} must be >= 0 (got {value!r})")
    n = s.size - 1
    delta = np.diff(s)
    cap = boundary.caps(n + 1)
    bf = boundary_feed(rows) if curves else np.zeros((n, 2))
    mvc = max_velocity_curve(rows) if curves else np.zeros((n, 2))
    hp = half_planes(rows, delta)
    plo, phi = linear_projection(hp)
    plo, phi, qlo, qhi = kernels.sqrt_projections(
        hp.alpha, hp.beta, hp.csq, hp.gamma, hp.end, hp.has_sqrt, plo, phi
    )
    v_start, v_end = boundary.sd_start**2, boundary.sd_end**2

    empty = plo > phi + kernels.REL_TOL * np.maximum(np.abs(plo), np.abs(np.where(np.isfinite(phi), phi, 0))) + kernels.ABS_TOL
    if np.any(empty):
        k = int(np.flatnonzero(empty)[0])
        row = _culprit(half_planes(rows, delta, compact=False), rows, k, 0.0, np.inf, np.inf)
        return _infeasible(s, bf, mvc, f"no admissible motion on interval {k}",
                           Location(k, float(s[k]), row))

    klo, khi, code, where, v = _passes(hp, plo, phi, qlo, qhi, cap, v_start, v_end)
    if code == kernels.END_CAP:
        return _infeasible(s, bf, mvc, "the end speed exceeds the bound there",
                           Location(n, float(s[n]), "sd_end"))
    if code == kernels.EMPTY_CONTROLLABLE:
        k = where
        row = _culprit(half_planes(rows, delta, compact=False), rows, k, klo[k + 1], khi[k + 1], cap[k])
        return _infeasible(
            s, bf, mvc, "no speed here from which the rest of the path can be followed",
            Location(k, float(s[k]), row),
        )
    if code == kernels.START_NOT_CONTROLLABLE:
        what = "too fast to be followed" if v_start > khi[0] else "too slow to be followed"
        return _infeasible(s, bf, mvc, f"the start speed is {what}", Location(0, float(s[0]), "sd_start"))
    if not np.all(np.isfinite(v)):
        k = int(np.flatnonzero(~np.isfinite(v))[0])
        return _infeasible(s, bf, mvc, "the speed is unbounded (no row limits it)",
                           Location(k, float(s[k]), "none"))
    v, khi = _resolve_defects(hp, plo, phi, qlo, qhi, cap, v_start, v_end, delta, v, khi)
    v = np.maximum(v, 0.0)
    u = np.diff(v) / (2.0 * delta)
    sd = np.sqrt(v)
    speed_sum = sd[:-1] + sd[1:]
    active = _active(rows, u, v, cap)
    if np.any(speed_sum <= 0.0):
        k = int(np.flatnonzero(speed_sum <= 0.0)[0])
        limit = active[k] if active[k] not in ("", "sd_start") else active[k + 1]
        return _infeasible(s, bf, mvc, f"the speed is zero over the whole interval {k}",
                           Location(k, float(s[k]), limit or "sd_max"))
    dt = 2.0 * delta / speed_sum
    t = np.concatenate([[0.0], np.cumsum(dt)])
    return FeedProfile(
        s=s, sd=sd, sdd=u, t=t, duration=float(t[-1]), boundary_feed=bf, max_velocity=mvc,
        controllable=np.sqrt(np.maximum(khi, 0.0)), active=active, status="optimal",
        message="optimal feed of the discretised problem", location=None,
    )
