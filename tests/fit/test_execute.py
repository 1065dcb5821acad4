"""The servo-rate executor against closed forms: ramps, trapezoids, triangles, a stop inside."""

from __future__ import annotations

import numpy as np
import pytest
from fit_reference import acceleration_problem, force_problem

from contourfeed.errors import FeedProfileError
from contourfeed.execution.interpolator import execute
from contourfeed.execution.feedpoly import PiecewiseFeed
from contourfeed.output.fit import fit_feed

ACCEL = 2.0


def trapezoid(v_cruise: float, cruise: float) -> tuple[PiecewiseFeed, float]:
    """Stop -> constant acceleration -> cruise -> constant deceleration -> stop."""
    ramp = v_cruise / (2 * ACCEL)
    feed = PiecewiseFeed(
        [0.0, ramp, ramp + cruise, 2 * ramp + cruise],
        [[0.0, v_cruise], [v_cruise, 0.0], [v_cruise, -v_cruise]],
    )
    return feed, 2 * np.sqrt(v_cruise) / ACCEL + cruise / np.sqrt(v_cruise)


@pytest.mark.parametrize("period", [1e-3, 4e-4, 3.7e-3])
def test_constant_acceleration_ramp_is_exact(period: float) -> None:
    length = 0.3
    feed = PiecewiseFeed([0.0, length], [[0.0, 2 * ACCEL * length]])
    run = execute(feed, period)
    exact = np.sqrt(2 * length / ACCEL)
    assert abs(run.duration - exact) <= 1e-9 * exact
    # samples on the closed form s = A t^2 / 2, sd = A t, sdd = A
    np.testing.assert_allclose(run.s, 0.5 * ACCEL * run.t**2, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(run.sd, ACCEL * run.t, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(run.sdd, ACCEL, rtol=1e-12)
    np.testing.assert_allclose(np.diff(run.t[:-1]), period, rtol=1e-9)
    assert run.t[-1] == run.duration and run.s[-1] == length


@pytest.mark.parametrize(("v_cruise", "cruise"), [(0.04, 0.1), (0.01, 0.0005), (0.09, 0.3)])
def test_trapezoid_duration(v_cruise: float, cruise: float) -> None:
    feed, exact = trapezoid(v_cruise, cruise)
    run = execute(feed)
    assert abs(run.duration - exact) <= 1e-6 * exact
    np.testing.assert_allclose(feed.duration(), exact, rtol=1e-13)
    # sd never exceeds the law, s increases
    assert np.all(np.diff(run.s) >= 0)
    assert np.all(run.sd <= np.sqrt(v_cruise) * (1 + 1e-12))


def test_triangle_with_a_stop_inside() -> None:
    tri = PiecewiseFeed([0.0, 0.01, 0.02], [[0.0, 0.04], [0.04, -0.04]])
    feed = PiecewiseFeed(
        np.concatenate([tri.breaks, 0.02 + tri.breaks[1:]]),
        np.vstack([tri.coefficients, tri.coefficients]),
    )
    run = execute(feed)
    one = 2 * np.sqrt(2 * 0.01 / ACCEL)
    # at a stop, one ulp of s (3.5e-18 m) is sqrt(2 ulp / A) ~ 2e-9 s of time
    assert abs(run.duration - 2 * one) <= 1e-8
    # it passes the stop at s = 0.02 at t = one
    assert abs(np.interp(one, run.t, run.s) - 0.02) <= 1e-12
    assert np.all(np.diff(run.s) >= 0)


def test_polynomial_part_against_time_integral() -> None:
    # a genuine quintic from a stop: P(sigma) = sigma (a + b sigma + ...), positive inside
    c = np.array([0.0, 0.03, 0.02, -0.04, 0.01, 0.002])
    feed = PiecewiseFeed([0.0, 0.05], [c])
    run = execute(feed)
    assert abs(run.duration / feed.duration() - 1) <= 1e-6
    # the law: sd^2 = P(s), sdd = P'(s) / 2
    value, derivative = feed.evaluate(run.s)
    np.testing.assert_allclose(run.sd**2, value, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(run.sdd, derivative / 2, rtol=1e-12)
    # s(t) by finite differences matches sd
    mid = 0.5 * (run.sd[1:-2] + run.sd[2:-1])
    np.testing.assert_allclose(np.diff(run.s[1:-1]) / np.diff(run.t[1:-1]), mid, rtol=1e-4)


@pytest.mark.parametrize("seed", range(3))
def test_fitted_profiles_execute_in_their_time(seed: int) -> None:
    problem = force_problem(seed) if seed % 2 else acceleration_problem(seed)
    fit = fit_feed(problem.s, problem.v, problem.check, boundary=problem.boundary)
    run = execute(fit)
    assert abs(run.duration / fit.duration - 1) <= 1e-6  # the requirement is 1e-3
    assert run.s[-1] == problem.s[-1]
    # the law holds at every sample
    value, derivative = fit.evaluate(run.s)
    np.testing.assert_allclose(run.sd, np.sqrt(np.maximum(value, 0)), rtol=1e-12, atol=1e-12)


def test_stall_raises() -> None:
    # P dips to zero inside the part: the interpolator would never arrive
    feed = PiecewiseFeed([0.0, 0.1], [[0.01, -0.04, 0.04]])  # 0.01 (1 - 2 sigma)^2
    with pytest.raises(FeedProfileError, match="stalls"):
        execute(feed)
    # a part starting at a stop that does not accelerate
    feed = PiecewiseFeed([0.0, 0.1], [[0.0, 0.0, 0.01]])
    with pytest.raises(FeedProfileError, match="stalls"):
        execute(feed)
    with pytest.raises(FeedProfileError, match="period"):
        execute(PiecewiseFeed([0.0, 0.1], [[0.0, 0.01]]), period=0.0)


def test_fourth_order_convergence() -> None:
    # a part with curvature everywhere, from a stop to a stop: P = sigma (1 - sigma) (1 + sigma^2)
    c = 0.05 * np.array([0.0, 1.0, -1.0, 1.0, -1.0, 0.0])
    feed = PiecewiseFeed([0.0, 0.02, 0.05], [c, 1.5 * c])
    exact = feed.duration()
    errors = [abs(execute(feed, period).duration - exact) for period in (4e-3, 2e-3, 1e-3)]
    assert errors[2] <= 1e-7 * exact
    assert errors[0] / errors[1] > 6 and errors[1] / errors[2] > 6  # at least ~3rd order


def test_round_trip_through_cfpoly_text() -> None:
    """fit -> CFPOLY comments in mm/min -> parsed -> executed: the duration is the fit's."""
    from contourfeed.execution.cfpoly import blocks_to_feed, find_cfpoly, format_cfpoly, to_program_units

    problem = acceleration_problem(11, n=200)
    fit = fit_feed(problem.s, problem.v, problem.check, boundary=problem.boundary)
    text = "\n".join(f"G1 X{p.s_end * 1e3:.4f} {format_cfpoly(to_program_units(p.coefficients, 'mm'))}"
                     for p in fit.parts)
    comments = find_cfpoly(text)
    feed = blocks_to_feed([c.coefficients for c in comments], fit.feed.lengths, "mm")
    run = execute(feed)
    assert abs(run.duration / fit.duration - 1) <= 1e-9
    assert abs(run.duration / execute(fit).duration - 1) <= 1e-12
