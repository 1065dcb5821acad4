"""The figure of the cost of smoothness: actuator forces against time with and without the
third-order limits (:mod:`contourfeed.comparison.smoothness`), and its CSV data."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from contourfeed.comparison.smoothness import FIGURE_LIMITS, SmoothnessCost, actuator_forces
from contourfeed.files import write_text
from contourfeed.report.html import Section, Table
from contourfeed.report.plots import _save

CAPTION = (f"Actuator forces against time: the optimum without third-order limits (top, bang-bang: the "
           f"forces jump between their limits) and under a tool jerk of {FIGURE_LIMITS[0]:g} m/s^3 and a force "
           f"rate of {FIGURE_LIMITS[1]:g} N/s (bottom); dashed: the force limits.")


def write_force_figure(cost: SmoothnessCost, folder: Path, stem: str = "forces_smoothness", *,
                       force: bool = False) -> tuple[Path, Path]:
    """PNG and CSV (method, t_s, tau_1 .. tau_n) of the forces with and without the limits."""
    curves = {"unlimited": actuator_forces(cost.unlimited), "limited": actuator_forces(cost.limited)}
    machine = cost.unlimited.machine
    names = list(machine.actuator_names)
    limit = np.asarray(machine.limits.force, dtype=float).reshape(-1)
    figure = Figure(figsize=(7.6, 6.6))
    titles = {"unlimited": f"no jerk or force-rate limit ({cost.unlimited.duration:.4f} s)",
              "limited": f"jerk {FIGURE_LIMITS[0]:g} m/s^3, force rate {FIGURE_LIMITS[1]:g} N/s "
                         f"({cost.limited.duration:.4f} s)"}
    for row, (key, (t, tau)) in enumerate(curves.items()):
        axes = figure.add_subplot(2, 1, row + 1)
        for j, name in enumerate(names):
            axes.plot(t, tau[:, j], lw=1.0, color=f"C{j}", label=name)
        for value in (limit.max(), -limit.max()):
            axes.axhline(value, color="0.4", lw=0.8, ls="--")
        axes.set_title(titles[key], fontsize=9)
        axes.set_xlabel("time t (s)")
        axes.set_ylabel("actuator force (N)")
        axes.set_xlim(0.0, max(cost.unlimited.duration, cost.limited.duration))
        if row == 0:
            axes.legend(loc="lower right", fontsize=7, ncol=3)
    figure.tight_layout()
    png = folder / f"{stem}.png"
    _save(figure, png, 110, force)
    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(["method", "t_s", *[f"tau_{j + 1}" for j in range(len(names))]])
    for key, (t, tau) in curves.items():
        for k in range(t.size):
            writer.writerow([key, repr(float(t[k])), *[repr(float(v)) for v in tau[k]]])
    csv_path = write_text(folder / f"{stem}.csv", buffer.getvalue(), force=force)
    return png, Path(csv_path)


def smoothness_section(cost: SmoothnessCost, figure: Path) -> Section:
    """The report's section: the table of cycle times and the force figure."""
    def limit(value: float | None, unit: str) -> str:
        return "-" if value is None else f"{value:g} {unit}"

    rows = [[limit(r.jerk, "m/s^3"), limit(r.force_rate, "N/s"), r.status,
             "-" if r.duration_s is None else f"{r.duration_s:.4f}",
             "-" if r.ratio is None else f"{r.ratio:.4f}"] for r in cost.rows]
    return Section("The cost of smoothness", paragraphs=[
        "The time-optimal feed is bang-bang: the actuator forces jump between their limits. A tool jerk limit "
        "(|d^3x/dt^3| per axis X, Y, Z) or an actuator force-rate limit (|d tau/dt|, without the step of Coulomb "
        "friction at a reversal, which no feed avoids) bounds how fast they change, at the cycle times below "
        "(ratio: to the optimum without these limits; optimisations of the discretised problem, smoothness.csv).",
        "Steps remain where the curvature of the path jumps (the line-arc and arc-line joins, at about "
        "0.40 s and 0.53 s under the limits): no feed passes such a join at a finite jerk without a "
        "curvature-continuous transition, which is not built yet; and the limits, taken at the grid points, "
        "do not act at a stop, where the feed is zero (the end of the rapid)."],
        tables=[Table(["tool jerk", "force rate", "status", "cycle time (s)", "ratio"], rows)],
        figures=[(figure, CAPTION)])
