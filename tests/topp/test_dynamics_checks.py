"""Acceptance 2 (exact dynamics) and the block-join case: re-evaluation on a 10x finer grid."""

from __future__ import annotations

import numpy as np

from contourfeed.topp import solve

from .analytic import LineArcPath, PointMass, fine_force_overshoot, rows_for


def test_force_overshoot_on_finer_grid_is_below_half_a_percent_at_n_1000() -> None:
    path, machine = LineArcPath(), PointMass()
    s = path.grid(1000)
    rows = rows_for(path, machine, s, feed=1.0)
    r = solve(s, rows)
    assert r.status == "optimal"
    assert rows.violation(r.sdd, r.sd**2).max() <= 1e-9
    # friction reverses inside the arc (x' = 0 at phi = pi/2, y' = 0 at phi = pi): grid points
    assert fine_force_overshoot(path, machine, s, r.sd, r.sdd) <= 0.005


def test_line_to_arc_join_needs_one_sided_rows() -> None:
    """Rows at both ends with the interval's own block keep the arc's centripetal load; the
    naive scheme (left end only, the join evaluated with the line) overshoots it."""
    path, machine = LineArcPath(), PointMass()
    s = path.grid(100)
    ours = solve(s, rows_for(path, machine, s, feed=1.0))
    naive = solve(s, rows_for(path, machine, s, feed=1.0, one_sided=False))
    assert ours.status == naive.status == "optimal"
    over_ours = fine_force_overshoot(path, machine, s, ours.sd, ours.sdd)
    over_naive = fine_force_overshoot(path, machine, s, naive.sd, naive.sdd)
    assert over_ours <= 0.005
    assert over_naive > 0.10  # recorded 22 % at N = 100
    # the join is a grid point and the speed there respects the arc's centripetal limit:
    # M sd^2 / r + M g + coulomb_y <= F_y (y' > 0 just after the join)
    j = int(np.flatnonzero(np.isclose(s, path.line))[0])
    limit = np.sqrt((machine.force[1] - machine.mass * machine.gravity - machine.coulomb[1])
                    * path.radius / machine.mass)
    assert ours.sd[j] <= limit * (1 + 1e-9)
    assert naive.sd[j] > limit * 1.05
