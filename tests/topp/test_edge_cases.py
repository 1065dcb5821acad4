"""Edge cases: singularities, friction reversals, zero feed, infeasible problems."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.errors import ConfigurationError
from contourfeed.topp import (
    BoundaryConditions,
    ConstraintRows,
    actuator_force_rows,
    actuator_speed_rows,
    coulomb_terms,
    lattice_defects,
    solve,
    tool_feed_rows,
)

from .problems import clarabel_duration, ends, random_problem


def single_actuator(s, m, b, g, force, dq=None, coulomb=0.0, feed=2.0):
    n = s.size - 1
    e = lambda x: ends(np.asarray(x, float).reshape(-1, 1))  # noqa: E731
    w = coulomb_terms(e(dq), [coulomb]) if dq is not None else None
    return tool_feed_rows(np.full(n, feed)) + actuator_force_rows(e(m), e(b), e(g), [force],
                                                                  coulomb=w)


def test_dynamic_singularity_matches_convex_optimum() -> None:
    """m(s) crosses zero: the row turns into a bound on sd alone there (non-lattice rows)."""
    s = np.linspace(0, 1, 201)
    m = 30 * (s - 0.43)
    rows = single_actuator(s, m, 400 + 0 * s, 50 + 0 * s, 300.0)
    assert lattice_defects(s, rows).any()
    r = solve(s, rows)
    ref = clarabel_duration(s, rows)
    assert r.status == "optimal"
    assert abs(r.duration - ref) <= 1e-4 * ref
    assert rows.violation(r.sdd, r.sd**2).max() <= 1e-9
    # at the singular point the speed is at the static limit b sd^2 + g <= F
    k = int(np.argmin(np.abs(m)))
    assert r.sd[k] <= np.sqrt((300 - 50) / 400) * (1 + 1e-6)


def test_friction_reversal_uses_the_sign_inside_each_interval() -> None:
    s = np.linspace(0, 1, 201)
    dq = np.cos(3 * np.pi * s)  # reverses at s = 1/6, 1/2, 5/6 (grid points)
    rows = single_actuator(s, 20 * dq, -60 * np.sin(3 * np.pi * s), 10 + 0 * s, 120.0, dq=dq,
                           coulomb=40.0)
    w = rows.d[:, :, 1] - 10.0
    k = np.flatnonzero(np.isclose(s, 0.5))[0]
    assert w[k - 1, 1] == pytest.approx(-40.0) and w[k, 0] == pytest.approx(40.0)
    r = solve(s, rows)
    ref = clarabel_duration(s, rows)
    assert abs(r.duration - ref) <= 1e-4 * ref
    assert rows.violation(r.sdd, r.sd**2).max() <= 1e-9


def test_zero_feed_points_and_corner_feeds() -> None:
    s, rows = random_problem(5, n=120)
    caps = {40: 0.0, 80: 0.05}
    r = solve(s, rows, BoundaryConditions(sd_max=caps))
    assert r.status == "optimal"
    assert r.sd[40] == 0.0 and r.sd[80] <= 0.05 * (1 + 1e-12)
    assert r.active[40] == "sd_max"
    ref = clarabel_duration(s, rows, sd_max=caps)
    assert abs(r.duration - ref) <= 1e-4 * ref
    assert np.all(np.isfinite(r.t))


def test_two_adjacent_stops_are_infeasible_with_location() -> None:
    s, rows = random_problem(5, n=60)
    r = solve(s, rows, BoundaryConditions(sd_max={20: 0.0, 21: 0.0}))
    assert r.status == "infeasible" and not r.success
    assert r.location.index == 20
    assert np.all(np.isfinite(r.sd)) and r.duration == np.inf


def test_gravity_exceeding_force_limit_is_infeasible_at_the_segment() -> None:
    """A long climb where holding the weight needs more than the force limit."""
    s = np.linspace(0, 1, 301)
    climb = (s > 0.4) & (s < 0.8)
    mass, g_acc = 10.0, 9.81
    m = np.where(climb, mass, 0.0) + 1e-3  # force of the vertical actuator along the path
    g = np.where(climb, mass * g_acc, 0.0)
    rows = single_actuator(s, m, 0 * s, g, 90.0, feed=0.5)  # 98.1 N needed, 90 N available
    r = solve(s, rows)
    assert r.status == "infeasible"
    assert 0.4 <= r.location.s <= 0.8
    assert r.location.row == "force[0]"
    assert "grid point" in r.message and "force[0]" in r.message
    assert np.isinf(clarabel_duration(s, rows))


def test_start_speed_too_high_to_be_followed() -> None:
    s, rows = random_problem(2, n=80)
    r = solve(s, rows, BoundaryConditions(sd_start=50.0))
    assert r.status == "infeasible"
    assert r.location.index == 0 and r.location.row == "sd_start"


def test_end_speed_above_its_cap() -> None:
    s, rows = random_problem(2, n=80)
    r = solve(s, rows, BoundaryConditions(sd_end=0.1, sd_max={80: 0.05}))
    assert r.status == "infeasible"
    assert r.location.index == 80 and r.location.row == "sd_end"


def test_static_impossibility_names_the_row() -> None:
    """b = m = 0 and |g| > F: no motion at all on that block."""
    s = np.linspace(0, 1, 51)
    g = np.where(s > 0.5, 200.0, 0.0)
    rows = single_actuator(s, 0 * s + np.where(s > 0.5, 0.0, 1.0), 0 * s, g, 100.0)
    r = solve(s, rows)
    assert r.status == "infeasible"
    assert r.location.row == "force[0]"
    assert r.location.s >= 0.48


def test_bad_input_raises_configuration_errors() -> None:
    s, rows = random_problem(1, n=30)
    with pytest.raises(ConfigurationError, match="increasing"):
        solve(s[::-1].copy(), rows)
    with pytest.raises(ConfigurationError, match="grid has"):
        solve(s[:-1], rows)
    with pytest.raises(ConfigurationError, match="sd_start"):
        solve(s, rows, BoundaryConditions(sd_start=-1.0))
    with pytest.raises(ConfigurationError, match="speed"):
        actuator_speed_rows(np.ones((3, 2, 2)), [1.0, 0.0])
    bad = rows.a.copy()
    bad[3, 1, 2] = np.nan
    with pytest.raises(ConfigurationError, match="interval 3"):
        ConstraintRows(bad, rows.b, rows.c, rows.d, rows.lower, rows.upper, rows.names)
