"""Batched small dense linear algebra for the models (compiled: one sequential LU per pose).

``numpy.linalg.solve`` on (N, 6, 6) stacks costs about 1 us per matrix in LAPACK call
overhead, half the per-grid-point budget of the path dynamics; these kernels do the same
partially pivoted LU in a few tens of nanoseconds.
"""

from __future__ import annotations

import numba
import numpy as np

from contourfeed.machines.base import FloatArray


@numba.njit(cache=True, error_model="numpy")
def _lu_inplace(a: np.ndarray, perm: np.ndarray, recip: np.ndarray) -> bool:
    """Partially pivoted LU of ``a`` in place; ``recip`` gets the pivots' reciprocals (divisions
    are the slow part of these small solves, so each pivot is divided only once)."""
    n = a.shape[0]
    for i in range(n):
        perm[i] = i
    for k in range(n):
        pivot = k
        biggest = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > biggest:
                biggest = abs(a[i, k])
                pivot = i
        if biggest == 0.0 or not np.isfinite(biggest):
            return False
        if pivot != k:
            for j in range(n):
                a[k, j], a[pivot, j] = a[pivot, j], a[k, j]
            perm[k], perm[pivot] = perm[pivot], perm[k]
        recip[k] = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= recip[k]
            factor = a[i, k]
            for j in range(k + 1, n):
                a[i, j] -= factor * a[k, j]
    return True


@numba.njit(cache=True, error_model="numpy")
def _lu_solve_columns(lu: np.ndarray, perm: np.ndarray, recip: np.ndarray, rhs: np.ndarray,
                      out: np.ndarray) -> None:
    n = lu.shape[0]
    for col in range(rhs.shape[1]):
        for i in range(n):
            total = rhs[perm[i], col]
            for j in range(i):
                total -= lu[i, j] * out[j, col]
            out[i, col] = total
        for i in range(n - 1, -1, -1):
            total = out[i, col]
            for j in range(i + 1, n):
                total -= lu[i, j] * out[j, col]
            out[i, col] = total * recip[i]


@numba.njit(cache=True, error_model="numpy")
def _solve_transposed(matrices: np.ndarray, rhs: np.ndarray, out: np.ndarray, ok: np.ndarray) -> None:
    n = matrices.shape[1]
    a = np.empty((n, n))
    perm = np.empty(n, dtype=np.int64)
    recip = np.empty(n)
    for p in range(matrices.shape[0]):
        for i in range(n):
            for j in range(n):
                a[i, j] = matrices[p, j, i]
        ok[p] = _lu_inplace(a, perm, recip)
        if ok[p]:
            _lu_solve_columns(a, perm, recip, rhs[p], out[p])
        else:
            out[p, :, :] = np.nan


@numba.njit(cache=True, error_model="numpy")
def _frobenius_condition(matrices: np.ndarray, out: np.ndarray) -> None:
    n = matrices.shape[1]
    a = np.empty((n, n))
    perm = np.empty(n, dtype=np.int64)
    recip = np.empty(n)
    eye = np.eye(n)
    inverse = np.empty((n, n))
    for p in range(matrices.shape[0]):
        norm = 0.0
        for i in range(n):
            for j in range(n):
                a[i, j] = matrices[p, i, j]
                norm += a[i, j] * a[i, j]
        if not _lu_inplace(a, perm, recip):
            out[p] = np.inf
            continue
        _lu_solve_columns(a, perm, recip, eye, inverse)
        inverse_norm = 0.0
        for i in range(n):
            for j in range(n):
                inverse_norm += inverse[i, j] * inverse[i, j]
        out[p] = np.sqrt(norm * inverse_norm)


def solve_transposed(matrices: FloatArray, rhs: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """Solve ``A_p^T X_p = B_p`` for every p.

    Parameters
    ----------
    matrices : (N, n, n) array
    rhs : (N, n, K) array

    Returns
    -------
    X : (N, n, K) array (NaN rows where singular)
    ok : (N,) bool array, False where a matrix is singular
    """
    matrices = np.ascontiguousarray(matrices, dtype=float)
    rhs = np.ascontiguousarray(rhs, dtype=float)
    out = np.empty_like(rhs)
    ok = np.empty(matrices.shape[0], dtype=np.bool_)
    _solve_transposed(matrices, rhs, out, ok)
    return out, ok


def condition_number(matrices: FloatArray) -> FloatArray:
    """Frobenius-norm condition number ``|A|_F |A^-1|_F`` of square matrices (N, n, n).

    It bounds the 2-norm condition number: ``cond_2 <= cond_F <= n cond_2``. Non-square
    (N, n, m) matrices with n < m use ``sqrt(cond_F(A A^T))``. Singular matrices give ``inf``.
    """
    matrices = np.asarray(matrices, dtype=float)
    squared = matrices.shape[1] != matrices.shape[2]
    if squared:
        matrices = matrices @ np.swapaxes(matrices, 1, 2)
    out = np.empty(matrices.shape[0])
    _frobenius_condition(np.ascontiguousarray(matrices), out)
    return np.sqrt(out) if squared else out


def jacobian_condition(machine: object, x: FloatArray) -> FloatArray:
    """Condition number (N,) of a machine's Jacobian at poses x (N, 6), Frobenius norm.

    For a machine with a ``twist_jacobian`` (the PKMs: actuator speeds from the platform's
    TCP velocity and angular velocity, in SI units) that one: it measures the machine's
    nearness to a singularity independently of the angle convention (the pose Jacobian is
    also singular at b = +-90 deg, where nothing physical happens). Otherwise the pose
    Jacobian ``jacobian(x)``.
    """
    jacobian = getattr(machine, "twist_jacobian", None) or machine.jacobian  # type: ignore[attr-defined]
    return condition_number(jacobian(x))
