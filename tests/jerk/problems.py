"""Seeded small programs (lines and arcs) and the discretised third-order problem of each."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contourfeed.machines import load_machine
from contourfeed.planning.optimize import OptimizationResult, optimize_prepared, prepare_path
from contourfeed.planning.third_order import ThirdOrderProblem, resolve_limits, third_order_problem

CARTESIAN = "tests/data/cartesian_frictionless.toml"


def random_program(seed: int) -> str:
    """2 to 4 blocks in the XY plane (mm): lines and tangent arcs, under G61.1 (a stop at every
    block end) or G64 (tangent joins run through, the curvature jumps there)."""
    rng = np.random.default_rng(seed)
    mode = "G61.1" if rng.random() < 0.5 else "G64 P0"
    feed = float(rng.choice([3000.0, 12000.0, 30000.0]))
    lines = [f"G21 G90 G17 {mode}", "G0 X0 Y0 Z0"]
    x, y, heading = 0.0, 0.0, rng.uniform(0, 2 * math.pi)
    for _ in range(int(rng.integers(2, 5))):
        if rng.random() < 0.5:
            length = rng.uniform(10.0, 40.0)
            x, y = x + length * math.cos(heading), y + length * math.sin(heading)
            lines.append(f"G1 X{x:.6f} Y{y:.6f} F{feed:.0f}")
        else:
            radius = rng.uniform(8.0, 30.0)
            turn = rng.uniform(0.3, 2.0) * rng.choice([-1.0, 1.0])
            normal = heading + math.copysign(math.pi / 2, turn)
            cx, cy = x + radius * math.cos(normal), y + radius * math.sin(normal)
            a0 = math.atan2(y - cy, x - cx)
            i, j = cx - x, cy - y
            x, y = cx + radius * math.cos(a0 + turn), cy + radius * math.sin(a0 + turn)
            lines.append(f"{'G3' if turn > 0 else 'G2'} X{x:.6f} Y{y:.6f} I{i:.6f} J{j:.6f} F{feed:.0f}")
            heading += turn
    lines.append("M2")
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Case:
    """A program, its machine, limits, our third-order result and the problem it solved."""

    seed: int
    machine: str
    jerk: float
    force_rate: float | None
    second: OptimizationResult
    ours: OptimizationResult
    problem: ThirdOrderProblem


def make_case(seed: int, spacing: float = 4e-3) -> Case:
    """Seed even: the Hexaglide with a jerk limit; odd: the frictionless Cartesian machine with
    jerk and force-rate limits (rows without viscous terms, which the reference supports)."""
    rng = np.random.default_rng(1000 + seed)
    name = "hexaglide" if seed % 2 == 0 else CARTESIAN
    machine = load_machine(name)
    jerk = float(rng.choice([50.0, 200.0, 1000.0]))
    rate = None if seed % 2 == 0 else float(rng.choice([2e4, 1e5]))
    program = f"seed{seed}.ngc"
    from contourfeed.nc import interpret

    prog = interpret(random_program(seed), filename=program)
    common = dict(grid_spacing=spacing, finest_spacing=1e-5)
    # one path for both: with the limits, curvature jumps become transitions (G64)
    prepared = prepare_path(prog, machine, jerk=jerk, force_rate=rate)
    second = optimize_prepared(prepared, **common)
    ours = optimize_prepared(prepared, jerk=jerk, force_rate=rate, **common)
    grid = second.grid
    assert np.array_equal(grid.s, ours.grid.s)
    caps = {}
    for c in second.corners:
        k = int(np.searchsorted(grid.s, c.s))
        if k < grid.s.size and grid.s[k] == c.s:
            caps[k] = min(c.sd_max, caps.get(k, np.inf))
    limits = resolve_limits(machine, jerk, rate)
    problem = third_order_problem(machine, second.path, grid, caps, limits)
    return Case(seed, name, jerk, rate, second, ours, problem)
