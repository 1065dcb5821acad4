"""LinuxCNC example programs through ``optimize -o`` under jerk and force-rate limits.

Each program is placed in the Hexaglide's working volume as ``scripts/output_ncfiles.py`` places
it (:func:`contourfeed.planning.placement.fit_program`), read by the built-in interpreter with
rs274's default tool table (or by LinuxCNC's ``rs274`` where the built-in one declines), then
optimised, fitted, written and verified with ``jerk`` and ``force_rate`` (defaults 500 m/s^3 and
3e5 N/s). Prints one line per program: verified or not, optimum, executed duration, the
largest utilisations and the wall time; an error is printed as the CLI prints it.

Usage: python scripts/jerk_ncfiles.py NAME.ngc [...] [--jerk J] [--force-rate R]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "scripts"))

from output_ncfiles import FOLDER, read_example  # noqa: E402

from contourfeed.errors import ContourfeedError  # noqa: E402
from contourfeed.machines import load_machine  # noqa: E402
from contourfeed.output.emit import optimize_and_emit  # noqa: E402
from contourfeed.planning.placement import fit_program  # noqa: E402


def _option(argv: list[str], name: str, default: float) -> float:
    return float(argv[argv.index(name) + 1]) if name in argv else default


def main(argv: list[str]) -> int:
    jerk, force_rate = _option(argv, "--jerk", 500.0), _option(argv, "--force-rate", 3e5)
    values = {argv[i + 1] for i, a in enumerate(argv[:-1]) if a in ("--jerk", "--force-rate")}
    names = [a for a in argv if not a.startswith("--") and a not in values]
    machine = load_machine("hexaglide")
    for name in names:
        path = FOLDER / name
        started = time.perf_counter()
        try:
            program, _ = read_example(path)
            placed, origin, _ = fit_program(program, machine.working_volume)
            with tempfile.TemporaryDirectory() as folder:
                emitted = optimize_and_emit(placed, Path(folder) / "out.ngc", machine, origin=origin, jerk=jerk,
                                            force_rate=force_rate, force=True)
        except ContourfeedError as error:
            print(f"{name}: {error.format()} ({time.perf_counter() - started:.1f} s)", flush=True)
            continue
        v = emitted.verification
        peaks = ", ".join(f"{k} {x:.4f}" for k, x in v.max_utilization.items())
        print(f"{name}: {len(program.motions)} blocks, {'verified' if v.ok else 'FAILED'}, optimum "
              f"{emitted.result.duration:.4f} s, executed {v.duration_s:.4f} s, {peaks} "
              f"({time.perf_counter() - started:.1f} s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
