"""Figures and the HTML report of an optimisation or a comparison.

``write_*_figures`` write each figure's PNG with its CSV data next to it; ``*_page`` turn the
results and the figures into one self-contained HTML page (:mod:`contourfeed.report.html`).
Matplotlib is imported only when a figure is drawn (in :mod:`contourfeed.report.plots`).
"""

from __future__ import annotations

import json
import math
import tempfile
from collections.abc import Sequence
from pathlib import Path

from contourfeed.comparison.compare import TOLERANCE, Comparison, model_based_curves
from contourfeed.comparison.figure_data import comparison_plot_data, feed_plot_data
from contourfeed.planning.optimize import OptimizationResult
from contourfeed.files import check_writable, write_text
from contourfeed.report.html import Section, Table, render

Figure = tuple[Path, str]

FEED_CAPTION = ("Fig. 6: step-1 boundary feed (largest feed with zero path acceleration) and the time-optimal "
                "feed against the path parameter; dotted lines: block boundaries, labelled with the source line.")
COMPARISON_CAPTION = ("Fig. 7: the feed of every method against the path parameter (top) and against time "
                      "(bottom), each executed at the servo period against the exact model.")


def is_html(path: str | Path) -> bool:
    """Whether a report path asks for HTML (``.html`` / ``.htm``) rather than JSON."""
    return Path(path).suffix.lower() in (".html", ".htm")


def write_feed_figure(result: OptimizationResult, folder: Path, curves: object | None = None,
                      stem: str = "feed_plot", *, force: bool = False) -> tuple[Path, Path]:
    """Fig. 6 as ``<stem>.png`` and ``<stem>.csv`` in ``folder``; returns (png, csv)."""
    from contourfeed.report.plots import plot_feed

    data = feed_plot_data(result, curves if curves is not None else model_based_curves(result))
    return plot_feed(data, folder / f"{stem}.png", force=force), data.write_csv(folder / f"{stem}.csv", force=force)


def write_comparison_figure(comparison: Comparison, folder: Path, stem: str = "comparison", *,
                            force: bool = False) -> tuple[Path, Path]:
    """Fig. 7 as ``<stem>.png`` and ``<stem>.csv`` in ``folder``; returns (png, csv)."""
    from contourfeed.report.plots import plot_comparison

    data = comparison_plot_data(comparison)
    return plot_comparison(data, folder / f"{stem}.png", force=force), data.write_csv(folder / f"{stem}.csv", force=force)


def _num(value: float | None) -> float:
    return math.nan if value is None else float(value)


def methods_table(comparison: Comparison) -> Table:
    """Method, durations, speed-ups and the largest utilisations (cells above 1 marked)."""
    header = ["method", "duration (s)", "feed blocks (s)", "model-based speed-up", "speed-up (feed blocks)",
              "force", "speed", "tool feed", "verdict"]
    rows, classes = [], {}
    for i, (name, m) in enumerate(comparison.methods.items()):
        use = m.max_utilization
        verdict = "infeasible" if m.check is None else ("within limits" if m.within_limits else "EXCEEDS a limit")
        rows.append([name, m.duration, m.feed_duration, comparison.speedup(name), comparison.speedup(name, True),
                     _num(use.get("actuator_force")), _num(use.get("actuator_speed")), _num(use.get("tool_feed")),
                     verdict])
        for j, key in ((5, "actuator_force"), (6, "actuator_speed"), (7, "tool_feed")):
            if key in use and use[key] > 1.0 + TOLERANCE:
                classes[(i, j)] = "bad"
        classes[(i, 8)] = "good" if m.within_limits else "bad"
    return Table(header, rows, classes)


def _peaks_table(comparison: Comparison) -> Table:
    rows = []
    for name, m in comparison.methods.items():
        if m.check is None:
            continue
        for limit, peak in m.check.peaks.items():
            rows.append([name, limit, peak.value, peak.line, peak.s * 1e3, peak.t, peak.actuator or "tool"])
    return Table(["method", "limit", "largest utilisation", "line", "s (mm)", "t (s)", "actuator"], rows)


def _blocks_table(comparison: Comparison) -> Table:
    names = list(comparison.methods)
    motions = comparison.optimization.program.motions
    rows = []
    for k, motion in enumerate(motions):
        rows.append([f"N{motion.line} {motion.kind}"] + [
            comparison.methods[n].block_durations[k] if comparison.methods[n].block_durations else math.nan
            for n in names])
    return Table(["block"] + [f"{n} (s)" for n in names], rows)


def _tuned_paragraph(comparison: Comparison) -> list[str]:
    tuned = comparison.methods.get("conventional_tool_tuned")
    if tuned is None or tuned.tuning is None:
        return []
    t = tuned.tuning
    return [(f"conventional_tool_tuned: the certified tool-space box scaled by x{t.factor:.4f}, the largest common "
             f"factor this program allows ({t.candidates} candidates executed against the model; largest utilisation "
             f"{t.peak:.4f}). The model-based gain over it, {comparison.speedup('conventional_tool_tuned'):.2f}, is a "
             "lower bound of what the model gives over any constant-limit controller on this program.")]


