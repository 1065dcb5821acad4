"""Fingerprints of ``optimize_and_emit`` on the paper's example and the LinuxCNC CI programs.

For each program (placed as ``scripts/output_ncfiles.py`` places them): optimum, fitted and
executed durations, parts, per-part times and utilisations, and SHA-1 of the coefficients,
breaks and written text, as JSON, so that two versions can be compared to the last bit
(e.g. a speed-up that must not change results).

Usage: python scripts/output_fingerprint.py OUT.json [REPO] [NAME ...]
  (REPO: the checkout whose src/ is imported, default this one; NAME: "paper" or a file of
  /usr/share/linuxcnc/ncfiles, default all)
"""
import hashlib, json, sys, time, tempfile
from pathlib import Path
repo = Path(sys.argv[2] if len(sys.argv) > 2 else Path(__file__).resolve().parents[1])
sys.path.insert(0, str(repo / "src")); sys.path.insert(0, str(repo / "scripts"))
import numpy as np
from contourfeed.output.emit import optimize_and_emit
from contourfeed.machines import load_machine
from contourfeed.nc import interpret_file
from contourfeed.errors import NCError
from contourfeed.nc.interpreter import RS274_DEFAULT_TOOLS_MM
from contourfeed.nc.rs274_frontend import interpret_rs274
from contourfeed.planning.placement import fit_program
FOLDER = Path("/usr/share/linuxcnc/ncfiles")
PROGRAMS = ("hole-circle.ngc", "polar.ngc", "3dtest.ngc", "skeleton.ngc", "comp.ngc", "toplevel.ngc",
            "useful-subroutines.ngc", "lathe_g7x_quadrants.ngc", "lathe_pawn.ngc", "lathe_g7x_face_boring.ngc")
names = sys.argv[3:] or (["paper"] + list(PROGRAMS))
machine = load_machine("hexaglide")
out = {}
for name in names:
    t0 = time.perf_counter()
    if name == "paper":
        path = repo / "examples" / "paper_path.ngc"
        placed = interpret_file(path, filename=str(path)); origin = None
    else:
        path = FOLDER / name
        try:
            program = interpret_file(path, filename=str(path), tools=RS274_DEFAULT_TOOLS_MM)
        except NCError:
            program = interpret_rs274(path, filename=str(path))
        placed, origin, scale = fit_program(program, machine.working_volume)
    with tempfile.TemporaryDirectory() as folder:
        kw = {} if origin is None else {"origin": origin}
        e = optimize_and_emit(placed, Path(folder) / "out.ngc", machine, **kw)
    fit = e.feed.fit
    out[name] = {"optimum": e.result.duration, "fit_duration": fit.duration, "fit_optimal": fit.duration_optimal,
                 "executed": e.verification.duration_s, "parts": len(fit.parts),
                 "max_util_fit": fit.max_utilization,
                 "util": {k: p.value for k, p in e.verification.peaks.items()},
                 "coef_sha": hashlib.sha1(np.ascontiguousarray(fit.coefficients).tobytes()).hexdigest(),
                 "breaks_sha": hashlib.sha1(np.ascontiguousarray(fit.breaks).tobytes()).hexdigest(),
                 "text_sha": hashlib.sha1(e.annotated.text.encode()).hexdigest(),
                 "part_times": [p.time for p in fit.parts], "part_utils": [p.max_utilization for p in fit.parts],
                 "refinements": e.refinements, "wall": time.perf_counter() - t0}
    print(name, out[name]["fit_duration"], out[name]["executed"], out[name]["parts"], f"{out[name]['wall']:.1f}s", flush=True)
Path(sys.argv[1]).write_text(json.dumps(out, indent=1))
