"""The paper's example end to end on the built-in Hexaglide (``contourfeed demo``).

examples/paper_path.ngc (packaged as ``contourfeed/data/paper_path.ngc``), program zero at the
working-volume centre (0, 0, -1 m): a rapid to the start point that ends at rest, then the
paper's path, three feed blocks (-X line, quarter circle, -Y line). The demo compares every
method (:func:`contourfeed.comparison.compare_program`), writes the optimised program (fitted
and verified, :func:`contourfeed.output.emit.emit_program`), the four figures with their CSV data (the
polar feed at the centre in the YZ plane, the +Y acceleration map over YZ at X = 0, the feed
plot, the comparison plot), the cost of smoothness (cycle time against tool-jerk and actuator
force-rate limits, :mod:`contourfeed.comparison.smoothness`, and the actuator forces with and
without them), the report JSON and the self-contained HTML report.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from contourfeed.errors import OutputError

#: Program zero of the demo in machine coordinates (m): the Hexaglide's working-volume centre.
ORIGIN = (0.0, 0.0, -1.0)
MACHINE = "hexaglide"
PROGRAM = "paper_path.ngc"
#: Grid points per axis of the acceleration map (moderate: the demo's time budget).
MAP_RESOLUTION = 91
POLAR_ANGLES = 360


@dataclass(frozen=True)
class DemoResult:
    """What the demo wrote and computed."""

    comparison: object
    files: dict[str, Path]
    verification: object | None
    seconds: float
    smoothness: object | None = None


def paper_program_text() -> str:
    """The paper's example program (the packaged copy of examples/paper_path.ngc)."""
    return resources.files("contourfeed").joinpath("data", PROGRAM).read_text(encoding="utf-8")


def prepare_folder(out: Path, force: bool) -> Path:
    """Create ``out``; an existing non-empty folder needs ``force``."""
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise OutputError(f"{out}: folder exists and is not empty (use --force to reuse it)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"{out}: cannot create the output folder ({error.strerror})") from None
    return out


def run_demo(out: str | Path, *, force: bool = False, progress=None) -> DemoResult:  # noqa: ANN001
    """Run the demo into folder ``out`` (see the module docstring)."""
    from contourfeed.analysis.accel_map import acceleration_map
    from contourfeed.analysis.polar import polar_feed
    from contourfeed.analysis.scan import parse_direction
    from contourfeed.comparison import compare_program
    from contourfeed.report.comparison import (
        COMPARISON_CAPTION, FEED_CAPTION, comparison_page, write_comparison_figure, write_feed_figure,
    )
    from contourfeed.output.emit import emit_program
    from contourfeed.files import write_text
    from contourfeed.report.plots import plot_acceleration_map, plot_polar
    from contourfeed.comparison.smoothness import smoothness_cost
    from contourfeed.report.html import Section
    from contourfeed.report.smoothness_plot import smoothness_section, write_force_figure

    tick = progress or (lambda step: None)
    started = time.perf_counter()
    folder = prepare_folder(Path(out), force)
    program = write_text(folder / PROGRAM, paper_program_text(), force=True)
    files: dict[str, Path] = {"program": program}
    tick("comparison")
    comparison = compare_program(program, MACHINE, origin=ORIGIN)
    opt = comparison.optimization
    tick("optimised program")
    emitted = emit_program(opt, folder / "paper_path_optimized.ngc", fmt="annotated", force=True,
                           period=comparison.period)
    files["optimized_program"] = folder / "paper_path_optimized.ngc"
    tick("figures")
    machine = opt.machine
    polar = polar_feed(machine, np.asarray(ORIGIN), plane="yz", angles=POLAR_ANGLES,
                       conventional=comparison.tool_limits)
    files["polar_csv"] = polar.write_csv(folder / "polar_yz.csv", force=True)
    files["polar_png"] = plot_polar(polar, folder / "polar_yz.png", force=True)
    e, label = parse_direction("+y")
    accel = acceleration_map(machine, e, plane="yz", at=0.0, resolution=MAP_RESOLUTION, direction_label=label)
    files["accel_map_csv"] = accel.write_csv(folder / "accel_map_py_yz.csv", force=True)
    files["accel_map_png"] = plot_acceleration_map(accel, folder / "accel_map_py_yz.png", force=True)
    files["feed_plot_png"], files["feed_plot_csv"] = write_feed_figure(opt, folder, comparison.curves, force=True)
    files["comparison_png"], files["comparison_csv"] = write_comparison_figure(comparison, folder, force=True)
    tick("cost of smoothness")
    smooth = smoothness_cost(opt.program, machine, origin=ORIGIN, unlimited=opt)
    files["smoothness_csv"] = Path(smooth.write_csv(folder / "smoothness.csv", force=True))
    files["forces_png"], files["forces_csv"] = write_force_figure(smooth, folder, force=True)
    tick("reports")
    report = comparison.report()
    report["optimized_program"] = emitted.report()
    report["analyses"] = {
        "polar_yz": {"position_m": list(ORIGIN), "model_area_m2_per_min2": polar.model_area,
                     "conventional_area_m2_per_min2": polar.conventional_area, "area_ratio": polar.area_ratio},
        "accel_map_py_yz": {"at_x_m": 0.0, "min_m_per_s2": accel.minimum, "max_m_per_s2": accel.maximum},
    }
    report["smoothness"] = smooth.to_json_dict()
    report["files"] = {k: str(v) for k, v in files.items()}
    files["report_json"] = write_text(folder / "report.json", json.dumps(report, indent=1) + "\n", force=True)
    v = emitted.verification
    extra = [Section("The optimised program", paragraphs=[
        f"{files['optimized_program'].name}: the program with one (CFPOLY c0 .. c5) squared-feed polynomial per "
        f"block, fitted to the optimum and verified by simulated execution: executed {v.duration_s:.4f} s, "
        "largest utilisation " + ", ".join(f"{k} {u:.4f}" for k, u in v.max_utilization.items())
        + f" ({'ok' if v.ok else 'FAILED'})."]),
        Section("Machine analyses", paragraphs=[
            f"Polar feed at the working-volume centre in the YZ plane: model area {polar.model_area:.5g} (m/min)^2, "
            f"conventional area {polar.conventional_area:.5g} (m/min)^2, ratio {polar.area_ratio:.3g}.",
            f"Acceleration from standstill along +Y over the YZ plane at X = 0: {accel.minimum:.3g} to "
            f"{accel.maximum:.3g} m/s^2."]),
        smoothness_section(smooth, files["forces_png"])]
    figures = [(files["polar_png"], "Fig. 2: maximum feed against direction in the YZ plane at the centre (0, 0, -1000) mm."),
               (files["accel_map_png"], "Fig. 3: maximum acceleration from standstill along +Y over the YZ plane at X = 0."),
               (files["feed_plot_png"], FEED_CAPTION), (files["comparison_png"], COMPARISON_CAPTION)]
    files["report_html"] = write_text(folder / "report.html", comparison_page(comparison, figures, extra), force=True)
    return DemoResult(comparison, files, v, time.perf_counter() - started, smooth)
