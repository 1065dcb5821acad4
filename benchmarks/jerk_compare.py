"""Third-order feed: ours (conservative sequential LP, HiGHS) vs the SCP reference (cvxpy + Clarabel).

The problem: a wave of 25 tangent semicircles (radius 6 mm, alternating G2/G3 under G64 P0:
the curvature changes sign at every join) at F30000 on the Hexaglide, with a tool jerk limit
(default 500 m/s^3 on X, Y and Z) and all of today's second-order limits, on the
optimisation's grid with the spacing chosen for about N points.  Both solve the same
discretised problem (:func:`contourfeed.planning.third_order.third_order_problem`) from the
same start (the second-order optimum scaled down until it meets the jerk rows):

- ours: :func:`contourfeed.topp.third_order.solve_third_order` (row building excluded);
- reference: ``tests/jerk/scp_reference.py`` (true convex time objective, jerk rows by the
  tangent of J / sqrt(v), trust region), one start, the cvxpy model rebuilt every iteration
  as its trust region and tangents change.

Both results are checked against the nonlinear rows and timed by the same model (constant sdd
except the jerk-limited starts next to the stops, which ours determines: the reference is
given them).  Printed: N, wall times, speed ratio
(reference / ours), durations and their ratio (ours / reference).

Run:  PYTHONPATH=src python benchmarks/jerk_compare.py [--points 1000 10000] [--jerk 500]
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from contourfeed.machines import load_machine  # noqa: E402
from contourfeed.planning.optimize import optimize_program  # noqa: E402
from contourfeed.planning.third_order import resolve_limits, third_order_problem  # noqa: E402
from contourfeed.topp.third_order import check_feasible, profile_time, solve_third_order  # noqa: E402
from tests.jerk.scp_reference import _scaled_start, scp_solve  # noqa: E402

ARCS = 25
RADIUS_MM = 6.0


def wave() -> str:
    """25 tangent semicircles along X from -150 mm, alternately clockwise and counter-clockwise."""
    lines = ["G21 G90 G17 G64 P0", f"G0 X{-ARCS * RADIUS_MM:g} Y0 Z0"]
    for i in range(ARCS):
        x = -ARCS * RADIUS_MM + 2 * RADIUS_MM * (i + 1)
        lines.append(f"{'G2' if i % 2 == 0 else 'G3'} X{x:g} Y0 I{RADIUS_MM:g} J0 F30000")
    return "\n".join(lines + ["M2"]) + "\n"


def problem_for(points: int, jerk: float):
    from contourfeed.nc import interpret

    machine = load_machine("hexaglide")
    program = interpret(wave(), filename="wave.ngc")
    spacing = 2 * ARCS * np.pi * RADIUS_MM * 1e-3 / points
    for _ in range(8):  # refinement next to the stops adds points: adjust the spacing
        second = optimize_program(program, machine, grid_spacing=spacing)
        n = second.grid.s.size
        if abs(n - points) < 0.05 * points:
            break
        spacing *= n / points
    grid = second.grid
    caps = {}
    for c in second.corners:
        k = int(np.searchsorted(grid.s, c.s))
        if k < grid.s.size and grid.s[k] == c.s:
            caps[k] = min(c.sd_max, caps.get(k, np.inf))
    problem = third_order_problem(machine, second.path, grid, caps, resolve_limits(machine, jerk, None))
    return second, problem


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--points", type=int, nargs="+", default=[1000, 10000])
    parser.add_argument("--jerk", type=float, default=500.0)
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    print("| N | ours s | reference s | speed ratio | ours duration s | reference duration s | duration ratio |")
    print("|---|---|---|---|---|---|---|")
    for points in args.points:
        second, p = problem_for(points, args.jerk)
        cap = p.boundary.caps(p.s.size)
        started = time.perf_counter()
        ours, info = solve_third_order(p.s, p.rows, p.product, p.boundary, second.profile)
        t_ours = time.perf_counter() - started
        v = ours.sd**2
        assert check_feasible(p.s, v, p.rows, p.product, cap)[0]
        started = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            start = _scaled_start(p.s, second.profile.sd**2, p.rows, p.product, cap, 1.0)
            # the same time model: ours' jerk-limited starts
            v_ref = scp_solve(p.s, p.rows, p.product, p.boundary, start, jerk_start=info.jerk_start)
        t_ref = time.perf_counter() - started
        assert check_feasible(p.s, v_ref, p.rows, p.product, cap)[0]
        d_ref = float(profile_time(p.s, v_ref, info.jerk_start)[-1])
        print(f"| {p.s.size} | {t_ours:.3f} | {t_ref:.2f} | {t_ref / t_ours:.1f} | {ours.duration:.6f} | "
              f"{d_ref:.6f} | {ours.duration / d_ref:.6f} |  (ours: {info.iterations} LPs)", flush=True)


if __name__ == "__main__":
    main()
