"""Whole-program benchmark: a generated surfacing program end to end on the Hexaglide.

The program: a raster over a 400 mm x 300 mm field of a smooth surface z = f(x, y), passes
along X of short G1 segments (``--step`` mm), joined by G2/G3 half circles at the pass ends,
under G64 P0.01 (``--tolerance``), F3000; ``--blocks`` motion blocks in all. Stages timed: parse (built-in
interpreter), path and smoothing, grid, dynamics and rows, solve. Peak memory is the process's
maximum resident set size (``resource.getrusage``). The peer is LinuxCNC's ``rs274``
interpreting the same program (where installed): the parse stage's ratio to it is reported.

Usage: python benchmarks/optimize_large.py [--blocks 100000] [--step 0.4]
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def surfacing_program(blocks: int, step_mm: float = 0.4, width_mm: float = 400.0, tolerance_mm: float = 0.01) -> str:
    """RS274/NGC text of the raster with about ``blocks`` motion blocks."""
    per_pass = int(round(width_mm / step_mm))
    passes = max(1, round(blocks / (per_pass + 2)))
    stepover = 300.0 / passes
    lines = [f"G21 G90 G17 G64 P{tolerance_mm:g}", "F3000", f"G0 X{-width_mm / 2:.4f} Y-150 Z5", "G1 Z0"]
    x = np.linspace(-width_mm / 2, width_mm / 2, per_pass + 1)
    count = 2
    for k in range(passes):
        y = -150.0 + k * stepover
        xs = x if k % 2 == 0 else x[::-1]
        z = 4.0 * np.sin(xs / 6.0) * np.cos(y / 8.0)
        for xi, zi in zip(xs[1:], z[1:]):
            lines.append(f"G1 X{xi:.4f} Y{y:.4f} Z{zi:.4f}")
        count += per_pass
        if k + 1 < passes:
            end = xs[-1]
            zi = 4.0 * np.sin(end / 6.0) * np.cos((y + stepover) / 8.0)
            arc = "G3" if k % 2 == 0 else "G2"
            lines.append(f"G1 Z{zi:.4f}")
            lines.append(f"{arc} X{end:.4f} Y{y + stepover:.4f} R{stepover / 2:.4f}")
            count += 2
    lines += ["G0 Z5", "M2"]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--blocks", type=int, default=100_000)
    parser.add_argument("--step", type=float, default=0.4, help="segment length (mm)")
    parser.add_argument("--tolerance", type=float, default=0.01, help="G64 P (mm; Q = P merges)")
    parser.add_argument("--workers", type=int, default=None, help="processes for the path stage")
    parser.add_argument("--chunk-intervals", type=int, default=None, help="grid intervals solved at a time")
    args = parser.parse_args(argv)

    from contourfeed.nc import interpret
    from contourfeed.planning.optimize import optimize_program

    text = surfacing_program(args.blocks, args.step, tolerance_mm=args.tolerance)
    with tempfile.TemporaryDirectory() as folder:
        program_file = Path(folder) / "surfacing.ngc"
        program_file.write_text(text)
        peer = None
        rs274 = shutil.which("rs274")
        if rs274:
            started = time.perf_counter()
            subprocess.run([rs274, "-g", str(program_file), str(Path(folder) / "out.txt")],
                           stdin=subprocess.DEVNULL, capture_output=True, check=False)
            peer = time.perf_counter() - started
        started = time.perf_counter()
        program = interpret(text, filename="surfacing.ngc")
        parse_s = time.perf_counter() - started
        options = {} if args.chunk_intervals is None else {"chunk_intervals": args.chunk_intervals}
        if args.workers is not None:
            options["workers"] = args.workers
        result = optimize_program(program, "hexaglide", **options)
        total = parse_s + result.timing["total_s"]
    usage, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    peak = max(usage.ru_maxrss, children.ru_maxrss) / 1024.0  # KiB -> MiB on Linux; largest process
    cpu_s = usage.ru_utime + usage.ru_stime + children.ru_utime + children.ru_stime
    blocks = len(program.motions)
    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor())
    print(f"machine: {shutil.os.cpu_count()} cores, {cpu}; Python {platform.python_version()}, numpy {np.__version__}")
    print(f"program: {blocks} blocks, {len(result.path)} segments "
          f"({sum(seg.kind == 'blend' for seg in result.path.segments)} smoothing blocks), "
          f"{result.grid.s.size} grid points ({result.grid.reversals} reversal points)")
    print(f"status: {result.status}; cycle time {result.duration:.3f} s; {result.message}")
    stages = {"parse_s": parse_s, **{k: v for k, v in result.timing.items() if k not in ("parse_s", "total_s")}}
    print("stages: " + ", ".join(f"{k[:-2]} {v:.2f} s" for k, v in stages.items()))
    print(f"wall time {total:.2f} s (CPU {cpu_s:.2f} s incl. path workers and rs274), peak RSS {peak:.0f} MiB, "
          f"{blocks / total:.0f} blocks/s; load average {os.getloadavg()[0]:.1f}")
    if peer is not None:
        print(f"peer: rs274 interprets the same program in {peer:.2f} s; built-in parse / rs274 = {parse_s / peer:.2f}")
    return 0 if result.success else 1


if __name__ == "__main__":
    sys.exit(main())
