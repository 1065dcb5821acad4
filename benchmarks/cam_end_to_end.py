"""End-to-end benchmark of ``contourfeed optimize`` on CAM-like programs at real sizes (issue 16).

Programs (deterministic, seeded):

- ``raster``: a zig-zag raster over a smooth bumpy surface z = f(x, y) inside +-80 mm in X/Y and
  about -16..0 mm in Z: passes along X of G1 segments of 0.1-0.5 mm (random lengths), G64 P0.01,
  F 2000-6000 mm/min (one feed per pass), a retract, a rapid and a plunge between passes;
- ``waterline``: constant-Z contours of a bumpy mound (a closed loop per Z level, 0.1-0.5 mm G1
  segments, same feeds and G64 P0.01), rapids between the levels;
- ``ncfile:NAME``: the largest LinuxCNC example programs (``--ncfiles N`` takes the N largest
  ``.ngc`` under /usr/share/linuxcnc/ncfiles), placed in the working volume as
  ``scripts/optimize_ncfiles.py`` does (``contourfeed.planning.placement.fit_program``: bounding-box
  centre to the working-volume centre; passed as ``--origin``; a program that would need
  scaling is skipped, the CLI has no scale option); the built-in front end, or ``--frontend
  rs274`` where the built-in one rejects the program.

Each run is ``python -m contourfeed optimize PROG [-o OUT] --report R.json --force -q`` in a
subprocess (the CLI is the stable interface). ``--force`` replaces earlier files and also
writes an output that fails verification: such a run is reported as VERIFICATION FAILED (the
CLI without ``--force`` would exit with an error and write no report). The subprocess is started through a small
bootstrap that wraps, where they exist, a few package functions with timers (the report's
``timing`` dict covers parse, path, grid, dynamics, solve of the *last* optimisation only; it has
no certificate, fit, write or verify times and no time for the optimisations repeated by grid
refinements). The bootstrap logs stage begin/end events to a file, flushed at once, so a run
stopped at ``--timeout`` is reported with the stage(s) it was in (and, with ``--pyspy``, a
``py-spy dump`` of its stack). Peak memory: the child's ru_maxrss (written at exit), or the last
VmHWM polled from /proc when the run was stopped.

``--profile DIR`` records each run with ``py-spy record --format raw`` (collapsed stacks; about
100 samples per second) and prints the hot functions by inclusive (cumulative) and own time.

Usage::

    python benchmarks/cam_end_to_end.py --sizes 15k --kinds raster waterline --modes plain output \\
        --timeout 1200 --json cam.json
    python benchmarks/cam_end_to_end.py --kinds none --ncfiles 3 --modes plain --timeout 600
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

NCFILES = Path("/usr/share/linuxcnc/ncfiles")
SIZES = {"2k": 2_000, "15k": 15_000, "100k": 100_000, "1M": 1_000_000}
FEEDS = (2000, 3000, 4000, 5000, 6000)
HALF = 80.0  # mm: the part spans -HALF..HALF in X and Y
CLEAR = 5.0  # mm above the part's top for rapids


# ----------------------------------------------------------------------------- programs


def surface(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Smooth bumpy surface (mm), about -16..0."""
    return (-8.0 + 4.0 * np.sin(x / 11.0) * np.cos(y / 13.0) + 2.5 * np.sin((x + 0.6 * y) / 7.0)
            + 1.0 * np.cos(np.hypot(x, y) / 4.0))


def _steps(rng: np.random.Generator, length: float) -> np.ndarray:
    """Cumulative stations 0..length with random 0.1-0.5 mm steps (last one to the end)."""
    steps = rng.uniform(0.1, 0.5, size=int(length / 0.1) + 2)
    stations = np.concatenate([[0.0], np.cumsum(steps)])
    stations = stations[stations < length - 0.1]
    return np.append(stations, length)


