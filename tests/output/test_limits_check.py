"""The fit's limit check against the solver's own constraint rows at the grid points.

The checker evaluates the path dynamics itself (``evaluate_points`` at s, its own utilisation
formula, the interval's friction sign); the rows come from ``interval_terms`` and
``program_rows``. At every grid point, one-sided with each interval, both must give the same
utilisation: |a u + b v + c sqrt(v) + d| / upper for the force rows, sqrt(v / upper) for the
folded feed/speed row.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import REPO


@pytest.fixture(scope="module")
def feed():  # noqa: ANN201
    from contourfeed.planning.optimize import optimize_program
    from contourfeed.output.program_fit import fit_program_feed

    return fit_program_feed(optimize_program(REPO / "examples" / "paper_path.ngc").raise_for_status())


def _row_utilisation(rows, v: np.ndarray, u: np.ndarray, end: int) -> np.ndarray:  # noqa: ANN001
    a, b, c, d = (getattr(rows, name)[:, end, :] for name in ("a", "b", "c", "d"))
    upper = rows.upper[:, end, :]
    value = a * u[:, None] + b * v[:, None] + c * np.sqrt(v)[:, None] + d
    util = np.abs(value) / upper
    feed_row = [k for k, name in enumerate(rows.names) if name == "feed_or_speed"]
    for k in feed_row:  # v <= upper, written as b v <= upper with b = 1
        util[:, k] = np.sqrt(v / upper[:, k])
    return util.max(axis=1)


@pytest.mark.parametrize("seed", [0, 1])
def test_checker_equals_the_rows_at_grid_points(feed, seed: int) -> None:  # noqa: ANN001
    from contourfeed.dynamics.intervals import interval_terms
    from contourfeed.planning.rows import program_rows

    result = feed.result
    grid, path = result.grid, result.path
    terms = interval_terms(result.machine, path, grid)
    feeds = np.array([np.inf if seg.feed is None else seg.feed for seg in path.segments])[grid.segment]
    rows = program_rows(result.machine, terms, feeds)
    rng = np.random.default_rng(seed)
    n = grid.n_intervals
    # random states, not only the optimum's: v up to twice the optimum, u of either sign
    v_opt = result.profile.sd ** 2
    v = rng.uniform(0.0, 2.0, n) * np.maximum(v_opt[:-1], 1e-4)
    u = rng.normal(0.0, 20.0, n)
    check = feed.checker
    start = check(grid.s[:-1], v, u, side=np.ones(n, dtype=int))
    end = check(grid.s[1:], v, u, side=-np.ones(n, dtype=int))
    assert start == pytest.approx(_row_utilisation(rows, v, u, 0), rel=1e-9, abs=1e-12)
    assert end == pytest.approx(_row_utilisation(rows, v, u, 1), rel=1e-9, abs=1e-12)


def test_compiled_utilisation_is_the_numpy_one_to_the_last_bit(feed) -> None:  # noqa: ANN001
    """The kernel of LimitChecker against LimitTerms.utilisation on the same terms, and a bound
    check against a fresh call (grid points one- and two-sided, sub-samples, new samples)."""
    from contourfeed.output.limits_check import LimitTerms

    checker = feed.checker
    store = checker._store
    terms = LimitTerms(*store.arrays)
    rng = np.random.default_rng(7)
    rows = rng.integers(0, store.arrays[0].shape[0], 5000)
    v = rng.uniform(-1e-3, 0.05, rows.size)
    v[::50] = 0.0
    u = rng.normal(0.0, 5.0, rows.size)
    want = checker._max(terms.take(rows), v, u)
    got = checker._kernel(store, rows, np.full(rows.size, -1), v, u)
    assert np.array_equal(got, want)
    grid = checker.grid
    k = rng.integers(0, grid.n_intervals, 200)
    s = np.concatenate([grid.s[k], checker._sub_s[rng.integers(0, checker._sub_s.size, 200)],
                        grid.s[k] + rng.uniform(0, 1, k.size) * (grid.s[k + 1] - grid.s[k])])
    side = rng.integers(-1, 2, s.size)
    bound = checker.bind(s, side)
    for _ in range(3):
        v = rng.uniform(0.0, 0.05, s.size)
        u = rng.normal(0.0, 5.0, s.size)
        assert np.array_equal(bound(v, u), checker(s, v, u, side=side))


def test_loaded_window_gives_the_preloaded_values(feed) -> None:  # noqa: ANN001
    """A checker without preload keeps only the dense samples of the intervals it loads: inside,
    outside and across the window, and after loading another one, every utilisation is the
    preloaded checker's to the last bit (samples off the window are evaluated on demand)."""
    from contourfeed.output.limits_check import LimitChecker

    result = feed.result
    grid = result.grid
    args = (result.machine, result.path, grid)
    full = LimitChecker(*args, signs=feed.checker.signs)
    lazy = LimitChecker(*args, signs=feed.checker.signs, preload=False)
    ns = 20
    h = np.diff(grid.s)
    dense = (grid.s[:-1, None] + h[:, None] * ((np.arange(ns) + 0.5) / ns)[None, :]).ravel()
    rng = np.random.default_rng(4)
    samples = np.concatenate([dense, grid.s, rng.uniform(grid.s[0], grid.s[-1], 200)])
    v = rng.uniform(0.0, 0.05, samples.size)
    u = rng.uniform(-5.0, 5.0, samples.size)
    expected = full(samples, v, u)
    n = grid.n_intervals
    for k0, k1 in ((0, n // 3), (n // 3, n), (n // 2, n // 2 + 1)):
        lazy.load(float(grid.s[k0]), float(grid.s[k1]))
        assert lazy._window[1] - lazy._window[0] <= k1 - k0 + 1
        assert np.array_equal(lazy(samples, v, u), expected)


def test_min_boundary_feeds_is_the_scalar_one(feed) -> None:  # noqa: ANN001
    rng = np.random.default_rng(6)
    s = feed.result.grid.s
    a = rng.uniform(s[0], s[-1], 300)
    b = np.minimum(a + rng.uniform(0, 0.3 * (s[-1] - s[0]), 300), s[-1])
    a[:5], b[:5] = s[3], s[3]  # on a grid point, of zero width
    got = feed.min_boundary_feeds(a, b)
    assert got.tolist() == [feed.min_boundary_feed(float(x), float(y)) for x, y in zip(a, b)]
