"""O-word control flow state: subroutine table, call frames, loops and skipping.

LinuxCNC matches o-words by label: a false ``if`` skips forward to the ``elseif``/``else``/
``endif`` with the same label, ``break`` to the loop's end, a subroutine definition is
skipped to its ``endsub``. Lines skipped are cleaned (comments must still be well formed)
but their words are not read.

Bounds: :data:`MAX_CALL_DEPTH` nested calls; every loop at most ``max_iterations`` passes;
all loops and calls of one program together at most :data:`MAX_TOTAL_PASSES` passes and calls
(nested loops or a recursive subroutine tree multiply: 1000 x 1000 x 1000 passes of an empty
body take hours); one program at most :data:`MAX_ITEMS` motions and events (about 0.4 kB
each in memory).
"""

from __future__ import annotations

from dataclasses import dataclass, field

MAX_CALL_DEPTH = 64
DEFAULT_MAX_ITERATIONS = 1_000_000
MAX_TOTAL_PASSES = 20_000_000
MAX_ITEMS = 20_000_000


@dataclass(slots=True)
class Loop:
    """An active while / do / repeat loop."""

    label: str
    kind: str  # "while", "do", "repeat"
    start: int  # line index of the while/do/repeat line
    remaining: int = 0  # repeat passes still to run
    iterations: int = 0


@dataclass(slots=True)
class Frame:
    """An active subroutine call."""

    label: str
    return_index: int
    saved: list[float]
    loops: list[Loop] = field(default_factory=list)
    conditions: list[tuple[str, bool]] = field(default_factory=list)
    source: object = None  # the LineSource to return to
    call_line: int = 0


@dataclass(slots=True)
class Skip:
    """Skipping forward to one of ``targets`` with ``label``; ``taken`` for if-chains."""

    label: str
    targets: tuple[str, ...]
    reason: str
    start: int


@dataclass(slots=True)
class ControlState:
    """All o-word state of one interpretation."""

    subs: dict[str, tuple[object, int]] = field(default_factory=dict)  # label -> (LineSource, line index)
    frames: list[Frame] = field(default_factory=list)
    loops: list[Loop] = field(default_factory=list)
    # label -> whether a branch of the current if-chain was already taken
    conditions: list[tuple[str, bool]] = field(default_factory=list)
    skip: Skip | None = None
