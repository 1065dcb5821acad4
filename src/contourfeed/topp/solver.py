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
3. Forward pass: v_0 = v_start (must be in K_0), v_k+1 = max{v' in K_k+1 : (v_k, v') in P_k}
   (:func:`kernels.forward_pass`): at every grid point the largest speed both reachable from
   the start and controllable to the end.
4. Rows next to dynamic singularities that break the lattice property (below) are resolved
   exactly (:func:`_resolve_defects`), unless a relaxation certifies the greedy profile (tried
   on grids of at least RELAX_FIRST_INTERVALS intervals, where it does).
   Both the relaxation and the final profile differ from the greedy passes only in windows
   around the defects: they are recomputed there alone (:func:`kernels.rerun_passes`, bitwise
   the full passes), and the search over the defects' boxes is one compiled kernel
   (:func:`kernels.resolve_boxes`).

Cost: each pass is one sweep over the intervals, O(N R) with R rows, reading the rows once in
the backward pass (which also folds the speed rows into bounds and keeps, per interval, the
one-step map at the top of K_k, which the forward pass reuses wherever the profile follows a
braking curve); defect resolution adds O(windows).

Why the greedy forward pass is the exact optimum
------------------------------------------------
T decreases in every v_k, so a feasible sequence that is largest in *every* component is
optimal.  It exists when every P_k is closed under componentwise max.  A linear constraint
``alpha v + beta v' <= gamma`` keeps that property unless alpha > 0 and beta > 0 (an upper
bound on a positive combination).  For a row with sdd coefficient a and sd^2 coefficient b
that happens at end 0 where 2 Δ b / a > 1 and at end 1 where 2 Δ b / a < -1: only where
|a| < 2 Δ |b|, i.e. within about one interval of a dynamic singularity (a = m_j crossing zero,
where the row turns into a bound on v alone; exactly at a = 0 it is one again).  With
max-closed P_k, by induction the greedy v_k is the largest v_k of any feasible sequence w:
from w_k <= v_k, (w_k, w_k+1) and (v_k, v_k+1) in P_k follows (v_k, max(v_k+1, w_k+1)) in P_k
with max(...) in K_k+1 (K_k+1 is max-closed too), so greedy takes v_k+1 >= w_k+1.
:func:`lattice_defects` lists the intervals with such rows; the optimality tests compare with
a convex solver.

Viscous friction (c sqrt(v)) is kept exactly: the one-step maps solve the row in closed form
(a quadratic in sd, :func:`kernels.quad_clip`).  Monotone coupling holds there too, except for
sd below about viscous q' 2 Δ / m next to standstill; the projections of such intervals are
found by scan and bisection on the exact rows (:func:`kernels.sqrt_projection`), assuming the
admissible speeds of one interval form one interval.  Non-lattice rows are only resolved on
intervals without viscous terms.

That assumption fails where a row is concave in sd (b < 0 < c, or with the u term folded in):
the speeds from which a step exists are then two ranges, and the main passes hold their hull
(or drop the lower one).  A profile through the gap breaks a row; a lost range can make a
feasible problem look infeasible.  Both are caught: a profile that breaks a row on a viscous
interval by more than FEASIBILITY_RTOL, and an infeasible status of a problem with viscous
rows, hand the problem to :mod:`viscous_sets`, which computes every controllable set exactly
as a union of ranges and takes the greedy profile inside them.

No profile of a problem with viscous rows is "optimal" without a certificate
(:func:`_certify_viscous`, run on every such profile): speed bounds from a linear relaxation,
the per-constraint certificate (:func:`viscous_sets.uncertified_intervals`: no constraint can
admit a larger v_k+1 to a faster profile below the greedy one); where it fails, the speed
bounds' duration bounds the optimum from below, and the linear relaxation's speeds, as caps
around the uncertified intervals, improve the profile (a non-lattice viscous row makes the
backward pass keep too small a controllable set).  Within GAP_TOL of the bound the profile is
"optimal", otherwise "feasible" with the bound (``optimality_gap``, and in the message).  No profile that
breaks a row by more than ACCEPT_RTOL is returned as a success.

Edge cases
----------
- Block joins: rows are evaluated one-sided (each interval with its own block), so a curvature
  jump at a grid point is seen by the interval it belongs to.
- Zero feed: sd_max = 0 at a grid point is an exact stop; two adjacent stops (or rows that
  force sd = 0 at both ends of an interval) give infinite time: status "infeasible".
- Infeasible problems (an empty K_k, a start speed outside K_0, an end speed above its cap)
  return ``status="infeasible"`` with the grid point and the row responsible (the row whose
  removal makes that stage admissible, rows with an sdd term first), never NaN.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contourfeed.errors import ConfigurationError
