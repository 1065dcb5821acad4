"""Acceptance 1 and 2 (rows): optimal against the convex reference, feasible on every row."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.topp import lattice_defects, solve

from .problems import clarabel_duration, random_problem

SEEDS = range(50)


@pytest.mark.parametrize("seed", SEEDS)
def test_duration_equals_global_optimum_of_discretised_problem(seed: int) -> None:
    n = 100 + (seed * 37) % 201  # 100..300 intervals
    s, rows = random_problem(seed, n=n)
    result = solve(s, rows)
    reference = clarabel_duration(s, rows)
    assert result.status == "optimal", result.message
    assert np.isfinite(reference)
    # equal within 1e-4 both ways (below the reference only by the reference's own tolerance)
    assert abs(result.duration - reference) <= 1e-4 * reference
    # every row at every grid point within 1e-9 relative
    assert rows.violation(result.sdd, result.sd**2).max() <= 1e-9
    assert result.sd[0] == 0.0 and result.sd[-1] == 0.0


def test_random_problems_exercise_sign_changes_and_singularities() -> None:
    """The generator gives what the acceptance asks for: m_j and friction change sign."""
    s, rows = random_problem(3, n=200)
    force = [i for i, name in enumerate(rows.names) if name.startswith("force")]
    m = rows.a[:, 0, force]
    assert np.any(np.diff(np.sign(m), axis=0) != 0)
    # Coulomb reversals: d (gravity + friction) jumps by 2 coulomb between neighbours
    jump = np.abs(rows.d[1:, 0, force] - rows.d[:-1, 1, force])
    assert np.any(jump > 5.0)
    assert lattice_defects(s, rows).any()


def test_time_is_consistent_with_sd() -> None:
    s, rows = random_problem(11, n=150)
    r = solve(s, rows)
    dt = np.diff(r.t)
    # constant sdd per interval: t = 2 Δ / (sd_k + sd_k+1) and sd_k+1^2 = sd_k^2 + 2 Δ sdd
    np.testing.assert_allclose(dt, 2 * np.diff(s) / (r.sd[:-1] + r.sd[1:]), rtol=1e-12)
    np.testing.assert_allclose(r.sd[1:] ** 2, r.sd[:-1] ** 2 + 2 * np.diff(s) * r.sdd,
                               rtol=1e-9, atol=1e-12)
    assert r.t[-1] == pytest.approx(r.duration)
