"""Accuracy figures of the path geometry on seeded random corners (run on demand).

    PYTHONPATH=src python scripts/path_accuracy.py [corners]

Prints the largest finite-difference derivative error of blends and helices, the largest
blend deviation / tolerance, position gap, and relative curvature jump at blend joins.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path as FilePath

import numpy as np

sys.path.insert(0, str(FilePath(__file__).resolve().parents[1]))

from contourfeed.path import Blend, build_path, smooth_corners  # noqa: E402
from tests.path.checks import derivative_errors, speed_error  # noqa: E402
from tests.path.test_corners import _curvature_scale, measured_deviation, random_corner  # noqa: E402


def main(corners: int = 300) -> None:
    rng = np.random.default_rng(2024)
    tol = 0.01e-3
    worst = dict(deriv1=0.0, deriv2=0.0, speed=0.0, ratio=0.0, gap=0.0, curvature=0.0)
    arc_worst = [0.0, 0.0]
    for k in range(corners):
        angle = math.pi * (1 - 10 ** rng.uniform(-2.7, 0)) if k % 3 else rng.uniform(0, math.pi)
        angle = min(angle, math.pi - 2.1e-3)
        # corners at zero: finite differences of sub-micrometre blends need small coordinates
        path = build_path(random_corner(rng, angle, tiny=bool(k % 2), at_origin=True))
        smoothed = smooth_corners(path)
        blend = next(seg for seg in smoothed.segments if isinstance(seg, Blend))
        for seg in path.segments:
            if seg.kind == "arc":
                e1, e2 = derivative_errors(seg)
                arc_worst = [max(arc_worst[0], e1), max(arc_worst[1], e2)]
        e1, e2 = derivative_errors(blend)
        gap = np.abs(smoothed.end_pose[:-1] - smoothed.start_pose[1:]).max()
        jumps = [
            np.linalg.norm(smoothed.end_curvature[i, :3] - smoothed.start_curvature[i + 1, :3])
            / _curvature_scale(smoothed, i)
            for i in range(len(smoothed) - 1)
        ]
        current = dict(deriv1=e1, deriv2=e2, speed=speed_error(blend),
                       ratio=measured_deviation(blend, *path.segments) / tol, gap=gap, curvature=max(jumps))
        worst = {key: max(value, current[key]) for key, value in worst.items()}
    print(f"{corners} random corners (half tiny blocks, a third near reversals):")
    print(f"  blend  max rel. derivative error x' {worst['deriv1']:.2e}  x'' {worst['deriv2']:.2e}")
    print(f"  arcs   max rel. derivative error x' {arc_worst[0]:.2e}  x'' {arc_worst[1]:.2e}")
    print(f"  blend  max | |x'| - 1 | {worst['speed']:.2e}")
    print(f"  max deviation / tol {worst['ratio']:.4f}")
    print(f"  max position gap {worst['gap']:.2e} m, max relative curvature jump {worst['curvature']:.2e}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 300)
