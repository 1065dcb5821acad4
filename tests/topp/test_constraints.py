"""Row builders, step-1 curves and the result object."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from contourfeed.topp import (  # noqa: E402
    ConstraintRows,
    actuator_acceleration_rows,
    actuator_force_rows,
    actuator_speed_rows,
    axis_acceleration_rows,
    axis_velocity_rows,
    coulomb_terms,
    solve,
    tool_feed_rows,
)

from .problems import random_problem  # noqa: E402


def test_builders_evaluate_their_physical_quantity() -> None:
    rng = np.random.default_rng(0)
    n, j = 5, 3
    dq, ddq = rng.normal(size=(n, 2, j)), rng.normal(size=(n, 2, j))
    m, b, g, c = (rng.normal(size=(n, 2, j)) for _ in range(4))
    w = coulomb_terms(dq, [1.0, 2.0, 3.0])
    u = rng.normal(size=n)
    v = rng.uniform(0.1, 2.0, n + 1)
    vv = np.stack([v[:-1], v[1:]], axis=1)[:, :, None]
    uu = u[:, None, None]
    sd = np.sqrt(vv)
    force = actuator_force_rows(m, b, g, [9.0] * j, c=c, coulomb=w)
    np.testing.assert_allclose(force.evaluate(u, v), m * uu + b * vv + c * sd + g + w)
    speed = actuator_speed_rows(dq, [2.0] * j)
    np.testing.assert_allclose(speed.evaluate(u, v), dq**2 * vv)
    np.testing.assert_allclose(speed.upper, 4.0)
    acc = actuator_acceleration_rows(dq, ddq, [5.0] * j)
    np.testing.assert_allclose(acc.evaluate(u, v), dq * uu + ddq * vv)
    dx, ddx = rng.normal(size=(n, 2, 6)), rng.normal(size=(n, 2, 6))
    assert axis_velocity_rows(dx, [1.0] * 6).names[0] == "axis_velocity[x]"
    np.testing.assert_allclose(axis_acceleration_rows(dx, ddx, [1.0] * 6).evaluate(u, v),
                               dx * uu + ddx * vv)
    feed = tool_feed_rows([0.5, 0.5, 1.0, 1.0, 0.2])
    np.testing.assert_allclose(feed.upper[:, :, 0], np.array([[0.25] * 2] * 2 + [[1.0] * 2] * 2
                                                             + [[0.04] * 2]))
    both = force + speed
    assert both.n_rows == 2 * j and both.names[j] == "speed[0]"
    assert list(both.actuator) == [0, 1, 2, 0, 1, 2]


def test_coulomb_sign_is_the_sign_inside_the_interval() -> None:
    dq = np.array([[[1.0], [0.0]], [[0.0], [-2.0]], [[0.0], [0.0]]])
    w = coulomb_terms(dq, [5.0])
    np.testing.assert_allclose(w[:, :, 0], [[5, 5], [-5, -5], [0, 0]])


def test_step_one_curves() -> None:
    """Boundary feed (sdd = 0) and maximum-velocity curve against closed forms."""
    n = 4
    ones = np.ones((n, 2, 1))
    # |m sdd + b sd^2 + g| <= F with b = 2, g = 1, F = 9: boundary feed sqrt((9 - 1) / 2) = 2
    rows = actuator_force_rows(3 * ones, 2 * ones, 1 * ones, [9.0]) + tool_feed_rows(np.full(n, 5.0))
    s = np.linspace(0, 1, n + 1)
    r = solve(s, rows)
    np.testing.assert_allclose(r.boundary_feed, 2.0)
    # any sdd is admissible for a single force row (m != 0): the feed limit decides
    np.testing.assert_allclose(r.max_velocity, 5.0)
    # two rows with opposite sdd coefficients: 3 u + 2 v <= 9 and -3 u + 2 v <= 9 -> v <= 4.5
    rows2 = ConstraintRows.stack([
        actuator_force_rows(3 * ones, 2 * ones, 0 * ones, [9.0]),
        actuator_force_rows(-3 * ones, 2 * ones, 0 * ones, [9.0]),
        tool_feed_rows(np.full(n, 5.0)),
    ])
    np.testing.assert_allclose(solve(s, rows2).max_velocity, np.sqrt(4.5))
    # the optimal feed never exceeds the maximum-velocity curve
    s3, rows3 = random_problem(4, n=100)
    r3 = solve(s3, rows3)
    assert np.all(r3.sd[:-1] <= r3.max_velocity[:, 0] * (1 + 1e-9))
    assert np.all(r3.sd[1:] <= r3.max_velocity[:, 1] * (1 + 1e-9))
    assert np.all(r3.controllable >= r3.sd * (1 - 1e-9))


def test_active_rows_and_plot() -> None:
    s, rows = random_problem(8, n=80)
    r = solve(s, rows)
    assert len(r.active) == s.size
    assert r.active[0] in rows.names + ("sd_start",)
    named = [name for name in r.active if name]
    assert len(named) >= 0.9 * s.size  # an optimal profile is limited nearly everywhere
    from contourfeed.report.profile_plot import plot_profile

    ax = plot_profile(r)
    line = [ln for ln in ax.get_lines() if ln.get_label() == "optimal feed"][0]
    np.testing.assert_allclose(line.get_ydata(), r.sd)
    import matplotlib.pyplot as plt

    plt.close("all")


def test_result_is_frozen() -> None:
    s, rows = random_problem(8, n=20)
    r = solve(s, rows)
    with pytest.raises(AttributeError):
        r.status = "x"  # type: ignore[misc]
