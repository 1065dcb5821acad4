"""The NC front end: RS274/NGC text -> :class:`~contourfeed.nc.program.Program`.

:func:`interpret` is the built-in interpreter (LinuxCNC 2.9 semantics);
:mod:`contourfeed.nc.rs274_frontend` imports LinuxCNC's own ``rs274`` output instead.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from contourfeed.nc.control_flow import DEFAULT_MAX_ITERATIONS
from contourfeed.nc.program import Event, Motion, PathControl, Program

__all__ = ["Event", "Motion", "PathControl", "Program", "interpret", "interpret_file"]


def interpret(
    source: str,
    *,
    filename: str | None = None,
    max_loop_iterations: int = DEFAULT_MAX_ITERATIONS,
    tools: Mapping[int, float] | None = None,
) -> Program:
    """Interpret program text.

    Parameters
    ----------
    source : str
        The program text.
    filename : str, optional
        Name used in error messages and in :attr:`Program.source`.
    max_loop_iterations : int
        Bound on the passes of any one o-word loop.
    tools : mapping of int to float, optional
        Tool table, tool number -> Z length offset in mm (G43). Default: any tool, length 0.
        ``contourfeed.nc.interpreter.RS274_DEFAULT_TOOLS_MM`` is the table of ``rs274``.

    Returns
    -------
    Program
        Motions and events in execution order, coordinates as LinuxCNC's canonical commands.

    Raises
    ------
    contourfeed.errors.NCError
        A program LinuxCNC would reject, or a feature the built-in interpreter does not support.
    contourfeed.errors.ResourceLimitError
        A documented bound was hit (expression depth, loop passes, call depth, program size).
    """
    from contourfeed.nc.interpreter import Interpreter
    from contourfeed.nc.source import LineSource

    lines = LineSource.from_text(source, filename)
    return Interpreter(lines, max_loop_iterations=max_loop_iterations, tools=tools).run()


def interpret_file(
    path: str | Path,
    *,
    filename: str | None = None,
    max_loop_iterations: int = DEFAULT_MAX_ITERATIONS,
    tools: Mapping[int, float] | None = None,
) -> Program:
    """Interpret a program file, read line by line (see :func:`interpret`).

    A call of a named subroutine the program does not define opens ``name.ngc`` in the
    program's directory, as ``rs274`` does in its working directory.
    """
    from contourfeed.nc.interpreter import Interpreter
    from contourfeed.nc.source import LineSource

    lines, handle = LineSource.from_path(path, filename)
    with handle:
        return Interpreter(
            lines, max_loop_iterations=max_loop_iterations, tools=tools, search_dirs=[Path(path).resolve().parent]
        ).run()
