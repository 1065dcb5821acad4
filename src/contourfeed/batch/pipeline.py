"""The one place where the batch package reaches into the rest of contourfeed.

Every import of a library stage that is not a stable top-level name (``contourfeed.load_machine``,
``contourfeed.errors``, ``contourfeed.comparison``, ``contourfeed.conventional``) goes through
the functions here, imported when called, so that a move of a module changes one line.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any


def optimize_program(program: Any, machine: Any, **options: Any) -> Any:
    """:func:`contourfeed.planning.optimize.optimize_program` (moving to ``contourfeed.planning.optimize``)."""
    from contourfeed.planning.optimize import optimize_program as run

    return run(program, machine, **options)


def optimize_and_emit(program: Any, out: str | os.PathLike[str], machine: Any, **options: Any) -> Any:
    """:func:`contourfeed.output.emit.optimize_and_emit` (moving to ``contourfeed.output.emit``)."""
    from contourfeed.output.emit import optimize_and_emit as run

    return run(program, out, machine, **options)


def output_paths(out: str | os.PathLike[str], fmt: str) -> tuple[Path, ...]:
    """The files an output of format ``fmt`` named ``out`` consists of."""
    from contourfeed.output.emit import setpoints_paths

    return tuple(setpoints_paths(out)) if fmt == "setpoints" else (Path(out),)


def read_program(path: str | os.PathLike[str], *, filename: str, frontend: str) -> Any:
    """Interpret an NC file (``builtin``, ``rs274``, or ``auto``: built-in, else LinuxCNC's rs274
    where the built-in interpreter lacks a feature); messages name ``filename``."""
    from contourfeed.errors import NCError
    from contourfeed.nc import interpret_file
    from contourfeed.nc.rs274_frontend import interpret_rs274

    if frontend == "rs274":
        return interpret_rs274(path, filename=filename)
    try:
        return interpret_file(path, filename=filename)
    except NCError as error:
        if frontend == "auto" and "--frontend rs274" in error.message:
            return interpret_rs274(path, filename=filename)
        raise


def fit_program(program: Any, box: Any) -> tuple[Any, Any, float]:
    """:func:`contourfeed.planning.placement.fit_program`: the program placed (and scaled) into ``box``."""
    from contourfeed.planning.placement import fit_program as fit

    return fit(program, box)


def default_grid_spacing() -> float:
    """The default largest grid spacing (m)."""
    from contourfeed.path.grid import DEFAULT_SPACING

    return DEFAULT_SPACING


def machine_text(name_or_path: str) -> tuple[str, str]:
    """(file name for messages, TOML text) of a built-in machine name or a definition file."""
    from importlib import resources

    from contourfeed.machines.definition import builtin_names

    if name_or_path in builtin_names():
        text = (resources.files("contourfeed.machines") / "data" / f"{name_or_path}.toml").read_text()
        return f"<built-in {name_or_path}>", text
    return name_or_path, Path(name_or_path).read_text()


def check_writable(path: str | os.PathLike[str], inputs: tuple[str, ...]) -> Path:
    """:func:`contourfeed.files.check_writable` with ``force`` (never an input file)."""
    from contourfeed.files import check_writable as check

    return check(path, force=True, inputs=inputs)


def html_page(title: str, sections: list[tuple[str, list[str], list[tuple[list[str], list[list[object]]]],
                                               list[tuple[Path, str]]]], intro: str = "") -> str:
    """A self-contained HTML page (:func:`contourfeed.report.html.render`, moving to
    ``contourfeed.report``): sections of (heading, paragraphs, tables (header, rows), figures)."""
    from contourfeed.report.html import Section, Table, render

    return render(title, [Section(heading, paragraphs=list(paragraphs),
                                  tables=[Table(header, rows) for header, rows in tables], figures=list(figures))
                          for heading, paragraphs, tables, figures in sections], intro=intro)
