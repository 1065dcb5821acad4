"""The compiled speed of :class:`contourfeed.path.batch.BlendBatch` (the blends' arc-length rate).

Every evaluation of a blend inverts its arc-length table by Newton steps whose integrals sum
the speed |q'_xyz(u)| at Gauss nodes: the speed is the inner loop of every path evaluation on
smoothing blocks (the fit's checks, the writer's chords, the verification). Horner's rule per
coordinate and the root of the sum of squares, the same IEEE operations in the same order as
the numpy code it replaces, so the values are bitwise the same.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def blend_speed(velocity: np.ndarray, row: np.ndarray, u: np.ndarray) -> np.ndarray:
    """|q'_xyz(u)| (N, K) for the parameters u (N, K) of blends ``row`` (N,), whose velocity
    polynomials are ``velocity`` (B, 5, 3) (descending powers of u)."""
    n, k = u.shape
    out = np.empty((n, k))
    for i in range(n):
        c = velocity[row[i]]
        for j in range(k):
            x = u[i, j]
            total = 0.0
            for axis in range(3):
                p = c[0, axis] * x + c[1, axis]
                for m in range(2, 5):
                    p = p * x + c[m, axis]
                total = total + p * p if axis else p * p
            out[i, j] = np.sqrt(total)
    return out
