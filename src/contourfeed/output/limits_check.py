"""The limit check of a feed profile on a fine grid: what the feed fit needs from the machine.

:class:`LimitChecker` is the ``check(s, v, u)`` callable of :func:`contourfeed.output.fit.fit_feed`:
for samples s (global path parameter, m), squared feed v = sd^2 ((m/s)^2) and path
acceleration u = sdd (m/s^2) it returns the largest utilisation |value| / limit over

- the tool feed, sd / programmed feed (no limit on rapids),
- the actuator speeds, |q'_j| sd / speed_j,
- the actuator forces, |m_j u + b_j v + viscous_j q'_j sd + g_j + coulomb_j sign_j| / force_j,
- the actuator accelerations, |q'_j u + q''_j v| / acceleration_j, where the machine has them,

with the path geometry and path dynamics evaluated at s itself (not interpolated). Each sample
is evaluated with the geometry of the grid interval it lies in and that interval's Coulomb
sign (the sign of q' inside the interval, as the solver's rows take it). A sample exactly on a
grid point is evaluated with the interval the caller names (``side``: the fit says whether the
point starts or ends the part it checks) or, without one, with both neighbouring intervals,
keeping the larger value.

The fit asks for the same dense samples many times with different (v, u): the path dynamics
at the dense sample of every interval (``samples_per_interval`` points at the fit's own
positions) and at the grid points are computed once; other samples are evaluated on demand.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from contourfeed.path.grid import Grid
from contourfeed.dynamics.intervals import evaluate_points
from contourfeed.machines.base import Machine
from contourfeed.path import Path
from contourfeed.output.limits_kernel import locate_samples, max_utilisation

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Names of the limits, in the order of :meth:`LimitTerms.utilisation`'s result.
LIMITS = ("tool_feed", "actuator_speed", "actuator_force", "actuator_acceleration")


@dataclass(frozen=True)
class LimitTerms:
    """Path dynamics at K samples, each with its interval's segment and Coulomb sign.

    Attributes
    ----------
    dq, ddq, m, b, g : ndarray (K, n)
        q' (m/m), q'' (1/m) and the force reduction tau = m sdd + b sd^2 + c sd + g + w.
    sign : ndarray (K, n)
        Sign of q' inside the sample's interval (Coulomb friction).
    feed : ndarray (K,)
        Programmed feed (m/s, rad/s on rotary-only segments; inf for rapids).
    """

    dq: FloatArray
    ddq: FloatArray
    m: FloatArray
    b: FloatArray
    g: FloatArray
    sign: FloatArray
    feed: FloatArray

    def take(self, index: IntArray) -> LimitTerms:
        """The terms of the samples ``index``."""
        return LimitTerms(*(getattr(self, name)[index] for name in ("dq", "ddq", "m", "b", "g", "sign", "feed")))

    def utilisation(self, machine: Machine, v: FloatArray, u: FloatArray) -> dict[str, FloatArray]:
        """|value| / limit per limit: ``tool_feed`` (K,), the others (K, n) (acceleration only
        when the machine has such limits).

        Parameters
        ----------
        v : ndarray (K,)
            sd^2 in (m/s)^2 (negative values count as 0).
        u : ndarray (K,)
            sdd in m/s^2.
        """
        limits, friction = machine.limits, machine.friction
        v = np.maximum(np.asarray(v, dtype=float), 0.0)
        u = np.asarray(u, dtype=float)
        sd = np.sqrt(v)
        out: dict[str, FloatArray] = {}
        with np.errstate(divide="ignore", invalid="ignore"):
            out["tool_feed"] = np.where(np.isfinite(self.feed), sd / self.feed, 0.0)
        out["actuator_speed"] = np.abs(self.dq) * sd[:, None] / np.asarray(limits.speed)[None, :]
        force = (self.m * u[:, None] + self.b * v[:, None] + friction.viscous * self.dq * sd[:, None]
                 + self.g + friction.coulomb * self.sign)
        out["actuator_force"] = np.abs(force) / np.asarray(limits.force)[None, :]
        if limits.acceleration is not None:
            acc = self.dq * u[:, None] + self.ddq * v[:, None]
            out["actuator_acceleration"] = np.abs(acc) / np.asarray(limits.acceleration)[None, :]
        return out


def interval_signs(machine: Machine, path: Path, grid: Grid, *, source: str | None = None,
                   intervals: IntArray | None = None) -> FloatArray:
    """Sign of q'_j inside every interval (N, n), read at the interval's midpoint.

    The grid has points where q'_j = 0 (:func:`contourfeed.path.grid.insert_reversals`), so the
    sign is constant inside an interval; the midpoint reads it away from the roots. With
    ``intervals`` (K,) only those, (K, n).
    """
    if intervals is None:
        mid = 0.5 * (grid.s[:-1] + grid.s[1:])
        segment = grid.segment
    else:
        mid = 0.5 * (grid.s[intervals] + grid.s[intervals + 1])
        segment = grid.segment[intervals]
    dq = evaluate_points(machine, path, mid, segment, source=source)["dq"]
    return np.sign(dq)


#: Intervals per block of :func:`inside_utilisation` (bounded memory on long paths).
INSIDE_BLOCK = 16384


def inside_utilisation(machine: Machine, path: Path, grid: Grid, fractions: FloatArray, v: FloatArray,
                       u: FloatArray, *, source: str | None = None,
                       intervals: IntArray | None = None) -> FloatArray:
    """Largest utilisation (N, F) of a piecewise-linear squared feed at the points ``fractions``
    (F,) of every grid interval (strictly inside), as :class:`LimitChecker` gives it there.

    Parameters
    ----------
    fractions : ndarray (F,)
        Positions inside an interval, in (0, 1).
    v : ndarray (N+1,)
        sd^2 at the grid points, (m/s)^2 (linear in s between them).
    u : ndarray (N,)
        sdd on every interval, m/s^2.
    intervals : ndarray (K,) of int, optional
        Only these intervals: the result is (K, F), row i for interval ``intervals[i]``, the
        same values as their rows of the whole.

    Evaluated in blocks of :data:`INSIDE_BLOCK` intervals: the path dynamics of one block at a
    time, no grid-point terms (a check of the optimum between its grid points on a long path).
    """
    s = grid.s
    which = np.arange(grid.n_intervals) if intervals is None else np.asarray(intervals, dtype=np.int64)
    frac = np.asarray(fractions, dtype=float).reshape(-1)
    signs = interval_signs(machine, path, grid, source=source, intervals=which)
    checker = LimitChecker.__new__(LimitChecker)  # only what terms() and the kernel need
    checker.machine, checker.path, checker.grid, checker.source = machine, path, grid, source
    checker.feeds = path.segment_feeds
    checker._limit_args = _limit_arguments(machine)
    out = np.empty((which.size, frac.size))
    for i0 in range(0, which.size, INSIDE_BLOCK):
        i1 = min(which.size, i0 + INSIDE_BLOCK)
        k = np.repeat(which[i0:i1], frac.size)
        at = np.tile(frac, i1 - i0)
        h = s[k + 1] - s[k]
        # the block's signs, indexed by position in the block (terms() reads signs[interval])
        checker.signs = signs[i0:i1]
        local = np.repeat(np.arange(i1 - i0), frac.size)
        terms = checker.terms(s[k] + h * at, local, segment=grid.segment[k])
        store = _Store.of(terms)
        rows = np.arange(k.size, dtype=np.int64)
        out[i0:i1] = checker._kernel(store, rows, np.full(k.size, -1, dtype=np.int64),
                                     v[k] + (v[k + 1] - v[k]) * at, u[k]).reshape(i1 - i0, frac.size)
    return out


def _limit_arguments(machine: Machine) -> tuple[FloatArray, ...]:
    """The machine's limits and friction in the kernel's argument order."""
    limits, friction = machine.limits, machine.friction
    n = len(machine.actuator_names)
    return (np.ascontiguousarray(limits.speed, dtype=float).reshape(n),
            np.ascontiguousarray(limits.force, dtype=float).reshape(n),
            np.empty(0) if limits.acceleration is None
            else np.ascontiguousarray(limits.acceleration, dtype=float).reshape(n),
            np.ascontiguousarray(np.broadcast_to(friction.viscous, (n,)), dtype=float),
            np.ascontiguousarray(np.broadcast_to(friction.coulomb, (n,)), dtype=float))


class LimitChecker:
    """``check(s, v, u) -> utilisation`` (M,) on a path's grid (see the module notes).

    Parameters
    ----------
    machine : Machine
    path : Path
    grid : Grid
        The solver's grid (intervals inside one segment, reversal points included).
    samples_per_interval : int
        The fit's dense sample per interval (:class:`contourfeed.output.fit.FitOptions`); those
        positions are precomputed.
    source : str, optional
        Program file, for error messages.
    signs : ndarray (N, n), optional
        Coulomb sign per interval (default :func:`interval_signs`).
    preload : bool
        Evaluate the dense samples of every interval now (default). Without, only those of the
        intervals :meth:`load` names are kept at a time (the fit loads its chunk's), so memory
        stays bounded on long paths and workers evaluate their own chunks.
    """

    def __init__(self, machine: Machine, path: Path, grid: Grid, *, samples_per_interval: int = 20,
                 source: str | None = None, signs: FloatArray | None = None, preload: bool = True) -> None:
        self.machine, self.path, self.grid, self.source = machine, path, grid, source
        self.signs = interval_signs(machine, path, grid, source=source) if signs is None else np.asarray(signs)
        self.feeds = path.segment_feeds
        s = grid.s
        n_int = grid.n_intervals
        ns = int(samples_per_interval)
        frac = (np.arange(ns) + 0.5) / ns
        h = np.diff(s)
        sub = (s[:-1, None] + h[:, None] * frac[None, :]).ravel()
        # grid points with the interval to their right (0..N-1) and to their left (1..N)
        node_s = np.concatenate([s[:-1], s[1:]])
        node_interval = np.concatenate([np.arange(n_int), np.arange(n_int)])
        self._node_terms = self.terms(node_s, node_interval)
        self._sub_s = sub
        self._ns = ns
        order = np.argsort(sub, kind="stable")
        self._sub_sorted = sub[order]
        self._sub_order = order
        self._sub_base = node_s.size
        # one store of the precomputed terms: the 2N grid-point rows, then the sub-samples of
        # the loaded intervals [_window[0], _window[1])
        self._window = (0, 0)
        self._store = _Store.of(self._node_terms)
        self._rows = self._store  # the grid-point rows with room for a window's samples after them
        if preload:
            self._load_intervals(0, n_int)
        # samples evaluated on demand (gap points, probes), kept while they are asked again
        self._extra = _Extra()
        self._no_extra: tuple[FloatArray, ...] | None = None  # kernel_view's terms when none are kept
        self._limit_args = _limit_arguments(machine)
        self.evaluations = 0

    def load(self, s0: float, s1: float) -> None:
        """Keep the dense samples of the grid intervals that meet [s0, s1] (m) evaluated, in
        place of those kept before (samples elsewhere are evaluated on demand)."""
        s = self.grid.s
        n_int = self.grid.n_intervals
        k0 = int(np.clip(np.searchsorted(s, s0, side="right") - 1, 0, n_int))
        k1 = int(np.clip(np.searchsorted(s, s1, side="left"), k0, n_int))
        if (k0, k1) != self._window:
            self._load_intervals(k0, k1)

    def _load_intervals(self, k0: int, k1: int) -> None:
        ns = self._ns
        sub = self._sub_s[k0 * ns : k1 * ns]
        window = _Store.of(self.terms(sub, np.repeat(np.arange(k0, k1), ns)))
        base, size = self._sub_base, sub.size
        if self._rows.arrays[0].shape[0] < base + size:
            # room for twice this window: the grid-point rows are copied once, not per window
            nodes = self._node_terms
            room = size if k1 - k0 == self.grid.n_intervals else 2 * size  # all of them: exactly
            self._rows = _Store.of(nodes, _Store.empty_like(window, room))
        for rows, values in zip(self._rows.arrays, window.arrays):
            rows[base : base + size] = values
        self._store = _Store(tuple(rows[: base + size] for rows in self._rows.arrays))
        self._window = (k0, k1)

    def terms(self, s: FloatArray, interval: IntArray, *, segment: IntArray | None = None) -> LimitTerms:
        """The path dynamics at s (K,), each with the geometry and sign of ``interval`` (K,)
        (``segment`` (K,): the segments, when ``interval`` indexes the signs only)."""
        s = np.asarray(s, dtype=float)
        interval = np.asarray(interval, dtype=np.int64)
        segment = self.grid.segment[interval] if segment is None else np.asarray(segment, dtype=np.int64)
        values = evaluate_points(self.machine, self.path, s, segment, source=self.source)
        return LimitTerms(values["dq"], values["ddq"], values["m"], values["b"], values["g"],
                          self.signs[interval], self.feeds[segment])

    def _max(self, terms: LimitTerms, v: FloatArray, u: FloatArray) -> FloatArray:
        """Largest utilisation per sample of ``terms`` (numpy; the reference of the kernel)."""
        parts = terms.utilisation(self.machine, v, u)
        out = parts.pop("tool_feed").copy()
        for value in parts.values():
            np.maximum(out, value.max(axis=1), out=out)
        return out

    def _kernel(self, store: _Store, first: IntArray, second: IntArray, v: FloatArray, u: FloatArray) -> FloatArray:
        out = np.empty(first.size)
        return max_utilisation(first, second, v, u, *store.arrays, *self._limit_args, out)

    def prefetch(self, s: FloatArray) -> None:
        """Evaluate the path dynamics at samples s (K,) that later calls will ask for, in one
        batch (the fit's gap points of many parts at once); off-grid samples only."""
        s = np.asarray(s, dtype=float).reshape(-1)
        grid_s = self.grid.s
        k = np.searchsorted(grid_s, s)
        on_node = (k <= self.grid.n_intervals) & (grid_s[np.minimum(k, self.grid.n_intervals)] == s)
        j = np.clip(np.searchsorted(self._sub_sorted, s), 0, self._sub_sorted.size - 1)
        index = self._sub_order[j] - self._window[0] * self._ns
        loaded = (self._sub_sorted[j] == s) & (index >= 0) & (index < (self._window[1] - self._window[0]) * self._ns)
        rest = s[~on_node & ~loaded]
        if rest.size:
            self._extra.add(self, rest)

    def kernel_view(self) -> tuple:  # type: ignore[type-arg]
        """What a compiled caller needs to locate and check samples as :meth:`bind` does
        (:func:`contourfeed.output.fit_round_kernel.fit_rounds`): the loaded window (start and
        count of its sub-samples), the store's base row, the sorted sub-samples and their
        order, the samples kept from on-demand evaluation (sorted keys, their rows), the stored
        terms, the kept terms and the machine's limits. Arrays are the checker's own: read only."""
        k0, k1 = self._window
        extra = self._extra
        if extra.store is None:
            if self._no_extra is None:
                self._no_extra = tuple(np.empty((0,) + a.shape[1:]) for a in self._store.arrays)
            kept = self._no_extra
        else:
            kept = extra.store.arrays
        return (k0 * self._ns, (k1 - k0) * self._ns, self._sub_base, self._sub_sorted, self._sub_order,
                extra.s, extra.row, self._store.arrays, kept, self._limit_args)

    def forget(self) -> None:
        """Drop the samples evaluated on demand (the precomputed ones stay): the fit does so at
        the start of every chunk, so that a chunk's result does not depend on the batches
        evaluated before it."""
        self._extra = _Extra()

    #: :func:`contourfeed.output.fit.fit_feed` passes the side of grid points (see there).
    accepts_side = True

    def __call__(self, s: FloatArray, v: FloatArray, u: FloatArray, side: NDArray[np.int_] | None = None) -> FloatArray:
        """Largest utilisation (M,) at s (M,) with sd^2 = v (M,) and sdd = u (M,).

        ``side`` (M,): +1 a grid point as the start of the interval to its right, -1 as the end
        of the interval to its left, 0 (default) the larger of both.
        """
        return self.bind(s, side)(v, u)

    def bind(self, s: FloatArray, side: NDArray[np.int_] | None = None) -> Callable[[FloatArray, FloatArray], FloatArray]:
        """``check(v, u)`` at fixed samples s (M,) (and ``side``, see :meth:`__call__`): the
        samples are located (and evaluated where new) once, each call only computes the
        utilisation. The fit checks the same samples with many (v, u)."""
        s = np.ascontiguousarray(s, dtype=float).reshape(-1)
        size = s.size
        first = np.zeros(size, dtype=np.int64)
        second = np.empty(size, dtype=np.int64)
        stored = np.empty(size, dtype=np.bool_)
        # grid points: both neighbouring intervals (node rows 0..N-1 start interval k, N..2N-1
        # end interval k - N); precomputed sub-samples of the loaded window; the rest is missed
        sides = np.zeros(0, dtype=np.int64) if side is None else np.ascontiguousarray(side, dtype=np.int64).reshape(-1)
        k0, k1 = self._window
        locate_samples(s, sides, self.grid.s, self._sub_sorted, self._sub_order, k0 * self._ns, (k1 - k0) * self._ns,
                       self._sub_base, first, second, stored)
        miss = np.flatnonzero(~stored)
        at = np.flatnonzero(stored)
        store, kernel = self._store, self._kernel

        def prepared(v: FloatArray) -> FloatArray:
            return np.asarray(v, dtype=float).reshape(-1)

        if at.size == size:
            def check_all(v: FloatArray, u: FloatArray) -> FloatArray:
                self.evaluations += size
                return kernel(store, first, second, prepared(v), prepared(u))
            return check_all
        first_at, second_at = first[at], second[at]
        extra_store, extra_rows = self._extra.rows(self, s[miss]) if miss.size else (None, None)
        no_second = np.full(miss.size, -1, dtype=np.int64)

        def check_mixed(v: FloatArray, u: FloatArray) -> FloatArray:
            self.evaluations += size
            v, u = prepared(v), prepared(u)
            if at.size == 0:  # all on demand (the fit's gap points)
                return kernel(extra_store, extra_rows, no_second, v, u)
            out = np.empty(size)
            out[at] = kernel(store, first_at, second_at, v[at], u[at])
            if miss.size:
                out[miss] = kernel(extra_store, extra_rows, no_second, v[miss], u[miss])
            return out
        return check_mixed


@dataclass(frozen=True)
class _Store:
    """Terms of many samples as contiguous arrays, in the kernel's argument order."""

    arrays: tuple[FloatArray, ...]  # dq, ddq, m, b, g, sign, feed

    @classmethod
    def of(cls, *terms: LimitTerms | _Store) -> _Store:
        names = ("dq", "ddq", "m", "b", "g", "sign", "feed")
        return cls(tuple(np.ascontiguousarray(np.concatenate([t.arrays[i] if isinstance(t, _Store) else getattr(t, name)
                                                              for t in terms]), dtype=float)
                         for i, name in enumerate(names)))

    @classmethod
    def empty_like(cls, store: _Store, rows: int) -> _Store:
        """A store of ``rows`` uninitialised rows shaped as ``store``'s."""
        return cls(tuple(np.empty((rows,) + a.shape[1:]) for a in store.arrays))


class _Extra:
    """The terms of samples off the precomputed ones, kept for the next calls (the fit asks for
    the same gap points with the optimum's and with the fitted feed, and again each round);
    at most ``capacity`` samples (then the oldest half is forgotten). A sample's interval
    follows from s, so s alone is the key."""

    capacity = 4096

    def __init__(self) -> None:
        self.s = np.empty(0)  # sorted keys
        self.row = np.empty(0, dtype=np.int64)  # row in the store of each key
        self.store: _Store | None = None
        self.stored_s = np.empty(0)  # s of each store row, in insertion order

    def rows(self, checker: LimitChecker, s: FloatArray) -> tuple[_Store, IntArray]:
        """The store and the rows of the samples s (evaluated now where not kept)."""
        if self.s.size:  # the common case: every sample kept (prefetched): one search
            j = np.searchsorted(self.s, s)
            jc = np.minimum(j, self.s.size - 1)
            if np.array_equal(self.s[jc], s):
                assert self.store is not None
                return self.store, self.row[jc]
        self.add(checker, s)
        assert self.store is not None
        return self.store, self.row[np.searchsorted(self.s, s)]

    def add(self, checker: LimitChecker, s: FloatArray) -> None:
        """Evaluate and keep the samples of s not kept yet (in one batch)."""
        new = s
        if self.s.size:
            j = np.clip(np.searchsorted(self.s, s), 0, self.s.size - 1)
            found = self.s[j] == s
            if np.all(found):
                return
            new = s[~found]
        new = np.unique(new)
        grid = checker.grid
        interval = np.clip(np.searchsorted(grid.s, new, side="right") - 1, 0, grid.n_intervals - 1)
        fresh = _Store.of(checker.terms(new, interval))
        self.capacity = max(self.capacity, 3 * new.size)
        if self.store is None or self.stored_s.size + new.size > self.capacity:
            keep = 0 if self.store is None else max(0, min(self.stored_s.size, self.capacity // 2 - new.size))
            old = None if keep == 0 else _Store(tuple(a[a.shape[0] - keep:] for a in self.store.arrays))
            old_s = self.stored_s[self.stored_s.size - keep:]
        else:
            old, old_s = self.store, self.stored_s
        self.store = fresh if old is None else _Store(tuple(np.concatenate([a, b]) for a, b in zip(old.arrays, fresh.arrays)))
        self.stored_s = np.concatenate([old_s, new])
        order = np.argsort(self.stored_s, kind="stable")
        self.s, self.row = self.stored_s[order], order
