"""Viscous rows whose admissible speeds at a grid point are two ranges.

A row ``a u + b v + c sqrt(v) + d <= upper`` with b < 0 < c is concave in sd: with
``-v + 3 sqrt(v) <= 2``, i.e. (sd - 1)(sd - 2) >= 0, the speeds sd <= 1 and sd >= 2 are
admissible and 1 < sd < 2 is not.  The references are closed forms and a brute-force search
over (v_1, v_2) on the same grid, independent of the solver.
"""

import numpy as np
import pytest

from contourfeed.topp import BoundaryConditions, ConstraintRows, solve
from tests.robust.test_fuzz_stages import assert_rows_hold

INF = np.inf


def _rows(n, accel, gap_points=(), coupled=None):
    """Rows on a grid of n unit intervals: |u| <= accel[k]; the gap row ``-v + 3 sqrt(v) <= 2``
    at the grid points ``gap_points``; ``coupled = (k, A)``: the row ``u - v + 3 sqrt(v) <= 2``
    at end 0 of interval k (the gap then depends on u, bounded below by -A there)."""
    shape = (n, 2, 2)
    a, b, c, d = (np.zeros(shape) for _ in range(4))
    lower = np.full(shape, -INF)
    upper = np.full(shape, INF)
    a[:, :, 0] = 1.0
    upper[:, :, 0] = np.asarray(accel, float)[:, None]
    lower[:, :, 0] = -upper[:, :, 0]
    for point in gap_points:
        for k, e in ((point - 1, 1), (point, 0)):
            if 0 <= k < n:
                b[k, e, 1], c[k, e, 1], upper[k, e, 1] = -1.0, 3.0, 2.0
    if coupled is not None:
        k, _ = coupled
        a[k, 0, 1], b[k, 0, 1], c[k, 0, 1], upper[k, 0, 1] = 1.0, -1.0, 3.0, 2.0
    return np.arange(n + 1.0), ConstraintRows(a, b, c, d, lower, upper, names=("accel", "viscous"))


def _duration(v, delta):
    sd = np.sqrt(v)
    return float(np.sum(2 * delta / (sd[:-1] + sd[1:])))


def test_reachable_speed_in_the_gap_takes_the_lower_range() -> None:
    """N = 2, |u| <= 1.5: v_1 <= 3 is reachable, (1, 4) is the gap: v_1 = 1, T = 4 s exactly."""
    s, rows = _rows(2, [1.5, 1.5], gap_points=(1,))
    result = solve(s, rows)
    assert result.success
    assert_rows_hold(s, rows, result.sdd, result.sd**2, rtol=1e-9)
    np.testing.assert_allclose(result.sd**2, [0.0, 1.0, 0.0], atol=1e-12)
    assert result.duration == pytest.approx(4.0, rel=1e-12)


def test_reachable_upper_range_is_kept() -> None:
    """N = 2, |u| <= 2.5: v_1 = 5 lies in the upper range [4, inf): T = 4 / sqrt(5)."""
    s, rows = _rows(2, [2.5, 2.5], gap_points=(1,))
    result = solve(s, rows)
    assert result.success
    np.testing.assert_allclose(result.sd**2, [0.0, 5.0, 0.0], rtol=1e-12)
    assert result.duration == pytest.approx(4.0 / np.sqrt(5.0), rel=1e-12)


def test_backward_sets_keep_both_ranges() -> None:
    """N = 3, the gap at grid point 2 and |u| <= (2, 0.5, 1.5): v_2 <= 3 to stop in time, so
    K_2 = [0, 1] (not [0, 3]) and K_1 = [0, 2]: the optimum is v = (0, 2, 1, 0)."""
    s, rows = _rows(3, [2.0, 0.5, 1.5], gap_points=(2,))
    result = solve(s, rows)
    assert result.success
    assert_rows_hold(s, rows, result.sdd, result.sd**2, rtol=1e-9)
    np.testing.assert_allclose(result.sd**2, [0.0, 2.0, 1.0, 0.0], atol=1e-12)
    expected = 2 / np.sqrt(2) + 2 / (np.sqrt(2) + 1) + 2
    assert result.duration == pytest.approx(expected, rel=1e-12)


def _brute_force(s, rows, top, n_grid=801, zooms=6):
    """min T over (v_1, v_2) with v_0 = v_3 = 0: a grid search, then five zooms around the best
    point (the feasible set is two-dimensional here: no constraint pins v_2 to v_1)."""
    delta = np.diff(s)
    lo1, hi1, lo2, hi2 = 0.0, top, 0.0, top
    best = (np.inf, None)
    for _ in range(zooms):
        v1, v2 = np.meshgrid(np.linspace(lo1, hi1, n_grid), np.linspace(lo2, hi2, n_grid),
                             indexing="ij")
        v = np.stack([np.zeros_like(v1), v1, v2, np.zeros_like(v1)], axis=-1)  # (g, g, 4)
        u = np.diff(v, axis=-1) / (2 * delta)
        ok = np.ones(v1.shape, bool)
        for k in range(3):
            for e in range(2):
                x = v[..., k + e]
                for r in range(rows.n_rows):
                    val = (rows.a[k, e, r] * u[..., k] + rows.b[k, e, r] * x
                           + rows.c[k, e, r] * np.sqrt(x) + rows.d[k, e, r])
                    ok &= (val <= rows.upper[k, e, r] + 1e-12) & (val >= rows.lower[k, e, r] - 1e-12)
        with np.errstate(divide="ignore"):
            sd = np.sqrt(v)
            t = np.sum(2 * delta / (sd[..., :-1] + sd[..., 1:]), axis=-1)
        t[~ok] = np.inf
        i, j = np.unravel_index(np.argmin(t), t.shape)
        if t[i, j] < best[0]:
            best = (float(t[i, j]), (v1[i, j], v2[i, j]))
        w1, w2 = 4 * (hi1 - lo1) / (n_grid - 1), 4 * (hi2 - lo2) / (n_grid - 1)
        c1, c2 = best[1]
        lo1, hi1, lo2, hi2 = max(c1 - w1, 0.0), c1 + w1, max(c2 - w2, 0.0), c2 + w2
    return best


