"""Time ``contourfeed demo`` cold (no compiled-kernel cache: as after a fresh install) and warm.

Two set-ups, each run cold then warm in fresh processes:

* ``source``: the working tree (``PYTHONPATH=src``) after deleting numba's cache files under
  ``src`` (``*.nbi``, ``*.nbc``);
* ``install`` (``--install``): ``pip install --no-deps .`` into a new virtual environment that
  sees this interpreter's packages (numpy, numba, ...), then the installed ``contourfeed demo``
  from an empty folder: exactly the README's main command after ``pip install .``.

Reported: wall time, the child's CPU time (user + system) and the load average, since the
machine may be shared. The target is at most 60 s cold.

Run: ``python benchmarks/demo_time.py [--install]`` from the repository root.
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

REPO = Path(__file__).resolve().parents[1]


def clear_numba_cache(root: Path) -> int:
    files = [p for p in root.rglob("*") if p.suffix in (".nbi", ".nbc")]
    for p in files:
        p.unlink()
    return len(files)


def timed(command: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float, str]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{done.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stdout


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--install", action="store_true", help="Also time a fresh pip install in a venv.")
    args = parser.parse_args()
    print(f"nproc {os.cpu_count()}, {cpu_model()}, Python {platform.python_version()}, numpy {np.__version__}")
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        work = Path(scratch)
        env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
        removed = clear_numba_cache(REPO / "src")
        for label in ("cold", "warm"):
            out = work / f"source_{label}"
            load = os.getloadavg()[0]
            wall, cpu, stdout = timed([sys.executable, "-m", "contourfeed", "demo", "--out", str(out)], work, env)
            rows.append(("source", label, wall, cpu, load))
            print(f"source {label}: wall {wall:.1f} s, CPU {cpu:.1f} s, load {load:.1f}", flush=True)
        print(f"(removed {removed} cache files before the cold run)")
        print(stdout)
        if args.install:
            venv = work / "venv"
            subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
            pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "--no-deps", "-q"]
            subprocess.run([*pip, str(REPO)], check=True, cwd=work)
            env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
            for label in ("cold", "warm"):
                out = work / f"install_{label}"
                load = os.getloadavg()[0]
                wall, cpu, _ = timed([str(venv / "bin" / "contourfeed"), "demo", "--out", str(out)], work, env)
                rows.append(("install", label, wall, cpu, load))
            print(f"install {label}: wall {wall:.1f} s, CPU {cpu:.1f} s, load {load:.1f}", flush=True)
    print("| set-up | run | wall s | CPU s | load average (1 min) |")
    print("|---|---|---|---|---|")
    for setup, label, wall, cpu, load in rows:
        print(f"| {setup} | {label} | {wall:.1f} | {cpu:.1f} | {load:.1f} |")
    cold = {s: w for s, l, w, _, _ in rows if l == "cold"}
    warm = {s: w for s, l, w, _, _ in rows if l == "warm"}
    for setup in cold:
        print(f"{setup}: cold / warm = {cold[setup] / warm[setup]:.2f}")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
