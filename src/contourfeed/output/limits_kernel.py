"""The compiled inner loop of :class:`contourfeed.output.limits_check.LimitChecker`.

The fit calls the check thousands of times on a few dozen samples each; in numpy every call
built a dozen (K, n) temporaries. This kernel computes the largest utilisation per sample from
the precomputed terms, gathered by index, with the operations of
:meth:`contourfeed.output.limits_check.LimitTerms.utilisation` in the same order (no fast-math:
the same IEEE results to the last bit).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _one(k, vk, uk, sd, dq, ddq, m, b, g, sign, feed, speed, force, acceleration, viscous, coulomb):  # noqa: ANN001, ANN202
    f = feed[k]
    best = sd / f if math.isfinite(f) else 0.0
    n = dq.shape[1]
    for j in range(n):
        value = abs(dq[k, j]) * sd / speed[j]
        if value > best or value != value:
            best = value
    for j in range(n):
        tau = m[k, j] * uk + b[k, j] * vk + viscous[j] * dq[k, j] * sd + g[k, j] + coulomb[j] * sign[k, j]
        value = abs(tau) / force[j]
        if value > best or value != value:
            best = value
    if acceleration.size:
        for j in range(n):
            value = abs(dq[k, j] * uk + ddq[k, j] * vk) / acceleration[j]
            if value > best or value != value:
                best = value
    return best


@njit(cache=True)
def max_utilisation(first, second, v, u, dq, ddq, m, b, g, sign, feed, speed, force, acceleration,
                    viscous, coulomb, out):  # noqa: ANN001, ANN201
    """out[i] = utilisation of term row first[i] (and the larger with row second[i] >= 0) at
    sd^2 = v[i] (negative counts as 0), sdd = u[i]; ``acceleration`` empty without such limits."""
    for i in range(first.size):
        vi = v[i]
        if vi < 0.0:
            vi = 0.0
        sd = math.sqrt(vi)
        best = _one(first[i], vi, u[i], sd, dq, ddq, m, b, g, sign, feed, speed, force, acceleration, viscous, coulomb)
        if second[i] >= 0:
            other = _one(second[i], vi, u[i], sd, dq, ddq, m, b, g, sign, feed, speed, force, acceleration, viscous,
                         coulomb)
            if other > best or other != other:
                best = other
        out[i] = best
    return out


def empty_index(size: int) -> np.ndarray:
    """``second`` with no second row anywhere."""
    return np.full(size, -1, dtype=np.int64)


@njit(cache=True)
def locate_samples(s, side, grid_s, sub_sorted, sub_order, window_start, window_count, sub_base,
                   first, second, stored):  # noqa: ANN001, ANN201
    """The term rows of samples s (M,) for :meth:`LimitChecker.bind` (in place, (M,) each).

    A grid point k gets the row of the interval to its right (rows 0..N-1) and/or the one to
    its left (rows N..2N-1) by ``side`` (+1, -1, 0 both; an empty ``side`` is all 0); a
    precomputed sub-sample of the loaded window gets ``sub_base`` plus its index there. Both
    are ``stored``; other samples keep ``first`` as it was and ``second = -1``.
    """
    n_int = grid_s.size - 1
    with_side = side.size > 0
    for i in range(s.size):
        x = s[i]
        second[i] = -1
        k = np.searchsorted(grid_s, x)
        if k <= n_int and grid_s[min(k, n_int)] == x:
            right = min(k, n_int - 1)
            left = max(k - 1, 0)
            idx_right = right if k < n_int else n_int + (n_int - 1)
            idx_left = n_int + left if k > 0 else right
            which = side[i] if with_side else 0
            first[i] = idx_left if which < 0 else idx_right
            if which == 0:
                second[i] = idx_left
            stored[i] = True
            continue
        stored[i] = False
        if sub_sorted.size == 0:
            continue
        j = min(max(np.searchsorted(sub_sorted, x), 0), sub_sorted.size - 1)
        index = sub_order[j] - window_start
        if sub_sorted[j] == x and index >= 0 and index < window_count:
            first[i] = sub_base + index
            stored[i] = True
