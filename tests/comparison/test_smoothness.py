"""The cost of smoothness: the forces along a result against the machine's own inverse dynamics,
and the table's durations against the limits (a tighter limit never gives a shorter cycle)."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from contourfeed.comparison.smoothness import actuator_forces, smoothness_cost
from contourfeed.machines import load_machine
from contourfeed.nc import interpret_file
from contourfeed.planning.optimize import optimize_program

PAPER = resources.files("contourfeed") / "data" / "paper_path.ngc"
ORIGIN = (0.0, 0.0, -1.0)


@pytest.fixture(scope="module")
def cost():  # noqa: ANN201
    return smoothness_cost(interpret_file(str(PAPER)), load_machine("hexaglide"), origin=ORIGIN,
                           jerks=(200.0, 1000.0), force_rates=(3e5, 1e6))


def test_forces_equal_the_inverse_dynamics() -> None:
    result = optimize_program(str(PAPER), "hexaglide", origin=ORIGIN)
    t, tau = actuator_forces(result)
    grid, sd = result.grid, result.profile.sd
    s0 = grid.s[:-1]
    sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * np.diff(grid.s))
    x, dx, ddx = result.path.evaluate(s0, grid.segment)
    xd = dx * sd[:-1, None]
    xdd = dx * sdd[:, None] + ddx * sd[:-1, None] ** 2
    machine = result.machine
    reference = machine.inverse_dynamics(x, xd, xdd, friction=True)
    qd = machine.actuator_motion(x, xd, xdd)[1]
    moving = np.all(np.abs(qd) > 1e-6, axis=1)  # the Coulomb sign is that of the interval
    assert moving.sum() > 100
    np.testing.assert_allclose(tau[0::2][moving], reference[moving], rtol=1e-9, atol=1e-6)
    np.testing.assert_array_equal(t[0::2], result.profile.t[:-1])


def test_table_rows(cost) -> None:  # noqa: ANN001
    rows = {(r.jerk, r.force_rate): r for r in cost.rows}
    base = rows[(None, None)]
    assert base.duration_s == cost.unlimited.duration and base.ratio == 1.0
    # a tighter limit is a smaller feasible set: never a shorter cycle (the solver's own
    # optimality gap is ~1e-7, see tests/jerk/test_reference.py)
    slack = 1e-6 * base.duration_s
    assert rows[(200.0, None)].duration_s >= rows[(1000.0, None)].duration_s - slack
    assert rows[(1000.0, None)].duration_s >= base.duration_s - slack
    assert rows[(None, 3e5)].duration_s >= rows[(None, 1e6)].duration_s - slack
    assert rows[(None, 1e6)].duration_s >= base.duration_s - slack
    both = rows[(500.0, 3e5)]
    assert both.duration_s == cost.limited.duration
    assert both.duration_s >= rows[(None, 3e5)].duration_s - slack
    assert rows[(200.0, None)].duration_s > 1.2 * base.duration_s  # the limit binds (0.80 s vs 0.62 s)
    for row in cost.rows:
        assert row.ratio == pytest.approx(row.duration_s / base.duration_s, rel=1e-15)
