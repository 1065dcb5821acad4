"""The fast fit (compiled kernels, batched dynamics) against the previous per-part code.

``reference_fit.py`` is the fit as it was before issue 16 (numpy per part and per round). On
seeded problems, with their checkers and with the machine model's :class:`LimitChecker`, the
package's :func:`fit_feed` gives the same parts: breaks, coefficients, times and utilisations
to the last bit. So do the single-part helpers it now uses.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference_feedpoly
import reference_fit
from fit_reference import acceleration_problem, force_problem

from contourfeed.execution import feedpoly
from contourfeed.output import fit as fast_fit


def assert_same_fit(new, old) -> None:  # noqa: ANN001
    assert len(new.parts) == len(old.parts)
    assert np.array_equal(new.breaks, old.breaks)
    assert np.array_equal(new.coefficients, old.coefficients)
    assert [p.time for p in new.parts] == [p.time for p in old.parts]
    assert [p.time_optimal for p in new.parts] == [p.time_optimal for p in old.parts]
    assert np.array_equal([p.max_utilization for p in new.parts], [p.max_utilization for p in old.parts], equal_nan=True)
    assert [p.block for p in new.parts] == [p.block for p in old.parts]
    assert new.duration == old.duration
    assert new.duration_optimal == old.duration_optimal


def assert_close_fit(new, old) -> None:  # noqa: ANN001
    """The same parts (breaks, blocks, the optimum's time per part) with numbers equal up to
    rounding amplified by a part's active QP rows. Measured on the rasters of
    tests/fit/test_fit_round_kernel.py (compiled rounds against the Python rounds), and with
    the fit's weight exponent changed from -1.5 to -1.45 in the compiled rounds only:

    - coefficients, relative to each part's largest: 9.0e-9 (changed weight: 6.0e-4), bound 1e-7;
    - part times, relative: 8.6e-12 (6.0e-7), bound 1e-10;
    - part utilisations: 1.4e-10 (6.7e-7), bound 1e-8;
    - the fit's duration, relative: 2.9e-13 (4.6e-9), bound 1e-11.
    """
    assert len(new.parts) == len(old.parts)
    assert np.array_equal(new.breaks, old.breaks)
    assert [p.block for p in new.parts] == [p.block for p in old.parts]
    assert [p.time_optimal for p in new.parts] == [p.time_optimal for p in old.parts]
    scale = np.abs(old.coefficients).max(axis=1, keepdims=True)
    assert np.all(np.abs(new.coefficients - old.coefficients) <= 1e-7 * scale)
    assert np.allclose([p.time for p in new.parts], [p.time for p in old.parts], rtol=1e-10, atol=0.0)
    assert np.allclose([p.max_utilization for p in new.parts], [p.max_utilization for p in old.parts],
                       rtol=0.0, atol=1e-8)
    assert new.duration == pytest.approx(old.duration, rel=1e-11)


@pytest.mark.parametrize("seed", range(6))
def test_acceleration_problems_as_before(seed: int) -> None:
    p = acceleration_problem(seed, n=200)
    blocks = np.array([0, 37, 120, 200])
    new = fast_fit.fit_feed(p.s, p.v, p.check, boundary=p.boundary, blocks=blocks)
    old = reference_fit.fit_feed(p.s, p.v, p.check, boundary=p.boundary, blocks=blocks)
    assert_same_fit(new, old)


@pytest.mark.parametrize("seed", range(6))
def test_force_problems_as_before(seed: int) -> None:
    p = force_problem(seed, n=150)
    new = fast_fit.fit_feed(p.s, p.v, p.check, boundary=p.boundary)
    old = reference_fit.fit_feed(p.s, p.v, p.check, boundary=p.boundary)
    assert_same_fit(new, old)


def test_without_checker_as_before() -> None:
    p = acceleration_problem(11, n=120)
    assert_same_fit(fast_fit.fit_feed(p.s, p.v), reference_fit.fit_feed(p.s, p.v))


def test_single_part_duration_and_horner_as_before() -> None:
    rng = np.random.default_rng(3)
    for i in range(3000):
        c = rng.normal(size=6) * 10.0 ** rng.uniform(-6, 0, 6)
        if i % 4 == 0:
            c[0], c[1] = 0.0, abs(c[1])
        if i % 4 == 1:
            c[2:] = 0.0
        if i % 4 == 2:
            c = np.abs(c)
        length = 10 ** rng.uniform(-5, -2)
        old = reference_feedpoly.PiecewiseFeed(np.array([0.0, length]), c[None]).part_durations()[0]
        assert feedpoly.part_duration(c, length) == old or (np.isinf(old) and np.isinf(feedpoly.part_duration(c, length)))
        x = rng.uniform(0, 1, 7)
        assert np.array_equal(feedpoly.polyval_sigma(c, x), reference_feedpoly.polyval_sigma(c, x))
        assert feedpoly.polyval_sigma(c, np.float64(x[0])) == reference_feedpoly.polyval_sigma(c, np.float64(x[0]))
    many = rng.normal(size=(50, 6))
    x = rng.uniform(0, 1, (50, 9))
    assert np.array_equal(feedpoly.polyval_sigma(many[:, None, :], x), reference_feedpoly.polyval_sigma(many[:, None, :], x))


def reference_program_fit(feed):  # noqa: ANN001, ANN201
    """The per-part reference fit of a ProgramFeed's optimum, with a fresh checker of the same
    machine, path, grid and Coulomb signs and the same step-1 boundary and block boundaries."""
    result = feed.result
    grid = result.grid
    check = type(feed.checker)(result.machine, result.path, grid, signs=feed.checker.signs)
    bnd = np.empty(grid.s.size)
    bf = feed.boundary_feed
    bnd[:-1] = bf[:, 0]
    bnd[-1] = bf[-1, 1]
    bnd[1:-1] = np.minimum(bnd[1:-1], bf[:-1, 1])
    return reference_fit.fit_feed(grid.s, result.profile.sd ** 2, check, boundary=np.minimum(bnd, 1e150) ** 2,
                                  blocks=np.asarray(grid.segment_start, dtype=np.int64))


RASTER = """G21 G90 G64 P0.01
G0 X-20 Y-5 Z2
G1 Z-1 F3000
G1 X-19.7 Y-5 Z-1.05 F6000
G1 X-19.3 Y-5 Z-1.12
G1 X-19.0 Y-5 Z-1.10
G1 X-18.6 Y-5 Z-1.02
G1 X-18.6 Y-4.7 Z-1.00
G1 X-19.0 Y-4.7 Z-1.08
G1 X-19.4 Y-4.7 Z-1.15
G1 X-19.8 Y-4.7 Z-1.11
G0 Z2
M2
"""


@pytest.fixture(scope="module")
def raster_result():  # noqa: ANN201
    from contourfeed.nc import interpret
    from contourfeed.planning.optimize import optimize_program

    return optimize_program(interpret(RASTER)).raise_for_status()


def test_machine_checker_as_before(raster_result) -> None:  # noqa: ANN001
    """The fit of a small raster with the Hexaglide's limit check, every part in the Python
    rounds: the same parts as the per-part reference with the same checker (gap points
    prefetched in batches or not), to the last bit."""
    from contourfeed.output.program_fit import fit_program_feed

    new = fit_program_feed(raster_result, fast_fit.FitOptions(compiled_round=False))
    assert_same_fit(new.fit, reference_program_fit(new))


def test_restrict_as_before() -> None:
    rng = np.random.default_rng(5)
    for _ in range(2000):
        c = rng.normal(size=6) * 10.0 ** rng.uniform(-6, 2, 6)
        a, b = np.sort(rng.uniform(0, 1, 2))
        for sa, sb in ((a, b), (float(a), float(b)), (0.0, float(b))):
            assert np.array_equal(feedpoly.restrict(c, sa, sb), reference_feedpoly.restrict(c, sa, sb))


def test_fit_progress_rises_to_one_and_changes_nothing() -> None:
    p = acceleration_problem(2, n=200)
    seen: list[float] = []
    with_progress = fast_fit.fit_feed(p.s, p.v, p.check, boundary=p.boundary, progress=seen.append)
    plain = fast_fit.fit_feed(p.s, p.v, p.check, boundary=p.boundary)
    assert seen and seen[-1] == 1.0 and all(0.0 <= a <= b <= 1.0 for a, b in zip(seen, seen[1:]))
    assert np.array_equal(with_progress.coefficients, plain.coefficients)


@pytest.mark.parametrize("seed", range(4))
def test_many_part_durations_and_stalls_as_before(seed: int) -> None:
    """PiecewiseFeed.part_durations and stalls (compiled per part, numpy's pairwise sum) against
    the numpy reference, to the last bit: random parts with stops at the start, linear parts,
    positive parts and parts that end at zero."""
    rng = np.random.default_rng(seed)
    k = 2500
    c = rng.normal(size=(k, 6)) * 10.0 ** rng.uniform(-6, 0, (k, 6))
    kind = rng.integers(0, 5, k)
    c[kind == 0, 0] = 0.0
    c[kind == 0, 1] = np.abs(c[kind == 0, 1])
    c[kind == 1, 2:] = 0.0
    c[kind == 2] = np.abs(c[kind == 2])
    c[kind == 3, -1] = -c[kind == 3, :-1].sum(axis=1)
    breaks = np.concatenate([[0.0], np.cumsum(10 ** rng.uniform(-5, -2, k))])
    new, old = feedpoly.PiecewiseFeed(breaks, c), reference_feedpoly.PiecewiseFeed(breaks, c)
    assert np.array_equal(new.stalls(), old.stalls())
    assert 0 < old.stalls().sum() < k  # both kinds present
    assert np.array_equal(new.part_durations(), old.part_durations())
