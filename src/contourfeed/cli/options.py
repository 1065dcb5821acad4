"""Options that several subcommands share, defined once so their names and help agree."""

from __future__ import annotations

from pathlib import Path

import click

from contourfeed.errors import ConfigurationError, NCError, SourceLocation


def program_file(program: str) -> Path:
    """The PROGRAM argument as a path: an existing, non-empty file, else the error that says so."""
    path = Path(program)
    if not path.is_file():
        raise ConfigurationError(f"PROGRAM {program!r}: no such file")
    if path.stat().st_size == 0:
        raise NCError("empty program (no blocks, no program end)", location=SourceLocation(program, 1, 1))
    return path

#: ``--machine``: a built-in machine or a definition file, passed as ``machine_name``.
machine_option = click.option(
    "--machine", "machine_name", default="hexaglide", show_default=True,
    help="Built-in machine name or a machine definition file (TOML).",
)


def origin_option(default_text: str = "the working-volume centre"):  # noqa: ANN201 - a click decorator
    """``--origin X,Y,Z``: machine coordinates (mm) of program zero; ``default_text`` says the default."""
    return click.option("--origin", default=None, metavar="X,Y,Z",
                        help=f"Machine coordinates (mm) of program zero [default: {default_text}].")


#: ``--grid-spacing``: the largest grid spacing along a block, mm.
grid_spacing_option = click.option(
    "--grid-spacing", type=float, default=None, metavar="MM",
    help="Largest grid spacing along a block (mm) [default: 2].",
)


#: ``--frontend``: the interpreter (parse, optimize, compare, verify).
frontend_option = click.option(
    "--frontend", type=click.Choice(["builtin", "rs274"]), default="builtin", show_default=True,
    help="Built-in interpreter, or LinuxCNC's rs274 (must be installed) for features the built-in one lacks.",
)


#: ``--nurbs``: G5.2/G5.3 as the exact curve or as LinuxCNC's biarcs (parse, optimize, compare).
nurbs_option = click.option(
    "--nurbs", type=click.Choice(["exact", "biarcs"]), default="exact", show_default=True,
    help="G5.2/G5.3: the exact NURBS, or the biarcs LinuxCNC's task runs for it (4 steps per control point).",
)


def nc_setup_options(function):  # noqa: ANN001, ANN201 - a click decorator
    """``--tool-table``, ``--parameters``, ``--ini``: what the program is interpreted with."""
    function = click.option(
        "--ini", "ini_file", type=click.Path(dir_okay=False), default=None, metavar="FILE",
        help="LinuxCNC INI file: [EMCIO]TOOL_TABLE, [RS274NGC]PARAMETER_FILE, [TRAJ]LINEAR_UNITS (the units "
             "of both files), [AXIS_*]MAX_VELOCITY/MAX_ACCELERATION (compare: the conventional tool-space limits).",
    )(function)
    function = click.option(
        "--parameters", "parameter_file", type=click.Path(dir_okay=False), default=None, metavar="FILE",
        help="LinuxCNC parameter file (.var): numbered parameters, G54-G59.3, G92, G28/G30 at the start "
             "[default: the INI's, else all zero, G54].",
    )(function)
    function = click.option(
        "--tool-table", "tool_table", type=click.Path(dir_okay=False), default=None, metavar="FILE",
        help="LinuxCNC tool table (.tbl: T P X Y Z A B C U V W D I J Q, ; comments), lengths in the INI's "
             "units, else inches as rs274 [default: the INI's, else any tool with zero offsets].",
    )(function)
    return function


def nc_setup(frontend: str = "builtin", tool_table: str | None = None, parameter_file: str | None = None,
             ini_file: str | None = None, defaults: dict[str, str] | None = None,
             nurbs: str = "exact"):  # noqa: ANN201
    """The :class:`~contourfeed.nc.setup.NCSetup` and the INI (or None) the options name.

    A file named on the command line wins over the INI's, the INI's over ``defaults`` (a
    machine definition's ``[nc]`` table: ``tool_table``, ``parameters``, ``ini``).
    """
    from contourfeed.nc.setup import NCSetup
    from contourfeed.nc.tool_table import read_tool_table
    from contourfeed.nc.var_file import read_parameter_file

    defaults = defaults or {}
    ini_name = ini_file or defaults.get("ini")
    ini = None
    if ini_name:
        from contourfeed.nc.ini import read_ini  # only with an INI file

        ini = read_ini(_existing(ini_name, "--ini"))
    units = ini.linear_units if ini is not None else "inch"
    table_name = tool_table or (ini.tool_table if ini is not None and ini.tool_table else defaults.get("tool_table"))
    var_name = parameter_file or (ini.parameter_file if ini is not None and ini.parameter_file
                                  else defaults.get("parameters"))
    tools = read_tool_table(_existing(table_name, "--tool-table"), units) if table_name else None
    parameters = None
    if var_name:
        if parameter_file is None and not Path(var_name).exists():
            parameters = None  # LinuxCNC: a parameter file that does not exist yet is created later
        else:
            parameters = read_parameter_file(_existing(var_name, "--parameters"), units)
    return NCSetup(frontend, tools, parameters, nurbs), ini


