"""A straight line from rest to rest with a tangential jerk limit against the closed-form S-curve.

The frictionless Cartesian machine moves a line along X: the speed limit of the X drive and
its force limit over the moving mass (X bridge, Y carriage and Z ram) are a constant speed
and acceleration limit, and the jerk limit on X is the tangential jerk limit: the time-optimal
profile is the jerk-limited S-curve, whose duration ruckig computes in closed form.

The grid problem converges to it.  Before, its error was dominated by the intervals next to
the stops, where the discretised problem assumed a constant sdd (the time ``2 h / sqrt(v_1)``,
a jerk-unlimited start) where the S-curve starts as ``s = J t^3 / 6`` (time
``3 h / sqrt(v_1)``), an error in time of order ``(h_0 / J)^(1/3)`` (-2.0e-5 relative with a
first spacing of 1e-12 m).  Now the first interval is the constant-jerk start, the stencils
of the first points are exact for ``v ~ s^(4/3)`` and the jerk-limited start is timed as such
(see :mod:`contourfeed.topp.third_order`): on a grid growing by 1.1 from 1e-9 m at both ends
to a uniform L / 1600 between (1746-1828 points), measured relative errors -3.4e-7 (speed and
acceleration limits reached), -4.1e-7 (acceleration only), -3.8e-7 (neither), +2.3e-8 (jerk
5000 m/s^3); with L / 3200, -4.2e-8, +2.2e-8, -8.3e-8.  The remaining error is the grid's
(constant sdd between the jerk-limited phases), O(h^2).
"""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.machines import load_machine
from contourfeed.nc import interpret
from contourfeed.path.grid import Grid
from contourfeed.planning.optimize import optimize_program
from contourfeed.planning.third_order import resolve_limits, third_order_problem
from contourfeed.topp import solve
from contourfeed.topp.third_order import (
    ThirdOrderOptions,
    check_feasible,
    profile_time,
    solve_third_order,
)

ruckig = pytest.importorskip("ruckig")

JERK = 500.0  # m/s^3
MASS = 610.0  # kg: X bridge + Y carriage + Z ram


@pytest.fixture(scope="module")
def machine():
    return load_machine("tests/data/cartesian_frictionless.toml")


def _scurve(length: float, speed: float, acceleration: float, jerk: float):
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [length]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [speed], [acceleration], [jerk]
    trajectory = ruckig.Trajectory(1)
    assert ruckig.Ruckig(1).calculate(inp, trajectory) == ruckig.Result.Working
    return trajectory


def _graded(length: float, n: int, growth: float, first: float) -> np.ndarray:
    """Spacing ``first`` at both ends growing by ``growth`` up to length / n, uniform between."""
    h = length / n
    ends = [0.0]
    step = first
    while step < h:
        ends.append(ends[-1] + step)
        step *= growth
    ends = np.array(ends)
    middle = np.linspace(ends[-1], length - ends[-1], int(np.ceil((length - 2 * ends[-1]) / h)) + 1)
    return np.unique(np.concatenate([ends, middle, length - ends]))


def _problem(machine, length: float, jerk: float, s: np.ndarray):
    program = interpret(f"G21 G90 G1 X{length * 1e3:g} F60000\nM2\n", filename="line.ngc")
    path = optimize_program(program, machine, origin=(0.0, 0.0, 0.0)).path
    grid = Grid(s=s, segment=np.zeros(s.size - 1, np.int64), segment_start=np.array([0, s.size - 1]))
    limits = resolve_limits(machine, [jerk, np.inf, np.inf], None)
    return third_order_problem(machine, path, grid, {}, limits)


def _sampled(trajectory, s: np.ndarray) -> np.ndarray:
    """v = sd^2 of the trajectory at the positions s (bisection on its time)."""
    lo, hi = np.zeros(s.size), np.full(s.size, trajectory.duration)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ahead = np.array([trajectory.at_time(t)[0][0] for t in mid]) < s
        lo, hi = np.where(ahead, mid, lo), np.where(ahead, hi, mid)
    v = np.array([trajectory.at_time(t)[1][0] for t in 0.5 * (lo + hi)]) ** 2
    v[[0, -1]] = 0.0
    return v


