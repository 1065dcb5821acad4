"""The third-order limits a program was optimised under, as header comments.

The writer records them (only when such limits were active) and ``verify`` reads them back
as its default limits::

    (CFJERK jx jy jz ja jb jc)       tool jerk X Y Z in m/s^3, A B C in rad/s^3
    (CFFORCERATE r1 ... rn)          actuator force rate in N/s (N m/s for rotary actuators)

SI units, one value per axis (6) or per actuator (n), ``inf`` where an axis or actuator has
no limit; numbers in Python's shortest round-trip form. The keyword is case-insensitive; a
comment with a token that is not a positive number or ``inf``, a wrong count, or a second
comment of the same kind is an :class:`~contourfeed.errors.NCError` naming file:line:col.
"""

from __future__ import annotations

import math
import re

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contourfeed.errors import NCError, SourceLocation

FloatArray = NDArray[np.float64]

__all__ = ["format_third_order_header", "read_third_order_header"]

_JERK = re.compile(r"\(\s*cfjerk\b([^)]*)\)?", re.IGNORECASE)
_RATE = re.compile(r"\(\s*cfforcerate\b([^)]*)\)?", re.IGNORECASE)
_NUMBER = re.compile(r"[+]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf", re.IGNORECASE)


def _format(values: ArrayLike) -> str:
    return " ".join("inf" if math.isinf(v) else repr(float(v)) for v in np.asarray(values, dtype=float).ravel())


def format_third_order_header(jerk: ArrayLike | None, force_rate: ArrayLike | None) -> tuple[str, ...]:
    """The header comments' texts (without parentheses) for the limits in force.

    Parameters
    ----------
    jerk : array_like (6,) or None
        Tool jerk X Y Z (m/s^3), A B C (rad/s^3); ``inf`` none; None (or all ``inf``): no line.
    force_rate : array_like (n,) or None
        Actuator force rate (N/s); None (or all ``inf``): no line.
    """
    out = []
    for keyword, values in (("CFJERK", jerk), ("CFFORCERATE", force_rate)):
        if values is None:
            continue
        array = np.asarray(values, dtype=float).ravel()
        if np.isfinite(array).any():
            out.append(f"{keyword} {_format(array)}")
    return tuple(out)


def _read(text: str, pattern: re.Pattern[str], keyword: str, count: int, source: str | None) -> FloatArray | None:
    found: FloatArray | None = None
    for number, content in enumerate(text.splitlines(), start=1):
        for match in pattern.finditer(content):
            where = SourceLocation(source, number, match.start() + 1)
            if found is not None:
                raise NCError(f"a second {keyword} comment (the limits are given once, in the header)", location=where)
            if not match.group(0).endswith(")"):
                raise NCError(f"unterminated {keyword} comment (missing ')')", location=where)
            values = []
            for token in re.finditer(r"\S+", match.group(1)):
                word = token.group(0)
                if not _NUMBER.fullmatch(word) or float(word) <= 0.0:
                    raise NCError(f"{keyword} value {len(values)} is not a positive number or inf: {word!r}",
                                  location=SourceLocation(source, number, match.start(1) + token.start() + 1))
                values.append(float(word))
            if len(values) != count:
                raise NCError(f"{keyword} needs {count} values ({'X Y Z A B C' if keyword == 'CFJERK' else 'one per actuator'}),"
                              f" found {len(values)}", location=where)
            found = np.array(values)
    return found


def read_third_order_header(text: str, actuators: int, source: str | None = None
                            ) -> tuple[FloatArray | None, FloatArray | None]:
    """The limits of a program's ``(CFJERK ..)`` and ``(CFFORCERATE ..)`` comments.

    Parameters
    ----------
    text : str
        The program.
    actuators : int
        Actuators of the machine (the count CFFORCERATE must have).
    source : str, optional
        File name for messages.

    Returns
    -------
    jerk : ndarray (6,) or None
    force_rate : ndarray (n,) or None
        SI; None where the program has no such comment (or only ``inf`` values).
    """
    lower = text.lower()  # one scan of the text when it has neither comment (the usual case)
    jerk = _read(text, _JERK, "CFJERK", 6, source) if "cfjerk" in lower else None
    rate = _read(text, _RATE, "CFFORCERATE", actuators, source) if "cfforcerate" in lower else None
    keep = lambda a: a if a is not None and np.isfinite(a).any() else None  # noqa: E731
    return keep(jerk), keep(rate)