def machine_nc_files(machine_name: str) -> dict[str, str]:
    """The default tool table, parameter file and INI a machine definition names (``[nc]``)."""
    from contourfeed.machines.definition import builtin_names, read_definition

    if ":" in machine_name and not machine_name.lower().endswith(".toml") and not Path(machine_name).exists():
        return {}  # a "module:Class" machine has no definition file
    if machine_name not in builtin_names() and not Path(machine_name).is_file():
        return {}  # the machine loader reports it
    return read_definition(machine_name).nc_files


def _existing(name: str | Path, option: str) -> Path:
    path = Path(name)
    if not path.is_file():
        raise ConfigurationError(f"{option} {str(name)!r}: no such file")
    return path


def ini_tool_limits(ini):  # noqa: ANN001, ANN201 - IniConfig -> ToolLimits | None
    """The INI's axis limits as the conventional tool-space limits (None without X, Y and Z);
    an axis the INI does not limit gets 0 (it must not move)."""
    import numpy as np

    from contourfeed.conventional.limits import ToolLimits

    if ini is None:
        return None
    axes = ini.axes.axes
    if not set("XYZ") <= set(axes):
        return None
    velocity = np.nan_to_num(np.array(ini.axes.velocity, float), nan=0.0)
    acceleration = np.nan_to_num(np.array(ini.axes.acceleration, float), nan=0.0)
    nan = np.full(6, np.nan)
    return ToolLimits(velocity, acceleration, f"INI file {ini.source}", axes, nan, nan, nan)


def jerk_option(default_text: str):  # noqa: ANN201 - a click decorator
    """``--jerk J``: the tool jerk limit (optimize, verify); ``default_text`` says the default."""
    return click.option(
        "--jerk", "jerk", default=None, metavar="J",
        help="Tool jerk limit: one value (m/s^3) for X, Y and Z, or X,Y,Z, or X,Y,Z,A,B,C (A B C in "
             f"deg/s^3) [default: {default_text}].")


def force_rate_option(default_text: str, coulomb_text: str):  # noqa: ANN201 - a click decorator
    """``--force-rate R``: the actuator force-rate limit (optimize, verify)."""
    return click.option(
        "--force-rate", "force_rate", default=None, metavar="R",
        help="Actuator force-rate limit |d tau/dt| (N/s): one value or one per actuator, comma-separated "
             f"[default: {default_text}]; the step of Coulomb friction at a reversal is excluded and "
             f"{coulomb_text}.")


def limit_values(option: str, text: str | None, counts: tuple[int, ...] | None, unit: str) -> list[float] | None:
    """A positive number or a comma list of positive numbers (``counts`` of them, None: any)."""
    if text is None:
        return None
    try:
        values = [float(p) for p in text.split(",")]
    except ValueError:
        values = []
    if not values or (counts is not None and len(values) not in counts) \
            or not all(0 < v < float("inf") for v in values):
        shapes = "" if counts is None else " or ".join(str(c) for c in counts) + " "
        raise ConfigurationError(f"{option} {text!r}: expected {shapes}positive comma-separated values ({unit})")
    return values


def jerk_values(text: str | None) -> list[float] | None:
    """``--jerk``: X Y Z in m/s^3 (one value for all three), A B C in deg/s^3 -> rad/s^3 (SI)."""
    import math

    values = limit_values("--jerk", text, (1, 3, 6), "m/s^3 for X Y Z, deg/s^3 for A B C")
    if values is not None and len(values) == 6:
        values[3:] = [math.radians(v) for v in values[3:]]
    return values


def force_rate_values(text: str | None) -> list[float] | None:
    """``--force-rate``: N/s, one value or one per actuator (the count is checked with the machine)."""
    return limit_values("--force-rate", text, None, "N/s")
