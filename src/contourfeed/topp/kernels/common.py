"""Tolerances and failure codes shared by the solver's compiled kernels."""

from __future__ import annotations

import numpy as np
from numba import njit


#: Relative tolerance of the emptiness tests on v (m^2/s^2).
REL_TOL = 1e-10
#: Absolute floor of the emptiness tests.
ABS_TOL = 1e-16
#: Relative difference below which a trial window counts as merged with the base solution.
MERGE_TOL = 1e-14
#: Machine epsilon of float64.
EPS = float(np.finfo(np.float64).eps)
#: Codes of failures returned by the kernels.
OK, EMPTY_INTERVAL, EMPTY_CONTROLLABLE, START_NOT_CONTROLLABLE, END_CAP = 0, 1, 2, 3, 4


@njit(cache=True)
def _tol(lo, hi):
    return REL_TOL * max(abs(lo), abs(hi) if hi < np.inf else 0.0) + ABS_TOL


@njit(cache=True)
def _ulps(lo, hi):
    return 16.0 * EPS * max(abs(lo), abs(hi) if hi < np.inf else 0.0) + ABS_TOL
