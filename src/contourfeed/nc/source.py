"""Program text read line by line, decoded strictly, cached for o-word jumps.

The file is never read whole: lines are pulled on demand in chunks (a forward skip reads
ahead, a loop or a subroutine call jumps back into the cache). Bound: at most
:data:`MAX_LINES` lines.

Each line is kept as an *entry*: the cleaned text (``str``) for a plain line (printable
ASCII without comments, block delete, ``%`` or line number), or a
:class:`~contourfeed.nc.lexer.CleanLine` for any other line, cleaned when first used (so a
malformed line after the program end is never an error, as in LinuxCNC). Beside each plain
entry its *shape* is kept: the entry without the characters of numbers (digits, ``.``, ``+``,
``-``), e.g. ``"xz"`` for ``x1.5z-2``; found for a whole chunk at once, it lets the
interpreter take runs of plain moves together (:mod:`contourfeed.nc.straight_runs`).
"""

from __future__ import annotations

import io
import re
from collections.abc import Iterator
from itertools import islice
from pathlib import Path

from contourfeed.errors import NCError, ResourceLimitError, SourceLocation
from contourfeed.nc.lexer import MAX_LINE_LENGTH, CleanLine, LexError, clean_line

MAX_LINES = 20_000_000
CHUNK = 2048
_LINE_NUMBER = re.compile(r"n\d[\d.]*")
#: Any character but printable ASCII without ( ) ; % / (tabs and control characters included).
_NOT_PLAIN_ASCII = re.compile(r"[^\x20-\x24\x26\x27\x2a-\x2e\x30-\x3a\x3c-\x7e]")
#: The same within a chunk of lines (line ends excepted).
_NOT_PLAIN_LINE = re.compile(r"[^\n\x20-\x24\x26\x27\x2a-\x2e\x30-\x3a\x3c-\x7e]")
#: The characters that class allows, as bytes.
_PLAIN = bytes([0x0A, *range(0x20, 0x25), 0x26, 0x27, *range(0x2A, 0x2F), *range(0x30, 0x3B), *range(0x3C, 0x7F)])
_NOT_PLAIN = re.compile(r"[();%/\t]")
#: The characters of numbers, deleted from an entry to give its shape.
_NUMBER_CHARS = b"0123456789.+-"


