"""`contourfeed parse` against LinuxCNC's `rs274` on the largest LinuxCNC example programs,
each as a user runs it: a fresh process, start-up included, the listing written to a file.

Ours: ``python -m contourfeed parse FILE > out`` (the interpreter running the console script
runs, without a launcher such as a pyenv shim in between). Theirs: ``rs274 -g FILE out``
(its canonical commands to a file, as ``--frontend rs274`` runs it). The programs: the N largest ``.ngc`` files of the Debian
package's examples and any files given with ``--program`` (e.g. the large trajectory-planner
test programs of a LinuxCNC source checkout, ``tests/trajectory-planner/circular-arcs/nc_files/
performance/``). A program either interpreter rejects is listed and left out of the ratio;
where both list motions, their counts must agree (splines excepted: rs274 prints one
NURBS_FEED, we list the arcs LinuxCNC's task runs). Median of ``--repeat`` rounds, rs274, ours
and a bare ``python -c pass`` (the interpreter's own start-up, the floor of ours) taking turns
in each round; wall clock and CPU time (the children's user + system). The modules are compiled
to bytecode first, as ``pip install`` does.

Run: ``python benchmarks/parse_largest.py [--count 5] [--program FILE ...] [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import compileall
import os
import re
import resource
import subprocess
import sys
import tempfile
import statistics
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from nc_throughput import machine  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
NCFILES = Path("/usr/share/linuxcnc/ncfiles")
_RS274_MOTION = re.compile(r"^ *\d+ N\S* +(STRAIGHT_TRAVERSE|STRAIGHT_FEED|ARC_FEED)\(", re.MULTILINE)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_once(command: list[str], out: Path | None, env: dict[str, str]) -> tuple[float, float, int]:
    """Wall and CPU time (s) of one run writing stdout to ``out`` (None: the command writes its
    own file); the exit status."""
    wall, cpu = time.perf_counter(), _children_cpu()
    with open(out if out is not None else os.devnull, "w") as stream:
        status = subprocess.run(command, stdout=stream, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
                                env=env, check=False).returncode
    return time.perf_counter() - wall, _children_cpu() - cpu, status


def run_alternating(commands: list[tuple[list[str], Path | None]], repeat: int,
                    env: dict[str, str]) -> list[tuple[float, float, int]]:
    """Median wall and CPU time of each command over ``repeat`` rounds, the commands taking turns
    within each round (the machine's speed drifts; alternating keeps the ratios fair)."""
    times: list[list[tuple[float, float]]] = [[] for _ in commands]
    status = [0] * len(commands)
    for _ in range(repeat):
        for k, (command, out) in enumerate(commands):
            wall, cpu, status[k] = run_once(command, out, env)
            times[k].append((wall, cpu))
    return [(statistics.median(w for w, _ in t), statistics.median(c for _, c in t), s)
            for t, s in zip(times, status, strict=True)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=5, help="the N largest Debian-shipped examples")
    parser.add_argument("--program", action="append", default=[], help="another program (repeatable)")
    parser.add_argument("--repeat", type=int, default=5, help="rounds (median)")
    parser.add_argument("--baseline", default=None, metavar="SRC",
                        help="another version's src folder (e.g. a checkout of an older commit), run in the same "
                             "rounds: its times in two more columns")
    args = parser.parse_args()
    programs = sorted(NCFILES.glob("*.ngc"), key=lambda p: -p.stat().st_size)[: args.count]
    programs += [Path(p) for p in args.program]
    # as installed: pip compiles the modules to bytecode; a PYTHONDONTWRITEBYTECODE environment
    # would otherwise compile them anew in every run
    compileall.compile_dir(str(REPO / "src"), quiet=1)
    if args.baseline:
        compileall.compile_dir(args.baseline, quiet=1)
    before = " before wall s | before CPU s |" if args.baseline else ""
    print(machine())
    print(f"| program | lines | motions | rs274 wall s | ours wall s | ratio (wall) | rs274 CPU s | ours CPU s | "
          f"ratio (CPU) | python -c pass wall s |{before}")
    print("|---|---|---|---|---|---|---|---|---|---|" + ("---|---|" if args.baseline else ""))
    with tempfile.TemporaryDirectory() as folder:
        home = Path(folder) / "home"  # rs274 keeps its tool table in $HOME/.tool.mmap
        home.mkdir()
        env = dict(os.environ, PYTHONPATH=str(REPO / "src"), HOME=str(home))
        ours_out, theirs_out = Path(folder) / "ours.txt", Path(folder) / "rs274.txt"
        for program in programs:
            lines = program.read_text(errors="replace").count("\n")
            commands = [
                (["rs274", "-g", str(program), str(theirs_out)], None),
                ([sys.executable, "-m", "contourfeed", "parse", str(program)], ours_out),
                ([sys.executable, "-c", "pass"], None),
            ]
            if args.baseline:
                commands.append((["env", f"PYTHONPATH={args.baseline}", sys.executable, "-m", "contourfeed", "parse",
                                  str(program)], None))
            theirs, ours, bare, *old = run_alternating(commands, args.repeat, env)
            old_text = f" {old[0][0]:.3f} | {old[0][1]:.3f} |" if old else ""
            listed = ours_out.read_text().splitlines()
            motions = int(listed[-1].split()[0]) if ours[2] == 0 and listed else None
            canonical = len(_RS274_MOTION.findall(theirs_out.read_text()))
            if ours[2] != 0 or "PROGRAM_END" not in theirs_out.read_text() and canonical == 0:
                print(f"| {program.name} | {lines} | rejected (ours exit {ours[2]}) | | | | | | | |")
                continue
            splines = "NURBS_FEED" in theirs_out.read_text()
            if not splines and motions != canonical:
                print(f"{program.name}: {motions} motions, rs274 {canonical}", file=sys.stderr)
                return 1
            print(f"| {program.name} | {lines} | {motions}{' (splines)' if splines else ''} | {theirs[0]:.3f} | "
                  f"{ours[0]:.3f} | {theirs[0] / ours[0]:.2f} | {theirs[1]:.3f} | {ours[1]:.3f} | "
                  f"{theirs[1] / ours[1]:.2f} | {bare[0]:.3f} |{old_text}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
