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

from contourfeed.output.qp_kernel import INFEASIBLE, OPTIMAL, solve_active_set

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
        # below this size times r_sum = 1 + sum |r_i|, d[q:] is rounding: z = H^-1 (g - N' r)
        # cancels terms of size ||J|| (|g| + sum |r_i| |n_i|) with unit rows, each with a relative
        # error of a few eps, and ||J|| = ||L^-1|| bounds |d| = |J' g| for a unit row g
        self._dependent_scale = 10.0 * self.n * _EPS * J_norm
        self.y = -(self.J @ (self.J.T @ f))  # -H^-1 f
        # the rows so far, normalised, in buffers that grow by doubling (rows are added often)
        self._G = np.empty((0, self.n))
        self._h = np.empty(0)
        self._on = np.zeros(0, dtype=np.bool_)  # True for the active rows
        self._m = 0
        self._active = np.zeros(self.n, dtype=np.int64)
        self._lam = np.zeros(self.n)
        self._q = 0
        self.tol = feasibility_tol
        self.max_iter = max_iter
        self.infeasible = False

    @property
    def G(self) -> NDArray[np.float64]:
        """The rows added so far, normalised to unit length, (m, n)."""
        return self._G[: self._m]

    @property
    def h(self) -> NDArray[np.float64]:
        """Their right-hand sides, (m,)."""
        return self._h[: self._m]

    @property
    def active(self) -> list[int]:
        """Indices of the active rows, in the order of the factorisation."""
        return self._active[: self._q].tolist()

    @property
    def lam(self) -> NDArray[np.float64]:
        """Multipliers of the active rows."""
        return self._lam[: self._q].copy()

    def add(self, G: NDArray[np.float64], h: NDArray[np.float64]) -> None:
        """Add rows G y <= h (rows of zero norm must have h >= 0, else the problem is infeasible).

        Raises
        ------
        ValueError
            When G or h is not finite.
        """
        G = np.asarray(G, dtype=float).reshape(-1, self.n)
        h = np.asarray(h, dtype=float).reshape(-1)
        norms = np.sqrt(np.add.reduce(G * G, axis=1))  # as np.linalg.norm(G, axis=1)
        if not (np.isfinite(norms).all() and np.isfinite(h).all()):  # NaN or inf in G: in norms
            raise ValueError("G and h must be finite")
        keep = norms > 0.0
        if not keep.all():
            if np.any(h[~keep] < -self.tol):
                self.infeasible = True
            G, h, norms = G[keep], h[keep], norms[keep]
        m, k = self._m, G.shape[0]
        if m + k > self._h.size:
            size = max(2 * self._h.size, m + k, 16)
            self._G = np.concatenate([self._G[:m], np.empty((size - m, self.n))])
            self._h = np.concatenate([self._h[:m], np.empty(size - m)])
            self._on = np.concatenate([self._on[:m], np.zeros(size - m, dtype=np.bool_)])
        self._G[m : m + k] = G / norms[:, None]
        self._h[m : m + k] = h / norms
        self._m = m + k

    def solve(self) -> QPResult:
        """Minimise over all rows added so far, from the previous solution (the active-set loop
        is :func:`contourfeed.output.qp_kernel.solve_active_set`)."""
        if self.infeasible:
            return QPResult(None, "infeasible", 0)
        m = self._m
        status, iterations, self._q = solve_active_set(
            self.y, self._G[:m], self._h[:m], self.J, self.R, self.Rinv, self._active, self._on[:m], self._lam,
            self._q, self.tol, self.max_iter, self._dependent_scale)
        if status == OPTIMAL:
            return QPResult(self.y.copy(), "optimal", iterations)
        if status == INFEASIBLE:
            self.infeasible = True
            return QPResult(None, "infeasible", iterations)
        return QPResult(None, "max_iter", iterations)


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