def test_coupled_gap_against_brute_force() -> None:
    """N = 3, ``u - v + 3 sqrt(v) <= 2`` at the start of interval 1 with |u| <= 0.1 there: the
    speeds at grid point 1 from which a step exists are sd <= 1.1127 or sd >= 1.8873 (roots of
    w^2 - 3 w + 2.1), the reachable v_1 <= 2.5 lies in the gap.  Larger v_1 (up to the lower
    range's top) forces a smaller u_1: the optimum trades them off.  Brute force over
    (v_1, v_2) with zooms finds the optimum to ~1e-9 s."""
    s, rows = _rows(3, [1.25, 0.1, 2.0], coupled=(1, 0.1))
    result = solve(s, rows)
    assert result.success
    assert_rows_hold(s, rows, result.sdd, result.sd**2, rtol=1e-9)
    w_top = (3 - np.sqrt(9 - 4 * 2.1)) / 2
    assert result.sd[1] <= w_top * (1 + 1e-12)
    t_ref, _ = _brute_force(s, rows, 2.6)
    assert result.duration <= t_ref * (1 + 1e-9)  # the brute force's grid optimum is feasible
    assert result.duration == pytest.approx(t_ref, rel=1e-8)


def _non_lattice_problem():
    """s = 0, 1, 2, 12; |u| <= 0.5 on interval 0 (v_1 <= 1), ``u - v + 3 sqrt(v) <= 2`` at the
    start of interval 1: v_2 <= 4 + 3 v_1 - 6 sqrt(v_1), which *decreases* in v_1 on [0, 1]
    (the row is not closed under componentwise max there).  The greedy profile takes v_1 = 1,
    v_2 = 1 (T = 23 s); the long last interval rewards a slower v_1 and a faster v_2: brute force
    gives T = 19.952 s at v_1 = 0.164, v_2 = 2.062."""
    _, rows = _rows(3, [0.5, 5.0, 5.0], coupled=(1, 5.0))
    return np.array([0.0, 1.0, 2.0, 12.0]), rows


def test_exact_sets_bound_the_optimum_where_greedy_is_not_certified() -> None:
    """The exact sets' greedy profile is not certified here: its gap (from the lower bound of
    the largest speeds on any feasible profile) must be positive and must bound the true loss."""
    from contourfeed.topp.solver import _exact_viscous

    s, rows = _non_lattice_problem()
    delta = np.diff(s)
    v, _, where, gap = _exact_viscous(rows, delta, np.full(4, np.inf), 0.0, 0.0)
    assert where == -1
    np.testing.assert_allclose(v, [0.0, 1.0, 1.0, 0.0], atol=1e-12)
    t_greedy = _duration(v, delta)
    assert t_greedy == pytest.approx(23.0, rel=1e-12)
    t_ref, _ = _brute_force(s, rows, 4.5)
    assert t_ref < 0.9 * t_greedy
    assert gap > 0.0
    assert t_greedy * (1 - gap) <= t_ref * (1 + 1e-12)  # the bound holds


def test_non_lattice_viscous_row_is_not_reported_optimal() -> None:
    """The main passes' profile (T = 23 s) keeps every row, but the per-constraint certificate
    fails (the row is not closed under componentwise max): the relaxation's speeds as caps
    improve it (to 20.6 s), and the result is "feasible", usable (every row holds), with a
    bound on the time lost that holds against the brute force's optimum (19.95 s)."""
    s, rows = _non_lattice_problem()
    result = solve(s, rows)
    t_ref, _ = _brute_force(s, rows, 4.5)
    assert result.status == "feasible" and result.success and not result.certified_optimal
    assert_rows_hold(s, rows, result.sdd, result.sd**2, rtol=1e-9)
    assert t_ref * (1 - 1e-9) <= result.duration < 23.0 * (1 - 1e-3)
    assert 0.0 < result.optimality_gap < 1.0
    assert result.duration * (1 - result.optimality_gap) <= t_ref * (1 + 1e-12)  # the bound holds
    assert f"at most {100 * result.optimality_gap:.3g} % slower" in result.message


#: The exact sets' greedy profile of random_problem(9, n=300, viscous=True) (s), recorded:
#: ``solver._exact_viscous`` takes about 50 s there.  The main passes gave 0.3236326 s.
SEED_9_EXACT = 0.3236055346439104


def test_physical_viscous_rows_next_to_a_singularity_are_bounded() -> None:
    """Physical-style rows whose backward pass settles for too small a controllable set (a
    non-lattice row on a viscous interval): the certificate fails, the relaxation's speeds as
    caps improve the profile, and the bound on the loss holds against the exact sets' profile
    (a feasible profile, so no faster than the optimum)."""
    from tests.topp.problems import random_problem

    s, rows = random_problem(9, n=300, viscous=True)
    result = solve(s, rows)
    assert result.success
    assert_rows_hold(s, rows, result.sdd, result.sd**2, rtol=1e-9)
    assert result.duration < 0.3236326 * (1 - 5e-5)  # improved on the main passes' profile
    if result.certified_optimal:
        assert result.duration <= SEED_9_EXACT * (1 + 1e-9)
    else:
        assert 0.0 < result.optimality_gap < 1e-4  # recorded: 3.8e-5
        assert result.duration * (1 - result.optimality_gap) <= SEED_9_EXACT * (1 + 1e-12)