from contourfeed.topp import kernels
from contourfeed.topp.kernels.certificate import linear_relaxation_rows
from contourfeed.topp.constraints import ConstraintRows
from contourfeed.topp.curves import step_one
from contourfeed.topp.halfplanes import (
    HalfPlanes,
    half_planes,
    projections,
    rows_tuple,
)
from contourfeed.topp.result import FeedProfile, Location
from contourfeed.topp import viscous_sets

FloatArray = NDArray[np.float64]

__all__ = ["BoundaryConditions", "solve", "lattice_defects"]

#: Rows within this relative slack of their bound are reported as active.
ACTIVE_TOL = 1e-7
#: Extra names after the rows' names in ``FeedProfile.active_index``.
SPECIAL_NAMES = ("sd_start", "sd_end", "sd_max")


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
    """Intervals with a constraint ``alpha v + beta v' <= gamma``, alpha > 0 and beta > 0, (N,).

    Only these break closure under componentwise max (a lower bound on a positive combination,
    alpha < 0 and beta < 0, keeps it); the greedy pass alone is provably optimal where this is
    all False, and :func:`solve` resolves the active ones exactly.
    """
    hp = half_planes(rows, np.diff(np.asarray(s, float)))
    return np.any(_defect_mask(hp), axis=1)


def _defect_mask(hp: HalfPlanes) -> NDArray[np.bool_]:
    return (hp.alpha > 0) & (hp.beta > 0) & np.isfinite(hp.gamma) & ~hp.has_sqrt[:, None]


class _Problem:
    """The compiled kernels' view of one problem (rows, layout, grid, caps)."""

    def __init__(self, rows: ConstraintRows, delta: FloatArray, cap: FloatArray,
                 v_start: float, v_end: float) -> None:
        self.rows, self.layout, self.row_of_column = rows_tuple(rows, fold=False)
        self.delta = delta
        self.cap = cap
        self.v_start = v_start
        self.v_end = v_end

    def passes(self, cap: FloatArray, relax: bool = False, known: FloatArray | None = None):
        """Backward then forward pass: klo, khi, stage, flags, code, where, v.

        ``known``: the projections ``stage[:, :4]`` of a complete earlier pass on the same rows
        without ``relax`` (see :func:`kernels.backward_pass`)."""
        klo, khi, stage, flags, code, where = kernels.backward_pass(
            self.rows, self.layout, self.delta, cap, self.v_end, relax,
            None if known is None else np.ascontiguousarray(known))
        if code != kernels.OK:
            return klo, khi, stage, flags, code, where, np.zeros(cap.size)
        v, code = kernels.forward_pass(self.rows, self.layout, self.delta, klo, khi,
                                       self.v_start, stage, relax)
        return klo, khi, stage, flags, code, (0 if code != kernels.OK else -1), v

    def stage(self, k: int) -> tuple[FloatArray, ...]:
        """Constraint arrays (alpha, beta, csq, gamma) of interval k."""
        m = self.layout[2].size
        arrays = tuple(np.empty(m) for _ in range(4))
        kernels.fill_stage(self.rows, self.layout, self.delta, k, *arrays)
        return arrays


def _sub(hp: HalfPlanes, k: int, drop_row: int = -2) -> HalfPlanes:
    keep = hp.row != drop_row
    al, be, cs, ga = (x[k : k + 1].copy() for x in (hp.alpha, hp.beta, hp.csq, hp.gamma))
    al[:, ~keep] = be[:, ~keep] = cs[:, ~keep] = 0.0
    ga[:, ~keep] = np.inf
    return HalfPlanes(al, be, cs, ga, hp.end, hp.row, np.any(cs != 0, axis=1))


def _stage_ok(hp: HalfPlanes, lo_n: float, hi_n: float, cap: float) -> bool:
    m = hp.end.size
    scratch = [np.empty(m) for _ in range(4)]
    al, be, cs, ga = hp.alpha[0], hp.beta[0], hp.csq[0], hp.gamma[0]
    sq = bool(hp.has_sqrt[0])
    plo, phi, qlo, qhi = kernels.stage_projections(al, be, cs, ga, hp.end, sq, *scratch)
    if plo > phi + kernels.REL_TOL * max(abs(plo), abs(phi) if np.isfinite(phi) else 0) + kernels.ABS_TOL:
        return False
    *_, ok = kernels.stage_backward(al, be, cs, ga, hp.end, sq, qlo, qhi, plo, phi, lo_n, hi_n,
                                    cap, *scratch)
    return bool(ok)


