"""A straight line from rest to rest with a tangential jerk limit against the closed-form S-curve.

The frictionless Cartesian machine moves a line along X: the speed limit of the X drive and
its force limit over the moving mass (X bridge, Y carriage and Z ram) are a constant speed
and acceleration limit, and the jerk limit on X is the tangential jerk limit: the time-optimal
profile is the jerk-limited S-curve, whose duration ruckig computes in closed form.

The grid problem converges to it as the grid is refined next to the stops.  Its error is
dominated by the first interval next to each stop: there the discretised problem assumes a
constant sdd (the time ``2 h / sqrt(v_1)``) where the S-curve starts as ``s = J t^3 / 6``
(time ``3 h / sqrt(v_1)``), an error in time of order ``(h_0 / J)^(1/3)``.  Measured (growth
1.05 of the spacing away from the stops, 0.5 mm between): relative error -4.3e-4, -1.1e-4,
-2.7e-5 at a first spacing of 1e-8, 1e-10, 1e-12 m; with growth 1.02 and 1e-12 m, -2.0e-5
(pinned below at 3e-5).  1e-6
is not reached: it would take a first spacing near 1e-16 m, below what a double resolves at
s = 0.2 m, or a time model of the first interval that knows the jerk-limited start.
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
from contourfeed.topp.third_order import ThirdOrderOptions, solve_third_order

ruckig = pytest.importorskip("ruckig")

LENGTH = 0.2  # m
JERK = 500.0  # m/s^3


def _scurve_time(speed: float, acceleration: float, jerk: float) -> float:
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [0.0], [LENGTH]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [speed], [acceleration], [jerk]
    trajectory = ruckig.Trajectory(1)
    assert ruckig.Ruckig(1).calculate(inp, trajectory) == ruckig.Result.Working
    return float(trajectory.duration)


def _graded(n: int, growth: float, first: float) -> np.ndarray:
    """Spacing ``first`` at both ends growing by ``growth`` up to LENGTH / n, uniform between."""
    h = LENGTH / n
    ends = [0.0]
    step = first
    while step < h:
        ends.append(ends[-1] + step)
        step *= growth
    ends = np.array(ends)
    middle = np.linspace(ends[-1], LENGTH - ends[-1], int(np.ceil((LENGTH - 2 * ends[-1]) / h)) + 1)
    return np.unique(np.concatenate([ends, middle, LENGTH - ends]))


@pytest.fixture(scope="module")
def line():
    machine = load_machine("tests/data/cartesian_frictionless.toml")
    program = interpret(f"G21 G90 G1 X{LENGTH * 1e3:g} F60000\nM2\n", filename="line.ngc")
    result = optimize_program(program, machine, origin=(0.0, 0.0, 0.0))
    return machine, result.path


def _duration(line, n: int, growth: float, first: float) -> tuple[float, float]:
    machine, path = line
    s = _graded(n, growth, first)
    grid = Grid(s=s, segment=np.zeros(s.size - 1, np.int64), segment_start=np.array([0, s.size - 1]))
    limits = resolve_limits(machine, [JERK, np.inf, np.inf], None)
    problem = third_order_problem(machine, path, grid, {}, limits)
    second = solve(s, problem.rows, problem.boundary)
    third, _ = solve_third_order(s, problem.rows, problem.product, problem.boundary, second,
                                 ThirdOrderOptions(max_iterations=2000))
    assert third.success, third.message
    return second.duration, third.duration


def test_the_machine_gives_the_trapezoid_without_the_jerk_limit(line) -> None:
    machine, _ = line
    speed = float(machine.limits.speed[0])
    acceleration = float(machine.limits.force[0]) / 610.0  # X bridge + Y carriage + Z ram
    second, _ = _duration(line, 400, 1.05, 1e-8)
    trapezoid = LENGTH / speed + speed / acceleration
    # the switch to the cruise speed falls inside an interval of 0.5 mm: 6.7e-6 measured
    assert 0 <= (second - trapezoid) / trapezoid < 1e-5


def test_grid_problem_converges_to_the_s_curve(line) -> None:
    machine, _ = line
    exact = _scurve_time(float(machine.limits.speed[0]), float(machine.limits.force[0]) / 610.0, JERK)
    errors = []
    for first in (1e-8, 1e-10, 1e-12):
        _, t = _duration(line, 400, 1.05, first)
        errors.append((t - exact) / exact)
        print(f"first spacing {first:g} m: {t:.9f} s, S-curve {exact:.9f} s, relative error {errors[-1]:.3g}")
    # faster than the S-curve (the constant-sdd first interval), the error shrinking ~ h0^(1/3)
    assert all(e < 0 for e in errors)
    assert abs(errors[1]) < 0.4 * abs(errors[0]) and abs(errors[2]) < 0.4 * abs(errors[1])
    _, t = _duration(line, 800, 1.02, 1e-12)
    error = (t - exact) / exact
    print(f"growth 1.02, first spacing 1e-12 m: relative error {error:.3g}")
    assert -3e-5 < error < 0
