"""Safe output files: written atomically, never over an existing file without ``force``.

A reader never sees a half-written output: the content goes to a temporary file in the target's
folder, is flushed to disk, and then renamed over the target in one step. An error while the
content is produced leaves no file behind.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from contourfeed.errors import OutputError


def check_writable(path: str | os.PathLike[str], *, force: bool = False, inputs: tuple[str | os.PathLike[str], ...] = ()) -> Path:
    """Check, before any work is done, that ``path`` may be written.

    Parameters
    ----------
    path : path-like
        The output file.
    force : bool
        Allow replacing an existing file.
    inputs : tuple of path-like
        Input files, which are never overwritten, with or without ``force``.

    Returns
    -------
    pathlib.Path
        The output path.

    Raises
    ------
    OutputError
        If the file exists and ``force`` is false, if it is one of the inputs, or if its folder
        does not exist.
    """
    target = Path(path)
    for source in inputs:
        if target.exists() and Path(source).exists() and target.resolve() == Path(source).resolve():
            raise OutputError(f"{target}: refusing to overwrite the input file")
    if target.exists() and not force:
        raise OutputError(f"{target}: file exists (use --force to replace it)")
    if target.exists() and target.is_dir():
        raise OutputError(f"{target}: is a directory")
    if not target.parent.exists() and str(target.parent) not in ("", "."):
        raise OutputError(f"{target}: folder {target.parent} does not exist")
    return target


@contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", *, force: bool = False, encoding: str | None = "utf-8") -> Iterator[IO]:
    """Open ``path`` for writing so that it appears complete or not at all.

    Parameters
    ----------
    path : path-like
        The output file.
    mode : {"w", "wb"}
        Text or binary.
    force : bool
        Allow replacing an existing file.
    encoding : str or None
        Text encoding (ignored in binary mode).

    Yields
    ------
    file object
        Write to it; on normal exit it replaces ``path``, on an exception it is removed.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_open: mode must be 'w' or 'wb', not {mode!r}")
    target = check_writable(path, force=force)
    folder = target.parent if str(target.parent) else Path(".")
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except OSError as error:  # a read-only or full file system is the user's to fix, not a bug
        raise OutputError(f"{target}: cannot write: {error.strerror or error}") from None
    try:
        with os.fdopen(handle, mode, encoding=None if "b" in mode else encoding) as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        if target.exists() and not force:
            # Appeared while we were writing: do not clobber it.
            raise OutputError(f"{target}: file exists (use --force to replace it)")
        # mkstemp creates the file 0600; give it the mode a plain open() would have.
        os.chmod(temporary, _default_file_mode())
        os.replace(temporary, target)
    except BaseException as error:
        try:
            os.unlink(temporary)
        except FileNotFoundError:
            pass
        if isinstance(error, OSError):
            raise OutputError(f"{target}: cannot write: {error.strerror or error}") from None
        raise


def _default_file_mode() -> int:
    """0666 less the process umask (os.umask can only be read by setting it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def write_text(path: str | os.PathLike[str], text: str, *, force: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_open`); returns the path."""
    with atomic_open(path, "w", force=force) as stream:
        stream.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike[str], data: bytes, *, force: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_open`); returns the path."""
    with atomic_open(path, "wb", force=force) as stream:
        stream.write(data)
    return Path(path)