def _culprit(rows: ConstraintRows, delta: FloatArray, k: int, lo_n: float, hi_n: float,
             cap: float) -> str:
    """Name of the row whose removal makes stage k admissible, or a summary.

    Rows with an sdd term (forces, accelerations) come first: where removing a speed limit
    also helps, it is because more speed carries the motion over what the force cannot do.
    """
    hp = half_planes(rows, delta, compact=False)
    dynamic = np.any(rows.a[k] != 0.0, axis=0)
    order = np.concatenate([np.flatnonzero(dynamic), np.flatnonzero(~dynamic)])
    for r in order.tolist():
        if _stage_ok(_sub(hp, k, r), lo_n, hi_n, cap):
            return rows.names[r]
    if np.isfinite(cap) and _stage_ok(_sub(hp, k), lo_n, hi_n, np.inf):
        return "sd_max"
    return "+".join(rows.names) if rows.n_rows <= 3 else "several rows"


def _first_empty_interval(rows: ConstraintRows, delta: FloatArray) -> int:
    """First interval without any admissible step (-1 if none)."""
    plo, phi = projections(half_planes(rows, delta))
    tol = kernels.REL_TOL * np.maximum(np.abs(plo), np.abs(np.where(np.isfinite(phi), phi, 0.0)))
    empty = plo > phi + tol + kernels.ABS_TOL
    return int(np.flatnonzero(empty)[0]) if empty.any() else -1


#: Golden-section steps per defect and the largest number of sweeps over all defects.
DEFECT_ITERATIONS = 40
DEFECT_SWEEPS = 6
#: Relative duration gap below which the greedy profile is accepted as optimal (certified by
#: the relaxation without the non-lattice rows).
GAP_TOL = 1e-8
#: Grids of at least this many intervals try the relaxation's certificate before the box
#: search; smaller ones go to the box search directly.  The relaxation's gap falls like Δ^3
#: (problem A of benchmarks/toppra_compare.py: 1.2e-6, 1.1e-9, 1.2e-12 relative at N = 1e3,
#: 1e4, 1e5), so on small grids it hardly ever certifies (none of 900 random test problems with
#: N <= 400) and costs more than the box search it would save; from about 2e4 intervals on it
#: certifies and the box search's long windows cost more (A at N = 1e5: 6.8 ms against 19 ms).
RELAX_FIRST_INTERVALS = 20_000


def _resolve_defects(problem: _Problem, klo, khi, stage, flags, v_greedy):
    """Exact optimum where some interval breaks the lattice property.

    A defect ``alpha v_k + beta v_k+1 <= gamma`` (alpha, beta > 0; next to a dynamic
    singularity) is the union over theta of the boxes ``v_k <= theta``,
    ``v_k+1 <= (gamma - alpha theta) / beta``; with the box the problem is a lattice again, so
    the greedy passes give its exact optimum g(theta), and g is convex in theta (the optimal
    value of a convex problem whose constraints are jointly convex in (v, theta)).  The defects
    that are active in the greedy solution are resolved -- unless the relaxation without them
    certifies that the greedy duration is within GAP_TOL of the optimum (tried first on grids
    of at least RELAX_FIRST_INTERVALS intervals) -- by golden-section
    search on their theta, evaluated on the window of the grid that changes
    (:func:`kernels.resolve_boxes`, :func:`kernels.window_trial`), in sweeps (block
    coordinate descent) until the duration stops improving.  The relaxation and the final
    profile are both passes that recompute only the windows that differ from the greedy
    passes (:func:`kernels.rerun_passes`, bitwise the full passes).

    Returns
    -------
    v, khi : the resolved solution and its controllable upper bounds.
    """
    v = v_greedy
    if not np.any(flags & 2):
        return v, khi
    ks, coef = kernels.tight_defects(problem.rows, problem.layout, problem.delta, flags, v, 1e-9)
    if ks.size == 0:
        return v, khi
    rerun = lambda caps, relax: kernels.rerun_passes(  # noqa: E731
        problem.rows, problem.layout, problem.delta, stage, flags, problem.cap, caps,
        problem.v_end, problem.v_start, klo, khi, v_greedy, relax)
    t_greedy = kernels.duration(v, problem.delta)
    t_relaxed = 0.0
    everyone = np.arange(ks.size)
    groups = everyone[None, :]
    code = -1
    if problem.delta.size >= RELAX_FIRST_INTERVALS:
        # certificate: with the non-lattice rows relaxed to boxes (bounds on v and v' alone)
        # the problem is a lattice, and its greedy duration (its optimum) is a lower bound
        _, khi_r, v_relaxed, code = rerun(problem.cap, True)
    if code == kernels.OK:
        t_relaxed = kernels.duration(v_relaxed, problem.delta)
        ks_r, _ = kernels.tight_defects(problem.rows, problem.layout, problem.delta, flags,
                                        v_relaxed, -1e-12)
        if ks_r.size == 0:
            # the relaxation's optimum meets every non-lattice row: it is the optimum
            return v_relaxed, khi_r
        if t_greedy - t_relaxed <= GAP_TOL * t_greedy:
            return v, khi
        # resolve first the rows the relaxation violates (they are the ones that bind), then,
        # unless that closes the gap to the relaxation, all
        violated = set(ks_r.tolist())
        first = np.array([e for e, k in enumerate(ks.tolist()) if k in violated], np.int64)
        groups = np.full((2, ks.size), -1, np.int64)
        groups[0, : first.size] = first
        groups[1] = everyone
    # A box at the greedy values is not installed until it moves: the greedy solution meets it,
    # and on its own interval it adds nothing the row does not already say.
    base_caps = kernels.resolve_boxes(
        problem.rows, problem.layout, problem.delta, stage, flags, problem.cap, klo.copy(),
        khi.copy(), v.copy(), problem.v_start, v_greedy, khi, ks,
        np.ascontiguousarray(coef[:, 0]), np.ascontiguousarray(coef[:, 1]),
        np.ascontiguousarray(coef[:, 2]), groups, t_relaxed, GAP_TOL, DEFECT_ITERATIONS,
        DEFECT_SWEEPS)
    if np.array_equal(base_caps, problem.cap):
        return v_greedy, khi
    # the exact profile for the chosen boxes (the windows leave stale sets below them)
    _, khi_b, v_b, code = rerun(base_caps, False)
    if code != kernels.OK or kernels.duration(v_b, problem.delta) > t_greedy:
        return v_greedy, khi
    return v_b, khi_b


