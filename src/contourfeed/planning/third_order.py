"""Third-order limits of a whole program: tool jerk and actuator force rate on the final grid.

The second-order optimum (:mod:`contourfeed.planning.optimize`) is the start and the lower
bound; here the quantities of :mod:`contourfeed.topp.third_order_rows` are evaluated at
every grid point, on both sides of a join (each side with its own segment):

- tool jerk ``x' sddd + 3 x'' sd sdd + x''' sd^3`` per axis: x', x'' from the segments,
  x''' analytic (:mod:`contourfeed.path.third_derivative`);
- actuator force rate ``d tau / dt`` of ``tau = m sdd + b sd^2 + c sd + g`` (c = viscous q'):
  ``m sddd + (m' + 2 b) sd sdd + b' sd^3 + g' sd + c sdd + c' sd^2`` with ``c' = viscous q''``
  exact and m', b', g' by a three-point difference of the exact path dynamics along the
  segment (step ``DERIVATIVE_STEP``, central inside the segment, one-sided of second order
  within it at its ends; error O(step^2)).  The Coulomb term ``coulomb sign(q')`` is
  constant between reversals: its step where an actuator reverses (2 coulomb) or starts or
  stops (coulomb) cannot be avoided by any feed and is excluded from the rows; it is listed
  in the report (``coulomb_steps``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.dynamics.intervals import interval_terms
from contourfeed.dynamics.third_order import AXES, DERIVATIVE_STEP, ThirdOrderLimits, resolve_limits
from contourfeed.dynamics.third_order import term_derivatives as dynamics_derivatives
from contourfeed.machines.base import Machine
from contourfeed.path import Path
from contourfeed.path.grid import Grid
from contourfeed.path.third_derivative import path_third_derivative
from contourfeed.planning.rows import program_rows
from contourfeed.topp import BoundaryConditions, ConstraintRows, FeedProfile, coulomb_terms
from contourfeed.topp.third_order import ThirdOrderInfo, solve_third_order
from contourfeed.topp.third_order_rows import ProductRows, third_order_rows

FloatArray = NDArray[np.float64]

# ThirdOrderLimits, resolve_limits, DERIVATIVE_STEP and the differences of m, b, g live in
# contourfeed.dynamics.third_order (the verification measures the same quantities).


#: Finest grid spacing next to stops under third-order limits (m). The optimum grows like
#: s^(4/3) from a stop (a jerk-limited start); the fitted squared feed, a polynomial per part
#: (:mod:`contourfeed.output.c1_fit`), follows it on a grid graded down to here (1.2-1.3 % of
#: the paper's path's time lost at 1e-9 to 1e-10 m, 3.6 % at the default 1e-6 m).
REST_SPACING = 1e-9


def _sides(grid: Grid) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Segment of both sides of every grid point (N+1, 2) and where they differ (N+1,)."""
    seg = grid.segment
    side = np.empty((seg.size + 1, 2), np.int64)
    side[1:, 0] = seg
    side[0, 0] = seg[0]
    side[:-1, 1] = seg
    side[-1, 1] = seg[-1]
    return side, side[:, 0] != side[:, 1]


def product_rows(machine: Machine, path: Path, grid: Grid, limits: ThirdOrderLimits, rest: NDArray[np.bool_],
                 source: str | None = None, condition: float | None = None) -> ProductRows:
    """The jerk and force-rate rows of the whole grid (see the module docstring)."""
    s = grid.s
    side, two = _sides(grid)
    flat_s = np.repeat(s, 2)
    flat_seg = side.reshape(-1)
    parts = []
    if limits.jerk is not None:
        _, dx, ddx = path.evaluate(flat_s, flat_seg)
        dddx = path_third_derivative(path, flat_s, flat_seg)
        shape = (s.size, 2, 6)
        terms = {"P": dx.reshape(shape), "Q": 3.0 * ddx.reshape(shape), "R": dddx.reshape(shape)}
        parts.append(third_order_rows(s, terms, limits.jerk, rest, two, tuple(f"jerk[{a}]" for a in AXES)))
    if limits.force_rate is not None:
        d = dynamics_derivatives(machine, path, flat_s, flat_seg, source, condition)
        n = len(machine.actuator_names)
        shape = (s.size, 2, n)
        viscous = np.asarray(machine.friction.viscous, dtype=float)
        r = lambda a: a.reshape(shape)  # noqa: E731
        terms = {"P": r(d["m"]), "Q": r(d["dm"] + 2.0 * d["b"]), "R": r(d["db"]), "S": r(d["dg"]),
                 "U": r(viscous * d["dq"]), "W": r(viscous * d["ddq"])}
        names = tuple(f"force_rate[{a}]" for a in machine.actuator_names)
        parts.append(third_order_rows(s, terms, limits.force_rate, rest, two, names))
    return ProductRows.stack(parts)