def raster_program(blocks: int, seed: int = 16) -> str:
    """Zig-zag raster along X over :func:`surface`, about ``blocks`` motion blocks."""
    rng = np.random.default_rng(seed)
    width = 2 * HALF
    per_pass = width / 0.3 + 4  # mean segment 0.3 mm, + retract, rapid, rapid, plunge
    passes = max(2, round(blocks / per_pass))
    lines = ["(contourfeed benchmark: zig-zag raster over a bumpy surface)",
             "G21 G90 G17 G40 G49 G64 P0.01", f"G0 Z{CLEAR:.4f}"]
    for k in range(passes):
        y = -HALF + width * k / (passes - 1)
        x = -HALF + _steps(rng, width)
        if k % 2:
            x = x[::-1]
        z = surface(x, np.full_like(x, y))
        feed = FEEDS[int(rng.integers(len(FEEDS)))]
        lines.append(f"G0 X{x[0]:.4f} Y{y:.4f}")
        lines.append(f"G0 Z{z[0] + 1.0:.4f}")
        lines.append(f"G1 Z{z[0]:.4f} F2000")
        lines.append(f"F{feed}")
        lines.extend(f"G1 X{xi:.4f} Z{zi:.4f}" for xi, zi in zip(x[1:], z[1:]))
        lines.append(f"G0 Z{CLEAR:.4f}")
    lines += ["G0 X0 Y0", "M2"]
    return "\n".join(lines) + "\n"


def _mound_radius(theta: np.ndarray, level: float) -> np.ndarray:
    """Radius (mm) of the waterline contour at angle ``theta`` and depth ``level`` (0..1)."""
    base = 30.0 + 45.0 * level
    return base * (1.0 + 0.06 * np.sin(5 * theta + 3 * level) + 0.03 * np.cos(3 * theta - 7 * level)
                   + 0.015 * np.sin(11 * theta))


def waterline_program(blocks: int, seed: int = 16) -> str:
    """Constant-Z closed contours of a bumpy mound, about ``blocks`` motion blocks."""
    rng = np.random.default_rng(seed)
    dense = np.linspace(0.0, 2 * np.pi, 20001)
    perimeters = []
    for level in np.linspace(0.0, 1.0, 5):
        r = _mound_radius(dense, level)
        xy = np.stack([r * np.cos(dense), r * np.sin(dense)])
        perimeters.append(np.hypot(*np.diff(xy, axis=1)).sum())
    per_level = float(np.mean(perimeters)) / 0.3 + 4
    levels = max(2, round(blocks / per_level))
    lines = ["(contourfeed benchmark: waterline of a bumpy mound)",
             "G21 G90 G17 G40 G49 G64 P0.01", f"G0 Z{CLEAR:.4f}"]
    for k in range(levels):
        level = k / (levels - 1)
        z = -1.0 - 24.0 * level
        r = _mound_radius(dense, level)
        xy = np.stack([r * np.cos(dense), r * np.sin(dense)])
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=1)))])
        stations = _steps(rng, arc[-1])
        theta = np.interp(stations, arc, dense)
        theta[-1] = dense[-1]
        rs = _mound_radius(theta, level)
        xs, ys = rs * np.cos(theta), rs * np.sin(theta)
        xs[-1], ys[-1] = xs[0], ys[0]
        feed = FEEDS[int(rng.integers(len(FEEDS)))]
        lines.append(f"G0 X{xs[0]:.4f} Y{ys[0]:.4f}")
        lines.append(f"G0 Z{z + 1.0:.4f}")
        lines.append(f"G1 Z{z:.4f} F2000")
        lines.append(f"F{feed}")
        lines.extend(f"G1 X{xi:.4f} Y{yi:.4f}" for xi, yi in zip(xs[1:], ys[1:]))
        lines.append(f"G0 Z{CLEAR:.4f}")
    lines += ["G0 X0 Y0", "M2"]
    return "\n".join(lines) + "\n"


def largest_ncfiles(count: int) -> list[Path]:
    if count <= 0 or not NCFILES.is_dir():
        return []
    return sorted(NCFILES.rglob("*.ngc"), key=lambda p: p.stat().st_size, reverse=True)[:count]


