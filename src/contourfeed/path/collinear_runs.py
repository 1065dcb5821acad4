"""The runs of G64 Q (naive CAM) merging, found in one compiled sweep over the lines.

A run starting at line i grows while the next line is mergeable with the same feed and
orientation and every inner vertex of the run lies within the tolerance of the chord from the
run's first start to its last end, projecting onto it in order (:func:`run_fits`). The sweep is
sequential (a run's end decides where the next begins), so it is a numba kernel; its
arithmetic is that of the former numpy version, term by term, so the decisions are the same.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True)
def run_fits(start: NDArray[np.float64], ends: NDArray[np.float64], i: int, j: int, tolerance: float) -> bool:
    """Whether the vertices ends[i..j-1] lie within ``tolerance`` of the chord start[i] -> ends[j], in order.

    Parameters
    ----------
    start, ends : ndarray (M, 3)
        Start and end points of the lines (m).
    i, j : int
        First and last line of the candidate run (j > i).
    tolerance : float
        Largest distance of an inner vertex from the chord (m).
    """
    a0, a1, a2 = start[i, 0], start[i, 1], start[i, 2]
    c0, c1, c2 = ends[j, 0] - a0, ends[j, 1] - a1, ends[j, 2] - a2
    length2 = c0 * c0 + c1 * c1 + c2 * c2
    if length2 == 0.0:
        return False
    previous = -np.inf
    for k in range(i, j):
        d0, d1, d2 = ends[k, 0] - a0, ends[k, 1] - a1, ends[k, 2] - a2
        t = (d0 * c0 + d1 * c1 + d2 * c2) / length2
        if t < 0.0 or t > 1.0 or t < previous:
            return False
        previous = t
        e0, e1, e2 = ends[k, 0] - (a0 + t * c0), ends[k, 1] - (a1 + t * c1), ends[k, 2] - (a2 + t * c2)
        if not np.sqrt(e0 * e0 + e1 * e1 + e2 * e2) <= tolerance:
            return False
    return True


@njit(cache=True)
def collinear_runs(start: NDArray[np.float64], ends: NDArray[np.float64], mergeable: NDArray[np.bool_],
                   joinable: NDArray[np.bool_], tolerance: NDArray[np.float64], max_blocks: int) -> NDArray[np.int64]:
    """Last line of the run that starts at each run start (``last[i] = i``: no merge).

    Parameters
    ----------
    start, ends : ndarray (M, 3)
        Start and end points of the segments (m; only lines are read).
    mergeable : ndarray of bool (M,)
        Segment may take part in a run (a G64 Q feed line without rotation).
    joinable : ndarray of bool (M,)
        Segment k may follow segment k - 1 in a run (same feed and orientation; index 0 unused).
    tolerance : ndarray (M,)
        G64 Q tolerance of each segment's block (m), read at the run's first line.
    max_blocks : int
        Most lines in one run.

    Returns
    -------
    ndarray of int (M,)
        For every segment that starts a run, the run's last segment; -1 for segments inside a run.
    """
    m = mergeable.size
    last = np.full(m, -1, dtype=np.int64)
    i = 0
    while i < m:
        j = i
        if mergeable[i]:
            while j + 1 < m and j + 1 - i < max_blocks:
                if not (mergeable[j + 1] and joinable[j + 1]):
                    break
                if not run_fits(start, ends, i, j + 1, tolerance[i]):
                    break
                j += 1
        last[i] = j
        i = j + 1
    return last
