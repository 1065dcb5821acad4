"""Interpretation throughput: the built-in interpreter against LinuxCNC's rs274, same file, same run.

Generates a program of at least 100 000 lines (G1 lines, G2/G3 arcs in centre and radius
format, parameter arithmetic and expressions with functions), checks that both interpreters
accept it and produce the same number of motions, then times each (best of ``--repeat`` runs,
wall clock and CPU time): our :func:`contourfeed.nc.interpret_file` in-process, and
``rs274 -g`` as a subprocess writing its canonical output to a file (as ``--frontend rs274``
does). CPU time (user + system, children included for rs274) is the robust figure on a
shared machine; wall clock is reported too.

Run: ``python benchmarks/nc_throughput.py [--lines 100000] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import platform
import random
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy  # noqa: E402

from contourfeed.nc import interpret_file  # noqa: E402


def generate(lines: int, seed: int = 1) -> str:
    """A valid program of ``lines`` motion/parameter lines plus a header and M2."""
    rng = random.Random(seed)
    out = ["%", "G21 G90 G17 G64 P0.01", "F1500", "#1=0", "#<depth>=-1.5"]
    x = y = 0.0
    for i in range(lines):
        kind = i % 20
        if kind < 11:  # 55 % straight lines
            x = round(rng.uniform(-50, 50), 3)
            y = round(rng.uniform(-50, 50), 3)
            out.append(f"G1 X{x:.3f} Y{y:.3f}")
        elif kind < 14:  # 15 % centre-format arcs
            out.append(f"G2 X{x + 10:.3f} Y{y:.3f} I5 J0")
            x += 10
        elif kind < 16:  # 10 % radius-format arcs
            out.append(f"G3 X{x - 10:.3f} Y{y:.3f} R5")
            x -= 10
        elif kind == 16:  # 5 % parameter arithmetic with a function
            out.append("#1=[#1+1] G1 Z[SIN[#1*7]*2+#<depth>]")
        elif kind == 17:  # 5 % expressions with literal numbers
            out.append(f"G1 X[{x:.3f}+0] Y[{y:.3f}*1] Z[ABS[#<depth>]-2]")
        else:  # 10 % lines with a line number and a comment
            out.append(f"N{i % 99999} G1 X{x:.3f} Y{y:.3f} (comment {i})")
    out += ["M2", "%"]
    return "\n".join(out) + "\n"


def _cpu() -> float:
    """CPU time (user + system) of this process and its finished children, s."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def time_best(function, repeat: int) -> tuple[float, float, object]:  # noqa: ANN001
    """Best wall-clock and best CPU time of ``repeat`` calls, and the last result."""
    best_wall = best_cpu = float("inf")
    result = None
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), _cpu()
        result = function()
        best_wall = min(best_wall, time.perf_counter() - wall)
        best_cpu = min(best_cpu, _cpu() - cpu)
    return best_wall, best_cpu, result


def machine() -> str:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import os

    return (
        f"{os.cpu_count()} cores ({cpu}), Python {platform.python_version()}, numpy {numpy.__version__}, "
        f"{platform.system()} {platform.release()}"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    rs274 = shutil.which("rs274")
    if rs274 is None:
        print("rs274 not found (install linuxcnc-uspace)", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as tmp:
        program = Path(tmp) / "bench.ngc"
        program.write_text(generate(args.lines))
        n_lines = sum(1 for _ in program.open())

        def ours() -> int:
            return len(interpret_file(program).motions)

        def theirs() -> int:
            out = Path(tmp) / "canon.txt"
            done = subprocess.run([rs274, "-g", str(program), str(out)], stdin=subprocess.DEVNULL,
                                  capture_output=True, text=True, check=False)
            if done.returncode != 0:
                raise RuntimeError(done.stdout + done.stderr)
            text = out.read_text()
            return sum(text.count(name) for name in ("STRAIGHT_FEED(", "STRAIGHT_TRAVERSE(", "ARC_FEED("))

        t_ours, c_ours, m_ours = time_best(ours, args.repeat)
        t_rs, c_rs, m_rs = time_best(theirs, args.repeat)
    if m_ours != m_rs:
        print(f"motion counts differ: ours {m_ours}, rs274 {m_rs}", file=sys.stderr)
        return 1
    print(f"program: {n_lines} lines, {m_ours} motions (best of {args.repeat})")
    print(f"{'':22}{'wall s':>8}{'lines/s':>11}{'CPU s':>8}{'lines/s (CPU)':>15}")
    for name, wall, cpu in (("contourfeed builtin", t_ours, c_ours), ("rs274 -g", t_rs, c_rs)):
        print(f"{name:22}{wall:8.3f}{n_lines / wall:11,.0f}{cpu:8.3f}{n_lines / cpu:15,.0f}")
    print(f"ratio ours/rs274 throughput: wall {t_rs / t_ours:.2f}, CPU {c_rs / c_ours:.2f}")
    print(f"machine: {machine()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
