"""Optimise, write, verify and rs274-check LinuxCNC example programs (and the paper's example).

Programs the built-in interpreter declines (probing, threading, lathe cycles) are read with
LinuxCNC's ``rs274`` front end. Each program is placed in the Hexaglide's working volume by
:func:`contourfeed.planning.placement.fit_program` (bounding-box centre to the volume centre, uniform
scale-down to fit), optimised, fitted, written as an annotated program, verified by simulated
execution at 1 ms and run through LinuxCNC's ``rs274`` (geometry compared with
:func:`output_geometry.compare`). Prints one line per program; ``--markdown`` a table.

Usage: python scripts/output_ncfiles.py [NAME.ngc ...] [--markdown]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO / "scripts"))

from output_geometry import output_deviation  # noqa: E402

from contourfeed.output.emit import optimize_and_emit  # noqa: E402
from contourfeed.machines import load_machine  # noqa: E402
from contourfeed.nc import interpret_file  # noqa: E402
from contourfeed.errors import NCError  # noqa: E402
from contourfeed.nc.codes import RS274_DEFAULT_TOOL_TABLE_MM  # noqa: E402
from contourfeed.nc.rs274_frontend import interpret_rs274  # noqa: E402
from contourfeed.planning.placement import fit_program  # noqa: E402

FOLDER = Path("/usr/share/linuxcnc/ncfiles")


def read_example(path: Path):  # noqa: ANN201
    """A LinuxCNC example program and its front end ("built-in", or "rs274" where the built-in
    interpreter declines it)."""
    try:
        # rs274's default tool table (lengths and diameters), so that G43 and G41/G42 D mean
        # the same to both interpreters
        return interpret_file(path, filename=str(path), tools=RS274_DEFAULT_TOOL_TABLE_MM), "built-in"
    except NCError:  # probing, threading, lathe cycles: LinuxCNC's own interpreter
        return interpret_rs274(path, filename=str(path)), "rs274"


def run(path: Path, machine, placed_in_volume: bool = True) -> dict[str, object]:  # noqa: ANN001
    started = time.perf_counter()
    program, frontend = read_example(path)
    if placed_in_volume:
        placed, origin, scale = fit_program(program, machine.working_volume)
    else:
        placed, origin, scale = program, None, 1.0
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "out.ngc"
        emitted = optimize_and_emit(placed, out, machine, origin=origin)
        result = emitted.result
        geometry = output_deviation(placed, result, emitted.annotated, out, scale=scale, original=path)
    v = emitted.verification
    return {"name": path.name, "frontend": frontend, "blocks": len(program.motions), "scale": scale, "optimum_s": result.duration,
            "executed_s": v.duration_s, "ratio": v.duration_s / result.duration,
            "max_utilization": v.max_utilization, "ok": v.ok, "geometry": geometry,
            "parts": len(emitted.feed.fit.parts), "refinements": emitted.refinements,
            "grid_points": int(result.grid.s.size), "wall_s": time.perf_counter() - started}


def main(argv: list[str]) -> int:
    markdown = "--markdown" in argv
    names = [a for a in argv if not a.startswith("--")]
    machine = load_machine("hexaglide")
    paths = [REPO / "examples" / "paper_path.ngc"] + [FOLDER / n for n in names]
    rows = []
    for path in paths:
        try:
            row = run(path, machine, placed_in_volume=path.parent != REPO / "examples")
        except Exception as error:  # noqa: BLE001 - report and go on
            print(f"{path.name}: {type(error).__name__}: {error}", flush=True)
            continue
        rows.append(row)
        u = row["max_utilization"]
        g = row["geometry"]
        print(f"{row['name']} ({row['frontend']}): blocks {row['blocks']}, optimum {row['optimum_s']:.4f} s, executed "
              f"{row['executed_s']:.4f} s (x{row['ratio']:.5f}), util feed {u['tool_feed']:.4f} speed "
              f"{u['actuator_speed']:.4f} force {u['actuator_force']:.4f}, ok {row['ok']}, rs274 "
              f"{g['rs274_ok']} dev {g['max_deviation']:.2e} input {g['max_input_deviation']:.2e} chord {g['max_chord_deviation']:.2e} "
              f"(limit {g['chord_limit']:.2e}), grid {row['grid_points']} (refined {row['refinements']}x), {row['wall_s']:.1f} s", flush=True)
    if markdown:
        print("| program | blocks | grid points (halvings) | optimum (s) | executed (s) | ratio | tool feed | actuator speed | actuator force | verified | rs274 | max deviation | input deviation | chord deviation / limit |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---:|---:|---:|")
        for r in rows:
            u, g = r["max_utilization"], r["geometry"]
            print(f"| {r['name']} | {r['blocks']} | {r['grid_points']} ({r['refinements']}) | {r['optimum_s']:.4f} | {r['executed_s']:.4f} | {r['ratio']:.5f} | "
                  f"{u['tool_feed']:.4f} | {u['actuator_speed']:.4f} | {u['actuator_force']:.4f} | {r['ok']} | "
                  f"{g['rs274_ok']} | {g['max_deviation']:.1e} | {g['max_input_deviation']:.1e} | {g['max_chord_deviation']:.1e} / {g['chord_limit']:.1e} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
