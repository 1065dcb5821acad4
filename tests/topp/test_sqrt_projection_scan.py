"""The projection of a stage with viscous (sqrt) terms searches its first and its last
admissible scan point from each side; it must give bitwise the pair of the full scan of all 65
points (a geometric scan down from the pure bound, then bisection to machine precision), also
where the admissible speeds are several ranges. The reference below is that full scan."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from contourfeed.topp import ConstraintRows, kernels
from contourfeed.topp.halfplanes import rows_tuple
from contourfeed.topp.kernels.rows import _fold_interval
from contourfeed.topp.kernels.stage import _nonempty, _pure_bound, sqrt_projection

from .problems import random_problem


def _full_scan(al, be, cs, ga, end, which):
    """The projection with every scan point evaluated (the code before the two-sided search)."""
    ub = _pure_bound(al, be, cs, ga, which)
    if not ub < np.inf:
        ub = 1e12
    n_scan = 64
    best_hi = best_lo = -1
    for j in range(n_scan + 1):
        x = 0.0 if j == n_scan else ub * 0.5**j
        if _nonempty(al, be, cs, ga, end, x, which):
            if best_hi < 0:
                best_hi = j
            best_lo = j
    if best_hi < 0:
        return 1.0, -1.0
    x_hi = 0.0 if best_hi == n_scan else ub * 0.5**best_hi
    if best_hi > 0:
        lo, hi = x_hi, ub * 0.5 ** (best_hi - 1)
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                break
            if _nonempty(al, be, cs, ga, end, mid, which):
                lo = mid
            else:
                hi = mid
        x_hi = lo
    if best_lo == n_scan:
        return 0.0, x_hi
    lo = 0.0 if best_lo == n_scan - 1 else ub * 0.5 ** (best_lo + 1)
    hi = ub * 0.5**best_lo
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if _nonempty(al, be, cs, ga, end, mid, which):
            hi = mid
        else:
            lo = mid
    return hi, x_hi


def _stages(rows: ConstraintRows, s: np.ndarray):
    """Every interval's constraint arrays, as the backward pass builds them."""
    rows_t, layout, _ = rows_tuple(rows, fold=False)
    delta = np.diff(s)
    _, b, _, d, lower, upper, bounds = rows_t
    m = 2 * layout[0].size + 4
    for k in range(delta.size):
        _fold_interval(b, d, lower, upper, layout[3], layout[4], k, bounds[k])
        al, be, cs, ga = (np.empty(m) for _ in range(4))
        if kernels.fill_stage(rows_t, layout, delta, k, al, be, cs, ga):
            yield k, al, be, cs, ga, layout[2]


def _assert_same(rows: ConstraintRows, s: np.ndarray) -> tuple[int, int]:
    """Compare every viscous stage of a problem; (stages, stages whose lower end is above 0)."""
    count = above_zero = 0
    for k, al, be, cs, ga, end in _stages(rows, s):
        for which in (0, 1):
            got = sqrt_projection(al, be, cs, ga, end, which)
            want = _full_scan(al, be, cs, ga, end, which)
            assert got == want or (np.isnan(got[0]) and np.isnan(want[0])), (k, which, got, want)
            above_zero += want[0] > 0.0
        count += 1
    return count, above_zero


@pytest.mark.parametrize("seed", range(8))
def test_two_sided_scan_is_the_full_scan_on_viscous_problems(seed: int) -> None:
    s, rows, *_ = random_problem(seed, n=60, viscous=True)
    count, _ = _assert_same(rows, s)
    assert count > 0


@pytest.mark.parametrize("name", ["viscous_unstructured.npz", "viscous_projection.npz"])
def test_two_sided_scan_is_the_full_scan_on_recorded_problems(name: str) -> None:
    """Recorded problems with several ranges of speeds (a projection whose lower end is above
    zero, so the search from x = 0 up must pass empty points first)."""
    data = np.load(Path(__file__).with_name("data") / name)
    rows = ConstraintRows(*(data[k] for k in "abcd"), data["lower"], data["upper"],
                          names=tuple(f"row{i}" for i in range(data["a"].shape[2])))
    count, _ = _assert_same(rows, data["s"])
    assert count > 0


def test_two_sided_scan_with_a_projection_away_from_zero() -> None:
    """A stage whose admissible v start above zero (a lower bound on the feed): both ends are
    bisected, and the search from x = 0 up crosses inadmissible points."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        n = 2
        shape = (n, 2, 2)
        a = rng.uniform(-1, 1, shape) * 1e-3
        b = rng.uniform(-1, 1, shape)
        c = rng.uniform(-1, 1, shape)
        d = rng.uniform(-1, 1, shape)
        lower = np.where(rng.random(shape) < 0.5, -np.inf, rng.uniform(-2, 0, shape))
        upper = rng.uniform(0.5, 3, shape)
        rows = ConstraintRows(a, b, c, d, lower, upper, names=("r0", "r1"))
        _assert_same(rows, np.array([0.0, 0.01, 0.02]))


def test_certificate_ranges_on_a_subset_are_the_full_ones() -> None:
    """The certificate's speed ranges computed only at some grid points (its later rounds) are
    bitwise the full computation's there."""
    from contourfeed.topp.solver import _certificate_ranges

    rng = np.random.default_rng(3)
    n = 500
    delta = rng.uniform(1e-4, 1e-3, n)
    v = rng.uniform(0.0, 0.05, n + 1)
    v[[0, 200, n]] = 0.0  # stops
    top = v * rng.uniform(1.0, 1.0 + 1e-4, n + 1)  # close bounds: ranges well above 0
    full = _certificate_ranges(delta, v, top)
    at = np.sort(rng.choice(n + 1, size=60, replace=False))
    part = _certificate_ranges(delta, v, top, at)
    np.testing.assert_array_equal(part[at], full[at])
    assert np.any(full[at] > 0.0)
    rest = np.setdiff1d(np.arange(n + 1), at)
    assert np.all(part[rest] == 0.0)
