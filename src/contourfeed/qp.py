"""A small dense strictly convex QP: min 1/2 y'Hy + f'y subject to G y <= h.

The feed fit solves one such problem per part with 4 unknowns and up to a few thousand
inequality rows (the dense samples), and then re-solves it with a few rows added (cutting
planes). The dual active-set method of Goldfarb and Idnani (Math. Programming 27, 1983) suits
this exactly: it starts from the unconstrained minimiser, needs no feasible start, adds the most
violated row at a time while keeping the multipliers non-negative, proves infeasibility when a
violated row cannot be satisfied, and resumes from the previous solution when rows are added.
Active rows hold to rounding at the solution, which matters for "the fit never exceeds the
optimum". With n <= 6 every step is a few tiny dense solves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class QPResult:
    """Outcome of :meth:`DualActiveSetQP.solve` or :func:`solve_qp`.

    Parameters
    ----------
    y : (n,) array or None
        The minimiser (None when infeasible or not converged).
    status : {"optimal", "infeasible", "max_iter"}
        What happened.
    iterations : int
        Active-set changes.
    """

    y: NDArray[np.float64] | None
    status: str
    iterations: int


class DualActiveSetQP:
    """Goldfarb-Idnani dual active-set solver that keeps its state between added rows.

    Parameters
    ----------
    H : (n, n) array
        Symmetric positive definite.
    f : (n,) array
    feasibility_tol : float
        Allowed violation of a row normalised to unit length.
    max_iter : int
        Active-set changes per :meth:`solve` before giving up.
    """

    def __init__(self, H: NDArray[np.float64], f: NDArray[np.float64], *, feasibility_tol: float = 1e-12,
                 max_iter: int = 500) -> None:
        self.n = H.shape[0]
        self.Hinv = np.linalg.inv(H)
        self.Hinv = 0.5 * (self.Hinv + self.Hinv.T)
        self.y = -self.Hinv @ f
        self.G = np.empty((0, self.n))
        self.h = np.empty(0)
        self.active: list[int] = []
        self.lam = np.empty(0)
        self.tol = feasibility_tol
        self.max_iter = max_iter
        self.infeasible = False

    def add(self, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        """Add rows G y <= h (rows of zero norm must have h >= 0, else the problem is infeasible)."""
        norms = np.linalg.norm(G, axis=1)
        keep = norms > 0.0
        if np.any(h[~keep] < -self.tol):
            self.infeasible = True
        self.G = np.vstack([self.G, G[keep] / norms[keep, None]])
        self.h = np.concatenate([self.h, h[keep] / norms[keep]])

    def solve(self) -> QPResult:
        """Minimise over all rows added so far, from the previous solution."""
        if self.infeasible:
            return QPResult(None, "infeasible", 0)
        y, Hinv, G, h = self.y, self.Hinv, self.G, self.h
        active, lam = list(self.active), self.lam.copy()
        for iteration in range(self.max_iter):
            violation = G @ y - h
            if active:
                violation[active] = -np.inf
            p = int(np.argmax(violation)) if violation.size else -1
            if p < 0 or violation[p] <= self.tol:
                self.y, self.active, self.lam = y, active, lam
                return QPResult(y.copy(), "optimal", iteration)
            lam_p = 0.0
            gp = G[p]
            while True:  # raise the multiplier of row p until it is active
                if active:
                    N = G[active]  # (q, n)
                    NH = N @ Hinv
                    r = np.linalg.solve(NH @ N.T, NH @ gp)
                    z = Hinv @ (gp - N.T @ r)
                else:
                    r = np.empty(0)
                    z = Hinv @ gp
                gz = float(gp @ z)
                slack = float(gp @ y - h[p])
                # largest step keeping the active multipliers >= 0
                t1, drop = np.inf, -1
                pos = np.flatnonzero(r > 1e-14 * (1.0 + np.abs(r).max(initial=0.0)))
                if pos.size:
                    ratios = lam[pos] / r[pos]
                    j = int(np.argmin(ratios))
                    t1, drop = float(ratios[j]), int(pos[j])
                full = gz > 1e-14 * float(gp @ Hinv @ gp)
                t2 = slack / gz if full else np.inf
                if not np.isfinite(t1) and not full:
                    self.infeasible = True
                    return QPResult(None, "infeasible", iteration)
                t = min(t1, t2)
                if full:
                    y = y - t * z
                lam = lam - t * r
                lam_p += t
                if t2 <= t1:
                    active = active + [p]
                    lam = np.append(lam, lam_p)
                    break
                # partial step: drop the row whose multiplier reached zero, keep raising lam_p
                del active[drop]
                lam = np.delete(lam, drop)
        self.y, self.active, self.lam = y, active, lam
        return QPResult(None, "max_iter", self.max_iter)


def solve_qp(
    H: NDArray[np.float64],
    f: NDArray[np.float64],
    G: NDArray[np.float64],
    h: NDArray[np.float64],
    *,
    feasibility_tol: float = 1e-12,
    max_iter: int = 500,
) -> QPResult:
    """Minimise ``1/2 y'Hy + f'y`` subject to ``G y <= h`` (H symmetric positive definite).

    Parameters
    ----------
    H : (n, n) array
    f : (n,) array
    G : (m, n) array
        Inequality rows; rows are normalised internally, so ``feasibility_tol`` is a distance.
    h : (m,) array
    """
    qp = DualActiveSetQP(H, f, feasibility_tol=feasibility_tol, max_iter=max_iter)
    qp.add(G, h)
    return qp.solve()
