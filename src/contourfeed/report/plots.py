"""Figures of the analyses (matplotlib is imported here only, and only by who plots).

Figures are drawn on :class:`matplotlib.figure.Figure` objects without pyplot, so no GUI
backend is involved; ``savefig`` writes PNG files.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from contourfeed.analysis.accel_map import AccelerationMap
from contourfeed.analysis.polar import PolarFeed
from contourfeed.comparison.figure_data import ComparisonPlotData, FeedPlotData

#: Colour of the poses an acceleration map marks as not holdable at rest.
NOT_HELD_COLOUR = "0.55"


def plot_polar(result: PolarFeed, path: str | Path, *, force: bool = False) -> Path:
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
    _save(figure, path, 120, force)
    return path


def plot_acceleration_map(result: AccelerationMap, path: str | Path, *, force: bool = False) -> Path:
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
    not_held = result.not_held
    if not_held.any():
        # Poses the machine reaches but cannot hold at rest: their own colour, not 0 on the scale.
        axes.pcolormesh(u_mm, v_mm, np.ma.masked_where(~not_held, np.ones(not_held.shape)), shading="nearest",
                        cmap=ListedColormap([NOT_HELD_COLOUR]), vmin=0.0, vmax=1.0)
        axes.legend(handles=[Patch(facecolor=NOT_HELD_COLOUR, label="cannot be held at rest "
                                   "(gravity alone exceeds a force limit)")], loc="lower left", fontsize=7)
    axes.set_xlabel(f"{u_name} (mm)")
    axes.set_ylabel(f"{v_name} (mm)")
    axes.set_aspect("equal")
    axes.set_title(f"{result.machine}: acceleration from standstill along {result.direction_label or 'e'} in the "
                   f"{result.plane.upper()} plane at {normal} = {result.at * 1e3:g} mm\n"
                   f"min {result.minimum:.3g}, max {result.maximum:.3g} m/s^2 where the pose can be held at rest; "
                   f"blank: unreachable or near-singular", fontsize=9)
    path = Path(path)
    _save(figure, path, 120, force)
    return path


def _save(figure, path: str | Path, dpi: int, force: bool) -> None:  # noqa: ANN001 - Figure
    """Write ``figure`` as PNG atomically (contourfeed.files: no overwrite without force)."""
    from contourfeed.files import atomic_open

    with atomic_open(path, "wb", force=force) as stream:
        figure.savefig(stream, format="png", dpi=dpi)


def _finite(values: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(values), values, np.nan)


def _mark_blocks(axes, block_s: np.ndarray, lines: np.ndarray | None = None) -> None:  # noqa: ANN001 - Axes
    """Dotted vertical lines at the block boundaries, labelled with the source line of each block."""
    for s in block_s:
        axes.axvline(s * 1e3, color="0.75", lw=0.7, ls=":")
    if lines is not None:
        top = axes.get_ylim()[1]
        for a, b, line in zip(block_s[:-1], block_s[1:], lines):
            axes.text(0.5e3 * (a + b), top, f"N{line}", ha="center", va="bottom", fontsize=7, color="0.4")


def plot_feed(data: FeedPlotData, path: str | Path, dpi: int = 110, *, force: bool = False) -> Path:
    """The step-1 boundary feed and the optimal feed against s, block boundaries marked (Fig. 6)."""
    figure = Figure(figsize=(7.6, 4.4))
    axes = figure.add_subplot()
    s_mm = data.s * 1e3
    axes.plot(s_mm, _finite(data.boundary_feed) * 60.0, "--", color="C1", lw=1.0,
              label="step 1: boundary feed (largest feed with sdd = 0)")
    axes.plot(s_mm, _finite(data.optimal_feed) * 60.0, color="C0", lw=1.6, label="optimal feed")
    top = np.nanmax(np.r_[_finite(data.boundary_feed), data.optimal_feed]) * 60.0
    axes.set_ylim(0.0, 1.12 * top if np.isfinite(top) and top > 0 else 1.0)
    _mark_blocks(axes, data.block_s, data.block_line)
    axes.set_xlabel("path parameter s (mm)")
    axes.set_ylabel("feed (m/min)")
    axes.set_title(f"{data.machine}: time-optimal feed along {Path(data.program).name}, "
                   f"duration {data.duration:.4f} s", fontsize=9, pad=14)
    axes.legend(loc="lower center", fontsize=8)
    figure.tight_layout()
    path = Path(path)
    _save(figure, path, dpi, force)
    return path


def plot_comparison(data: ComparisonPlotData, path: str | Path, dpi: int = 110, *, force: bool = False) -> Path:
    """Every method's executed feed against s (top) and against time (bottom) (Fig. 7)."""
    figure = Figure(figsize=(7.6, 7.0))
    along_s, along_t = figure.add_subplot(2, 1, 1), figure.add_subplot(2, 1, 2)
    for k, name in enumerate(data.methods):
        style = {"color": f"C{k}", "lw": 1.6 if name == "model_based" else 1.0}
        text = f"{name} ({data.duration[name]:.3f} s)"
        along_s.plot(data.s[name] * 1e3, data.feed[name] * 60.0, label=text, **style)
        along_t.plot(data.t[name], data.feed[name] * 60.0, label=text, **style)
    _mark_blocks(along_s, data.block_s)
    along_s.set_xlabel("path parameter s (mm)")
    along_t.set_xlabel("time t (s)")
    for axes in (along_s, along_t):
        axes.set_ylabel("feed (m/min)")
        axes.set_ylim(bottom=0.0)
    longest = max(data.duration.values())
    if longest > 10.0 * min(data.duration.values()):
        along_t.set_xscale("symlog", linthresh=1.0, linscale=1.5)
        along_t.set_xlabel("time t (s), linear up to 1 s, logarithmic beyond")
    along_t.set_xlim(0.0, 1.02 * longest)
    along_t.legend(loc="upper right", fontsize=7)
    along_s.set_title(f"{data.machine}: feed of every method along {Path(data.program).name},\n"
                      "executed at the servo period against the exact model", fontsize=9)
    figure.tight_layout()
    path = Path(path)
    _save(figure, path, dpi, force)
    return path
