"""Shared pieces of the whole-program tests."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from contourfeed.machines import load_machine
from contourfeed.machines.base import Friction


def frictionless_cartesian():  # noqa: ANN201 - a Machine
    """The built-in Cartesian gantry with friction switched off (constant acceleration capacity)."""
    machine = load_machine("cartesian")
    n = len(machine.actuator_names)
    return replace(machine, friction=Friction(coulomb=np.zeros(n), viscous=np.zeros(n)))


def x_acceleration_limit(machine) -> float:  # noqa: ANN001
    """Largest acceleration along X (m/s^2) from the machine's own inverse dynamics (friction off)."""
    x = np.zeros((1, 6))
    unit = np.zeros((1, 6))
    unit[0, 0] = 1.0
    tau = machine.inverse_dynamics(x, np.zeros((1, 6)), unit, friction=False)[0]
    return float(machine.limits.force[0] / abs(tau[0]))


def trapezoid_time(length: float, feed: float, acceleration: float) -> float:
    """Rest-to-rest time (s) over ``length`` with speed bound ``feed`` and acceleration bound."""
    if length >= feed**2 / acceleration:
        return length / feed + feed / acceleration
    return 2.0 * np.sqrt(length / acceleration)
