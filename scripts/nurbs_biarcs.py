"""How far LinuxCNC's biarcs are from the exact G5.2 curve, and what that does to the optimum.

For every G5.2/G5.3 of a program: the largest distance of the biarc path (LinuxCNC's task
motions, 4 parameter steps per control point) from the exact NURBS (each biarc sample projected
onto the curve by Newton's method from a dense start), the largest curvature of each, and the
optimum cycle time on a machine with either geometry. With ``--output OUT.ngc`` (an annotated
program written by ``contourfeed optimize -o``, optimised on the exact curve): the largest
utilisation of every limit when its CFPOLY feed runs along the biarcs instead (each G5.3
block's polynomial spread over its biarcs by arc-length share), as LinuxCNC's task would run it.

    PYTHONPATH=src python scripts/nurbs_biarcs.py examples/nurbs_path.ngc [--machine hexaglide] [--output OUT.ngc]
"""

from __future__ import annotations

import argparse

import numpy as np

from contourfeed.nc import interpret_file
from contourfeed.nc.program import Program
from contourfeed.nc.splines import biarc_motions
from contourfeed.path import build_path
from contourfeed.path.nurbs import Nurbs


def _distance_to_curve(curve: Nurbs, points: np.ndarray) -> np.ndarray:
    """Distance (K,) of points (K, 3) from the curve (nearest point by Newton on s)."""
    dense = np.linspace(0.0, curve.length, 4001)
    x = curve.evaluate(dense)[0][:, :3]
    s = dense[np.argmin(np.linalg.norm(points[:, None, :] - x[None, :, :], axis=2), axis=1)]
    for _ in range(20):
        p, dp, ddp = (a[:, :3] for a in curve.evaluate(s))
        r = p - points
        g = np.einsum("ij,ij->i", r, dp)
        h = np.einsum("ij,ij->i", dp, dp) + np.einsum("ij,ij->i", r, ddp)
        s = np.clip(s - g / h, 0.0, curve.length)
    return np.linalg.norm(curve.evaluate(s)[0][:, :3] - points, axis=1)


def compare(program: Program) -> list[dict[str, float]]:
    """Per NURBS: line, max distance (m), max curvature exact / biarcs (1/m)."""
    rows = []
    for motion in program.motions:
        if motion.kind != "nurbs":
            continue
        exact = build_path(Program(program.source, (motion,))).segments[0]
        arcs = build_path(Program(program.source, tuple(biarc_motions(motion)))).segments
        samples = np.concatenate([seg.evaluate(np.linspace(0.0, seg.length, 41))[0][:, :3] for seg in arcs])
        kappa_arcs = max(float(np.abs(seg.evaluate(np.array([0.5 * seg.length]))[2][0, :3]).max()) for seg in arcs)
        kappa = float(np.linalg.norm(exact.evaluate(np.linspace(0.0, exact.length, 2001))[2][:, :3], axis=1).max())
        rows.append({"line": motion.line, "pieces": len(arcs), "max_distance_m": float(_distance_to_curve(exact, samples).max()),
                     "max_curvature_exact": kappa, "max_curvature_biarcs": kappa_arcs})
    return rows


def on_biarcs(out: str, machine: str) -> dict[str, float]:
    """Largest utilisation per limit of an annotated output's feed executed along the biarcs."""
    from contourfeed.execution.verify import verify_program
    from contourfeed.nc.setup import NCSetup

    return verify_program(out, machine, nc_setup=NCSetup(nurbs="biarcs")).max_utilization


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("program")
    parser.add_argument("--machine", default="hexaglide")
    parser.add_argument("--output", default=None, help="an annotated output of PROGRAM to run along the biarcs")
    args = parser.parse_args()
    from contourfeed.planning.optimize import optimize_program

    exact = interpret_file(args.program)
    for row in compare(exact):
        print(f"line {row['line']}: {row['pieces']} biarc pieces, max distance {row['max_distance_m'] * 1e6:.3f} um, "
              f"max curvature exact {row['max_curvature_exact']:.3f} 1/m, biarcs {row['max_curvature_biarcs']:.3f} 1/m")
    t_exact = optimize_program(exact, args.machine).duration
    t_arcs = optimize_program(interpret_file(args.program, nurbs="biarcs"), args.machine).duration
    print(f"optimum: exact {t_exact:.6f} s, biarcs {t_arcs:.6f} s (biarcs/exact - 1 = {t_arcs / t_exact - 1:+.3%})")
    if args.output:
        peaks = on_biarcs(args.output, args.machine)
        print("exact-curve feed along the biarcs: " + ", ".join(f"{k} {v:.4f}" for k, v in peaks.items()))


if __name__ == "__main__":
    main()
