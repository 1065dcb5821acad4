"""Figures of a batch or sweep (matplotlib is imported here only; PNG written atomically).

Every function takes the result rows and a target path and returns the path written.
"""

from __future__ import annotations

import io
import itertools
import math
from pathlib import Path
from typing import Any

from contourfeed.files import write_bytes


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> Path:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    _pyplot().close(fig)
    return write_bytes(path, buffer.getvalue(), force=True)


def _number(value: Any) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return math.nan
    return number if math.isfinite(number) else math.nan


def _name(program: str) -> str:
    return Path(program).name


def cycle_times(rows: list[dict[str, Any]], methods: tuple[str, ...], path: Path) -> Path:
    """Bars of every program's cycle time: the model-based one and each conventional method's."""
    plt = _pyplot()
    programs = [_name(r["program"]) for r in rows]
    series = [("model_based", "duration_s")] + [(m, f"{m}_s") for m in methods]
    height = 0.8 / len(series)
    fig, ax = plt.subplots(figsize=(8.0, 1.2 + 0.32 * len(rows) * len(series) ** 0.5))
    for k, (label, column) in enumerate(series):
        values = [_number(r.get(column)) for r in rows]
        ax.barh([i + k * height for i in range(len(rows))], [0 if math.isnan(v) else v for v in values],
                height=height, label=label)
    ax.set_yticks([i + 0.4 - height / 2 for i in range(len(rows))], programs)
    ax.invert_yaxis()
    ax.set_xlabel("cycle time (s)")
    if any(_number(r.get("duration_s")) > 0 for r in rows):
        ax.set_xscale("log")
    ax.set_title("Cycle time per program (failed programs: no bar)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def against_key(rows: list[dict[str, Any]], key: str, keys: tuple[str, ...], programs: list[str],
                path: Path) -> Path:
    """Cycle time against one varied key, a panel per program, a line per value of the other keys."""
    plt = _pyplot()
    n = len(programs)
    cols = min(3, n)
    fig, axes = plt.subplots((n + cols - 1) // cols, cols, figsize=(4.2 * cols, 3.2 * ((n + cols - 1) // cols)),
                             squeeze=False)
    others = [k for k in keys if k != key]
    for ax, program in zip(axes.flat, programs):
        mine = [r for r in rows if _name(r["program"]) == program]
        groups: dict[tuple[float, ...], list[dict[str, Any]]] = {}
        for r in mine:
            groups.setdefault(tuple(_number(r.get(k)) for k in others), []).append(r)
        for combo, members in sorted(groups.items()):
            members = sorted(members, key=lambda r: _number(r.get(key)))
            label = ", ".join(f"{k} = {v:g}" for k, v in zip(others, combo)) or None
            ax.plot([_number(r.get(key)) for r in members], [_number(r.get("duration_s")) for r in members],
                    marker="o", label=label)
            failed = [r for r in members if r.get("status") != "ok"]
            if failed:
                ax.plot([_number(r.get(key)) for r in failed], [0.04] * len(failed), "rx", markersize=9,
                        transform=ax.get_xaxis_transform())
        ax.set_title(program, fontsize=9)
        ax.set_xlabel(key)
        ax.set_ylabel("cycle time (s)")
        if others and len(groups) <= 6:
            ax.legend(fontsize=6)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle(f"Cycle time against {key} (red x at the bottom: the design cannot run the program)",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def heat_map(rows: list[dict[str, Any]], keys: tuple[str, str], programs: list[str], path: Path) -> Path:
    """Cycle time over two varied keys, a panel per program (failed designs blank, marked x)."""
    import numpy as np

    plt = _pyplot()
    xs = sorted({_number(r.get(keys[0])) for r in rows})
    ys = sorted({_number(r.get(keys[1])) for r in rows})
    n = len(programs)
    cols = min(3, n)
    fig, axes = plt.subplots((n + cols - 1) // cols, cols, figsize=(4.4 * cols, 3.6 * ((n + cols - 1) // cols)),
                             squeeze=False)
    for ax, program in zip(axes.flat, programs):
        grid = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            if _name(r["program"]) != program:
                continue
            i, j = ys.index(_number(r.get(keys[1]))), xs.index(_number(r.get(keys[0])))
            grid[i, j] = _number(r.get("duration_s")) if r.get("status") == "ok" else np.nan
        image = ax.imshow(np.where(np.isnan(grid), 0.0, grid) if np.all(np.isnan(grid)) else grid,
                          origin="lower", aspect="auto", cmap="viridis")
        for (i, j) in itertools.product(range(len(ys)), range(len(xs))):
            text = "x" if np.isnan(grid[i, j]) else f"{grid[i, j]:.3g}"
            ax.text(j, i, text, ha="center", va="center", fontsize=7, color="red" if text == "x" else "white")
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs], fontsize=7)
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys], fontsize=7)
        ax.set_xlabel(keys[0], fontsize=8)
        ax.set_ylabel(keys[1], fontsize=8)
        ax.set_title(program, fontsize=9)
        fig.colorbar(image, ax=ax, label="cycle time (s)")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle("Cycle time over two design keys (x: the design cannot run the program)", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)
