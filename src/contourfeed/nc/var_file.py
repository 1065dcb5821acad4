"""LinuxCNC parameter files (``.var``): numbered parameters, G54-G59.3, G92, G28/G30 positions.

One ``number value`` pair per line in increasing order (LinuxCNC's ``restore_parameters``:
``Parameter file out of order`` otherwise; numbers 1-5601). LinuxCNC skips any line that does
not start with two numbers; here only blank lines and comment lines (``;`` or ``#``) are
skipped and anything else is an error at ``file:line:col``.

Units: LinuxCNC keeps the offset parameters in the machine's units and converts them to the
program's units when it uses them; ``rs274`` 2.9 reads them in inches (its length unit is
fixed). :class:`ParameterFile` holds the values as read and the file's ``units``;
:meth:`ParameterFile.program_values` gives them in mm for the built-in interpreter (which
keeps the offsets in program units, mm at the start) and :meth:`ParameterFile.rs274_text` a
copy in inches for ``rs274 -v`` (which writes the parameters back into that file at its end, so
it always gets a temporary copy).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from contourfeed.errors import NCError, SourceLocation
from contourfeed.nc.source import read_setup_text

MM_PER_INCH = 25.4
MAX_PARAMETER = 5601
UNITS = ("inch", "mm")


def _length_parameters() -> frozenset[int]:
    """The numbered parameters that hold lengths (X Y Z U V W of G28, G30, G92, G54-G59.3)."""
    numbers: set[int] = set()
    for base in (5161, 5181, 5211) + tuple(5221 + 20 * k for k in range(9)):
        numbers.update(base + i for i in (0, 1, 2, 6, 7, 8))
    return frozenset(numbers)


LENGTH_PARAMETERS = _length_parameters()


@dataclass(frozen=True)
class ParameterFile:
    """Numbered parameters as read (lengths in ``units``), and where from."""

    values: Mapping[int, float] = field(default_factory=dict)
    source: str | None = None
    units: str = "inch"

    def program_values(self) -> dict[int, float]:
        """The parameters with lengths in mm (the built-in interpreter starts in mm)."""
        scale = MM_PER_INCH if self.units == "inch" else 1.0
        return {n: v * scale if n in LENGTH_PARAMETERS else v for n, v in self.values.items()}

    def rs274_text(self) -> str:
        """The file in inches, for ``rs274 -v``."""
        scale = 1.0 / MM_PER_INCH if self.units == "mm" else 1.0
        lines = [f"{n}\t{v * scale if n in LENGTH_PARAMETERS else v:.17g}" for n, v in sorted(self.values.items())]
        return "\n".join(lines) + "\n"


def parse_parameter_file(text: str, source: str = "<parameter file>", units: str = "inch") -> ParameterFile:
    """Read the text of a ``.var`` file (see module docstring)."""
    if units not in UNITS:
        raise NCError(f"parameter file units must be 'inch' or 'mm', not {units!r}", location=SourceLocation(source))
    values: dict[int, float] = {}
    last = 0
    for number, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped or stripped[0] in ";#":
            continue
        fields = stripped.split()
        col = raw.index(fields[0]) + 1
        if len(fields) < 2:
            raise NCError("parameter line needs a number and a value", location=SourceLocation(source, number, col))
        try:
            index = int(fields[0])
        except ValueError:
            raise NCError(f"bad parameter number {fields[0]!r}", location=SourceLocation(source, number, col)) from None
        value_col = raw.index(fields[1], col + len(fields[0]) - 1) + 1
        try:
            value = float(fields[1])
        except ValueError:
            raise NCError(f"bad parameter value {fields[1]!r}", location=SourceLocation(source, number, value_col)) from None
        if not 1 <= index <= MAX_PARAMETER:
            raise NCError(f"Parameter number out of range: {index} (1-{MAX_PARAMETER})",
                          location=SourceLocation(source, number, col))
        if index <= last:
            raise NCError(f"Parameter file out of order: {index} after {last}", location=SourceLocation(source, number, col))
        if not math.isfinite(value):
            raise NCError(f"parameter value out of range: {fields[1]}", location=SourceLocation(source, number, value_col))
        if len(fields) > 2 and not fields[2].startswith((";", "#", "(")):
            extra = raw.index(fields[2], value_col + len(fields[1]) - 1) + 1
            raise NCError(f"unexpected text {fields[2]!r} after the value", location=SourceLocation(source, number, extra))
        values[index] = value
        last = index
    return ParameterFile(values, source, units)


def read_parameter_file(path: str | Path, units: str = "inch") -> ParameterFile:
    """Read a LinuxCNC ``.var`` file (lengths in ``units``, default inch as ``rs274``)."""
    text = read_setup_text(path, "parameter file")
    return parse_parameter_file(text, str(path), units)
