"""Compiled inner loops of the feed fit (:mod:`contourfeed.output.fit`), numba, cached.

Each replaces a handful of numpy calls on arrays of a few dozen values per part, where the
calls cost more than the arithmetic. The operations are those of the numpy code they replace,
in the same order and without fast-math, so the results are the same to the last bit
(``tests/fit/reference_fit.py`` keeps the numpy version).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _horner(c, x):  # noqa: ANN001, ANN202
    out = c[c.size - 1]
    for k in range(c.size - 2, -1, -1):
        out = out * x + c[k]
    return out


@njit(cache=True)
def interval_excess(c, sub, sig_nodes, v_nodes, vs):  # noqa: ANN001, ANN201
    """sigma of the interval maxima of P - v_opt above 1e-13 vs (see ``_Fitter._excess``):
    Newton on (P - v_opt)' = 0 from every sample (5 steps, clipped to the interval), the best
    of samples and Newton points per interval."""
    n_int, ns = sub.shape
    d1 = np.empty(c.size - 1)
    for k in range(d1.size):
        d1[k] = c[k + 1] * float(k + 1)
    d2 = np.empty(d1.size - 1)
    for k in range(d2.size):
        d2[k] = d1[k + 1] * float(k + 1)
    out = np.empty(n_int)
    count = 0
    m = ns + 2
    cand = np.empty(2 * m)
    for i in range(n_int):
        lo, hi = sig_nodes[i], sig_nodes[i + 1]
        slope = (v_nodes[i + 1] - v_nodes[i]) / (hi - lo)
        for j in range(ns):
            cand[j] = sub[i, j]
        cand[ns], cand[ns + 1] = lo, hi
        for j in range(m):
            x = cand[j]
            for _ in range(5):
                f1 = _horner(d1, x) - slope
                f2 = _horner(d2, x)
                step = -f1 / f2 if f2 < 0 else 0.0
                x = x + step
                if x < lo:
                    x = lo
                if x > hi:
                    x = hi
            cand[m + j] = x
        best = 0.0
        best_x = 0.0
        for j in range(2 * m):
            x = cand[j]
            e = _horner(c, x) - (v_nodes[i] + slope * (x - lo))
            if j == 0 or (best == best and (e > best or e != e)):
                best, best_x = e, x
        if best > 1e-13 * vs and best_x > 0 and best_x < 1:
            out[count] = best_x
            count += 1
    return out[:count]
