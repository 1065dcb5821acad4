"""G5.2 NURBS at CAM scale: the exact curve against LinuxCNC's biarcs, same program, same run.

Generates a program of ``--blocks`` G5.2/G5.3 sequences (cubic, 6 control points each with
random weights, a random walk of 2 mm steps inside the Hexaglide's working volume; seeded), and
times each stage for ``--nurbs exact`` and ``--nurbs biarcs`` (the peer: what LinuxCNC's task
runs, 48 arcs per NURBS): interpretation, ``build_path``, the grid, and ``optimize_program``
(the whole solve, default options). CPU times (the robust figure on a shared machine) and wall
times; the optimum durations of both, and their ratio.

Run: ``python benchmarks/nurbs_cam.py [--blocks 500]``.
"""

from __future__ import annotations

import argparse
import math
import platform
import random
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy  # noqa: E402

from contourfeed.nc import interpret_file  # noqa: E402
from contourfeed.path import build_path  # noqa: E402
from contourfeed.path.grid import build_grid  # noqa: E402
from contourfeed.planning.optimize import optimize_program  # noqa: E402


def generate(blocks: int, seed: int = 1) -> str:
    """A program of ``blocks`` G5.2 NURBS (mm), tangent-free joins, inside |x|, |y| < 150."""
    rng = random.Random(seed)
    lines = ["G21 G90 G17 G64", "G0 X0 Y0 Z0", "G1 X1 Y0 F20000"]
    x, y, angle = 1.0, 0.0, 0.0
    for _ in range(blocks):
        points = []
        for _ in range(5):
            angle += rng.uniform(-0.5, 0.5) + (0.3 if math.hypot(x, y) > 100 else 0.0)
            x, y = x + 2 * math.cos(angle), y + 2 * math.sin(angle)
            points.append((x, y))
        lines.append(f"G5.2 X{points[0][0]:.4f} Y{points[0][1]:.4f} P1 L4")
        lines += [f"X{px:.4f} Y{py:.4f} P{rng.uniform(0.5, 2):.3f}" for px, py in points[1:]]
        lines.append("G5.3")
    return "\n".join(lines + ["M2"]) + "\n"


def _timed(function, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202
    wall, cpu = time.perf_counter(), time.process_time()
    value = function(*args, **kwargs)
    return value, time.perf_counter() - wall, time.process_time() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--blocks", type=int, default=500)
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
          f"numpy {numpy.__version__}; {args.blocks} G5.2 blocks")
    with tempfile.TemporaryDirectory() as folder:
        program = Path(folder) / "nurbs_cam.ngc"
        program.write_text(generate(args.blocks))
        optimize_program(interpret_file(program))  # compile the kernels first (numba)
        durations = {}
        print("| mode | segments | interpret s | build_path s | grid s (points) | optimize s | optimum s |")
        print("|---|---|---|---|---|---|---|")
        for mode in ("exact", "biarcs"):
            parsed, _, t_parse = _timed(interpret_file, program, nurbs=mode)
            path, _, t_build = _timed(build_path, parsed, (0.0, 0.0, -1.0))
            grid, _, t_grid = _timed(build_grid, path)
            result, wall, t_opt = _timed(optimize_program, parsed)
            durations[mode] = result.duration
            print(f"| {mode} | {len(path.segments)} | {t_parse:.2f} | {t_build:.2f} | {t_grid:.2f} ({grid.s.size}) "
                  f"| {t_opt:.1f} (wall {wall:.1f}) | {result.duration:.4f} |")
        print(f"optimum biarcs / exact - 1 = {durations['biarcs'] / durations['exact'] - 1:+.3%}; times in CPU seconds")


if __name__ == "__main__":
    main()