def place_ncfile(path: Path) -> tuple[list[str], str]:
    """Extra CLI options (frontend, origin) for a foreign program, or raise ValueError."""
    from contourfeed.errors import ContourfeedError
    from contourfeed.machines import load_machine
    from contourfeed.nc import interpret_file
    from contourfeed.planning.placement import fit_program

    options: list[str] = []
    try:
        program = interpret_file(path, filename=str(path))
    except ContourfeedError as error:
        if "rs274" not in error.message or shutil.which("rs274") is None:
            raise ValueError(error.format()) from None
        from contourfeed.nc.rs274_frontend import interpret_rs274

        program = interpret_rs274(path, filename=str(path))
        options = ["--frontend", "rs274"]
    _, origin, factor = fit_program(program, load_machine("hexaglide").working_volume)
    if factor < 1.0:
        raise ValueError(f"needs scaling by {factor:.3g} to fit (the CLI has no scale option)")
    mm = origin * 1e3
    options += ["--origin", f"{mm[0]:.6f},{mm[1]:.6f},{mm[2]:.6f}"]
    return options, ("rs274" if options[0] == "--frontend" else "builtin")


# ----------------------------------------------------------------------------- the child

#: Run in the subprocess: timers around package functions (where they exist), stage events to
#: the log named by CF_BENCH_LOG, ru_maxrss at exit; then ``python -m contourfeed`` with argv.
BOOTSTRAP = r'''
import atexit, functools, importlib, json, os, resource, runpy, sys, time
_log = open(os.environ["CF_BENCH_LOG"], "a", buffering=1)
def _ev(kind, stage):
    _log.write(json.dumps({"ev": kind, "stage": stage, "t": time.perf_counter()}) + "\n")
atexit.register(lambda: _log.write(json.dumps({"ev": "exit", "maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}) + "\n"))
_ev("start", "import")
def _timed(stage, f):
    @functools.wraps(f)
    def wrapper(*a, **k):
        _ev("begin", stage)
        try:
            return f(*a, **k)
        finally:
            _ev("end", stage)
    wrapper.__cf_bench__ = True
    return wrapper
def _with_ticks(f):
    @functools.wraps(f)
    def wrapper(*a, **k):
        inner = k.get("progress") or (lambda stage: None)
        current = []
        def tick(stage):
            if current:
                _ev("end", current.pop())
            _ev("begin", stage); current.append(stage)
            inner(stage)
        k["progress"] = tick
        _ev("begin", "optimize")
        try:
            return f(*a, **k)
        finally:
            if current:
                _ev("end", current.pop())
            _ev("end", "optimize")
    wrapper.__cf_bench__ = True
    return wrapper
for _m in ("contourfeed.cli", "contourfeed.cli.optimize_cmd", "contourfeed.output.emit", "contourfeed.planning.optimize",
           "contourfeed.output.program_fit", "contourfeed.output.fit", "contourfeed.output.limits_check", "contourfeed.execution.verify",
           "contourfeed.execution.interpolator", "contourfeed.topp.solver", "contourfeed.planning.chunks", "contourfeed.output.writer"):
    try:
        importlib.import_module(_m)
    except Exception:
        pass
_HOOKS = [("contourfeed.planning.optimize", "prepare_path", None, "ticks"),
          ("contourfeed.planning.optimize", "optimize_prepared", None, "ticks"),
          ("contourfeed.topp.solver", "_certify_viscous", None, "certificate"),
          ("contourfeed.output.program_fit", "fit_program_feed", None, "fit"),
          ("contourfeed.output.limits_check", "LimitChecker", "__call__", "fit_check"),
          ("contourfeed.output.writer", "write_annotated", None, "write"),
          ("contourfeed.execution.verify", "verify_program", None, "verify"),
          ("contourfeed.execution.verify", "measure_execution", None, "verify_measure"),
          ("contourfeed.execution.interpolator", "execute", None, "execute")]
_found = []
for _mod, _name, _attr, _stage in _HOOKS:
    module = sys.modules.get(_mod)
    target = getattr(module, _name, None) if module else None
    if target is None:
        continue
    if _attr is not None:
        setattr(target, _attr, _timed(_stage, getattr(target, _attr)))
        _found.append(_stage)
        continue
    wrapped = _with_ticks(target) if _stage == "ticks" else _timed(_stage, target)
    for m in list(sys.modules.values()):
        if getattr(m, "__name__", "").startswith("contourfeed"):
            for key, value in list(vars(m).items()):
                if value is target:
                    setattr(m, key, wrapped)
    _found.append(_stage)
_log.write(json.dumps({"ev": "hooks", "found": _found}) + "\n")
_ev("end", "import")
sys.argv = ["contourfeed"] + sys.argv[1:]
runpy.run_module("contourfeed", run_name="__main__")
'''


