"""What a program is interpreted with: front end, tool table, parameter file (one object).

:class:`NCSetup` is passed from the command line (``--tool-table``, ``--parameters``,
``--ini``, a machine definition's defaults) down to :func:`read_program`, which runs either
front end with it: the built-in interpreter gets the table and parameters in mm, ``rs274``
temporary copies in inches (``-t``, ``-v``; see :mod:`contourfeed.nc.rs274_frontend`).
With neither file the behaviour is the interpreters' default: the built-in one accepts any
tool with zero offsets, ``rs274`` uses its own table (tools 1-3); all parameters zero.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from contourfeed.errors import ConfigurationError
from contourfeed.nc.program import Program
from contourfeed.nc.tool_table import ToolTable
from contourfeed.nc.var_file import ParameterFile

FRONTENDS = ("builtin", "rs274")


@dataclass(frozen=True)
class NCSetup:
    """Front end, tool table and starting parameters for interpreting a program; ``nurbs``:
    G5.2/G5.3 as the exact curve (``"exact"``) or as LinuxCNC's biarcs (``"biarcs"``)."""

    frontend: str = "builtin"
    tools: ToolTable | None = None
    parameters: ParameterFile | None = None
    nurbs: str = "exact"

    def __post_init__(self) -> None:
        if self.frontend not in FRONTENDS:
            raise ConfigurationError(f"frontend {self.frontend!r}: expected 'builtin' or 'rs274'")
        if self.nurbs not in ("exact", "biarcs"):
            raise ConfigurationError(f"nurbs {self.nurbs!r}: expected 'exact' or 'biarcs'")


def read_program(path: str | os.PathLike[str], setup: NCSetup | None = None, *, filename: str | None = None) -> Program:
    """Interpret a program file with the setup's front end, tool table and parameters."""
    setup = setup or NCSetup()
    file = Path(path)
    if not file.is_file():
        raise ConfigurationError(f"program {str(path)!r}: no such file")
    name = filename or str(path)
    if setup.frontend == "rs274":
        from contourfeed.nc.rs274_frontend import interpret_rs274  # subprocess, tempfile: only when used

        return interpret_rs274(file, filename=name, tools=setup.tools, parameters=setup.parameters,
                               nurbs=setup.nurbs)
    from contourfeed.nc import interpret_file

    return interpret_file(file, filename=name, tools=setup.tools, parameters=setup.parameters, nurbs=setup.nurbs)