def coulomb_steps(machine: Machine, dq: FloatArray, s: FloatArray) -> list[dict[str, object]]:
    """Steps of the Coulomb force at grid points (start, stops at the path's ends, reversals).

    Parameters
    ----------
    dq : ndarray (N, 2, n)
        q' at both ends of every interval.
    s : ndarray (N+1,)
    """
    w = coulomb_terms(dq, machine.friction.coulomb)
    before = np.concatenate([np.zeros((1, w.shape[2])), w[:, 1, :]])
    after = np.concatenate([w[:, 0, :], np.zeros((1, w.shape[2]))])
    jump = after - before
    k, j = np.nonzero(np.abs(jump) > 0.0)
    return [{"s_m": float(s[a]), "grid_point": int(a), "actuator": machine.actuator_names[b],
             "step_N": float(jump[a, b])} for a, b in zip(k, j)]


@dataclass(frozen=True)
class ThirdOrderProblem:
    """The discretised third-order problem of a program on a grid.

    Attributes
    ----------
    s : ndarray (N+1,)
    rows : ConstraintRows
        The second-order rows (:func:`contourfeed.planning.rows.program_rows`).
    product : ProductRows
        Jerk and force-rate rows.
    boundary : BoundaryConditions
        Rest at both ends, the corner bounds.
    dq : ndarray (N, 2, n)
        q' at both ends of every interval (for the Coulomb steps).
    """

    s: FloatArray
    rows: ConstraintRows
    product: ProductRows
    boundary: BoundaryConditions
    dq: FloatArray


def third_order_problem(machine: Machine, path: Path, grid: Grid, caps: dict[int, float], limits: ThirdOrderLimits,
                        source: str | None = None, condition: float | None = None) -> ThirdOrderProblem:
    """Rows, product rows and boundary conditions on ``grid`` (caps: grid index -> largest sd)."""
    terms = interval_terms(machine, path, grid, source=source, jacobian_condition_limit=condition)
    rows = program_rows(machine, terms, path.segment_feeds[grid.segment])
    boundary = BoundaryConditions(sd_max=caps)
    cap = boundary.caps(grid.s.size)
    rest = np.zeros(grid.s.size, bool)
    rest[[0, -1]] = True
    rest |= cap == 0.0
    product = product_rows(machine, path, grid, limits, rest, source, condition)
    return ThirdOrderProblem(grid.s, rows, product, boundary, terms.dq)


def _ranges(index: NDArray[np.int64]) -> list[list[int]]:
    """Sorted indices as inclusive runs ``[[first, last], ...]``."""
    if not index.size:
        return []
    cut = np.flatnonzero(np.diff(index) > 1)
    return [[int(a), int(b)] for a, b in zip(index[np.r_[0, cut + 1]], index[np.r_[cut, index.size - 1]])]


def jerk_start_indices(report: dict[str, object]) -> NDArray[np.int64]:
    """The intervals of the report's ``jerk_start_intervals`` (for
    :func:`contourfeed.topp.third_order.profile_time`)."""
    runs = report.get("jerk_start_intervals", [])
    return np.concatenate([np.arange(a, b + 1) for a, b in runs]).astype(np.int64) if runs else np.zeros(0, np.int64)


def solve_program_third_order(machine: Machine, path: Path, grid: Grid, profile: FeedProfile,
                              caps: dict[int, float], limits: ThirdOrderLimits, source: str | None = None,
                              condition: float | None = None) -> tuple[FeedProfile, dict[str, object]]:
    """The third-order feed on the final grid from the second-order optimum ``profile``.

    Returns the profile and the report's ``third_order`` entry (limits, iterations, start
    scale, second-order duration, the product rows' largest utilisation checked afresh, the
    Coulomb steps, the intervals timed as the jerk-limited start as inclusive index runs
    ``jerk_start_intervals``, times).
    """
    started = time.perf_counter()
    problem = third_order_problem(machine, path, grid, caps, limits, source, condition)
    product = problem.product
    built = time.perf_counter() - started
    result, info = solve_third_order(grid.s, problem.rows, product, problem.boundary, profile)
    peak = float(np.max(product.utilisation(result.sd**2))) if product.size and result.success else 0.0
    listed = lambda a: None if a is None else [float(x) if np.isfinite(x) else None for x in a]  # noqa: E731
    report: dict[str, object] = {
        "jerk_limit": listed(limits.jerk), "force_rate_limit": listed(limits.force_rate),
        "rows": product.size, "unchanged": info.unchanged, "iterations": info.iterations,
        "accepted_steps": info.accepted, "start_scale": float(info.start_scale),
        "second_order_duration_s": info.second_order_duration, "max_utilization": peak,
        "coulomb_steps": coulomb_steps(machine, problem.dq, grid.s),
        "jerk_start_intervals": _ranges(info.jerk_start),
        "build_s": built, "lp_s": info.lp_seconds, "solve_s": info.total_seconds,
    }
    return result, report


__all__ = ["AXES", "DERIVATIVE_STEP", "REST_SPACING", "ThirdOrderLimits", "ThirdOrderInfo",
           "ThirdOrderProblem", "resolve_limits", "product_rows", "dynamics_derivatives",
           "coulomb_steps", "third_order_problem", "solve_program_third_order", "jerk_start_indices"]
