"""LinuxCNC INI files: the tool table, the parameter file, the units and the axis limits.

Read as LinuxCNC reads them (``[SECTION]`` headers, ``KEY = VALUE`` lines, ``#`` and ``;``
comment lines; the first occurrence of a key in a section counts, as ``IniFile::Find``).
What is used:

- ``[EMCIO]TOOL_TABLE`` and ``[RS274NGC]PARAMETER_FILE``: paths relative to the INI's folder
  (LinuxCNC resolves them from its configuration folder, which is the INI's);
- ``[TRAJ]LINEAR_UNITS`` (``mm``/``metric`` or ``inch``/``imperial``, or a number of units per
  mm as in older files): the machine's units, the units of both files. Default ``inch`` when
  absent, as ``rs274``;
- ``[AXIS_X]`` ... ``[AXIS_C]`` ``MAX_VELOCITY`` (units/s), ``MAX_ACCELERATION`` (units/s^2)
  and, where given, ``MAX_JERK`` (units/s^3); A B C in degrees. :class:`AxisLimits` holds them
  in SI (m, rad) for the conventional methods (``contourfeed compare``), NaN where absent.

A malformed line (neither section, key, comment nor blank), an unknown unit or a value that is
not a positive number is an error at ``file:line:col``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from contourfeed.errors import NCError, SourceLocation
from contourfeed.nc.source import read_setup_text

AXIS_LETTERS = "XYZABC"
_UNITS = {"mm": "mm", "metric": "mm", "inch": "inch", "imperial": "inch", "in": "inch"}


@dataclass(frozen=True)
class AxisLimits:
    """Per-axis limits X Y Z (m/s, m/s^2, m/s^3) and A B C (rad/s, ...); NaN where not given."""

    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    jerk: tuple[float, ...]

    @property
    def axes(self) -> str:
        """Axes with both a velocity and an acceleration limit."""
        return "".join(a for a, v, acc in zip(AXIS_LETTERS, self.velocity, self.acceleration, strict=True)
                       if math.isfinite(v) and math.isfinite(acc))


@dataclass(frozen=True)
class IniConfig:
    """What contourfeed uses of a LinuxCNC INI file."""

    source: str
    linear_units: str
    tool_table: Path | None
    parameter_file: Path | None
    axes: AxisLimits
    sections: dict[str, dict[str, tuple[str, int, int]]]


def _error(message: str, source: str, line: int, col: int = 1) -> NCError:
    return NCError(message, location=SourceLocation(source, line, col))


def parse_ini(text: str, source: str = "<ini>", base: Path | None = None) -> IniConfig:
    """Read the text of a LinuxCNC INI file (see module docstring)."""
    sections: dict[str, dict[str, tuple[str, int, int]]] = {}
    current: dict[str, tuple[str, int, int]] | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped or stripped[0] in "#;":
            continue
        col = raw.index(stripped[0]) + 1
        if stripped.startswith("["):
            if not stripped.endswith("]") or len(stripped) < 3:
                raise _error(f"malformed section header {stripped!r}", source, number, col)
            current = sections.setdefault(stripped[1:-1].strip(), {})
            continue
        key, eq, value = stripped.partition("=")
        if not eq or not key.strip():
            raise _error(f"expected KEY = VALUE or [SECTION], found {stripped!r}", source, number, col)
        if current is None:
            raise _error(f"key {key.strip()!r} before the first [SECTION]", source, number, col)
        value_col = raw.index("=") + 2 + (len(value) - len(value.lstrip()))
        current.setdefault(key.strip(), (value.strip(), number, value_col))
    base = base if base is not None else Path(".")

    def get(section: str, key: str) -> tuple[str, int, int] | None:
        return sections.get(section, {}).get(key)

    units = "inch"
    found = get("TRAJ", "LINEAR_UNITS")
    if found is not None:
        value, line, col = found
        units = _UNITS.get(value.lower(), "")
        if not units:
            try:
                per_mm = float(value)
            except ValueError:
                per_mm = float("nan")
            if math.isclose(per_mm, 1.0):
                units = "mm"
            elif math.isclose(per_mm, 1.0 / 25.4, rel_tol=1e-6):
                units = "inch"
            else:
                raise _error(f"[TRAJ]LINEAR_UNITS {value!r}: expected mm or inch", source, line, col)
    metres = 1e-3 if units == "mm" else 25.4e-3

    def number(section: str, key: str, scale: float) -> float:
        found = get(section, key)
        if found is None:
            return math.nan
        value, line, col = found
        try:
            x = float(value)
        except ValueError:
            raise _error(f"[{section}]{key} {value!r} is not a number", source, line, col) from None
        if not (math.isfinite(x) and x > 0):
            raise _error(f"[{section}]{key} {value!r} must be positive", source, line, col)
        return x * scale

    velocity, acceleration, jerk = [], [], []
    for letter in AXIS_LETTERS:
        scale = metres if letter in "XYZ" else math.pi / 180.0
        section = f"AXIS_{letter}"
        velocity.append(number(section, "MAX_VELOCITY", scale))
        acceleration.append(number(section, "MAX_ACCELERATION", scale))
        jerk.append(number(section, "MAX_JERK", scale))

    def path(section: str, key: str) -> Path | None:
        found = get(section, key)
        if found is None or not found[0]:
            return None
        file = Path(found[0]).expanduser()
        return file if file.is_absolute() else base / file

    return IniConfig(source, units, path("EMCIO", "TOOL_TABLE"), path("RS274NGC", "PARAMETER_FILE"),
                     AxisLimits(tuple(velocity), tuple(acceleration), tuple(jerk)), sections)


def read_ini(path: str | Path) -> IniConfig:
    """Read a LinuxCNC INI file; relative file names are taken from its folder."""
    text = read_setup_text(path, "INI file")
    return parse_ini(text, str(path), Path(path).resolve().parent)
