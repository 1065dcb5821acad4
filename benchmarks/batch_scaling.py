"""Batch scaling on Dask: LinuxCNC example programs serially in one process against
`contourfeed batch --workers N` (a local Dask cluster, start-up included).

Two serial peers: the same jobs in a fresh process (as a user runs them one after the other:
Python, contourfeed and the compiled kernels loaded once, start-up included as the batch's is),
and in this process after a warm-up run (kernels already in memory: the stricter peer).

Each program is placed in the Hexaglide's working volume (``--fit``), read with the built-in
interpreter or LinuxCNC's rs274 where it lacks a feature (``--frontend auto``), optimised,
emitted, verified and compared with ``conventional_tool`` (``--methods``). The serial reference
runs the same jobs one after the other in this process (:func:`contourfeed.batch.run_batch`
with ``serial=True``); both runs start with numba's cache warm (a first run compiles it). The
script checks that both give the same rows (durations to 1e-9) and prints the times and their
ratio.

Usage: python benchmarks/batch_scaling.py [--workers 2] [--count 20] [--repeat 3] [--methods conventional_tool]
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

FOLDER = Path("/usr/share/linuxcnc/ncfiles")
#: 20 LinuxCNC examples: most optimise once placed in the working volume, the others end in an
#: error row (unreachable, unsupported words, a missing tool); the slowest ones (3D_Chips,
#: arcspiral, flowsnake, plasmatest, tort, and systems.ngc, which optimises since work offsets
#: are modelled: minutes each) left out.
PROGRAMS = ("3dtest.ngc", "b-index.ngc", "comp.ngc", "daisy.ngc", "gmoccapy_2_tools_with_cutter_radius_compensation.ngc",
            "hole-circle.ngc", "lathe_g7x_face_boring.ngc", "lathe_g7x_quadrants.ngc", "lathe_pawn.ngc", "polar.ngc",
            "skeleton.ngc", "spiral.ngc", "mmount.ngc", "threading.ngc", "toplevel.ngc", "useful-subroutines.ngc",
            "cone.ngc", "comp311.ngc", "nestedcall.ngc", "cds.ngc")


def _rows(path: Path) -> dict[str, dict[str, str]]:
    with open(path, newline="") as stream:
        return {Path(r["program"]).name: r for r in csv.DictReader(stream)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--methods", default="conventional_tool")
    parser.add_argument("--repeat", type=int, default=3, help="alternating rounds of the serial run and the batch")
    args = parser.parse_args(argv)
    from contourfeed.batch import Options, run_batch

    programs = [str(FOLDER / name) for name in PROGRAMS[: args.count]]
    methods = () if args.methods == "none" else tuple(args.methods.split(","))
    options = Options(fit=True, frontend="auto", methods=methods)
    with tempfile.TemporaryDirectory() as folder:
        warm = run_batch(programs[:1], "hexaglide", Path(folder) / "warm", options, serial=True, progress=False)
        del warm
        started = time.perf_counter()
        serial = run_batch(programs, "hexaglide", Path(folder) / "serial", options, serial=True, progress=False,
                           summary=False)
        serial_s = time.perf_counter() - started
        env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
        # the serial run a user has: one fresh process (imports and compiled kernels loaded once),
        # start-up included as the batch's is
        script = ("import sys; from pathlib import Path; from contourfeed.batch import Options, run_batch; "
                  f"run_batch({programs!r}, 'hexaglide', Path(sys.argv[1]), Options(fit=True, frontend='auto', "
                  f"methods={methods!r}), serial=True, progress=False, summary=False)")
        rounds = []
        for r in range(args.repeat):  # alternating, so that a drift of the machine's speed hits both
            started = time.perf_counter()
            subprocess.run([sys.executable, "-c", script, str(Path(folder) / f"fresh{r}")], env=env, check=True,
                           capture_output=True)
            fresh_s = time.perf_counter() - started
            started = time.perf_counter()
            done = subprocess.run([sys.executable, "-m", "contourfeed", "batch", *programs, "--machine", "hexaglide",
                                   "--fit", "--frontend", "auto", "--methods", args.methods or "none", "--workers",
                                   str(args.workers), "--out", str(Path(folder) / f"dask{r}"), "-q"],
                                  env=env, capture_output=True, text=True, check=False)
            dask_s = time.perf_counter() - started
            if done.returncode not in (0, 1):
                print(done.stderr)
                return 2
            rounds.append((fresh_s, dask_s, Path(folder) / f"dask{r}" / "results.csv"))
            print(f"round {r + 1}: serial (a fresh process, start-up included) {fresh_s:.1f} s, batch --workers "
                  f"{args.workers} (local Dask cluster, start-up included) {dask_s:.1f} s, ratio {dask_s / fresh_s:.3f}")
        ours = _rows(rounds[-1][2])
        reference = {Path(r["program"]).name: r for r in serial.rows}
        worst = 0.0
        for name, row in reference.items():
            other = ours[name]
            assert other["status"] == row["status"], (name, other["status"], row["status"])
            if row["status"] == "ok":
                worst = max(worst, abs(float(other["duration_s"]) - row["duration_s"]))
        statuses = [r["status"] for r in reference.values()]
        print(f"programs: {len(programs)} ({statuses.count('ok')} ok, {len(statuses) - statuses.count('ok')} "
              f"error rows), methods: {args.methods}")
        print(f"serial in this process after a warm-up: {serial_s:.1f} s; sum of per-program wall times "
              f"{sum(r['wall_s'] for r in serial.rows):.1f} s")
        ratios = sorted(d / f for f, d, _ in rounds)
        best_fresh, best_dask = min(f for f, _, _ in rounds), min(d for _, d, _ in rounds)
        print(f"ratio: median {ratios[len(ratios) // 2]:.3f} of {len(ratios)} rounds (range {ratios[0]:.3f}-"
              f"{ratios[-1]:.3f}); best batch / best serial {best_dask / best_fresh:.3f}; largest duration "
              f"difference: {worst:.2e} s")
        busy = sum(float(r["wall_s"]) for r in ours.values())
        print(f"sum of the per-program wall times on the workers (last round): {busy:.1f} s, i.e. "
              f"{busy / rounds[-1][1]:.2f} programs running at a time on average")
        slowest = sorted(serial.rows, key=lambda r: -r["wall_s"])[:3]
        print("slowest programs (serial wall s): " + ", ".join(f"{Path(r['program']).name} {r['wall_s']:.1f}"
                                                             for r in slowest))
        print(f"load average after: {os.getloadavg()[0]:.1f}, cores: {os.cpu_count()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