#: Relative feasibility of a profile on intervals with viscous terms below which it is taken
#: from the main passes; beyond it the exact sets (:mod:`viscous_sets`) decide.
FEASIBILITY_RTOL = 1e-9
#: Relative feasibility a returned profile must have in any case (the precision the solver
#: reaches on ill-conditioned rows: large v on narrow intervals).
ACCEPT_RTOL = 1e-6


def _sqrt_rows_excess(rows: ConstraintRows, delta: FloatArray, v: FloatArray,
                      intervals: NDArray[np.int64], rtol: float) -> float:
    """Largest violation of a row on ``intervals`` in units of its slack (<= 1: the rows hold).

    The main passes represent the speeds of a grid point by one range; on intervals with
    viscous terms the true set can be several (:mod:`viscous_sets`), and a profile through a gap
    between them breaks a row.  The slack is ``rtol`` of the row's magnitude plus the precision
    of v (a few ulps and kernels.ABS_TOL) and of u = dv / (2 Δ).
    """
    if intervals.size == 0 or not np.all(np.isfinite(v)):
        return 0.0
    eps = np.finfo(float).eps
    v = np.maximum(v, 0.0)
    vv = np.stack([v[intervals], v[intervals + 1]], axis=1)[:, :, None]
    u = ((v[intervals + 1] - v[intervals]) / (2.0 * delta[intervals]))[:, None, None]
    a, b, c, d = (x[intervals] for x in (rows.a, rows.b, rows.c, rows.d))
    lower, upper = rows.lower[intervals], rows.upper[intervals]
    value = a * u + b * vv + c * np.sqrt(vv) + d
    v_tol = 10.0 * kernels.ABS_TOL
    dv = 4.0 * eps * np.max(vv, axis=1, keepdims=True) + v_tol
    du = dv / (2.0 * delta[intervals])[:, None, None]
    bounds = np.maximum(np.abs(np.where(np.isfinite(upper), upper, 0.0)),
                        np.abs(np.where(np.isfinite(lower), lower, 0.0)))
    magnitude = np.abs(a * u) + np.abs(b * vv) + np.abs(c * np.sqrt(vv)) + np.abs(d) + bounds
    slack = (rtol * magnitude + np.abs(a) * du + np.abs(b) * v_tol
             + np.abs(c) * np.sqrt(v_tol) + 1e-300)
    return float(np.max(np.maximum(value - upper, lower - value) / slack))


