"""Numbered, named and global parameters with LinuxCNC's scoping.

- Numbered ``#1`` .. ``#5601`` (LinuxCNC's RS274NGC_MAX_PARAMETERS = 5602); unset ones read 0.
  ``#1`` .. ``#30`` are local to a subroutine call (saved and restored around it).
- Named ``#<name>``: local to the subroutine level where it was set; names starting with ``_``
  are global. Reading a name that was never set is an error, as in LinuxCNC.
- Read-only predefined globals (``#<_x>``, ``#<_metric>``, ...) come from a callback into the
  interpreter's modal state.
"""

from __future__ import annotations

from collections.abc import Callable

MAX_PARAMETERS = 5602
LOCAL_PARAMETERS = 30


class ParameterError(Exception):
    """A parameter rule broken (message as LinuxCNC's)."""


class Parameters:
    """The parameter store of one interpretation.

    Parameters
    ----------
    predefined : callable
        ``predefined(name) -> float or None`` for read-only names such as ``_x``.
    """

    __slots__ = ("numbered", "globals", "locals", "_predefined")

    def __init__(self, predefined: Callable[[str], float | None]) -> None:
        self.numbered: list[float] = [0.0] * MAX_PARAMETERS
        self.globals: dict[str, float] = {}
        self.locals: list[dict[str, float]] = [{}]
        self._predefined = predefined

    # numbered -------------------------------------------------------------------------
    @staticmethod
    def check_index(index: int) -> None:
        if index < 1 or index >= MAX_PARAMETERS:
            raise ParameterError("Parameter number out of range")

    def get(self, index: int) -> float:
        if 5420 <= index <= 5425:  # current position (program coordinates)
            if self._predefined("_ccomp") not in (None, 400.0):
                raise ParameterError("Cannot read current position with cutter radius compensation on")
            value = self._predefined("_" + "xyzabc"[index - 5420])
            return 0.0 if value is None else value
        self.check_index(index)
        return self.numbered[index]

    def set(self, index: int, value: float) -> None:
        self.check_index(index)
        self.numbered[index] = value

    # named ------------------------------------------------------------------------------
    def get_named(self, name: str) -> float:
        if name.startswith("_"):
            value = self._predefined(name)
            if value is not None:
                return value
            if name in self.globals:
                return self.globals[name]
        else:
            frame = self.locals[-1]
            if name in frame:
                return frame[name]
        raise ParameterError(f"Named parameter #<{name}> not defined")

    def exists(self, name: str) -> bool:
        if name.startswith("_"):
            return self._predefined(name) is not None or name in self.globals
        return name in self.locals[-1]

    def set_named(self, name: str, value: float) -> None:
        if name.startswith("_"):
            if self._predefined(name) is not None:
                raise ParameterError(f"Cannot assign to read-only parameter #<{name}>")
            self.globals[name] = value
        else:
            self.locals[-1][name] = value

    # subroutine frames ----------------------------------------------------------------
    def enter_call(self, arguments: list[float]) -> list[float]:
        """Start a subroutine level: save #1..#30, set them to the arguments (rest 0)."""
        saved = self.numbered[1 : LOCAL_PARAMETERS + 1]
        values = (arguments + [0.0] * LOCAL_PARAMETERS)[:LOCAL_PARAMETERS]
        self.numbered[1 : LOCAL_PARAMETERS + 1] = values
        self.locals.append({})
        return saved

    def leave_call(self, saved: list[float]) -> None:
        """End a subroutine level: restore #1..#30 and drop its named locals."""
        self.numbered[1 : LOCAL_PARAMETERS + 1] = saved
        self.locals.pop()
