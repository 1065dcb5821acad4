"""Optimise every LinuxCNC example program on a machine (issue 5, acceptance 2).

Each program the built-in front end accepts is placed in the machine's working volume by
:func:`contourfeed.planning.placement.fit_program` (bounding-box centre to the working-volume centre,
scaled uniformly to fit if larger) and optimised; the outcome is one of

- ``optimised``: an optimal feed was found;
- ``error``: a clear error naming the block (unreachable pose, near-singularity, infeasible
  feed; :class:`contourfeed.errors.ContourfeedError` with a source line);
- ``excluded``: the front end rejects the program (lathe-only, unsupported feature, ...), with
  the reason (with ``--rs274``, programs needing a feature the built-in interpreter lacks are
  read with LinuxCNC's ``rs274`` instead);
- ``bug``: anything else (must stay 0).

Usage: python scripts/optimize_ncfiles.py [--machine hexaglide] [--max-grid-points N] [FOLDER]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

from contourfeed.errors import ContourfeedError, NCError, ResourceLimitError
from contourfeed.machines import load_machine
from contourfeed.nc import interpret_file
from contourfeed.nc.rs274_frontend import interpret_rs274
from contourfeed.planning.optimize import optimize_program
from contourfeed.planning.placement import fit_program

FOLDER = Path("/usr/share/linuxcnc/ncfiles")


def classify(path: Path, machine, max_grid_points: int | None, use_rs274: bool = False) -> tuple[str, str]:  # noqa: ANN001
    """(outcome, detail) for one program file."""
    frontend = "built-in"
    try:
        program = interpret_file(path, filename=str(path))
    except (NCError, ResourceLimitError) as error:
        if not (use_rs274 and "--frontend rs274" in error.message):
            return "excluded", error.format()
        try:
            program = interpret_rs274(path, filename=str(path))
            frontend = "rs274"
        except ContourfeedError as rs274_error:
            return "excluded", f"{error.format()}; rs274: {rs274_error.format()}"
    if not program.motions:
        return "excluded", "no motion"
    if any(m.kind == "arc" and m.normal is not None and abs(m.normal[1]) > 0.5 for m in program.motions) and all(
        abs(m.start[1] - m.end[1]) < 1e-12 for m in program.motions
    ):
        return "excluded", "lathe program (XZ plane only)"
    placed, origin, _ = fit_program(program, machine.working_volume)
    try:
        result = optimize_program(placed, machine, origin=origin, max_grid_points=max_grid_points)
    except ContourfeedError as error:
        if error.location is None or error.location.line is None:
            return "bug", f"error without a source line: {error.format()}"
        return "error", error.format()
    except Exception as error:  # noqa: BLE001 - counted as a bug
        return "bug", f"{type(error).__name__}: {error}"
    if not result.success:
        if result.location is None or result.location.line is None:
            return "bug", f"infeasible without a source line: {result.message}"
        return "error", f"{result.location}: error: {result.message}"
    return "optimised", f"{result.duration:.3f} s, {result.grid.s.size} points ({frontend} front end)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", default=str(FOLDER))
    parser.add_argument("--machine", default="hexaglide")
    parser.add_argument("--max-grid-points", type=int, default=None)
    parser.add_argument("--rs274", action="store_true",
                        help="retry with LinuxCNC's rs274 front end where the built-in one lacks a feature")
    args = parser.parse_args(argv)
    machine = load_machine(args.machine)
    counts: Counter[str] = Counter()
    for path in sorted(Path(args.folder).glob("*.ngc")):
        started = time.perf_counter()
        outcome, detail = classify(path, machine, args.max_grid_points, args.rs274)
        counts[outcome] += 1
        print(f"{outcome:9s} {time.perf_counter() - started:6.2f} s  {path.name}: {detail}", flush=True)
    print(" ".join(f"{k}={counts[k]}" for k in ("optimised", "error", "excluded", "bug")))
    return 1 if counts["bug"] else 0


if __name__ == "__main__":
    sys.exit(main())
