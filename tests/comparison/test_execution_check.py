"""The execution against the exact model, checked against closed-form forces on a gantry."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.comparison.classical import classical_profile
from contourfeed.conventional import ToolLimits
from contourfeed.planning.corner_policy import CornerPolicy, corner_bounds
from contourfeed.execution.check import check_execution, feed_from_profile
from contourfeed.nc import interpret
from contourfeed.planning.program_path import build_program_path
from tests.pipeline.helpers import frictionless_cartesian

NAN6 = np.full(6, np.nan)


def test_constant_acceleration_along_x_gives_the_closed_form_force_and_speed() -> None:
    machine = frictionless_cartesian()
    program = interpret("G21 G90 G64\nG1 X300 F60000\nM2\n", filename="x.ngc")
    path = build_program_path(program, np.zeros(3), CornerPolicy(), workers=1)
    a, v = 5.0, 0.4
    limits = ToolLimits(np.array([v, v, v, 0, 0, 0]), np.array([a, a, a, 0, 0, 0]), "test", "XYZ", NAN6, NAN6, NAN6)
    profile = classical_profile(path, limits, corner_bounds(path, program, CornerPolicy()), "trapezoid")
    check = check_execution(machine, path, profile.feed, profile.part_segment)
    moving = 400.0 + 150.0 + 60.0  # the X stage carries Y and Z
    assert check.max_utilization["actuator_force"] == pytest.approx(moving * a / 6000.0, rel=1e-9)
    assert check.peaks["actuator_force"].actuator == "X"
    assert check.max_utilization["actuator_speed"] == pytest.approx(v / 0.5, rel=1e-9)
    assert check.max_utilization["tool_feed"] == pytest.approx(v / 1.0, rel=1e-9)
    # rest to rest: 2 ramps of v / a and the cruise; the interpolator ends exactly on time
    assert check.duration == pytest.approx(0.3 / v + v / a, rel=1e-9)


def test_friction_adds_coulomb_and_viscous_terms() -> None:
    # Accelerate at a to mid-way, then decelerate: the largest X force is at the top speed just
    # before mid-way, m a + coulomb + viscous v_top (the 1 ms sampling lands within one step).
    from contourfeed.machines import load_machine

    machine = load_machine("cartesian")
    program = interpret("G21 G90 G64\nG1 X200 F60000\nM2\n", filename="x.ngc")
    path = build_program_path(program, np.zeros(3), CornerPolicy(), workers=1)
    s = np.linspace(0.0, path.length, 3)
    a = 4.0
    sd = np.sqrt(2.0 * a * np.minimum(s, path.length - s))
    check = check_execution(machine, path, feed_from_profile(s, sd), np.zeros(2, np.int64))
    moving = 610.0
    peak = moving * a + 150.0 + 300.0 * np.sqrt(a * path.length)  # at the top speed, mid-way, still accelerating
    assert check.max_utilization["actuator_force"] == pytest.approx(peak / 6000.0, rel=2e-3)
