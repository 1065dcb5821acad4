"""The figure of the cost of smoothness: actuator forces against time with and without the
third-order limits (:mod:`contourfeed.comparison.smoothness`), and its CSV data."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from contourfeed.comparison.smoothness import FIGURE_LIMITS, SmoothnessCost, actuator_forces
from contourfeed.execution.interpolator import execute
from contourfeed.files import write_text
from contourfeed.output.program_fit import fit_program_feed
from contourfeed.planning.optimize import OptimizationResult
from contourfeed.report.html import Section, Table
from contourfeed.report.plots import _save

CAPTION = (f"Actuator forces against time: the optimum without third-order limits (top, bang-bang: the "
           f"forces jump between their limits) and the output written under a tool jerk of {FIGURE_LIMITS[0]:g} "
           f"m/s^3 and a force rate of {FIGURE_LIMITS[1]:g} N/s (bottom, executed at 0.1 ms: continuous, the "
           f"steps left are Coulomb friction's at reversals); dashed: the force limits.")

#: Step (s) at which the output written under the limits is executed for the figure.
FIGURE_PERIOD = 1e-4


def executed_forces(result: OptimizationResult, period: float = FIGURE_PERIOD) -> tuple[np.ndarray, np.ndarray]:
    """Actuator forces (M, n) at the steps t (M,) of the fitted output of ``result`` (the feed
    ``-o`` writes, :func:`contourfeed.output.program_fit.fit_program_feed`), executed at
    ``period`` against the exact model: tau = m sdd + b sd^2 + viscous q' sd + g + coulomb
    sign(q')."""
    fitted = fit_program_feed(result)
    run = execute(fitted.fit.feed, period)
    grid = result.grid
    interval = np.clip(np.searchsorted(grid.s, run.s, side="right") - 1, 0, grid.n_intervals - 1)
    terms = fitted.checker.terms(run.s, interval)  # the model with each interval's Coulomb sign
    friction = result.machine.friction
    sd = run.sd[:, None]
    tau = (terms.m * run.sdd[:, None] + terms.b * sd**2 + np.asarray(friction.viscous) * terms.dq * sd
           + terms.g + np.asarray(friction.coulomb) * terms.sign)
    return run.t, tau


def write_force_figure(cost: SmoothnessCost, folder: Path, stem: str = "forces_smoothness", *,
                       force: bool = False) -> tuple[Path, Path]:
    """PNG and CSV (method, t_s, tau_1 .. tau_n) of the forces with and without the limits."""
    curves = {"unlimited": actuator_forces(cost.unlimited), "limited": executed_forces(cost.limited)}
    machine = cost.unlimited.machine
    names = list(machine.actuator_names)
    limit = np.asarray(machine.limits.force, dtype=float).reshape(-1)
    figure = Figure(figsize=(7.6, 6.6))
    titles = {"unlimited": f"no jerk or force-rate limit ({cost.unlimited.duration:.4f} s)",
              "limited": f"the output under jerk {FIGURE_LIMITS[0]:g} m/s^3, force rate {FIGURE_LIMITS[1]:g} N/s "
                         f"(executed {curves['limited'][0][-1]:.4f} s, optimum {cost.limited.duration:.4f} s)"}
    end = max(float(t[-1]) for t, _ in curves.values())
    for row, (key, (t, tau)) in enumerate(curves.items()):
        axes = figure.add_subplot(2, 1, row + 1)
        for j, name in enumerate(names):
            axes.plot(t, tau[:, j], lw=1.0, color=f"C{j}", label=name)
        for value in (limit.max(), -limit.max()):
            axes.axhline(value, color="0.4", lw=0.8, ls="--")
        axes.set_title(titles[key], fontsize=9)
        axes.set_xlabel("time t (s)")
        axes.set_ylabel("actuator force (N)")
        axes.set_xlim(0.0, end)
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
