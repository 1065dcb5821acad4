"""Path dynamics at both ends of every grid interval, one-sided at joins.

A grid point inside a segment is evaluated once and serves as the end of one interval and the
start of the next; a join point is evaluated twice, once with each neighbour's geometry, so
every interval sees only its own segment (the contract of :mod:`contourfeed.topp`). Errors name
the block, the source line, s and the pose (:class:`contourfeed.dynamics.reduction.SampleContext`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.dynamics.reduction import SampleContext, path_dynamics
from contourfeed.path.grid import Grid
from contourfeed.machines.base import Machine
from contourfeed.path import Path

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: The path-dynamics terms the rows need, in this order.
TERMS = ("dq", "ddq", "m", "b", "g")

#: Samples per path-dynamics call (bounds the scratch memory; gives progress ticks).
SAMPLE_CHUNK = 65536


@dataclass(frozen=True)
class IntervalTerms:
    """q', q'', m, b, g at both ends of every interval: each (N, 2, n).

    Attributes
    ----------
    dq, ddq : ndarray (N, 2, n)
        q' (m/m) and q'' (1/m).
    m, b, g : ndarray (N, 2, n)
        The reduction tau = m sdd + b sd^2 + c sd + g + w without friction (see
        :mod:`contourfeed.dynamics.reduction`).
    """

    dq: FloatArray
    ddq: FloatArray
    m: FloatArray
    b: FloatArray
    g: FloatArray

    def split(self, interval: IntArray, root_terms: dict[str, FloatArray]) -> IntervalTerms:
        """Split intervals at inner points (see :func:`contourfeed.path.grid.insert_reversals`).

        ``interval`` (R,) sorted old interval indices, ``root_terms`` the terms (R, n) at the
        new points (which lie inside one segment, so one evaluation serves both sides).
        """
        out = {}
        for name in TERMS:
            ends = getattr(self, name)
            value = root_terms[name]
            start = np.insert(ends[:, 0], interval + 1, value, axis=0)
            end = np.insert(ends[:, 1], interval, value, axis=0)
            out[name] = np.stack([start, end], axis=1)
        return IntervalTerms(**out)


def evaluate_points(machine: Machine, path: Path, s: FloatArray, segment: IntArray, *,
                    source: str | None = None, jacobian_condition_limit: float | None = None,
                    tick: Callable[[int], None] | None = None) -> dict[str, FloatArray]:
    """The terms (K, n) at global s (K,) with the geometry of ``segment`` (K,), in chunks."""
    blocks, lines = path.segment_blocks, path.segment_lines
    n = len(machine.actuator_names)
    out = {name: np.empty((s.size, n)) for name in TERMS}
    keywords = {} if jacobian_condition_limit is None else {"jacobian_condition_limit": jacobian_condition_limit}
    for start in range(0, s.size, SAMPLE_CHUNK):
        part = slice(start, start + SAMPLE_CHUNK)
        seg = segment[part]
        x, dx, ddx = path.evaluate(s[part], seg)
        context = SampleContext(block=blocks[seg], line=lines[seg], s=s[part], file=source)
        terms = path_dynamics(machine, x, dx, ddx, context=context, **keywords)
        for name in TERMS:
            out[name][part] = getattr(terms, name)
        if tick is not None:
            tick(int(seg.size))
    return out


def interval_terms(machine: Machine, path: Path, grid: Grid, *, source: str | None = None,
                   jacobian_condition_limit: float | None = None,
                   tick: Callable[[int], None] | None = None) -> IntervalTerms:
    """Evaluate the terms at both ends of every interval of ``grid`` (one-sided at joins)."""
    n_int = grid.n_intervals
    seg = grid.segment
    # End of interval k: the same sample as the start of k + 1 unless a join (or the path end).
    own_end = np.ones(n_int, bool)
    own_end[:-1] = seg[1:] != seg[:-1]
    extra = np.flatnonzero(own_end)
    s = np.concatenate((grid.s[:-1], grid.s[extra + 1]))
    segment = np.concatenate((seg, seg[extra]))
    values = evaluate_points(machine, path, s, segment, source=source,
                             jacobian_condition_limit=jacobian_condition_limit, tick=tick)
    end_index = np.arange(1, n_int + 1)
    end_index[extra] = n_int + np.arange(extra.size)
    out = {}
    for name in TERMS:
        v = values.pop(name)
        out[name] = np.stack([v[:n_int], v[end_index]], axis=1)
        del v
    return IntervalTerms(**out)
