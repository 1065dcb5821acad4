"""The self-contained HTML summary of a batch or sweep: the table and the figures.

``DIR/summary.html`` embeds every figure as a PNG (``DIR/figures/*.png`` are written too) and
has no external resource, so it opens offline.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from contourfeed.batch import pipeline, store
from contourfeed.report import batch_figures as figures
from contourfeed.batch.jobs import Options
from contourfeed.files import write_text


def _cell(value: Any) -> object:
    if value is None:
        return ""
    if isinstance(value, float) and not math.isfinite(value):
        return ""
    return value


def _table(rows: list[dict[str, Any]], keys: tuple[str, ...]) -> tuple[list[str], list[list[object]]]:
    names = [c for c in store.columns(rows, keys) if any(r.get(c) not in (None, "") for r in rows)]
    return names, [[_cell(r.get(c)) for c in names] for r in rows]


def _counts(rows: list[dict[str, Any]]) -> str:
    statuses = [r.get("status") for r in rows]
    return (f"{len(rows)} rows: {statuses.count('ok')} ok, {statuses.count('infeasible')} infeasible, "
            f"{statuses.count('error')} error.")


def write_batch_summary(out: Path, rows: list[dict[str, Any]], machine: str, options: Options) -> list[Path]:
    """``figures/cycle_times.png`` and ``summary.html`` of a batch; returns the files written."""
    folder = out / "figures"
    folder.mkdir(exist_ok=True)
    made = [figures.cycle_times(rows, options.methods, folder / "cycle_times.png")]
    paragraphs = [_counts(rows), (f"Machine: {machine}. Durations in s; speedup_X: X's cycle time over the "
                                  "model-based one. conventional_tool_tuned: the certified tool-space box scaled up "
                                  "as far as each program allows, so its speed-up is a lower bound of the gain.")]
    page = pipeline.html_page(f"contourfeed batch: {len(rows)} programs on {machine}", [
        ("Results", paragraphs, [_table(rows, ())], []),
        ("Figures", [], [], [(made[0], "Cycle time of every program, model-based and conventional")]),
    ])
    return made + [write_text(out / "summary.html", page, force=True)]


def write_sweep_summary(out: Path, rows: list[dict[str, Any]], machine: str, keys: tuple[str, ...],
                        programs: list[str]) -> list[Path]:
    """Cycle time against each key, a heat map for two keys, and ``summary.html`` of a sweep."""
    folder = out / "figures"
    folder.mkdir(exist_ok=True)
    made = [figures.against_key(rows, key, keys, programs, folder / f"cycle_time_{key.replace('.', '_')}.png")
            for key in keys]
    captions = [f"Cycle time against {key}, per program" for key in keys]
    if len(keys) == 2:
        made.append(figures.heat_map(rows, (keys[0], keys[1]), programs, folder / "heat_map.png"))
        captions.append(f"Cycle time over {keys[0]} and {keys[1]}, per program")
    designs = sorted({r.get("design") for r in rows})
    page = pipeline.html_page(f"contourfeed sweep: {len(designs)} designs of {machine}, {len(programs)} programs", [
        ("Results", [_counts(rows), "Varied: " + ", ".join(keys) + ". Design files: designs/*.toml."],
         [_table(rows, keys)], []),
        ("Figures", [], [], list(zip(made, captions))),
    ])
    return made + [write_text(out / "summary.html", page, force=True)]