def _vmhwm_kb(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def _python_pid(root: int) -> int:
    """The python process under py-spy record (its child), or ``root`` itself."""
    try:
        children = Path(f"/proc/{root}/task/{root}/children").read_text().split()
        return int(children[0]) if children else root
    except OSError:
        return root


def _stages_from_log(log: Path) -> dict[str, object]:
    """Summed seconds per stage, the open stages at the end, hooks found, maxrss."""
    totals: dict[str, float] = collections.defaultdict(float)
    counts: dict[str, int] = collections.defaultdict(int)
    open_: list[tuple[str, float]] = []
    hooks, maxrss, first, last = None, None, None, None
    for line in log.read_text().splitlines() if log.exists() else []:
        try:
            event = json.loads(line)
        except json.JSONDecodeError:
            continue
        kind = event["ev"]
        if "t" in event:
            first = event["t"] if first is None else first
            last = event["t"]
        if kind in ("begin", "start"):
            open_.append((event["stage"], event["t"]))
        elif kind == "end":
            for i in range(len(open_) - 1, -1, -1):  # innermost of that name
                if open_[i][0] == event["stage"]:
                    name, began = open_.pop(i)
                    # nested calls of the same stage (e.g. fit_check inside fit_check) count once
                    if all(n != name for n, _ in open_):
                        totals[name] += event["t"] - began
                    counts[name] += 1
                    break
        elif kind == "hooks":
            hooks = event["found"]
        elif kind == "exit":
            maxrss = event["maxrss_kb"]
    return {"stage_s": dict(totals), "calls": dict(counts), "open": [n for n, _ in open_],
            "open_since_s": {n: (last - t) for n, t in open_} if last is not None else {},
            "hooks": hooks, "maxrss_kb": maxrss}


def run_case(name: str, program: Path, mode: str, extra: list[str], folder: Path, timeout: float,
             pyspy: bool, profile: Path | None) -> dict[str, object]:
    """One ``contourfeed optimize`` run; the record for the table and the JSON file."""
    report = folder / f"{name}.{mode}.json"
    log = folder / f"{name}.{mode}.log"
    log.unlink(missing_ok=True)
    out = folder / f"{name}.{mode}.out.ngc"
    argv = ["optimize", str(program), "--report", str(report), "--force", "-q", *extra]
    if mode == "output":
        argv += ["-o", str(out)]
    bootstrap = folder / "cf_bench_bootstrap.py"
    bootstrap.write_text(BOOTSTRAP)
    command = [sys.executable, str(bootstrap), *argv]
    raw = None
    if profile is not None:
        profile.mkdir(parents=True, exist_ok=True)
        raw = profile / f"{name}.{mode}.pyspy.txt"
        command = ["py-spy", "record", "--format", "raw", "--rate", "100", "--nonblocking", "-o", str(raw),
                   "--", *command]
    env = dict(os.environ, CF_BENCH_LOG=str(log))
    started = time.perf_counter()
    err_file = folder / f"{name}.{mode}.stderr"
    with open(err_file, "wb") as err:
        child = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=err, start_new_session=True)
    peak_kb, dump, timed_out, usage = None, None, False, None

    def reap(block: bool) -> bool:
        nonlocal usage
        pid, status, usage = os.wait4(child.pid, 0 if block else os.WNOHANG)
        if pid == 0:
            return False
        child.returncode = os.waitstatus_to_exitcode(status)
        return True

    while True:
        if reap(False):
            break
        time.sleep(0.5)
        pid = _python_pid(child.pid) if profile is not None else child.pid
        peak_kb = _vmhwm_kb(pid) or peak_kb
        if time.perf_counter() - started > timeout:
            timed_out = True
            if pyspy and shutil.which("py-spy"):
                dump = subprocess.run(["py-spy", "dump", "--pid", str(pid)], capture_output=True,
                                      text=True, timeout=60, check=False).stdout
            done = False
            if profile is not None:  # let py-spy record write its file
                os.kill(child.pid, signal.SIGINT)
                for _ in range(120):
                    if reap(False):
                        done = True
                        break
                    time.sleep(0.5)
            if not done:
                os.killpg(child.pid, signal.SIGKILL)
                reap(True)
            break
    wall = time.perf_counter() - started
    stderr = err_file.read_bytes()
    stages = _stages_from_log(log)
    record: dict[str, object] = {"case": name, "mode": mode, "argv": argv, "wall_s": wall,
                                 "returncode": child.returncode, "timed_out": timed_out,
                                 "timeout_s": timeout, "stages": stages,
                                 "cpu_s": (usage.ru_utime + usage.ru_stime) if usage else None,
                                 "peak_rss_mb": (stages["maxrss_kb"] or peak_kb
                                                 or (usage.ru_maxrss if usage else 0)) / 1024.0}
    if timed_out:
        record["stopped_in"] = stages["open"]
        record["stopped_in_since_s"] = stages["open_since_s"]
        if dump:
            record["pyspy_dump"] = dump
    elif child.returncode != 0:
        record["stderr"] = stderr.decode(errors="replace")[-2000:]
    if report.exists() and not timed_out:
        data = json.loads(report.read_text())
        record.update(status=data.get("status"), blocks=data.get("blocks"), grid_points=data.get("grid_points"),
                      duration_s=data.get("duration_s"), timing=data.get("timing"),
                      optimality_gap=data.get("optimality_gap"))
        fit = data.get("fit")
        if isinstance(fit, dict):
            verification = data.get("verification") or {}
            record.update(parts=fit.get("parts"), time_loss=fit.get("time_loss"),
                          grid_refinements=data.get("grid_refinements"), verified=verification.get("ok"),
                          verified_max_utilization=max((verification.get("max_utilization") or {"-": None}).values()))
    if raw is not None and raw.exists():
        record["profile_file"] = str(raw)
    return record


