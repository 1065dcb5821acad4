"""Piecewise polynomial squared feed: evaluation, time integral with stops, restriction."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from contourfeed.errors import FeedProfileError
from contourfeed.execution.feedpoly import PiecewiseFeed, polyval_sigma, restrict


def test_durations_closed_forms() -> None:
    # constant acceleration from a stop: L = A t^2 / 2, P = 2 A L sigma
    A, L = 3.0, 0.2
    feed = PiecewiseFeed([0.0, L], [[0.0, 2 * A * L, 0.0, 0.0, 0.0, 0.0]])
    assert feed.duration() == pytest.approx(np.sqrt(2 * L / A), rel=1e-14)
    # the same as a quintic (coefficients not exactly zero, so the quadrature path is taken):
    # P = 2 A L sigma + tiny sigma^5 changes the time by a computable amount
    eps = 1e-9
    feed = PiecewiseFeed([0.0, L], [[0.0, 2 * A * L, 0.0, 0.0, 0.0, eps]])
    expected, _ = quad(lambda x: L / np.sqrt(2 * A * L * x + eps * x**5), 0, 1, limit=200)
    assert feed.duration() == pytest.approx(expected, rel=1e-9)
    # stops at both ends: P = 4 v sigma (1 - sigma) -> time L pi / (2 sqrt(v))
    v = 0.04
    feed = PiecewiseFeed([0.0, L], [[0.0, 4 * v, -4 * v]])
    assert feed.duration() == pytest.approx(L * np.pi / (2 * np.sqrt(v)), rel=1e-10)


def test_random_quintics_against_quad() -> None:
    rng = np.random.default_rng(3)
    for _ in range(10):
        roots = rng.uniform(1.2, 3.0, 4) * rng.choice([-1, 1], 4)
        c = np.polynomial.polynomial.polyfromroots(roots) * rng.uniform(0.1, 2.0)
        c = c if polyval_sigma(c, np.float64(0.5)) > 0 else -c
        c = np.concatenate([[0.0], c])  # a stop at sigma = 0, no other root in [0, 1]
        if polyval_sigma(c, np.float64(0.5)) <= 0:
            c = -c
        L = rng.uniform(0.01, 0.5)
        feed = PiecewiseFeed([1.0, 1.0 + L], [c])
        exact, _ = quad(lambda x: L / np.sqrt(polyval_sigma(c, np.float64(x))), 0, 1, limit=400)
        assert feed.duration() == pytest.approx(exact, rel=1e-8)


def test_stalling_part_has_infinite_duration() -> None:
    feed = PiecewiseFeed([0.0, 1.0], [[0.01, -0.04, 0.0]])  # negative beyond sigma = 0.25
    assert feed.duration() == np.inf
    # touching zero inside (a double root: the time integral diverges like a logarithm)
    feed = PiecewiseFeed([0.0, 1.0, 2.0], [[0.0, 0.04, 0.0], [0.04, -0.16, 0.16]])
    np.testing.assert_array_equal(feed.stalls(), [False, True])
    assert np.isinf(feed.part_durations()[1]) and np.isfinite(feed.part_durations()[0])
    # a stop at the start that does not accelerate stalls; a stop at the end with P'(1) < 0 is fine
    feed = PiecewiseFeed([0.0, 1.0, 2.0], [[0.0, 0.0, 0.01], [0.01, 0.0, -0.01]])
    np.testing.assert_array_equal(feed.stalls(), [True, False])


def test_restrict_is_exact_composition() -> None:
    rng = np.random.default_rng(0)
    c = rng.normal(size=6)
    q = restrict(c, 0.3, 0.55)
    tau = np.linspace(0, 1, 11)
    np.testing.assert_allclose(polyval_sigma(q, tau), polyval_sigma(c, 0.3 + 0.25 * tau), rtol=1e-13, atol=1e-15)


def test_evaluate_one_sided_at_breaks() -> None:
    feed = PiecewiseFeed([0.0, 1.0, 3.0], [[0.0, 2.0], [2.0, -2.0]])
    value, derivative = feed.evaluate([1.0, 1.0], part=[0, 1])
    np.testing.assert_allclose(value, [2.0, 2.0])
    np.testing.assert_allclose(derivative, [2.0, -1.0])
    value, derivative = feed.evaluate([1.0])  # a break belongs to the part starting there
    assert derivative[0] == -1.0


@pytest.mark.parametrize(
    ("breaks", "coefficients", "message"),
    [
        ([0.0, 1.0, 1.0], [[1.0], [1.0]], "increase strictly"),
        ([0.0, 1.0], [[1.0], [1.0]], "shape"),
        ([0.0, np.nan], [[1.0]], "finite"),
        ([0.0], [[1.0]], "at least 2"),
    ],
)
def test_bad_feeds(breaks, coefficients, message) -> None:
    with pytest.raises(FeedProfileError, match=message):
        PiecewiseFeed(breaks, coefficients)


def test_a_start_from_rest_with_a_small_slope_is_not_a_stall() -> None:
    """P = a sigma + b sigma^2 with a << b (the fit under jerk limits leaves a stop with a tiny
    acceleration): finite, the closed-form time, in the scalar and the vectorised code."""
    from contourfeed.execution.feedpoly import PiecewiseFeed, part_duration

    a, b, length = 1.5e-8, 5.4e-6, 2e-6
    c = np.array([0.0, a, b, 0.0, 0.0, 0.0])
    exact = length * 2.0 / np.sqrt(b) * np.arcsinh(np.sqrt(b / a))  # int_0^1 dsigma / sqrt(a sigma + b sigma^2)
    assert part_duration(c, length) == pytest.approx(exact, rel=1e-3)
    feed = PiecewiseFeed(np.array([0.0, length]), c[None])
    assert not feed.stalls()[0]
    # a genuine stall stays one: a double root inside, and a start that does not accelerate
    assert PiecewiseFeed(np.array([0.0, 1.0]), np.array([[0.25, -1.0, 1.0, 0, 0, 0]])).stalls()[0]
    assert PiecewiseFeed(np.array([0.0, 1.0]), np.array([[0.0, 0.0, 1.0, 0, 0, 0]])).stalls()[0]


def test_restrict_rows_is_restrict_row_by_row() -> None:
    """The writer's chords restrict the polynomials of many parts to many sub-intervals at once:
    every row equals restrict() to the last bit (including d**k as Python's pow rounds it)."""
    from contourfeed.execution.feedpoly import restrict, restrict_rows

    rng = np.random.default_rng(8)
    for i in range(400):
        c = rng.normal(size=(4, 6)) * 10.0 ** rng.uniform(-3, 8, (4, 6))
        which = rng.integers(0, 4, 30)
        ab = np.sort(rng.uniform(0, 1, (30, 2)), axis=1)
        if i % 3 == 0:
            ab[:, 0] = 0.0
        many = restrict_rows(c[which], ab[:, 0], ab[:, 1])
        assert np.array_equal(many, np.array([restrict(c[w], float(a), float(b)) for w, (a, b) in zip(which, ab)]))
