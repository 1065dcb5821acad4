"""The feed fit against exactly solvable optima: below the optimum, continuous, within the
limits, at most 0.5 % slower per part."""

from __future__ import annotations

import numpy as np
import pytest
from fit_reference import Problem, acceleration_problem, dense_sample, force_problem
from scipy.integrate import quad

from contourfeed.errors import FeedProfileError
from contourfeed.execution.feedpoly import polyval_sigma
from contourfeed.output.fit import FeedFit, FitOptions, fit_feed

UTIL_TOL = FitOptions().util_tol


def optimum_utilisation(problem: Problem, x: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The optimum's own utilisation at interior points x of intervals k."""
    return problem.check(x, np.interp(x, problem.s, problem.v), problem.u[k])


def assert_safe(problem: Problem, fit: FeedFit) -> None:
    """P <= v_opt, P >= 0 and limits kept on a sample unrelated to the fit's own."""
    x, k = dense_sample(problem.s)
    x = np.concatenate([x, problem.s])
    P, dP = fit.evaluate(x)
    v_opt = np.interp(x, problem.s, problem.v)
    assert np.all(P <= v_opt + 1e-14 * problem.v.max())
    assert np.all(P >= -1e-14 * problem.v.max())
    xi, ki = dense_sample(problem.s)
    Pi, dPi = fit.evaluate(xi)
    util = problem.check(xi, Pi, dPi / 2)
    allowed = np.maximum(1.0, optimum_utilisation(problem, xi, ki))
    assert np.all(util <= allowed + UTIL_TOL)


def assert_continuous(fit: FeedFit) -> None:
    c = fit.coefficients
    end_values = np.array([polyval_sigma(ci, np.float64(1.0)) for ci in c[:-1]])
    np.testing.assert_array_equal(end_values, c[1:, 0])  # exact, bit for bit


def assert_time_loss(problem: Problem, fit: FeedFit) -> None:
    for part in fit.parts:
        assert 0.0 <= part.time_loss <= 0.005 + 1e-12
    assert fit.duration >= fit.duration_optimal
    assert fit.time_loss <= 0.005
    # the optimum's time by an independent integral of 1/sqrt(v) over the piecewise linear v
    h = np.diff(problem.s)
    r = np.sqrt(problem.v)
    np.testing.assert_allclose(fit.duration_optimal, np.sum(2 * h / (r[:-1] + r[1:])), rtol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_acceleration_problem(seed: int) -> None:
    problem = acceleration_problem(seed)
    fit = fit_feed(problem.s, problem.v, problem.check, boundary=problem.boundary)
    assert_safe(problem, fit)
    assert_continuous(fit)
    assert_time_loss(problem, fit)
    assert fit.coefficients.shape == (len(fit.parts), 6)
    # the parts start and end on stops
    assert fit.coefficients[0, 0] == 0.0
    assert polyval_sigma(fit.coefficients[-1], np.float64(1.0)) == 0.0


@pytest.mark.parametrize("seed", range(3))
def test_force_problem(seed: int) -> None:
    problem = force_problem(seed)
    # the reference really is at the force limit somewhere (else the test would prove little)
    x, k = dense_sample(problem.s)
    assert optimum_utilisation(problem, x, k).max() >= 1.0 - 1e-9
    fit = fit_feed(problem.s, problem.v, problem.check, boundary=problem.boundary)
    assert_safe(problem, fit)
    assert_continuous(fit)
    assert_time_loss(problem, fit)


def kinked_ramp() -> Problem:
    """Braking at the limit |sddot| = A, then along a speed cap 5 % gentler: the kink is below
    kink_tol, so one polynomial is tried over both, which must bend and so brake harder than A."""
    accel = 2.0
    s = np.linspace(0.0, 0.2, 201)

    def cap(x):
        return np.where(x <= 0.1, 10.0, 1.0 - 2 * accel * 0.1 - 1.9 * accel * (x - 0.1))

    v = np.where(s <= 0.1, 1.0 - 2 * accel * s, cap(s))
    return Problem(s, v, cap(s), lambda x, vv, u: np.maximum(np.abs(u) / accel, vv / cap(x)))


def test_naive_fit_below_optimum_breaks_the_limit_ours_does_not() -> None:
    problem = kinked_ramp()
    x, _ = dense_sample(problem.s)
    naive = fit_feed(problem.s, problem.v)  # no checker: only P <= v_opt
    P, dP = naive.evaluate(x)
    assert np.all(P <= np.interp(x, problem.s, problem.v) + 1e-14)
    assert problem.check(x, P, dP / 2).max() > 1.01  # below the optimum, yet too steep
    fit = fit_feed(problem.s, problem.v, problem.check)
    assert_safe(problem, fit)
    P, dP = fit.evaluate(x)
    assert problem.check(x, P, dP / 2).max() <= 1.0 + UTIL_TOL
    assert fit.max_utilization <= 1.0 + UTIL_TOL


def test_part_time_against_quadrature() -> None:
    problem = acceleration_problem(7)
    fit = fit_feed(problem.s, problem.v, problem.check, boundary=problem.boundary)
    for part in fit.parts[:4]:
        c = part.coefficients
        L = part.s_end - part.s_start
        t, _ = quad(lambda x: L / np.sqrt(max(polyval_sigma(c, np.float64(x)), 1e-300)), 0.0, 1.0, limit=200)
        np.testing.assert_allclose(part.time, t, rtol=1e-7)


def test_blocks_and_repeated_join_points() -> None:
    base = acceleration_problem(3, n=240)
    joins = [80, 160]
    # the solver repeats a join point: insert a copy of s and v there
    s = np.insert(base.s, joins, base.s[joins])
    v = np.insert(base.v, joins, base.v[joins])
    bnd = np.insert(base.boundary, joins, base.boundary[joins])
    fit = fit_feed(s, v, base.check, boundary=bnd, blocks=base.s[joins])
    join_s = base.s[joins]
    for js in join_s:
        assert js in fit.breaks
    for part in fit.parts:
        expected = int(np.searchsorted(join_s, 0.5 * (part.s_start + part.s_end)))
        assert part.block == expected
    assert_safe(base, fit)
    assert_continuous(fit)
    # the same with block boundaries as grid indices (into the repeated grid)
    fit_idx = fit_feed(s, v, base.check, boundary=bnd, blocks=np.array([81, 162]))
    np.testing.assert_array_equal(fit_idx.breaks, fit.breaks)


def test_interior_stop_is_a_part_boundary_with_zero_value() -> None:
    a = acceleration_problem(5, n=150)
    b = acceleration_problem(6, n=150)
    s = np.concatenate([a.s, a.s[-1] + b.s[1:]])
    v = np.concatenate([a.v, b.v[1:]])
    stop = a.s[-1]
    fit = fit_feed(s, v)
    k = int(np.flatnonzero(fit.breaks == stop)[0])
    assert fit.coefficients[k, 0] == 0.0
    assert polyval_sigma(fit.coefficients[k - 1], np.float64(1.0)) == 0.0
    value, derivative = fit.evaluate(np.array([stop]))
    assert value[0] == 0.0 and derivative[0] > 0.0


def test_evaluate_matches_parts() -> None:
    problem = acceleration_problem(1)
    fit = fit_feed(problem.s, problem.v, problem.check)
    part = fit.parts[len(fit.parts) // 2]
    sig = np.linspace(0.05, 0.95, 7)
    x = part.s_start + sig * (part.s_end - part.s_start)
    value, derivative = fit.evaluate(x)
    np.testing.assert_allclose(value, polyval_sigma(part.coefficients, sig), rtol=1e-13)
    # derivative w.r.t. s by central differences
    eps = 1e-7
    fd = (fit.evaluate(x + eps)[0] - fit.evaluate(x - eps)[0]) / (2 * eps)
    np.testing.assert_allclose(derivative, fd, rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError):
        part.coefficients[0] = 1.0  # read-only


@pytest.mark.parametrize(
    ("s", "v", "message"),
    [
        ([0.0, 0.2, 0.1], [0.0, 1.0, 0.0], "must not decrease"),
        ([0.0, 0.1, 0.2], [0.0, 1.0, -0.5], "negative squared feed"),
        ([0.0, 0.1, 0.2], [0.0, np.nan, 0.0], "non-finite"),
        ([0.0, 0.1, 0.2, 0.3], [0.0, 0.0, 1.0, 0.0], "zero feed over the whole interval"),
        ([0.0, 0.1], [0.0, 0.0], "zero everywhere"),
        ([0.0, 0.1], [0.0, 1.0, 2.0], "equal length"),
    ],
)
def test_bad_grids_raise_clear_errors(s, v, message) -> None:
    with pytest.raises(FeedProfileError, match=message):
        fit_feed(s, v)


def test_block_boundary_between_grid_nodes_becomes_a_node() -> None:
    problem = acceleration_problem(2, n=200)
    join = 0.5 * (problem.s[90] + problem.s[91])
    fit = fit_feed(problem.s, problem.v, problem.check, boundary=problem.boundary, blocks=[join])
    assert join in fit.breaks
    k = int(np.flatnonzero(fit.breaks == join)[0])
    assert fit.coefficients[k, 0] == pytest.approx(np.interp(join, problem.s, problem.v), rel=1e-15)
    assert [p.block for p in fit.parts[:k]] == [0] * k and {p.block for p in fit.parts[k:]} == {1}
    assert_safe(problem, fit)
    assert_time_loss(problem, fit)


def test_checker_errors_are_reported() -> None:
    problem = acceleration_problem(0, n=50)
    with pytest.raises(FeedProfileError, match="shape"):
        fit_feed(problem.s, problem.v, lambda s, v, u: np.zeros(3))
    with pytest.raises(FeedProfileError, match="non-finite utilisation"):
        fit_feed(problem.s, problem.v, lambda s, v, u: np.full(s.shape, np.nan))


@pytest.mark.parametrize("status", ["infeasible", "max_iter"])
def test_a_qp_that_fails_splits_the_part(status: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """Where the QP returns no solution the part is split, down to single intervals (the linear
    interpolation of the optimum, which needs no QP): still safe and continuous, never an error."""
    import contourfeed.output.fit as fit_module
    from contourfeed.output.qp import DualActiveSetQP, QPResult

    class Failing(DualActiveSetQP):
        def solve(self) -> QPResult:
            return QPResult(None, status, 0)

    monkeypatch.setattr(fit_module, "DualActiveSetQP", Failing)
    problem = acceleration_problem(0, n=60)
    fit = fit_feed(problem.s, problem.v, problem.check, boundary=problem.boundary)
    assert len(fit.parts) == problem.s.size - 1  # every part one grid interval
    assert_safe(problem, fit)
    assert_continuous(fit)
    np.testing.assert_allclose(fit.evaluate(problem.s)[0], problem.v, rtol=0.0, atol=1e-15 * problem.v.max())
