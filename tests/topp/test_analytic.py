"""Acceptance 3: analytic references (trapezoid, triangle, viscous friction)."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.topp import (
    BoundaryConditions,
    ConstraintRows,
    actuator_acceleration_rows,
    actuator_force_rows,
    solve,
    tool_feed_rows,
)


def line_rows(n: int, vmax: float, amax: float) -> ConstraintRows:
    ones = np.ones((n, 2, 1))
    return tool_feed_rows(np.full(n, vmax)) + actuator_acceleration_rows(ones, 0 * ones, [amax])


def test_trapezoid_closed_form() -> None:
    length, vmax, amax = 0.8, 0.5, 2.0
    ramp = vmax**2 / (2 * amax)  # 0.0625 m: put the corners of the trapezoid on the grid
    s = np.unique(np.concatenate([np.linspace(0, ramp, 41), np.linspace(ramp, length - ramp, 200),
                                  np.linspace(length - ramp, length, 41)]))
    r = solve(s, line_rows(s.size - 1, vmax, amax))
    expected = 2 * vmax / amax + (length - 2 * ramp) / vmax
    assert r.duration == pytest.approx(expected, rel=1e-12)
    assert r.sd.max() == pytest.approx(vmax, rel=1e-12)
    assert np.all(np.abs(r.sdd) <= amax * (1 + 1e-12))


def test_triangle_closed_form_with_start_and_end_speed() -> None:
    length, amax, v0, v1 = 0.1, 3.0, 0.2, 0.1
    # peak where 2 a s1 + v0^2 = 2 a (L - s1) + v1^2
    s1 = (2 * amax * length + v1**2 - v0**2) / (4 * amax)
    s = np.unique(np.concatenate([np.linspace(0, s1, 60), np.linspace(s1, length, 60)]))
    r = solve(s, line_rows(s.size - 1, 10.0, amax), BoundaryConditions(v0, v1))
    peak = np.sqrt(v0**2 + 2 * amax * s1)
    expected = (peak - v0) / amax + (peak - v1) / amax
    assert r.duration == pytest.approx(expected, rel=1e-12)


def viscous_closed_form(length, mass, viscous, force, vmax):
    """Rest-to-rest time on a line with m sdd + c sd = +-F and sd <= vmax (vmax reached)."""
    ratio = viscous * vmax / force
    s_acc = mass / viscous * (-vmax - force / viscous * np.log(1 - ratio))
    t_acc = -mass / viscous * np.log(1 - ratio)
    s_dec = mass / viscous * (vmax - force / viscous * np.log(1 + ratio))
    t_dec = mass / viscous * np.log(1 + ratio)
    assert s_acc + s_dec < length
    return t_acc + t_dec + (length - s_acc - s_dec) / vmax


def viscous_rows(n, length, mass, viscous, force, vmax):
    s = np.linspace(0, length, n + 1)
    ones = np.ones((n, 2, 1))
    rows = tool_feed_rows(np.full(n, vmax)) + actuator_force_rows(
        mass * ones, 0 * ones, 0 * ones, [force], c=viscous * ones)
    return s, rows


VISCOUS = dict(length=0.5, mass=10.0, viscous=80.0, force=100.0, vmax=0.9)


@pytest.mark.parametrize("n, tol", [(500, 5e-3), (4000, 8e-4)])
def test_viscous_friction_converges_to_closed_form(n: int, tol: float) -> None:
    s, rows = viscous_rows(n, **VISCOUS)
    r = solve(s, rows)
    assert r.status == "optimal"
    expected = viscous_closed_form(**VISCOUS)
    # recorded relative errors of the discretisation: 3.6e-3 (N = 500), 6.1e-4 (N = 4000),
    # falling about as 1/N; the discrete optimum is slower than the continuous one
    assert 0 < (r.duration - expected) / expected <= tol
    assert rows.violation(r.sdd, r.sd**2).max() <= 1e-9


def test_viscous_friction_equals_brute_force_of_discretised_problem() -> None:
    """Brute force on the same grid, by root finding on the exact rows.

    Accelerating, the binding row is the end row (largest sd): m (v' - v) / 2Δ + c sqrt(v') = F;
    decelerating, it is the end row too (smallest sd): m (v' - v) / 2Δ + c sqrt(v') = -F.  The
    discrete optimum of this single-actuator problem is the pointwise minimum of the forward
    curve, the backward curve and vmax^2 (each is the extreme of a monotone recursion).
    """
    from scipy.optimize import brentq

    n = 300
    p = VISCOUS
    s, rows = viscous_rows(n, **p)
    delta = np.diff(s)
    m, c, f, vcap = p["mass"], p["viscous"], p["force"], p["vmax"] ** 2
    fwd = np.zeros(n + 1)
    for k in range(n):
        g = lambda x, k=k: m * (x - fwd[k]) / (2 * delta[k]) + c * np.sqrt(x) - f  # noqa: E731
        fwd[k + 1] = min(brentq(g, fwd[k], fwd[k] + 2 * delta[k] * f / m + 1e-12, xtol=1e-15), 1e3)
        fwd[k + 1] = min(fwd[k + 1], vcap)
    bwd = np.zeros(n + 1)
    for k in range(n - 1, -1, -1):
        bwd[k] = min(bwd[k + 1] + 2 * delta[k] * (f + c * np.sqrt(bwd[k + 1])) / m, vcap)
    brute = np.minimum(fwd, bwd)
    # forward from the start inside the backward curve: take the greedy recursion once more
    v = np.zeros(n + 1)
    for k in range(n):
        g = lambda x, k=k: m * (x - v[k]) / (2 * delta[k]) + c * np.sqrt(x) - f  # noqa: E731
        top = brentq(g, v[k], v[k] + 2 * delta[k] * f / m + 1e-12, xtol=1e-15)
        v[k + 1] = min(top, brute[k + 1])
    r = solve(s, rows)
    np.testing.assert_allclose(r.sd**2, v, rtol=1e-9, atol=1e-14)
    expected = np.sum(2 * delta / (np.sqrt(v[:-1]) + np.sqrt(v[1:])))
    assert r.duration == pytest.approx(expected, rel=1e-9)


def test_viscous_term_is_not_dropped() -> None:
    """With viscous friction the optimum is measurably slower than without."""
    n, length, mass, force = 400, 0.5, 10.0, 100.0
    s = np.linspace(0, length, n + 1)
    ones = np.ones((n, 2, 1))
    base = tool_feed_rows(np.full(n, 0.9))
    no_visc = solve(s, base + actuator_force_rows(mass * ones, 0 * ones, 0 * ones, [force]))
    visc = solve(s, base + actuator_force_rows(mass * ones, 0 * ones, 0 * ones, [force],
                                               c=80.0 * ones))
    assert visc.duration > no_visc.duration * 1.01