def _exact_viscous(rows: ConstraintRows, delta: FloatArray, cap: FloatArray, v_start: float,
                   v_end: float):
    """Both passes with the exact (several-range) sets of :mod:`viscous_sets`.

    Returns
    -------
    v : ndarray, shape (N + 1,), or None when infeasible (+inf where unbounded)
    khi : ndarray, shape (N + 1,)
        Top of every controllable set.
    where : int
        Grid point of the infeasibility (N + 1: the start speed), -1 if none.
    gap : float
        Relative gap between the profile's duration and the lower bound of
        :func:`viscous_sets.duration_bound` (0 where :func:`viscous_sets.greedy_certified`
        certifies the greedy profile): the optimality lost at most.
    """
    hp = half_planes(rows, delta)
    stages = [(hp.alpha[k], hp.beta[k], hp.csq[k], hp.gamma[k], hp.end)
              for k in range(delta.size)]
    v, sets, where = viscous_sets.exact_passes(stages, cap, v_start, v_end)
    khi = np.array([ranges[-1][1] if ranges else 0.0 for ranges in sets])
    klo = np.array([ranges[0][0] if ranges else 0.0 for ranges in sets])
    gap = 0.0
    if (v is not None and np.all(np.isfinite(v))
            and not viscous_sets.greedy_certified(hp.alpha, hp.beta, hp.csq, hp.gamma, hp.end,
                                                  v, klo, khi)):
        t = kernels.duration(v, delta)
        bound = viscous_sets.duration_bound(
            delta, viscous_sets.reachable_ranges(stages, sets, cap, v_start))
        gap = max(t - bound, 0.0) / t if 0.0 < t < np.inf else 0.0
    return v, khi, where, gap


def _infeasible(s, bf, mvc, message: str, location: Location, names,
                status: str = "infeasible") -> FeedProfile:
    n = s.size - 1
    return FeedProfile(
        s=s, sd=np.zeros(n + 1), sdd=np.zeros(n), t=np.zeros(n + 1), duration=np.inf,
        boundary_feed=bf, max_velocity=mvc, controllable=np.zeros(n + 1),
        active_index=np.full(n + 1, -1), names=names, status=status,
        message=f"{message} at {location}", location=location, optimality_gap=np.inf,
    )


def _active(rows: ConstraintRows, u, v, cap) -> NDArray[np.int64]:
    """Index (into rows.names + SPECIAL_NAMES) of the tightest row per grid point, -1 none."""
    idx, best = kernels.tightest_rows(rows.a, rows.b, rows.c, rows.d, rows.lower, rows.upper, u, v)
    idx = np.where(best <= ACTIVE_TOL, idx, -1)
    r = rows.n_rows
    idx[np.isfinite(cap) & (v >= cap * (1 - ACTIVE_TOL))] = r + 2
    if idx[0] < 0:
        idx[0] = r
    if idx[-1] < 0:
        idx[-1] = r + 1
    return idx


