"""Program text read line by line, decoded strictly, cached for o-word jumps.

The file is never read whole: lines are pulled on demand (a forward skip reads ahead, a loop
or a subroutine call jumps back into the cache). Bounds: at most :data:`MAX_LINES` lines.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from pathlib import Path

from contourfeed.errors import NCError, ResourceLimitError, SourceLocation
from contourfeed.nc.lexer import CleanLine, LexError, clean_line

MAX_LINES = 20_000_000


class LineSource:
    """Lines of one program (file or text), 0-based index = source line - 1.

    Parameters
    ----------
    stream : iterator of bytes or str
        Lines with or without terminators.
    filename : str
        Name for error messages.
    """

    __slots__ = ("_iter", "raw", "clean", "filename", "_eof")

    def __init__(self, stream: Iterator[bytes] | Iterator[str], filename: str) -> None:
        self._iter = stream
        self.raw: list[str] = []
        self.clean: list[CleanLine | None] = []
        self.filename = filename
        self._eof = False

    @classmethod
    def from_path(cls, path: str | Path, filename: str | None = None) -> tuple["LineSource", io.BufferedReader]:
        """Open a file (binary, decoded per line); the caller closes the returned handle."""
        handle = open(path, "rb")  # noqa: SIM115 - closed by the caller
        return cls(iter(handle), filename or str(path)), handle

    @classmethod
    def from_text(cls, text: str, filename: str | None = None) -> "LineSource":
        return cls(iter(text.splitlines()), filename or "<input>")

    def location(self, index: int, col: int | None = 1) -> SourceLocation:
        return SourceLocation(self.filename, index + 1, col)

    def _pull(self) -> bool:
        if self._eof:
            return False
        try:
            item = next(self._iter)
        except StopIteration:
            self._eof = True
            return False
        number = len(self.raw) + 1
        if number > MAX_LINES:
            raise ResourceLimitError(
                f"program longer than {MAX_LINES} lines", location=SourceLocation(self.filename, number, 1)
            )
        if isinstance(item, bytes):
            try:
                text = item.decode("utf-8")
            except UnicodeDecodeError as error:
                raise NCError(
                    f"invalid UTF-8 byte 0x{item[error.start]:02x} (the program must be ASCII/UTF-8 text)",
                    location=SourceLocation(self.filename, number, len(item[: error.start].decode("utf-8", "replace")) + 1),
                ) from None
        else:
            text = item
        self.raw.append(text.rstrip("\r\n"))
        self.clean.append(None)
        return True

    def get(self, index: int) -> CleanLine | None:
        """The cleaned line ``index`` (0-based), or None past the end."""
        while index >= len(self.raw):
            if not self._pull():
                return None
        line = self.clean[index]
        if line is None:
            try:
                line = clean_line(self.raw[index])
            except LexError as error:
                raise NCError(error.message, location=self.location(index, error.column + 1)) from None
            self.clean[index] = line
        return line

    @property
    def line_count(self) -> int:
        """Lines read so far."""
        return len(self.raw)
