"""The output stage at real sizes: ``optimize -o`` (optimise, fit, write, verify) per stage.

A program file (e.g. a CAM raster) or the generated surfacing raster of
``benchmarks/optimize_large.py`` (``--blocks``) is optimised on the Hexaglide and written as an
annotated program by :func:`contourfeed.output.emit.optimize_and_emit` (by default no grid
refinement, ``--refinements 0``, so each stage runs once; written even when verification
fails, which is reported). Reported per stage: wall time, CPU time of the
process, parts, servo steps, and the per-block cost; the machine is shared, so the CPU time is
the steadier figure.

Usage: python benchmarks/output_large.py [PROGRAM.ngc] [--blocks 1500] [--origin 0,0,-1000]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "benchmarks"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("program", nargs="?", default=None)
    parser.add_argument("--blocks", type=int, default=1500, help="size of the generated raster (no PROGRAM)")
    parser.add_argument("--origin", default=None, help="program zero in machine coordinates, mm (X,Y,Z)")
    parser.add_argument("--refinements", type=int, default=0,
                        help="grid halvings allowed when verification fails (the CLI allows 2)")
    args = parser.parse_args(argv)

    import contourfeed.output.emit as emit
    from contourfeed.nc import interpret, interpret_file

    if args.program:
        program = interpret_file(Path(args.program), filename=args.program)
    else:
        from optimize_large import surfacing_program

        program = interpret(surfacing_program(args.blocks), filename="surfacing.ngc")
    origin = None if args.origin is None else np.array([float(v) for v in args.origin.split(",")]) * 1e-3
    cpu: dict[str, float] = {}
    original = {name: getattr(emit, name) for name in ("optimize_program", "fit_program_feed", "write_annotated",
                                                          "verify_program")}

    def timed(name: str, stage: str):  # noqa: ANN202
        def wrapper(*a, **k):  # noqa: ANN002, ANN003, ANN202
            started = time.process_time()
            try:
                return original[name](*a, **k)
            finally:
                cpu[stage] = cpu.get(stage, 0.0) + time.process_time() - started
        return wrapper

    for name, stage in (("optimize_program", "optimize"), ("fit_program_feed", "fit"), ("write_annotated", "write"),
                        ("verify_program", "verify")):
        setattr(emit, name, timed(name, stage))
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        kw = {} if origin is None else {"origin": origin}
        emitted = emit.optimize_and_emit(program, Path(folder) / "out.ngc", "hexaglide", refinements=args.refinements,
                                         force=True, **kw)
    total = time.perf_counter() - started
    result = emitted.result
    blocks = len(program.motions)
    model = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                  if line.startswith("model name")), platform.processor())
    import numba

    print(f"machine: {os.cpu_count()} cores, {model}; Python {platform.python_version()}, numpy {np.__version__}, "
          f"numba {numba.__version__}; load average {os.getloadavg()[0]:.1f}")
    print(f"program: {blocks} blocks, {len(result.path)} segments, {result.grid.s.size} grid points, "
          f"{len(emitted.feed.fit.parts)} parts, {emitted.verification.steps} servo steps")
    wall = {"optimize": result.timing["total_s"], **{k[:-2]: v for k, v in emitted.timing.items()}}
    if emitted.refinements:
        print(f"grid halvings: {emitted.refinements} (CPU times are sums over all attempts, wall times the last)")
    print("stages (wall / CPU s): " + ", ".join(f"{k} {wall.get(k, float('nan')):.2f} / {cpu.get(k, float('nan')):.2f}"
                                               for k in ("optimize", "fit", "write", "verify")))
    output_cpu = cpu["fit"] + cpu["write"] + cpu["verify"]
    print(f"total wall {total:.2f} s; fit + write + verify CPU {output_cpu:.2f} s = {output_cpu / cpu['optimize']:.2f} x "
          f"the optimisation; {1e3 * output_cpu / blocks:.2f} ms CPU per block")
    print(f"optimum {result.duration:.6f} s, fit {emitted.feed.fit.duration:.6f} s, executed "
          f"{emitted.verification.duration_s:.6f} s, verified {emitted.verification.ok}")
    return 0 if emitted.verification.ok else 1


if __name__ == "__main__":
    sys.exit(main())