# ----------------------------------------------------------------------------- profiles


def hot_functions(raw: Path, top: int = 40) -> list[tuple[str, float, float]]:
    """(function, inclusive share, own share) from py-spy's collapsed stacks."""
    inclusive: dict[str, int] = collections.Counter()
    own: dict[str, int] = collections.Counter()
    total = 0
    for line in raw.read_text().splitlines():
        stack, _, count = line.rpartition(" ")
        if not stack:
            continue
        n = int(count)
        total += n
        frames = [f.split(" (")[0] + " (" + f.split(" (")[1].split(":")[0].rsplit("/", 1)[-1] + ")"
                  if " (" in f else f for f in stack.split(";")]
        for frame in set(frames):
            inclusive[frame] += n
        own[frames[-1]] += n
    if not total:
        return []
    ranked = sorted(inclusive.items(), key=lambda kv: -kv[1])[:top]
    return [(name, count / total, own.get(name, 0) / total) for name, count in ranked]


# ----------------------------------------------------------------------------- output

STAGES = ("parse", "path", "grid", "dynamics", "solve", "certificate", "optimize", "fit", "fit_check", "write",
          "verify", "execute")


def _fmt(value: object, digits: int = 1) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def table(records: list[dict[str, object]]) -> str:
    head = ["case", "mode", "blocks", "grid pts", "parts", "status", *[f"{s} s" for s in STAGES], "wall s",
            "CPU s", "peak MB", "note"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in records:
        timing = r.get("timing") or {}
        stage_s = r["stages"]["stage_s"]  # type: ignore[index]
        cells = []
        for s in STAGES:
            if s in ("parse", "path", "grid", "dynamics", "solve") and f"{s}_s" in timing:
                cells.append(_fmt(float(timing[f"{s}_s"])))
            else:
                cells.append(_fmt(stage_s.get(s)))
        note = ""
        if r["timed_out"]:
            since = r.get("stopped_in_since_s") or {}
            note = "TIMEOUT in " + " > ".join(f"{n} ({since.get(n, 0):.0f} s)" for n in r.get("stopped_in", []))
        elif r["returncode"] != 0:
            note = f"exit {r['returncode']}: " + str(r.get("stderr", "")).strip().splitlines()[-1][:120] \
                if r.get("stderr") else f"exit {r['returncode']}"
        else:
            refinements = r.get("grid_refinements")
            calls = r["stages"]["calls"].get("optimize", 0)  # type: ignore[index]
            note = f"{calls} optimisation(s); " if calls > 1 else ""
            note += f"optimum {r.get('duration_s', 0):.2f} s" + (
                f"; {refinements} grid refinement(s)" if refinements else "") + (
                f"; loss {100 * r['time_loss']:.2f} %" if r.get("time_loss") is not None else "") + (
                "; verified" if r.get("verified") else "")
            if r.get("verified") is False:  # --force writes it anyway (the CLI alone would refuse)
                note += f"; VERIFICATION FAILED (max utilisation {_fmt(r.get('verified_max_utilization'), 4)})"
        status = "timeout" if r["timed_out"] else r.get("status")
        rows.append("| " + " | ".join([str(r["case"]), str(r["mode"]), _fmt(r.get("blocks")), _fmt(r.get("grid_points")),
                                       _fmt(r.get("parts")), _fmt(status), *cells, _fmt(r["wall_s"]),
                                       _fmt(r.get("cpu_s")), _fmt(r["peak_rss_mb"], 0), note]) + " |")
    return "\n".join(rows)


def machine_info() -> dict[str, str]:
    import numba

    info = {"python": platform.python_version(), "numpy": np.__version__, "numba": numba.__version__,
            "nproc": str(os.cpu_count()), "load_average": " ".join(f"{x:.2f}" for x in os.getloadavg())}
    try:
        info["cpu"] = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                           if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return info


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", default=["15k"], choices=sorted(SIZES))
    parser.add_argument("--kinds", nargs="+", default=["raster", "waterline"], choices=["raster", "waterline", "none"])
    parser.add_argument("--ncfiles", type=int, default=0, help="also the N largest LinuxCNC example programs")
    parser.add_argument("--modes", nargs="+", default=["plain", "output"], choices=["plain", "output"],
                        help="plain: without -o; output: with -o (fit, write, verify)")
    parser.add_argument("--timeout", type=float, default=1200.0, help="seconds per run before it is stopped")
    parser.add_argument("--pyspy", action="store_true", help="py-spy dump of a run stopped at the timeout")
    parser.add_argument("--profile", type=Path, default=None, help="py-spy record each run into this folder")
    parser.add_argument("--json", type=Path, default=Path("cam_end_to_end.json"))
    parser.add_argument("--keep", type=Path, default=None, help="keep programs, reports, outputs here")
    args = parser.parse_args(argv)

    records: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        cases: list[tuple[str, Path, list[str]]] = []
        for kind in [k for k in args.kinds if k != "none"]:
            for size in args.sizes:
                text = (raster_program if kind == "raster" else waterline_program)(SIZES[size])
                program = folder / f"{kind}_{size}.ngc"
                program.write_text(text)
                cases.append((f"{kind}_{size}", program, []))
        for path in largest_ncfiles(args.ncfiles):
            try:
                extra, _ = place_ncfile(path)
            except ValueError as error:
                print(f"skipped {path.name}: {error}", file=sys.stderr)
                continue
            cases.append((f"ncfile_{path.stem}", path, extra))
        for name, program, extra in cases:
            for mode in args.modes:
                print(f"running {name} {mode} ...", file=sys.stderr, flush=True)
                record = run_case(name, program, mode, extra, folder, args.timeout, args.pyspy, args.profile)
                record["program_bytes"] = program.stat().st_size
                records.append(record)
                print(f"  {record['wall_s']:.1f} s, {'TIMEOUT' if record['timed_out'] else record.get('status')}",
                      file=sys.stderr, flush=True)
                if record.get("profile_file"):
                    record["hot"] = hot_functions(Path(str(record["profile_file"])))
                args.json.write_text(json.dumps({"machine": machine_info(), "runs": records}, indent=1) + "\n")
    print(f"Machine: {json.dumps(machine_info())}\n")
    print(table(records))
    print("\nStages: parse..solve from the report's timing (last optimisation only); certificate (inside solve),"
          " optimize (all optimisations, grid refinements included), fit, fit_check (LimitChecker calls, inside fit), write, verify, execute (inside verify) from the"
          " bootstrap's timers (summed over grid refinements).")
    for r in records:
        if r.get("hot"):
            print(f"\nHot functions of {r['case']} {r['mode']} (py-spy; inclusive %, own %):")
            for fn, inc, own in r["hot"][:30]:  # type: ignore[index]
                print(f"  {100 * inc:5.1f} {100 * own:5.1f}  {fn}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
