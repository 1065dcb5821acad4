"""The compiled steps of :class:`contourfeed.output.qp.DualActiveSetQP` (the fit's per-part QP).

The method, its factorisation (``J = L^-T Q``, ``R`` and ``R^-1``) and its tolerances are
described in :mod:`contourfeed.output.qp`; these kernels are its active-set loop, one
Householder reflection per added row and Givens rotations per dropped row, on the state
arrays in place. With 4 unknowns every step is a few scalar loops, which numpy's per-call
overhead made the larger part of a fit (one QP per part, thousands of parts).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Outcomes of :func:`solve_active_set`.
OPTIMAL, INFEASIBLE, MAX_ITER = 0, 1, 2

_EPS = float(np.finfo(float).eps)


@njit(cache=True)
def append_row(J: np.ndarray, R: np.ndarray, Rinv: np.ndarray, d: np.ndarray, q: int) -> None:
    """Add the row with ``d = J' g`` (n,) as active row q: reflect ``d[q:]`` onto its first
    axis (J's columns q: in place) and extend R and R^-1 by one column."""
    n = J.shape[0]
    m = n - q
    if m > 1:
        norm2 = 0.0
        for i in range(q, n):
            norm2 += d[i] * d[i]
        norm = math.sqrt(norm2)
        alpha = -norm if d[q] >= 0.0 else norm
        v = d[q:].copy()
        v[0] -= alpha
        vv = 0.0
        for i in range(m):
            vv += v[i] * v[i]
        if vv > 0.0:
            scale = 2.0 / vv
            for row in range(n):
                dot = 0.0
                for i in range(m):
                    dot += J[row, q + i] * v[i]
                for i in range(m):
                    J[row, q + i] -= dot * (v[i] * scale)
    else:
        alpha = d[q]
    for i in range(q):
        R[i, q] = d[i]
    R[q, q] = alpha
    # inverse of [[R, d1], [0, alpha]]: [[R^-1, -R^-1 d1 / alpha], [0, 1 / alpha]]
    for i in range(q):
        acc = 0.0
        for j in range(q):
            acc += Rinv[i, j] * d[j]
        Rinv[i, q] = acc * (-1.0 / alpha)
    Rinv[q, q] = 1.0 / alpha


@njit(cache=True)
def remove_row(J: np.ndarray, R: np.ndarray, Rinv: np.ndarray, k: int, q: int) -> None:
    """Drop active row k of q: delete column k of R, restore its triangle by Givens rotations
    of rows k..q-2 (applied to the same columns of J) and recompute R^-1."""
    n = J.shape[0]
    for col in range(k, q - 1):
        for i in range(q):
            R[i, col] = R[i, col + 1]
    for i in range(q):
        R[i, q - 1] = 0.0
    for j in range(k, q - 1):
        a, b = R[j, j], R[j + 1, j]
        if b == 0.0:
            continue
        rho = math.hypot(a, b)
        c, sn = a / rho, b / rho
        for col in range(j, q - 1):
            x, y = R[j, col], R[j + 1, col]
            R[j, col] = c * x + sn * y
            R[j + 1, col] = -sn * x + c * y
        R[j + 1, j] = 0.0
        for row in range(n):
            x, y = J[row, j], J[row, j + 1]
            J[row, j] = x * c + y * sn
            J[row, j + 1] = -x * sn + y * c
    for col in range(q):
        R[q - 1, col] = 0.0
    # R^-1 anew by back substitution (R's diagonal is nonzero, see qp.py)
    m = q - 1
    for i in range(q):
        for col in range(q):
            Rinv[i, col] = 0.0
    for i in range(m - 1, -1, -1):
        Rinv[i, i] = 1.0 / R[i, i]
        for col in range(i + 1, m):
            acc = 0.0
            for t in range(i + 1, col + 1):
                acc += R[i, t] * Rinv[t, col]
            Rinv[i, col] = -acc * Rinv[i, i]


@njit(cache=True)
def solve_active_set(y: np.ndarray, G: np.ndarray, h: np.ndarray, J: np.ndarray, R: np.ndarray,
                     Rinv: np.ndarray, active: np.ndarray, on: np.ndarray, lam: np.ndarray, q: int,
                     tol: float, max_iter: int, dependent_scale: float) -> tuple[int, int, int]:
    """Goldfarb-Idnani iterations over the rows ``G y <= h`` (unit rows), from the state given.

    Parameters
    ----------
    y : (n,) array
        The current minimiser (updated in place).
    G, h : (m, n), (m,) arrays
        All rows so far, normalised.
    J, R, Rinv : (n, n) arrays
        The factorisation (updated in place).
    active : (n,) int array
        Indices of the q active rows (updated in place).
    on : (m,) bool array
        True for the active rows (updated in place).
    lam : (n,) array
        Their multipliers (updated in place).
    q : int
        Number of active rows.
    tol : float
        Allowed violation of a unit row.
    max_iter : int
        Active-set changes before giving up.
    dependent_scale : float
        ``d[q:]`` below this times ``1 + sum |r|`` is rounding (a dependent row).

    Returns
    -------
    status, iterations, q : int
        OPTIMAL, INFEASIBLE or MAX_ITER; active-set changes; active rows at the end.
    """
    n = J.shape[0]
    rows = G.shape[0]
    held = np.zeros(rows, dtype=np.bool_)  # dependent rows that hold while the active set stays
    any_held = False
    d = np.empty(n)
    r = np.empty(n)
    for iteration in range(max_iter):
        best, p = -np.inf, -1
        for i in range(rows):
            if on[i] or held[i]:
                continue
            acc = 0.0
            for j in range(n):
                acc += G[i, j] * y[j]
            violation = acc - h[i]
            if violation > best:
                best, p = violation, i
        if p < 0 or best <= tol:
            return OPTIMAL, iteration, q
        lam_p = 0.0
        while True:  # raise the multiplier of row p until it is active
            acc = 0.0
            for j in range(n):
                acc += G[p, j] * y[j]
            slack = acc - h[p]
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += J[j, i] * G[p, j]
                d[i] = acc
            r_abs_sum, r_abs_max = 0.0, 0.0
            for i in range(q):
                acc = 0.0
                for j in range(q):
                    acc += Rinv[i, j] * d[j]
                r[i] = acc
                r_abs_sum += abs(acc)
                r_abs_max = max(r_abs_max, abs(acc))
            gz = 0.0  # g' z = |d[q:]|^2
            for i in range(q, n):
                gz += d[i] * d[i]
            r_sum = 1.0 + r_abs_sum
            dependent = q == n or math.sqrt(gz) <= dependent_scale * r_sum
            # largest step keeping the active multipliers >= 0
            t1, drop = np.inf, -1
            threshold = 1e-14 * (1.0 + r_abs_max)
            for i in range(q):
                if r[i] > threshold:
                    ratio = max(lam[i], 0.0) / r[i]
                    if drop < 0 or ratio < t1:
                        t1, drop = ratio, i
            t2 = np.inf if dependent else slack / gz
            if dependent and not math.isfinite(t1):
                # g_p = N' r with r <= 0: infeasible unless h_p reaches r' h_N (to the rows'
                # tolerance and the rounding of the sums); then it holds as far as they do
                rh, abs_rh = 0.0, 0.0
                for i in range(q):
                    rh += r[i] * h[active[i]]
                    abs_rh += abs(r[i]) * abs(h[active[i]])
                gap = rh - h[p]
                y_size = 0.0
                for j in range(n):
                    y_size = max(y_size, abs(y[j]))
                slop = tol * r_sum + 8.0 * q * _EPS * (abs(h[p]) + abs_rh + r_sum * y_size)
                if lam_p == 0.0 and gap <= slop and slack <= slop:
                    held[p] = True
                    any_held = True
                    break
                return INFEASIBLE, iteration, q
            t = min(t1, t2)
            if not dependent:
                for row in range(n):
                    acc = 0.0
                    for i in range(q, n):
                        acc += J[row, i] * d[i]
                    y[row] = y[row] - t * acc
            for i in range(q):
                lam[i] = max(lam[i] - t * r[i], 0.0)
            lam_p += t
            if any_held:  # the active set changes
                held[:] = False
                any_held = False
            if t2 <= t1:
                append_row(J, R, Rinv, d, q)
                active[q] = p
                on[p] = True
                lam[q] = lam_p
                q += 1
                break
            # partial step: drop the row whose multiplier reached zero, keep raising lam_p
            remove_row(J, R, Rinv, drop, q)
            on[active[drop]] = False
            for i in range(drop, q - 1):
                active[i] = active[i + 1]
                lam[i] = lam[i + 1]
            q -= 1
    return MAX_ITER, max_iter, q
