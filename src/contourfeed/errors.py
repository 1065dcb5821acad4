"""One exception hierarchy for every anticipated failure.

Every error carries *where* (a :class:`SourceLocation`: file, line, column; or a machine file
and key; or a block, grid point and actuator) and *what* (the message names the rule or limit).
The CLI prints :meth:`ContourfeedError.format` on stderr and exits with status 2; anything that
is not a ``ContourfeedError`` is a bug (exit status 3).

An infeasible optimisation is *not* an exception: it is a result status with a location.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class SourceLocation:
    """A place in an input file.

    Parameters
    ----------
    file : str or None
        Path of the file as the user gave it (``None`` for text without a file).
    line : int or None
        1-based line number.
    col : int or None
        1-based column number.
    """

    file: str | None = None
    line: int | None = None
    col: int | None = None

    def __str__(self) -> str:
        parts = [self.file or "<input>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.col is not None:
                parts.append(str(self.col))
        return ":".join(parts)


class ContourfeedError(Exception):
    """Base of every anticipated error.

    Parameters
    ----------
    message : str
        What is wrong, naming the rule or limit that is broken.
    location : SourceLocation, optional
        Where it is wrong.
    """

    def __init__(self, message: str, *, location: SourceLocation | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.location = location

    def format(self) -> str:
        """The one-line form the CLI prints: ``file:line:col: error: message``."""
        if self.location is None:
            return f"error: {self.message}"
        return f"{self.location}: error: {self.message}"


class NCError(ContourfeedError):
    """An NC program that is malformed or that LinuxCNC would reject."""


class ResourceLimitError(ContourfeedError):
    """A documented resource bound was hit (expression depth, loop iterations, grid size...)."""


class MachineDefinitionError(ContourfeedError):
    """A machine definition that is missing a key, has a wrong type or an impossible value.

    Parameters
    ----------
    message : str
        What is wrong with the value.
    file : str
        The machine file (or the built-in name).
    key : str
        Dotted key inside the file, e.g. ``"limits.force"``.
    """

    def __init__(self, message: str, *, file: str, key: str) -> None:
        super().__init__(message)
        self.file = file
        self.key = key

    def format(self) -> str:
        return f"{self.file}: {self.key}: {self.message}"


class GeometryError(ContourfeedError):
    """A path that cannot be built (degenerate arc, zero-length block where one is needed...)."""


class KinematicsError(ContourfeedError):
    """A pose the machine cannot take: unreachable for an actuator, or near a singularity.

    The message names the block, source line, path parameter s, the pose and the actuator.
    """


class ConfigurationError(ContourfeedError):
    """A bad command-line option or API argument (names the option and the value)."""


class OutputError(ContourfeedError):
    """An output that cannot or must not be written (exists without --force, failed verification)."""


class InfeasibleError(ContourfeedError):
    """No feed meets every limit at some place of the path (names block, line, s and the limit)."""


class FeedProfileError(ContourfeedError):
    """A feed profile that cannot be fitted or executed (malformed grid, zero feed over an
    interval, a polynomial that stalls the interpolator); the message names the s position."""