def test_the_machine_gives_the_trapezoid_without_the_jerk_limit(machine) -> None:
    speed = float(machine.limits.speed[0])
    acceleration = float(machine.limits.force[0]) / MASS
    s = _graded(0.2, 400, 1.05, 1e-8)
    problem = _problem(machine, 0.2, JERK, s)
    second = solve(s, problem.rows, problem.boundary)
    trapezoid = 0.2 / speed + speed / acceleration
    # the switch to the cruise speed falls inside an interval of 0.5 mm: 6.7e-6 measured
    assert 0 <= (second.duration - trapezoid) / trapezoid < 1e-5


def test_the_rows_and_the_time_model_hold_the_s_curve(machine) -> None:
    """The discretisation is exact for the jerk-limited start: the S-curve sampled on the grid
    meets the rows and is timed as ruckig times it (the remaining errors are O(h^2))."""
    speed, acceleration = float(machine.limits.speed[0]), float(machine.limits.force[0]) / MASS
    s = _graded(0.2, 800, 1.1, 1e-9)
    problem = _problem(machine, 0.2, JERK, s)
    trajectory = _scurve(0.2, speed, acceleration, JERK)
    v = _sampled(trajectory, s)
    # 1 + 9.0e-6 measured (the stencils' O(h^2) where the jerk switches); 1.17 at the first
    # inner point before the stencils there were made exact for v ~ s^(4/3)
    assert np.max(problem.product.utilisation(v)) < 1 + 2e-5
    # the first and last 0.6 mm (the jerk-limited start and stop) timed as constant jerk
    start = np.flatnonzero((s[1:] < 5.9e-4) | (s[:-1] > 0.2 - 5.9e-4))
    t = profile_time(s, v, start)
    print(f"utilisation {np.max(problem.product.utilisation(v)):.8f}, time {t[-1]:.10f} s, S-curve "
          f"{trajectory.duration:.10f} s")
    # +1.75e-6 measured: constant sdd between the jerk-limited start and stop (O(h^2), h = 0.25 mm)
    assert abs(t[-1] - trajectory.duration) < 2.5e-6 * trajectory.duration


# (length m, jerk m/s^3, what the S-curve reaches)
CASES = [
    (0.2, 500.0, "speed and acceleration limits"),
    (0.02, 500.0, "acceleration limit only"),
    (0.004, 500.0, "neither limit"),
    (0.2, 5000.0, "both, short jerk phases"),
]


@pytest.mark.slow
@pytest.mark.parametrize(("length", "jerk", "reaches"), CASES)
def test_duration_equals_the_closed_form_s_curve(machine, length: float, jerk: float, reaches: str) -> None:
    speed, acceleration = float(machine.limits.speed[0]), float(machine.limits.force[0]) / MASS
    trajectory = _scurve(length, speed, acceleration, jerk)
    # the case is what it says
    samples = [trajectory.at_time(t) for t in np.linspace(0.0, trajectory.duration, 4001)]
    top_speed = max(abs(x[1][0]) for x in samples)
    top_acceleration = max(abs(x[2][0]) for x in samples)
    assert (top_speed > speed * (1 - 1e-9)) == ("speed" in reaches or "both" in reaches)
    assert (top_acceleration > acceleration * (1 - 1e-9)) == ("neither" not in reaches)
    s = _graded(length, 1600, 1.1, 1e-9)
    problem = _problem(machine, length, jerk, s)
    second = solve(s, problem.rows, problem.boundary)
    third, info = solve_third_order(s, problem.rows, problem.product, problem.boundary, second,
                                    ThirdOrderOptions(max_iterations=2000))
    assert third.success, third.message
    v = third.sd**2
    # the reported duration is the returned profile's, which keeps the rows
    assert third.duration == profile_time(s, v, info.jerk_start)[-1]
    assert check_feasible(s, v, problem.rows, problem.product, problem.boundary.caps(s.size))[0]
    error = (third.duration - trajectory.duration) / trajectory.duration
    print(f"{reaches}: {s.size} points, {third.duration:.10f} s, S-curve {trajectory.duration:.10f} s, "
          f"relative error {error:.3g}, {info.iterations} LPs")
    assert abs(error) < 1e-6