class LineSource:
    """Lines of one program (file or text), 0-based index = source line - 1.

    Parameters
    ----------
    stream : iterator of bytes or str
        Lines with or without terminators.
    filename : str
        Name for error messages.
    """

    __slots__ = ("_iter", "raw", "entries", "shapes", "filename", "_eof")

    def __init__(self, stream: Iterator[bytes] | Iterator[str], filename: str) -> None:
        self._iter = stream
        self.raw: list[str] = []
        self.entries: list[str | CleanLine | None] = []
        #: The shape of each plain entry (None for the others): the entry without its numbers.
        self.shapes: list[str | None] = []
        self.filename = filename
        self._eof = False

    @classmethod
    def from_path(cls, path: str | Path, filename: str | None = None) -> tuple["LineSource", io.BufferedReader]:
        """Open a file (binary, decoded per line); the caller closes the returned handle."""
        handle = open(path, "rb")  # noqa: SIM115 - closed by the caller
        return cls(iter(handle), filename or str(path)), handle

    @classmethod
    def from_text(cls, text: str, filename: str | None = None) -> "LineSource":
        # Lines end at "\n" only, as when the same text is read from a file (and by LinuxCNC):
        # str.splitlines would also split at \r, \f, \x1c.. and U+2028 and shift line numbers.
        lines = text.split("\n")
        if lines[-1] == "":
            lines.pop()
        return cls(iter(lines), filename or "<input>")

    def location(self, index: int, col: int | None = 1) -> SourceLocation:
        return SourceLocation(self.filename, index + 1, col)

    def fill(self, index: int) -> bool:
        """Read until line ``index`` is available; False at the end of the input."""
        raw = self.raw
        entries = self.entries
        while index >= len(raw):
            if self._eof:
                return False
            chunk = list(islice(self._iter, CHUNK))
            if len(chunk) < CHUNK:
                self._eof = True
            if len(raw) + len(chunk) > MAX_LINES:
                raise ResourceLimitError(
                    f"program longer than {MAX_LINES} lines", location=SourceLocation(self.filename, MAX_LINES + 1, 1)
                )
            if chunk and isinstance(chunk[0], bytes):
                joined = b"".join(chunk)  # type: ignore[arg-type]
                try:
                    text = joined.decode("utf-8")
                except UnicodeDecodeError:
                    self._raise_decode(chunk)  # type: ignore[arg-type]
            else:
                text = "\n".join(item.rstrip("\r\n") for item in chunk) + "\n"  # type: ignore[union-attr]
            lines = text.split("\n")
            if lines and lines[-1] == "":
                lines.pop()
            # the cleaned text of plain lines, from one lower-casing of the whole chunk
            low = text.lower().replace(" ", "") if text.isascii() else None
            lowered = low.split("\n") if low is not None else None
            if low is not None and "\r" not in text and "\nn" not in low and low[:1] != "n" \
                    and (not lines or max(map(len, lines)) <= MAX_LINE_LENGTH):
                # the usual chunk, no line by line: only the lines with a character that is not
                # plain (comments, tabs, block delete, %) are marked for the full lexer
                del lowered[len(lines):]
                shapes = low.encode("ascii").translate(None, _NUMBER_CHARS).decode("ascii").split("\n")
                del shapes[len(lines):]
                line = 0
                last = 0
                # most chunks have no such line: a search for none of the plain characters
                # (bytes.translate deleting them) costs a tenth of the regular expression's
                marked = _NOT_PLAIN_LINE.finditer(text) if text.encode("ascii").translate(None, _PLAIN) else ()
                for found in marked:
                    at = found.start()
                    line += text.count("\n", last, at)
                    last = at
                    lowered[line] = None  # type: ignore[call-overload]
                    shapes[line] = None  # type: ignore[call-overload]
                raw.extend(lines)
                entries.extend(lowered)
                self.shapes.extend(shapes)
                continue
            first = len(entries)
            for k, line in enumerate(lines):
                if line.endswith("\r"):
                    line = line.rstrip("\r")
                raw.append(line)
                if lowered is None:
                    entries.append(_plain(line))
                elif len(line) > MAX_LINE_LENGTH or _NOT_PLAIN_ASCII.search(line):
                    entries.append(None)
                else:
                    cleaned = lowered[k]
                    if cleaned.endswith("\r"):
                        cleaned = cleaned.rstrip("\r")
                    if cleaned[:1] == "n":  # a line number: no meaning, drop it
                        number = _LINE_NUMBER.match(cleaned)
                        entries.append(cleaned[number.end():] if number is not None else None)
                    else:
                        entries.append(cleaned)
            self.shapes.extend(_shape(entry) for entry in islice(entries, first, None))
        return True

    def _raise_decode(self, chunk: list[bytes]) -> None:
        """Report the first undecodable byte of a chunk with its line and column."""
        for offset, item in enumerate(chunk):
            try:
                item.decode("utf-8")
            except UnicodeDecodeError as error:
                prefix = item[: error.start].decode("utf-8", "replace")
                raise NCError(
                    f"invalid UTF-8 byte 0x{item[error.start]:02x} (the program must be ASCII/UTF-8 text)",
                    location=SourceLocation(self.filename, len(self.raw) + offset + 1, len(prefix) + 1),
                ) from None
        raise NCError("invalid UTF-8 text", location=SourceLocation(self.filename, len(self.raw) + 1, 1))  # pragma: no cover

    def get(self, index: int) -> CleanLine | None:
        """The cleaned line ``index`` (0-based), or None past the end."""
        if index >= len(self.raw) and not self.fill(index):
            return None
        entry = self.entries[index]
        if entry.__class__ is CleanLine:
            return entry  # type: ignore[return-value]
        if entry is None:
            return self.clean(index)
        return CleanLine(entry, (), False, False)  # type: ignore[arg-type]

    def clean(self, index: int) -> CleanLine:
        """Clean a non-plain line (raising its lexical error) and cache the result."""
        try:
            line = clean_line(self.raw[index])
        except LexError as error:
            raise NCError(error.message, location=self.location(index, error.column + 1)) from None
        self.entries[index] = line
        return line

    @property
    def line_count(self) -> int:
        """Lines read so far."""
        return len(self.raw)


def _shape(entry: str | None) -> str | None:
    """The shape of a plain entry (see the module's docstring); None for another entry."""
    if entry is None or not entry.isascii():
        return None
    return entry.encode("ascii").translate(None, _NUMBER_CHARS).decode("ascii")


def _plain(text: str) -> str | None:
    """The cleaned text of a plain line, or None when it needs the full lexer."""
    if len(text) > MAX_LINE_LENGTH or not text.isascii() or not text.isprintable():
        return None
    if _NOT_PLAIN.search(text) is not None:
        return None
    cleaned = text.replace(" ", "").lower()
    if cleaned[:1] == "n":
        return None
    return cleaned


def read_setup_text(path: str | Path, what: str) -> str:
    """The text of a machine set-up file (tool table, parameter file, INI) for its reader.

    Parameters
    ----------
    path : path-like
    what : str
        The file's kind for the message, e.g. ``"tool table"``.

    Raises
    ------
    NCError
        The file cannot be read (the message names the file and the reason).
    """
    try:
        return Path(path).read_text(encoding="utf-8", errors="replace")
    except OSError as error:
        raise NCError(f"cannot read the {what}: {error.strerror}", location=SourceLocation(str(path))) from None