def solve(
    s: ArrayLike,
    rows: ConstraintRows,
    boundary: BoundaryConditions | None = None,
    *,
    curves: bool = True,
    resolve_defects: bool = True,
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
    resolve_defects : bool
        Resolve the rows that break the lattice property next to dynamic singularities
        (:func:`_resolve_defects`); False gives the plain greedy profile (feasible, and optimal
        wherever :func:`lattice_defects` is False), as toppra computes it.

    Returns
    -------
    FeedProfile
        ``status == "optimal"`` with the certified optimum, ``"feasible"`` (viscous rows: every
        row holds, ``optimality_gap`` bounds the time lost), or ``"infeasible"`` with the
        location.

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
    names = rows.names + SPECIAL_NAMES
    bf, mvc = step_one(rows) if curves else (np.zeros((n, 2)), np.zeros((n, 2)))
    v_start, v_end = boundary.sd_start**2, boundary.sd_end**2
    problem = _Problem(rows, delta, cap, v_start, v_end)
    fail = lambda msg, k, row: _infeasible(s, bf, mvc, msg, Location(k, float(s[k]), row), names)  # noqa: E731

    klo, khi, stage, flags, code, where, v = problem.passes(cap)
    # the projections of a complete pass serve every later pass on these rows
    projections = stage[:, :4] if code == kernels.OK else None
    viscous = code != kernels.OK and bool(np.any(rows.c != 0.0))
    gap = 0.0  # optimality lost at most (relative), where the exact viscous sets decide
    if viscous:
        # the main passes may have lost a range of speeds on an interval with viscous terms:
        # the exact sets decide (and locate an infeasibility the same way if there is one)
        v_exact, khi_exact, _, gap = _exact_viscous(rows, delta, cap, v_start, v_end)
        if v_exact is not None:
            v, khi, code = v_exact, khi_exact, kernels.OK
            resolve_defects = False
    if code == kernels.END_CAP:
        return fail("the end speed exceeds the bound there", n, "sd_end")
    if code == kernels.EMPTY_CONTROLLABLE:
        k = _first_empty_interval(rows, delta)
        if k >= 0:
            return fail(f"no admissible motion on interval {k}", k,
                        _culprit(rows, delta, k, 0.0, np.inf, np.inf))
        k = where
        return fail("no speed here from which the rest of the path can be followed", k,
                    _culprit(rows, delta, k, klo[k + 1], khi[k + 1], cap[k]))
    if code == kernels.START_NOT_CONTROLLABLE:
        k = _first_empty_interval(rows, delta)
        if k >= 0:
            return fail(f"no admissible motion on interval {k}", k,
                        _culprit(rows, delta, k, 0.0, np.inf, np.inf))
        what = "too fast to be followed" if v_start > khi[0] else "too slow to be followed"
        return fail(f"the start speed is {what}", 0, "sd_start")
    if not np.all(np.isfinite(v)):
        k = int(np.flatnonzero(~np.isfinite(v))[0])
        return fail("the speed is unbounded (no row limits it)", k, "none")
    if resolve_defects:
        v, khi = _resolve_defects(problem, klo, khi, stage, flags, v)
    sqrt_intervals = (np.flatnonzero(np.any(rows.c != 0.0, axis=(1, 2))) if viscous
                      else np.flatnonzero(flags & 1))
    excess = lambda x: _sqrt_rows_excess(rows, delta, x, sqrt_intervals, FEASIBILITY_RTOL)  # noqa: E731
    if not viscous and excess(v) > 1.0:
        # a profile through a gap between the ranges of speeds of a viscous interval: the
        # exact sets decide, unless they find the problem infeasible where the main profile
        # holds to ACCEPT_RTOL (rounding at a tangency the exact sets resolve more strictly)
        v_exact, khi_exact, where, gap_exact = _exact_viscous(rows, delta, cap, v_start, v_end)
        if v_exact is not None and not np.all(np.isfinite(v_exact)):
            k = int(np.flatnonzero(~np.isfinite(v_exact))[0])
            return fail("the speed is unbounded (no row limits it)", k, "none")
        if v_exact is None:
            if _sqrt_rows_excess(rows, delta, v, sqrt_intervals, ACCEPT_RTOL) > 1.0:
                k = 0 if where > n else where
                return fail("no speed here from which the rest of the path can be followed"
                            if where <= n else "the start speed cannot be followed", k,
                            _culprit(rows, delta, min(k, n - 1), 0.0, np.inf, np.inf))
        elif excess(v_exact) <= 1.0 or excess(v_exact) < excess(v):
            v, khi, gap, viscous = v_exact, khi_exact, gap_exact, True
    checked = np.arange(n) if viscous else sqrt_intervals  # exact sets: check every interval
    if _sqrt_rows_excess(rows, delta, v, checked, ACCEPT_RTOL) > 1.0:
        k = int(checked[0])
        return _infeasible(s, bf, mvc, "no profile found that meets the viscous rows",
                           Location(k, float(s[k]), "none"), names, status="failed")
    v = np.maximum(v, 0.0)
    certificate_s = 0.0
    if np.any(rows.c != 0.0) and (not viscous or gap > GAP_TOL):
        certificate_started = time.perf_counter()
        v, khi, gap = _certify_viscous(s, rows, boundary, delta, cap, v, klo, khi, viscous, gap,
                                       projections=projections)
        certificate_s = time.perf_counter() - certificate_started
    sd, u, t, k = kernels.profile_arrays(v, delta)
    active = _active(rows, u, v, cap)
    if k >= 0:
        j = active[k] if active[k] >= 0 and names[active[k]] != "sd_start" else active[k + 1]
        return fail(f"the speed is zero over the whole interval {k}", k,
                    names[j] if j >= 0 else "sd_max")
    certified = gap <= GAP_TOL
    bound = (f"at most {100 * gap:.3g} % slower than the optimum" if np.isfinite(gap)
             else "no bound on the time lost could be proven")
    return FeedProfile(
        s=s, sd=sd, sdd=u, t=t, duration=float(t[-1]), boundary_feed=bf, max_velocity=mvc,
        controllable=np.sqrt(np.maximum(khi, 0.0)), active_index=active, names=names,
        status="optimal" if certified else "feasible",
        message="optimal feed of the discretised problem" if certified else
        f"feasible feed, {bound} (viscous rows that are not closed under componentwise max:"
        " the greedy profile is not certified)",
        location=None, optimality_gap=0.0 if certified else gap, certificate_s=certificate_s,
    )


#: Largest grid (intervals) on which an uncertified profile is recomputed with the exact
#: several-range sets of :mod:`viscous_sets` (pure Python, about 0.2 s per interval with 12
#: rows); larger grids keep the main profile with the relaxation's bound.
EXACT_MAX_INTERVALS = 40


def _certify_viscous(s, rows: ConstraintRows, boundary: BoundaryConditions, delta: FloatArray,
                     cap: FloatArray, v: FloatArray, klo: FloatArray, khi: FloatArray,
                     exact: bool, gap: float, projections: FloatArray | None = None):
    """Certify a profile of a problem with viscous rows, or improve and bound it.

    1. Speed bounds: the greedy profile of a lattice relaxation of the linear relaxation
       (:func:`_linear_relaxation`, non-lattice constraints as boxes) bounds every feasible
       speed componentwise; RELAXATION_ROUNDS rounds tighten it (chords up to the last bound).
    2. The per-constraint certificate (:func:`viscous_sets.uncertified_intervals`) over the
       ranges a faster profile could take (:func:`_certificate_ranges` up to those bounds)
       runs on every profile with viscous rows (vectorised: a few operations per constraint).
    3. Where it fails: the speed bounds' duration is a lower bound on the optimum; the linear
       relaxation's optimum, as caps on the grid points around the uncertified intervals,
       leads the main passes to a better profile where a non-lattice row made them settle for
       a worse one (their passes take the largest v before the largest v').  Small grids also
       get the exact sets' profile (if not computed already, ``exact``).  The best profile
       that meets every row is kept; its gap to the lower bound (and, with the exact sets, to
       theirs, ``gap`` on input) is the bound on the time lost.

    ``projections``: ``stage[:, :4]`` of the main passes on ``rows`` (complete), reused by the
    passes with caps in step 3.

    Returns
    -------
    v, khi, gap : the profile, its controllable tops and its gap (0: certified).
    """
    n = delta.size
    hp = half_planes(rows, delta)
    top = None
    bad = np.ones(n, dtype=bool)
    for _ in range(RELAXATION_ROUNDS):  # further rounds only while the certificate fails
        relaxed = _linear_relaxation(rows, v, top)
        passes = _Problem(relaxed, delta, cap, v[0], v[-1]).passes(cap, relax=True)
        if passes[4] != kernels.OK:  # the relaxation is infeasible only by rounding: no bound
            return v, khi, (gap if exact else np.inf)
        top = np.maximum(passes[6], v) if top is None else np.clip(passes[6], v, top)
        # Every round's bounds hold for every feasible profile, so an interval certified in one
        # round stays certified (the induction needs each interval's condition for the values
        # of a faster profile, which lie within every round's ranges): later rounds check only
        # the intervals no round has certified yet.
        still = np.flatnonzero(bad)
        ranges = _certificate_ranges(delta, v, top, None if still.size == n else still)
        bad[still] = viscous_sets.uncertified_intervals(hp.alpha, hp.beta, hp.csq, hp.gamma, hp.end, v,
                                                        ranges, top, still)
        if not exact and not np.any(bad):
            return v, khi, 0.0
    gap = gap if exact else np.inf
    # the lattice relaxation's greedy profile is the componentwise largest of a set that holds
    # every feasible profile: its duration is a lower bound (the linear relaxation's optimum
    # would be tighter, but the solver's box search is not proven exact with many coupled
    # non-lattice rows, so it only guides the improvement below)
    t_lower = kernels.duration(top, delta)

    def gap_of(x: FloatArray) -> float:
        t = kernels.duration(x, delta)
        return max(t - t_lower, 0.0) / t if 0.0 < t < np.inf and t_lower > 0.0 else np.inf

    def better(x: FloatArray | None, x_khi: FloatArray) -> bool:
        nonlocal v, khi
        if (x is None or not np.all(np.isfinite(x))
                or _sqrt_rows_excess(rows, delta, x, np.arange(n), FEASIBILITY_RTOL) > 1.0
                or not kernels.duration(x, delta) < kernels.duration(v, delta)):
            return False
        v, khi = np.maximum(x, 0.0), np.maximum(khi, x_khi)
        return True

    try:
        guide = solve(s, relaxed, boundary, curves=False) if np.any(bad) else None
    except ConfigurationError:
        guide = None
    if guide is not None and guide.status == "optimal":
        points = np.unique((np.flatnonzero(bad)[:, None] + np.arange(-1, 3)[None, :]).ravel())
        points = points[(points > 0) & (points < n)]
        caps = cap.copy()
        caps[points] = np.minimum(cap[points], guide.sd[points] ** 2)
        _, khi_c, *_, code, _, v_c = _Problem(rows, delta, caps, v[0], v[-1]).passes(caps, known=projections)
        if code == kernels.OK:
            better(v_c, khi_c)
    gap = min(gap, gap_of(v))
    if gap > GAP_TOL and not exact and n <= EXACT_MAX_INTERVALS:
        v_exact, khi_exact, _, gap_exact = _exact_viscous(rows, delta, cap, v[0], v[-1])
        if better(v_exact, khi_exact):
            gap = min(gap_exact, gap_of(v))
    return v, khi, gap


def _certificate_ranges(delta: FloatArray, v: FloatArray, top: FloatArray,
                        at: NDArray[np.int64] | None = None) -> FloatArray:
    """Smallest v_k of any profile faster than ``v``, shape (N + 1,) ((m/s)^2).

    ``top`` bounds every feasible profile's speeds componentwise, so a profile with
    w_k <= x takes at least T(top) with top_k replaced by x (only the two intervals at k
    change); where that exceeds T(v), no faster profile has w_k <= x.  Bisection in sqrt(x),
    vectorised over k, kept one step on the safe (low) side.  With ``at`` (grid indices) only
    those entries are computed (bitwise the same values; the others are 0).
    """
    n = delta.size
    w = np.sqrt(np.maximum(top, 0.0))
    with np.errstate(divide="ignore"):
        base = np.where(w[:-1] + w[1:] > 0, 2.0 * delta / (w[:-1] + w[1:]), np.inf)
    t_top, t_v = float(np.sum(base)), kernels.duration(v, delta)
    if not (np.isfinite(t_top) and np.isfinite(t_v)):
        return np.zeros(n + 1)
    left = np.concatenate([[0.0], w[:-1]])  # neighbours (0 and no interval at the ends)
    right = np.concatenate([w[1:], [0.0]])
    d_left = np.concatenate([[0.0], delta])
    d_right = np.concatenate([delta, [0.0]])
    own = (np.concatenate([[0.0], base]) + np.concatenate([base, [0.0]]))
    if at is not None:  # every step below is elementwise in k
        out = np.zeros(n + 1)
        out[at] = _ranges_bisection(t_top, t_v, left[at], right[at], d_left[at], d_right[at], own[at],
                                    w[at], v[at])
        return out
    return _ranges_bisection(t_top, t_v, left, right, d_left, d_right, own, w, v)


def _ranges_bisection(t_top: float, t_v: float, left: FloatArray, right: FloatArray, d_left: FloatArray,
                      d_right: FloatArray, own: FloatArray, w: FloatArray, v: FloatArray) -> FloatArray:
    """The bisection of :func:`_certificate_ranges` on the given points (arrays of one shape)."""

    def t_with(p: FloatArray) -> FloatArray:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            a = np.where(d_left > 0, 2.0 * d_left / (left + p), 0.0)
            b = np.where(d_right > 0, 2.0 * d_right / (p + right), 0.0)
            return t_top - own + a + b  # inf where a stop at k meets a stop next to it

    lo, hi = np.zeros(w.size), w.copy()
    slower = t_with(lo) > t_v  # else even a stop at k need not be slower: x* = 0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        above = t_with(mid) > t_v  # still slower: x* is above mid
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    low = np.where(slower, lo * (1.0 - 1e-9), 0.0) ** 2
    return np.minimum(low, v)


#: Rounds of the linear relaxation: each uses the speed bounds of the one before for its
#: chords (:func:`_linear_relaxation`).
RELAXATION_ROUNDS = 5


def _linear_relaxation(rows: ConstraintRows, v: FloatArray,
                       top: FloatArray | None = None) -> ConstraintRows:
    """Linear rows whose admissible set contains that of ``rows`` (viscous terms relaxed).

    Each side of a row with a term c sqrt(x) is relaxed to a linear constraint that every
    admissible x meets: sqrt is concave, so sqrt(x) <= its tangent at any X0 > 0,
    sqrt(X0) / 2 + x / (2 sqrt(X0)), and sqrt(x) >= x / sqrt(X1) (its chord) for x in [0, X1].
    An upper side (value <= upper) needs a lower estimate of c sqrt(x): c times the tangent
    where c < 0, c times the chord where c > 0; a lower side the opposite.  The tangent is
    taken at the profile ``v`` (where the profile is tight the relaxation is too), the chord
    up to ``top`` (N + 1,), a bound on every feasible speed (without it, sqrt(x) >= 0).  The
    relaxed rows are linear; with their non-lattice rows as boxes their greedy profile bounds
    every feasible speed componentwise.
    """
    # compiled (kernels.certificate), elementwise the numpy formulation that
    # tests/topp/reference_certificate.py keeps
    floor = max(float(np.max(v)), 1.0) * 1e-12
    arrays = linear_relaxation_rows(rows.a, rows.b, rows.c, rows.d, rows.lower, rows.upper,
                                    np.ascontiguousarray(v, dtype=float), floor,
                                    np.zeros(0) if top is None else np.ascontiguousarray(top, dtype=float),
                                    top is not None)
    return ConstraintRows(
        *arrays,
        names=tuple(f"{n} (upper)" for n in rows.names) + tuple(f"{n} (lower)" for n in rows.names))
