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
