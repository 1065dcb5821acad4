"""A small dense convex QP: min 1/2 y'Hy + f'y subject to G y <= h, for a handful of unknowns.

The feed fit solves one such problem per part with 4 unknowns and up to a few thousand
inequality rows (the dense samples), many times. A primal active-set method is exact at its
solution (active rows hold to rounding, which matters for "the fit never exceeds the optimum")
and fast for so few unknowns; the feasible start comes from a phase-1 LP (HiGHS through
:func:`scipy.optimize.linprog`), which also proves infeasibility.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linprog


@dataclass(frozen=True, slots=True)
class QPResult:
    """Outcome of :func:`solve_qp`.

    Parameters
    ----------
    y : (n,) array or None
        The minimiser (None when infeasible or not converged).
    status : {"optimal", "infeasible", "max_iter"}
        What happened.
    iterations : int
        Active-set iterations.
    """

    y: NDArray[np.float64] | None
    status: str
    iterations: int


def solve_qp(
    H: NDArray[np.float64],
    f: NDArray[np.float64],
    G: NDArray[np.float64],
    h: NDArray[np.float64],
    *,
    feasibility_tol: float = 1e-12,
    max_iter: int = 200,
) -> QPResult:
    """Minimise ``1/2 y'Hy + f'y`` subject to ``G y <= h`` (H symmetric positive definite).

    Parameters
    ----------
    H : (n, n) array
    f : (n,) array
    G : (m, n) array
        Inequality rows; rows are normalised internally, so ``feasibility_tol`` is a distance.
    h : (m,) array
    feasibility_tol : float
        Allowed violation of a normalised row.
    max_iter : int
        Active-set iterations before giving up.
    """
    n = H.shape[0]
    norms = np.linalg.norm(G, axis=1)
    keep = norms > 0.0
    if np.any(h[~keep] < -feasibility_tol):
        return QPResult(None, "infeasible", 0)
    G = G[keep] / norms[keep, None]
    h = h[keep] / norms[keep]

    y = np.linalg.solve(H, -f)
    m = G.shape[0]
    if m == 0 or np.all(G @ y <= h + feasibility_tol):
        return QPResult(y, "optimal", 0)

    # Constraint generation: solve on a subset of the rows (an even spread plus the rows the
    # unconstrained minimiser breaks most), add the rows the result breaks, repeat. The subset
    # problem is a relaxation, so a minimiser that keeps every row is the full minimiser.
    step = max(1, m // 256)
    subset = np.zeros(m, dtype=bool)
    subset[::step] = True
    subset[np.argsort(h - G @ y)[:64]] = True
    iterations = 0
    for _ in range(m):
        Gs, hs = G[subset], h[subset]
        y0 = _phase1(Gs, hs, n, feasibility_tol)
        if y0 is None:
            return QPResult(None, "infeasible", iterations)
        res = _active_set(H, f, Gs, hs, y0, feasibility_tol, max_iter)
        iterations += res.iterations
        if res.y is None:
            return QPResult(None, res.status, iterations)
        y = res.y
        excess = G @ y - h
        broken = np.flatnonzero(excess > feasibility_tol)
        if broken.size == 0:
            return QPResult(y, "optimal", iterations)
        subset[broken[np.argsort(-excess[broken])[:64]]] = True
    return QPResult(None, "max_iter", iterations)


def _phase1(G: NDArray[np.float64], h: NDArray[np.float64], n: int, tol: float) -> NDArray[np.float64] | None:
    """A point of {G y <= h} as deep inside as an LP finds it (min t s.t. G y - t <= h)."""
    m = G.shape[0]
    cost = np.zeros(n + 1)
    cost[-1] = 1.0
    A = np.hstack([G, -np.ones((m, 1))])
    scale = max(1.0, float(np.max(np.abs(h))))
    bounds = [(-1e6 * scale, 1e6 * scale)] * n + [(-scale, None)]
    res = linprog(cost, A_ub=A, b_ub=h, bounds=bounds, method="highs")
    if res.status != 0 or res.x[-1] > tol:
        return None
    return np.asarray(res.x[:n])


def _active_set(
    H: NDArray[np.float64],
    f: NDArray[np.float64],
    G: NDArray[np.float64],
    h: NDArray[np.float64],
    y: NDArray[np.float64],
    tol: float,
    max_iter: int,
) -> QPResult:
    """Primal active-set iterations (Nocedal & Wright, algorithm 16.3) from a feasible y."""
    n = H.shape[0]
    working: list[int] = []
    scale = 1.0 + float(np.max(np.abs(np.diag(H))))
    for iteration in range(1, max_iter + 1):
        gradient = H @ y + f
        nw = len(working)
        kkt = np.zeros((n + nw, n + nw))
        kkt[:n, :n] = H
        if nw:
            A = G[working]
            kkt[:n, n:] = A.T
            kkt[n:, :n] = A
        rhs = np.concatenate([-gradient, np.zeros(nw)])
        sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
        p, lam = sol[:n], sol[n:]
        if np.linalg.norm(p) <= 1e-13 * (1.0 + np.linalg.norm(y)):
            if nw == 0 or lam.min() >= -1e-12 * scale:
                return QPResult(y, "optimal", iteration)
            working.pop(int(np.argmin(lam)))
            continue
        Gp = G @ p
        slack = h - G @ y
        candidates = Gp > 1e-15
        if working:
            candidates[working] = False
        alpha, blocking = 1.0, -1
        if np.any(candidates):
            idx = np.flatnonzero(candidates)
            ratios = np.maximum(slack[idx], 0.0) / Gp[idx]
            j = int(np.argmin(ratios))
            if ratios[j] < 1.0:
                alpha, blocking = float(ratios[j]), int(idx[j])
        y = y + alpha * p
        if blocking >= 0:
            working.append(blocking)
    return QPResult(None, "max_iter", max_iter)
