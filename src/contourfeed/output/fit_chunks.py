"""The feed fit of a whole path, chunk by chunk, on every core (:mod:`contourfeed.output.fit`).

The fit's parts depend on each other only through their joins: a part starts with the squared
feed the part before ends with, which is the optimum's value at that node to the last bit
(``_pin_end``), except where no float sum reaches it and the part ends a few ulps below. So
the path is cut into chunks of whole parts (fixed size, independent of the number of workers),
every chunk is fitted from the optimum's value at its first node, in forked workers
(:func:`contourfeed.parallel.forking.fork_map`), and a pass in path order fits a chunk again from the
actual end value of the chunk before wherever the two differ. The result is the one the
chunks give fitted one after the other here, whatever the number of workers.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from contourfeed.execution.feedpoly import polyval_sigma
from contourfeed.parallel.forking import available_cores, can_fork, fork_map

if TYPE_CHECKING:
    from contourfeed.output.fit import Done, _Fitter


def default_jobs() -> int:
    """Worker processes for the fit: every core this process may use."""
    return available_cores()


def _end_value(done: list[Done]) -> float:
    return float(polyval_sigma(done[-1][2], np.float64(1.0)))


def fit_chunks(fitter: _Fitter, jobs: int) -> list[Done]:
    """Every part of the path in path order, fitted chunk by chunk (see the module notes).

    Parameters
    ----------
    fitter : _Fitter
        The prepared fit (grid, checker, options, progress callback).
    jobs : int
        Worker processes (1: here, one chunk after the other).
    """
    g = fitter.g
    chunks = fitter.chunks()
    first_value = [float(g.v[int(chunk[0, 0])]) for chunk in chunks]
    progress = fitter.progress
    total = float(g.s[-1] - g.s[0])
    results: list[list[Done] | None] = [None] * len(chunks)
    if jobs > 1 and len(chunks) > 1 and can_fork():
        fitted = 0.0
        for index, done in fork_map(lambda k: fitter.fit_chunk(chunks[k], first_value[k]), len(chunks), jobs):
            results[index] = done
            if progress is not None and total > 0:
                chunk = chunks[index]
                fitted += float(g.s[int(chunk[-1, 1])] - g.s[int(chunk[0, 0])])
                progress(min(fitted / total, 1.0))
        report = None
    else:
        report = _reporter(progress, g.s)
    start = float(g.v[0])
    out: list[Done] = []
    for k, chunk in enumerate(chunks):
        done = results[k]
        if done is None or start != first_value[k]:
            done = fitter.fit_chunk(chunk, start, report)
        out.extend(done)
        start = _end_value(done)
    return out


def _reporter(progress: Callable[[float], None] | None, s: np.ndarray) -> Callable[[int], None] | None:
    """``report(i0)``: the share of the path before node i0, passed on about every 1 %."""
    if progress is None or s[-1] <= s[0]:
        return None
    total = float(s[-1] - s[0])
    reported = [0.0]

    def report(i0: int) -> None:
        fraction = float(s[i0] - s[0]) / total
        if fraction >= reported[0] + 0.01:
            reported[0] = fraction
            progress(fraction)
    return report
