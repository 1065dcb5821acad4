"""A small dense strictly convex QP: min 1/2 y'Hy + f'y subject to G y <= h.

The feed fit solves one such problem per part with 4 unknowns and up to a few thousand
inequality rows (the dense samples), and then re-solves it with a few rows added (cutting
planes). The dual active-set method of Goldfarb and Idnani (Math. Programming 27, 1983) suits
this exactly: it starts from the unconstrained minimiser, needs no feasible start, adds the most
violated row at a time while keeping the multipliers non-negative, proves infeasibility when a
violated row cannot be satisfied, and resumes from the previous solution when rows are added.
Active rows hold to rounding at the solution, which matters for "the fit never exceeds the
optimum". The active set is kept as the method's orthogonal factorisation, updated per change,
so rows that are (nearly) linearly dependent on it, as the fit's rows often are, are
recognised to working precision instead of making a system singular. With n <= 6 every step
is a few tiny dense products.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

_EPS = float(np.finfo(float).eps)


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

    The active set is kept factorised as in the original method: with ``H = L L'`` (Cholesky)
    and the active rows ``N`` (q, n), an orthogonal ``Q`` gives ``L^-1 N' = Q [R; 0]`` with
    ``R`` (q, q) upper triangular; the solver stores ``J = L^-T Q`` (n, n) and ``R`` and updates
    both per added row (one Householder reflection) and per dropped row (Givens rotations), so
    no system in ``N H^-1 N'`` is ever formed or solved. With ``d = J' g`` for a row ``g``, the
    primal step direction is ``z = J[:, q:] d[q:]`` and the multiplier direction
    ``r = R^-1 d[:q]``. A row whose ``d[q:]`` is zero to working precision (relative to the
    size of the terms that cancel in it) is linearly dependent on the active rows: it never
    joins the active set; the step then only moves the multipliers, dropping the active row
    whose multiplier reaches zero first, or proves the problem infeasible when none can drop
    (``g = N' r`` with ``r <= 0`` and a bound below ``r' h_N``). A dependent row that the active
    rows imply, violated only by their tolerance and rounding amplified by ``r``, holds: it
    is passed over until the active set changes (such a row may end violated by up to
    ``feasibility_tol * (1 + sum |r|)`` plus rounding, every other row by ``feasibility_tol``).

    Parameters
    ----------
    H : (n, n) array
        Symmetric positive definite.
    f : (n,) array
    feasibility_tol : float
        Allowed violation of a row normalised to unit length.
    max_iter : int
        Active-set changes per :meth:`solve` before giving up.

    Raises
    ------
    ValueError
        When H is not symmetric positive definite or H, f are not finite.
    """

    def __init__(self, H: NDArray[np.float64], f: NDArray[np.float64], *, feasibility_tol: float = 1e-12,
                 max_iter: int = 500) -> None:
        H = np.asarray(H, dtype=float)
        f = np.asarray(f, dtype=float)
        self.n = H.shape[0]
        try:
            chol = np.linalg.cholesky(H)  # reads the lower triangle only
        except np.linalg.LinAlgError:
            raise ValueError("H must be symmetric positive definite") from None
        if not (np.isfinite(chol).all() and np.isfinite(f).all()):  # NaN in H gives NaN here
            raise ValueError("H and f must be finite")
        Linv = np.linalg.inv(chol)  # lower triangular, well defined: the diagonal is positive
        self.J = np.ascontiguousarray(Linv.T)  # J = L^-T Q with Q = I while no row is active
        self.R = np.zeros((self.n, self.n))  # R[:q, :q] is the active part
        self.Rinv = np.zeros((self.n, self.n))  # its inverse (upper triangular), for r = R^-1 d[:q]
        # ||L^-1||_F bounds the size of d = J' g for a unit row g (J has the norm of L^-1)
        J_norm = math.sqrt(float((Linv * Linv).sum()))
        # below this size (times 1 + sum |r|), d[q:] is rounding, see _dependent_tol
        self._dependent_scale = 10.0 * self.n * _EPS * J_norm
        self.y = -(self.J @ (self.J.T @ f))  # -H^-1 f
        self.G = np.empty((0, self.n))
        self.h = np.empty(0)
        self.active: list[int] = []
        self.lam = np.empty(0)
        self.tol = feasibility_tol
        self.max_iter = max_iter
        self.infeasible = False

    def add(self, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        """Add rows G y <= h (rows of zero norm must have h >= 0, else the problem is infeasible).

        Raises
        ------
        ValueError
            When G or h is not finite.
        """
        G = np.asarray(G, dtype=float).reshape(-1, self.n)
        h = np.asarray(h, dtype=float).reshape(-1)
        norms = np.linalg.norm(G, axis=1)
        if not (np.isfinite(norms).all() and np.isfinite(h).all()):  # NaN or inf in G: in norms
            raise ValueError("G and h must be finite")
        keep = norms > 0.0
        if np.any(h[~keep] < -self.tol):
            self.infeasible = True
        self.G = np.vstack([self.G, G[keep] / norms[keep, None]])
        self.h = np.concatenate([self.h, h[keep] / norms[keep]])

    def _dependent_tol(self, r_sum: float) -> float:
        """Size below which ``d[q:]`` is rounding: ``z = H^-1 (g - N' r)`` cancels terms of size
        ||J|| (|g| + sum |r_i| |n_i|) with unit rows (``r_sum = 1 + sum |r_i|``), each with a
        relative error of a few eps; ||J|| = ||L^-1|| bounds |d| = |J' g| for a unit row g."""
        return self._dependent_scale * r_sum

    def _append(self, d: NDArray[np.float64], q: int) -> None:
        """Add the row with ``d = J' g`` as active row q: reflect ``d[q:]`` onto its first axis."""
        J, R = self.J, self.R
        d2 = d[q:]
        if d2.size > 1:
            norm = math.sqrt(float(d2 @ d2))
            alpha = -norm if d2[0] >= 0.0 else norm
            v = d2.copy()
            v[0] -= alpha
            vv = float(v @ v)
            if vv > 0.0:
                J2 = J[:, q:]
                J2 -= (J2 @ v)[:, None] * (v * (2.0 / vv))
        else:
            alpha = float(d2[0])
        R[:q, q] = d[:q]
        R[q, q] = alpha
        # inverse of [[R, d1], [0, alpha]]: [[R^-1, -R^-1 d1 / alpha], [0, 1 / alpha]]
        self.Rinv[:q, q] = self.Rinv[:q, :q] @ d[:q] * (-1.0 / alpha)
        self.Rinv[q, q] = 1.0 / alpha

    def _remove(self, k: int, q: int) -> None:
        """Drop active row k of q: delete column k of R and restore its triangle by Givens
        rotations of rows k..q-1, applied to the same columns of J."""
        J, R = self.J, self.R
        R[:q, k : q - 1] = R[:q, k + 1 : q].copy()
        R[:q, q - 1] = 0.0
        for j in range(k, q - 1):
            a, b = float(R[j, j]), float(R[j + 1, j])
            if b == 0.0:
                continue
            rho = math.hypot(a, b)
            rot = np.array([[a / rho, b / rho], [-b / rho, a / rho]])
            R[j : j + 2, j : q - 1] = rot @ R[j : j + 2, j : q - 1]
            R[j + 1, j] = 0.0
            J[:, j : j + 2] = J[:, j : j + 2] @ rot.T
        R[q - 1, :q] = 0.0
        # R^-1 anew by back substitution (q <= n is tiny; R's diagonal is nonzero: each entry is
        # a row's |d[q:]| above the dependence tolerance, or a hypot of such entries)
        m = q - 1
        Rinv = self.Rinv
        Rinv[:q, :q] = 0.0
        for i in range(m - 1, -1, -1):
            Rinv[i, i] = 1.0 / R[i, i]
            Rinv[i, i + 1 : m] = -(R[i, i + 1 : m] @ Rinv[i + 1 : m, i + 1 : m]) * Rinv[i, i]

    def solve(self) -> QPResult:
        """Minimise over all rows added so far, from the previous solution."""
        if self.infeasible:
            return QPResult(None, "infeasible", 0)
        y, G, h, J = self.y, self.G, self.h, self.J
        active, lam = self.active, self.lam
        n = self.n
        held: list[int] = []  # dependent rows that hold to rounding while the active set stays
        for iteration in range(self.max_iter):
            violation = G @ y - h
            if active:
                violation[active] = -np.inf
            if held:
                violation[held] = -np.inf
            p = int(np.argmax(violation)) if violation.size else -1
            if p < 0 or violation[p] <= self.tol:
                self.y, self.lam = y, lam
                return QPResult(y.copy(), "optimal", iteration)
            lam_p = 0.0
            gp = G[p]
            while True:  # raise the multiplier of row p until it is active
                q = len(active)
                slack = float(gp @ y - h[p])
                d = J.T @ gp
                r = self.Rinv[:q, :q] @ d[:q]
                d2 = d[q:]
                gz = float(d2 @ d2)  # g' z = |d[q:]|^2
                abs_r = np.abs(r)
                r_sum = 1.0 + float(abs_r.sum())
                dependent = q == n or math.sqrt(gz) <= self._dependent_tol(r_sum)
                # largest step keeping the active multipliers >= 0
                t1, drop = np.inf, -1
                pos = np.flatnonzero(r > 1e-14 * (1.0 + abs_r.max(initial=0.0)))
                if pos.size:
                    ratios = np.maximum(lam[pos], 0.0) / r[pos]
                    j = int(np.argmin(ratios))
                    t1, drop = float(ratios[j]), int(pos[j])
                t2 = np.inf if dependent else slack / gz
                if dependent and not np.isfinite(t1):
                    # g_p = N' r with r <= 0, so every y with N y <= h_N has g_p y >= r' h_N: the
                    # row is infeasible unless h_p reaches r' h_N (to the tolerance of each row
                    # and the rounding of the sums). If it does and its violation is within the
                    # same bound (the active rows' tolerance, amplified by r), it holds as far as
                    # they do: it is passed over until the active set changes. Otherwise r is
                    # not accurate enough to tell, and infeasible is the safe answer.
                    h_act = h[active]
                    gap = float(r @ h_act) - float(h[p])
                    y_size = float(np.abs(y).max())
                    slop = (self.tol * r_sum
                            + 8.0 * q * _EPS * (abs(float(h[p])) + float(abs_r @ np.abs(h_act)) + r_sum * y_size))
                    if lam_p == 0.0 and gap <= slop and slack <= slop:
                        held.append(p)
                        break
                    self.infeasible = True
                    self.y, self.lam = y, lam
                    return QPResult(None, "infeasible", iteration)
                t = min(t1, t2)
                if not dependent:
                    y = y - t * (J[:, q:] @ d2)
                lam = np.maximum(lam - t * r, 0.0)
                lam_p += t
                held.clear()  # the active set changes
                if t2 <= t1:
                    self._append(d, q)
                    active.append(p)
                    lam = np.append(lam, lam_p)
                    break
                # partial step: drop the row whose multiplier reached zero, keep raising lam_p
                self._remove(drop, q)
                del active[drop]
                lam = np.delete(lam, drop)
        self.y, self.lam = y, lam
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
