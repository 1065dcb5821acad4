"""The NC front end: RS274/NGC text -> :class:`~contourfeed.nc.program.Program`.

:func:`interpret` is the built-in interpreter (LinuxCNC 2.9 semantics, checked against
``rs274`` on LinuxCNC's example programs); :mod:`contourfeed.nc.rs274_frontend` imports
LinuxCNC's own ``rs274`` output instead, for programs that need what the built-in one rejects
(cutter radius compensation, probing, threading and lathe cycles, splines, G84/G86-G88,
feed per revolution).

Modules: :mod:`~contourfeed.nc.lexer` (line cleaning), :mod:`~contourfeed.nc.expressions`
(values and ``[ ]`` expressions), :mod:`~contourfeed.nc.fast_reader` (the same, accelerated),
:mod:`~contourfeed.nc.parameters`, :mod:`~contourfeed.nc.blocks` (words of a line),
:mod:`~contourfeed.nc.arcs`, :mod:`~contourfeed.nc.cycles`, :mod:`~contourfeed.nc.control_flow`
(o-words), :mod:`~contourfeed.nc.source` (streamed lines), :mod:`~contourfeed.nc.interpreter`
(modal state, execution).

Documented bounds (``ResourceLimitError`` with the location, or LinuxCNC's own error):

- expression brackets nest at most 64 deep;
- any one o-word loop runs at most ``max_loop_iterations`` passes (default 1 000 000);
- subroutine calls nest at most 64 deep;
- a program has at most 20 000 000 lines, each at most 252 characters (LinuxCNC's limit);
  the file is read in chunks of lines, never whole.

Behaviour as ``rs274`` without options: block delete ``/`` is off (the line runs), no tool
table unless ``tools`` is given (then any tool number is accepted, all offsets zero), all
parameters zero unless ``parameters`` is given (G54, no G92, G28/G30 at machine zero),
subroutine files ``name.ngc`` are looked up in the program's directory. Tool tables, parameter
files and LinuxCNC INI files: :mod:`~contourfeed.nc.tool_table`, :mod:`~contourfeed.nc.var_file`,
:mod:`~contourfeed.nc.ini`, put together by :class:`~contourfeed.nc.setup.NCSetup`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from contourfeed.nc.control_flow import DEFAULT_MAX_ITERATIONS
from contourfeed.nc.program import Event, Motion, PathControl, Program
from contourfeed.nc.setup import NCSetup, read_program
from contourfeed.nc.tool_table import ToolTable
from contourfeed.nc.var_file import ParameterFile

__all__ = ["Event", "Motion", "NCSetup", "ParameterFile", "PathControl", "Program", "ToolTable", "interpret",
           "interpret_file", "read_program"]


def interpret(
    source: str | Path,
    *,
    filename: str | None = None,
    max_loop_iterations: int = DEFAULT_MAX_ITERATIONS,
    tools: ToolTable | Mapping[int, float] | None = None,
    parameters: ParameterFile | Mapping[int, float] | None = None,
    nurbs: str = "exact",
) -> Program:
    """Interpret program text.

    Parameters
    ----------
    source : str or Path
        The program text, or a :class:`~pathlib.Path` to a program file (then as
        :func:`interpret_file`).
    filename : str, optional
        Name used in error messages and in :attr:`Program.source`.
    max_loop_iterations : int
        Bound on the passes of any one o-word loop.
    tools : ToolTable or mapping of int to float or (z, diameter[, orientation]), optional
        Tool table (:func:`contourfeed.nc.tool_table.read_tool_table`), or tool number -> Z
        length offset in mm (G43) or (Z length, diameter[, lathe orientation]) in mm (cutter
        compensation). Default: any tool, all offsets and diameters 0.
        ``contourfeed.nc.interpreter.RS274_DEFAULT_TOOLS_MM`` is the table of ``rs274``
        (``contourfeed.nc.codes.RS274_DEFAULT_TOOL_TABLE_MM`` with its diameters).
    parameters : ParameterFile or mapping of int to float, optional
        Numbered parameters at the start (:func:`contourfeed.nc.var_file.read_parameter_file`;
        a mapping holds lengths in mm). Default: all zero, G54.
    nurbs : {"exact", "biarcs"}
        G5.2/G5.3 as one exact NURBS motion (default) or as LinuxCNC's biarcs.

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

    if isinstance(source, Path):
        return interpret_file(source, filename=filename, max_loop_iterations=max_loop_iterations, tools=tools,
                              parameters=parameters, nurbs=nurbs)
    lines = LineSource.from_text(source, filename)
    return Interpreter(lines, max_loop_iterations=max_loop_iterations, tools=tools, parameters=parameters,
                       nurbs=nurbs).run()


def interpret_file(
    path: str | Path,
    *,
    filename: str | None = None,
    max_loop_iterations: int = DEFAULT_MAX_ITERATIONS,
    tools: ToolTable | Mapping[int, float] | None = None,
    parameters: ParameterFile | Mapping[int, float] | None = None,
    nurbs: str = "exact",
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
            lines, max_loop_iterations=max_loop_iterations, tools=tools, search_dirs=[Path(path).resolve().parent],
            parameters=parameters, nurbs=nurbs,
        ).run()