def comparison_page(comparison: Comparison, figures: Sequence[Figure] = (), extra: Sequence[Section] = ()) -> str:
    """The comparison as one HTML page."""
    opt = comparison.optimization
    ratios = ", ".join(f"{comparison.speedup(n):.2f}x faster than {n}" for n in comparison.methods if n != "model_based")
    summary = Section("Summary", paragraphs=[
        f"Program {opt.program.source} on the machine {opt.machine.name}: {len(opt.program.motions)} blocks, "
        f"path length {opt.path.length * 1e3:.1f} mm, {opt.grid.s.size} grid points. "
        f"The model-based method takes {comparison.reference.duration:.4f} s "
        f"({comparison.reference.feed_duration:.4f} s in the feed blocks G1/G2/G3): {ratios}.",
        "Every method runs on the same path with the same corner and stop policy; each method's feed is executed at "
        f"the servo period ({comparison.period * 1e3:g} ms) against the exact model of the machine (inverse dynamics "
        "with friction) and the largest utilisation of every limit is shown as measured: a value above 1 means the "
        f"method exceeds that limit (counted within the limits up to 1 + {TOLERANCE:g}, the discretisation's "
        "excess between grid points)."]
        + ([] if opt.certified_optimal else [f"Warning (model-based method): {opt.message}."])
        + _tuned_paragraph(comparison),
        tables=[methods_table(comparison)])
    sections = [summary,
                Section("Where each limit is used most", tables=[_peaks_table(comparison)]),
                Section("Time per block", tables=[_blocks_table(comparison)]),
                Section("The conventional constant limits",
                        paragraphs=["The conventional methods' constants must hold throughout the working volume; "
                                    "they are taken from the machine file or derived from the model (docs/analysis.md)."],
                        preformatted=[limits.describe() for limits in (comparison.tool_limits, comparison.actuator_limits)
                                      if limits is not None]),
                *extra]
    if figures:
        sections.append(Section("Figures", figures=list(figures)))
    return render(f"contourfeed: comparison on {Path(str(opt.program.source)).name}", sections)


def optimization_page(result: OptimizationResult, figures: Sequence[Figure] = (),
                      verification: dict[str, object] | None = None) -> str:
    """An optimisation's report as one HTML page."""
    blocks = Table(["line", "kind", "duration (s)"], [[b.line, b.kind, b.duration_s] for b in result.block_durations])
    corners = Table(["s (mm)", "lines", "angle (deg)", "feed bound (m/min)", "reason"],
                    [[c.s * 1e3, f"{c.line_before}/{c.line_after}", math.degrees(c.angle), c.sd_max * 60.0, c.reason]
                     for c in result.corners])
    sections = [Section("Summary", paragraphs=[
        f"Program {result.program.source} on the machine {result.machine.name}: cycle time {result.duration:.4f} s, "
        f"{result.feed_duration:.4f} s in the feed blocks (G1/G2/G3); {len(result.program.motions)} blocks, "
        f"path length {result.path.length * 1e3:.1f} mm, {result.grid.s.size} grid points, status {result.status}."]
        + ([] if result.certified_optimal else [f"Warning: {result.message}."])),
        Section("Time per block", tables=[blocks]),
        Section("Corners and stops", tables=[corners])]
    if verification is not None:
        sections.append(Section("Verification of the written program",
                                preformatted=[json.dumps(verification, indent=1)]))
    if figures:
        sections.append(Section("Figures", figures=list(figures)))
    return render(f"contourfeed: optimisation of {Path(str(result.program.source)).name}", sections)


def write_optimization_html(result: OptimizationResult, path: str | Path, *, force: bool = False,
                            verification: dict[str, object] | None = None) -> Path:
    """The optimisation's HTML report with the feed plot embedded (figure drawn in a scratch folder)."""
    target = check_writable(path, force=force)
    with tempfile.TemporaryDirectory() as scratch:
        png, _ = write_feed_figure(result, Path(scratch))
        text = optimization_page(result, [(png, FEED_CAPTION)], verification)
    return write_text(target, text, force=force)


def write_comparison_html(comparison: Comparison, path: str | Path, *, force: bool = False,
                          figures: Sequence[Figure] | None = None, extra: Sequence[Section] = ()) -> Path:
    """The comparison's HTML report; without ``figures`` Fig. 6 and Fig. 7 are drawn in a scratch folder."""
    target = check_writable(path, force=force)
    if figures is not None:
        return write_text(target, comparison_page(comparison, figures, extra), force=force)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        feed_png, _ = write_feed_figure(comparison.optimization, folder, comparison.curves)
        cmp_png, _ = write_comparison_figure(comparison, folder)
        text = comparison_page(comparison, [(feed_png, FEED_CAPTION), (cmp_png, COMPARISON_CAPTION)], extra)
    return write_text(target, text, force=force)
