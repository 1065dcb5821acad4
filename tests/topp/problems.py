"""Seeded random feed problems (Hexaglide-like coefficients) and the convex reference solver."""

from __future__ import annotations

import warnings

import numpy as np

from contourfeed.topp import (
    ConstraintRows,
    actuator_force_rows,
    actuator_speed_rows,
    coulomb_terms,
    tool_feed_rows,
)


def smooth(rng: np.random.Generator, s: np.ndarray, n: int, scale: float, offset: float = 0.0,
           terms: int = 3) -> np.ndarray:
    """n random smooth functions of s (sums of sines), shape (len(s), n)."""
    length = s[-1] - s[0]
    out = np.full((s.size, n), offset, dtype=float)
    for _ in range(terms):
        freq = rng.uniform(0.5, 4.0, n) * 2 * np.pi / length
        phase = rng.uniform(0, 2 * np.pi, n)
        amp = rng.uniform(0.3, 1.0, n) * scale / terms
        out += amp * np.sin(freq * s[:, None] + phase)
    return out


def ends(x: np.ndarray) -> np.ndarray:
    """Per-point values (N+1, n) as per-interval ends (N, 2, n) (continuous geometry)."""
    return np.stack([x[:-1], x[1:]], axis=1)


def random_grid(rng: np.random.Generator, n: int, length: float = 1.0) -> np.ndarray:
    """An irregular increasing grid of n intervals on [0, length]."""
    steps = rng.uniform(0.5, 1.5, n)
    return np.concatenate([[0.0], np.cumsum(steps)]) * length / steps.sum()


def random_problem(seed: int, n: int = 120, actuators: int = 6, viscous: bool = False,
                   joins: bool = True):
    """A Hexaglide-like problem: force rows with sign changes of m_j, Coulomb reversals.

    Returns s (N+1,), rows, and the raw coefficients (m, b, c, g, w per interval end).
    """
    rng = np.random.default_rng(seed)
    s = random_grid(rng, n, rng.uniform(0.05, 0.5))
    dq = smooth(rng, s, actuators, 1.0)                 # q'_j, reversing
    m = smooth(rng, s, actuators, rng.uniform(20, 80)) + dq * rng.uniform(5, 40, actuators)
    b = smooth(rng, s, actuators, rng.uniform(50, 400))
    g = smooth(rng, s, actuators, rng.uniform(50, 200), offset=rng.uniform(-100, 100))
    force = rng.uniform(400, 1500, actuators)
    m_e, b_e, g_e, dq_e = ends(m), ends(b), ends(g), ends(dq)
    if joins:
        # curvature jumps at a few block joins: one-sided b (and m) per interval end
        for k in rng.choice(np.arange(5, n - 5), size=3, replace=False):
            jump = rng.uniform(-300, 300, actuators)
            b_e[k:, :, :] += jump
            b_e[k - 1, 1, :] -= 0.0  # left interval keeps its own end value
    w = coulomb_terms(dq_e, rng.uniform(5, 60, actuators))
    c = ends(dq * rng.uniform(50, 300, actuators)) if viscous else None
    parts = [
        tool_feed_rows(np.full(n, rng.uniform(0.2, 2.0))),
        actuator_speed_rows(dq_e, rng.uniform(0.2, 2.0, actuators)),
        actuator_force_rows(m_e, b_e, g_e, force, c=c, coulomb=w),
    ]
    return s, ConstraintRows.stack(parts)


def clarabel_duration(s: np.ndarray, rows: ConstraintRows, sd_start: float = 0.0,
                      sd_end: float = 0.0, sd_max: dict | None = None) -> float:
    """Duration of :func:`clarabel_solution` (inf when the convex solver finds no solution)."""
    v = clarabel_solution(s, rows, sd_start, sd_end, sd_max)
    if v is None:
        return np.inf
    sd = np.sqrt(np.maximum(v, 0.0))
    return float(np.sum(2 * np.diff(s) / (sd[:-1] + sd[1:])))


def clarabel_solution(s: np.ndarray, rows: ConstraintRows, sd_start: float = 0.0,
                      sd_end: float = 0.0, sd_max: dict | None = None) -> np.ndarray | None:
    """v at the global optimum of the same discretised problem (Verscheure's SOCP, Clarabel).

    Variables u_k (sdd per interval) and v_k = sd^2 >= 0; every row at both interval ends;
    time = sum 2 Δ_k / (sqrt(v_k) + sqrt(v_k+1)).  Rows must have c = 0.
    """
    import cvxpy as cp

    assert not np.any(rows.c), "the SOCP reference has no viscous term"
    n = s.size - 1
    delta = np.diff(s)
    u = cp.Variable(n)
    v = cp.Variable(n + 1, nonneg=True)
    w = cp.Variable(n + 1, nonneg=True)
    cons = [v[1:] == v[:-1] + 2 * cp.multiply(delta, u), cp.square(w) <= v,
            v[0] == sd_start**2, v[n] == sd_end**2]
    for k, val in (sd_max or {}).items():
        cons.append(v[k] <= val**2)
    for end, vv in ((0, v[:-1]), (1, v[1:])):
        for r in range(rows.n_rows):
            a, b, d = rows.a[:, end, r], rows.b[:, end, r], rows.d[:, end, r]
            expr = cp.multiply(a, u) + cp.multiply(b, vv) + d
            up, lo = rows.upper[:, end, r], rows.lower[:, end, r]
            fu, fl = np.isfinite(up), np.isfinite(lo)
            if fu.any():
                cons.append(expr[fu] <= up[fu]) if not fu.all() else cons.append(expr <= up)
            if fl.any():
                cons.append(expr[fl] >= lo[fl]) if not fl.all() else cons.append(expr >= lo)
    time = cp.sum(cp.multiply(2 * delta, cp.inv_pos(w[:-1] + w[1:])))
    prob = cp.Problem(cp.Minimize(time), cons)
    with warnings.catch_warnings():
        # "solution may be inaccurate": the status below says so and is handled
        warnings.simplefilter("ignore", UserWarning)
        prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10,
                   max_iter=400)
    if prob.status not in ("optimal", "optimal_inaccurate"):
        return None
    # v itself (the duration is then evaluated exactly: the objective carries the
    # w <= sqrt(v) relaxation gap and the interior-point tolerance)
    return np.asarray(v.value, float)
