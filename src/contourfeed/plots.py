"""Figures of the analyses (matplotlib is imported here only, and only by who plots).

Figures are drawn on :class:`matplotlib.figure.Figure` objects without pyplot, so no GUI
backend is involved; ``savefig`` writes PNG files.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from contourfeed.analysis.accel_map import AccelerationMap
from contourfeed.analysis.polar import PolarFeed


def plot_polar(result: PolarFeed, path: str | Path) -> Path:
    """Polar plot of the model's feed and the conventional box's feed against direction (Fig. 2)."""
    names = {"yz": ("Y", "Z"), "xy": ("X", "Y"), "xz": ("X", "Z")}[result.plane]
    figure = Figure(figsize=(6.4, 6.4))
    axes = figure.add_subplot(projection="polar")
    closed = np.r_[result.angle, result.angle[:1]]

    def close(values: np.ndarray) -> np.ndarray:
        return 60.0 * np.r_[values, values[:1]]

    axes.plot(closed, close(result.feed), label=f"model (speed and force limits), area {result.model_area:.4g}")
    axes.plot(closed, close(result.conventional), "--",
              label=f"conventional box, area {result.conventional_area:.4g}")
    if np.all(np.isfinite(result.single_axis)):
        axes.plot(closed, close(result.single_axis), ":",
                  label=f"single-axis figures (not combined), area {result.single_axis_area:.4g}")
    axes.set_title(f"{result.machine}: maximum feed (m/min) against direction in the {result.plane.upper()} plane\n"
                   f"at ({', '.join(f'{v * 1e3:g}' for v in result.position)}) mm; direction angle (deg) from +{names[0]} towards "
                   f"+{names[1]}; areas in (m/min)^2", fontsize=9)
    axes.set_ylabel("feed (m/min)", labelpad=28)
    axes.legend(loc="lower center", bbox_to_anchor=(0.5, -0.22), fontsize=8)
    figure.subplots_adjust(bottom=0.2)
    path = Path(path)
    figure.savefig(path, dpi=120)
    return path


def plot_acceleration_map(result: AccelerationMap, path: str | Path) -> Path:
    """Colour map with contours of the acceleration from standstill over the plane (Fig. 3)."""
    u_name, v_name = (name.upper() for name in result.axis_names)
    normal = ({"yz": "X", "xy": "Z", "xz": "Y"})[result.plane]
    figure = Figure(figsize=(7.0, 5.6))
    axes = figure.add_subplot()
    values = np.ma.masked_invalid(result.acceleration)
    u_mm, v_mm = result.u * 1e3, result.v * 1e3
    mesh = axes.pcolormesh(u_mm, v_mm, values, shading="nearest", cmap="viridis")
    if values.count() > 3 and np.nanmax(result.acceleration) > np.nanmin(result.acceleration):
        lines = axes.contour(u_mm, v_mm, values, levels=10, colors="white", linewidths=0.6)
        axes.clabel(lines, fontsize=7, fmt="%.3g")
    colour = figure.colorbar(mesh, ax=axes)
    colour.set_label("maximum acceleration from standstill (m/s^2)")
    axes.set_xlabel(f"{u_name} (mm)")
    axes.set_ylabel(f"{v_name} (mm)")
    axes.set_aspect("equal")
    axes.set_title(f"{result.machine}: acceleration from standstill along {result.direction_label or 'e'} in the "
                   f"{result.plane.upper()} plane at {normal} = {result.at * 1e3:g} mm\n"
                   f"min {result.minimum:.3g}, max {result.maximum:.3g} m/s^2; blank: unreachable or near-singular",
                   fontsize=9)
    path = Path(path)
    figure.savefig(path, dpi=120)
    return path
