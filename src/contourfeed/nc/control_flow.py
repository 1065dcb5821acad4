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

import math
from dataclasses import dataclass, field

from contourfeed.nc.blocks import BlockError, OWord, read_oword
from contourfeed.nc.expressions import ExpressionError
from contourfeed.nc.source import LineSource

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


class ControlFlowMixin:
    """O-word methods of :class:`contourfeed.nc.interpreter.Interpreter`."""

    def _condition(self, oword: OWord, required: bool = True) -> float | None:
        rest = oword.text
        if not rest:
            if required:
                raise self.error(f"o{oword.label} {oword.keyword} needs a condition in [ ]", oword.offset)
            return None
        if rest[0] != "[":
            raise self.error(f"Unexpected character after o-word {oword.keyword}", oword.offset)
        try:
            value, end = self.reader.expression(rest, 0, 1)
        except ExpressionError as error:
            raise self.error(error.message, oword.offset + error.index, resource=error.resource) from None
        if end != len(rest):
            raise self.error(f"Unexpected character after o-word {oword.keyword}", oword.offset + end)
        return value

    def _arguments(self, oword: OWord) -> list[float]:
        rest = oword.text
        values: list[float] = []
        pos = 0
        while pos < len(rest):
            if rest[pos] != "[":
                raise self.error("Unexpected character after O-word call (arguments must be in [ ])", oword.offset + pos)
            try:
                value, pos = self.reader.expression(rest, pos, 1)
            except ExpressionError as error:
                raise self.error(error.message, oword.offset + error.index, resource=error.resource) from None
            values.append(value)
        if len(values) > 30:
            raise self.error("More than 30 arguments to a subroutine call", oword.offset)
        return values

    def _read_oword(self, text: str) -> OWord:
        try:
            return read_oword(text)
        except BlockError as error:
            raise self.error(error.message, error.index) from None

    def _skipping(self, text: str, index: int) -> int:
        """An o-word line while skipping forward: stop at the awaited label/keyword."""
        control = self.control
        skip = control.skip
        assert skip is not None
        oword = self._read_oword(text)
        if oword.label != skip.label:
            return index + 1
        kw = oword.keyword
        if kw not in skip.targets and skip.reason != "continue-do":
            return index + 1
        control.skip = None
        if skip.reason == "sub":
            return index + 1
        if skip.reason in ("if", "elseif"):
            # reached elseif / else / endif of a chain not yet taken
            if kw == "endif":
                control.conditions.pop()
                return index + 1
            if kw == "else":
                control.conditions[-1] = (oword.label, True)
                return index + 1
            # elseif: evaluate it now
            return self._oword(text, index)
        if skip.reason == "taken":
            if kw == "endif":
                control.conditions.pop()
            return index + 1
        if skip.reason == "continue-do":
            # LinuxCNC stops at the next o-word with the loop's label (normally its closing
            # while, but a break or continue on the way is executed too)
            return self._oword(text, index)
        # "while-false" / "break": continue after the loop's end line
        return index + 1

    def _oword(self, text: str, index: int) -> int:
        control = self.control
        oword = self._read_oword(text)
        kw = oword.keyword
        label = oword.label
        loops = control.loops
        if kw == "sub":
            if control.frames and control.frames[-1].label == label:
                raise self.error(f"o{label} sub found inside its own definition")
            control.subs[label] = (self.source, index)
            control.skip = Skip(label, ("endsub",), "sub", index)
            return index + 1
        if kw == "call":
            found = control.subs.get(label) or self._subroutine_file(label)
            if found is None:
                raise self.error(
                    f"Unknown subroutine o{label} (not defined before the call, no file {label.strip('<>')}.ngc "
                    "in the program's directory)",
                    0,
                )
            sub_source, start = found
            if len(control.frames) >= MAX_CALL_DEPTH:
                raise self.error(f"Subroutine calls nested deeper than {MAX_CALL_DEPTH}", 0, resource=True)
            self._check_work()
            arguments = self._arguments(oword)
            saved = self.params.enter_call(arguments)
            control.frames.append(
                Frame(label, index + 1, saved, loops=control.loops, conditions=control.conditions,
                      source=self.source, call_line=self.call_line)
            )
            control.loops = []
            control.conditions = []
            self.value_returned = 0.0
            if sub_source is not self.main_source and self.source is self.main_source:
                self.call_line = self.line_index + 1
            self.source = sub_source
            return start + 1
        if kw in ("endsub", "return"):
            if not control.frames:
                if kw == "endsub":
                    raise self.error(f"o{label} endsub without a matching sub", 0)
                raise self.error(f"o{label} return outside a subroutine", 0)
            value = self._condition(oword, required=False)
            frame = control.frames.pop()
            if frame.label != label and kw == "endsub":
                raise self.error(f"o{label} endsub does not match the called subroutine o{frame.label}", 0)
            self.params.leave_call(frame.saved)
            self.source = frame.source  # type: ignore[assignment]
            self.call_line = frame.call_line
            control.loops = frame.loops
            control.conditions = frame.conditions
            if value is not None:
                self.value = value
                self.value_returned = 1.0
            return frame.return_index
        if kw == "if":
            value = self._condition(oword)
            control.conditions.append((label, bool(value)))
            if value:
                return index + 1
            control.skip = Skip(label, ("elseif", "else", "endif"), "if", index)
            return index + 1
        if kw == "elseif":
            if not control.conditions or control.conditions[-1][0] != label:
                raise self.error(f"o{label} elseif without a matching if", 0)
            if control.conditions[-1][1]:
                control.skip = Skip(label, ("endif",), "taken", index)
                return index + 1
            value = self._condition(oword)
            if value:
                control.conditions[-1] = (label, True)
                return index + 1
            control.skip = Skip(label, ("elseif", "else", "endif"), "if", index)
            return index + 1
        if kw == "else":
            if not control.conditions or control.conditions[-1][0] != label:
                raise self.error(f"o{label} else without a matching if", 0)
            if control.conditions[-1][1]:
                control.skip = Skip(label, ("endif",), "taken", index)
            return index + 1
        if kw == "endif":
            if not control.conditions or control.conditions[-1][0] != label:
                raise self.error(f"o{label} endif without a matching if", 0)
            control.conditions.pop()
            return index + 1
        if kw == "do":
            if loops and loops[-1].start == index:
                loop = loops[-1]
            else:
                loop = Loop(label, "do", index)
                loops.append(loop)
            return index + 1
        if kw == "while":
            if loops and loops[-1].label == label and loops[-1].kind == "do":
                loop = loops[-1]
                value = self._condition(oword)
                if value:
                    self._count(loop)
                    return loop.start + 1
                loops.pop()
                return index + 1
            value = self._condition(oword)
            if loops and loops[-1].start == index:
                loop = loops[-1]
            else:
                loop = Loop(label, "while", index)
                loops.append(loop)
            if value:
                self._count(loop)
                return index + 1
            loops.pop()
            control.skip = Skip(label, ("endwhile",), "while-false", index)
            return index + 1
        if kw == "endwhile":
            if not loops or loops[-1].label != label or loops[-1].kind != "while":
                raise self.error(f"o{label} endwhile without a matching while", 0)
            return loops[-1].start
        if kw == "repeat":
            value = self._condition(oword)
            count = int(math.floor((value or 0.0) + 0.5))
            if count <= 0:
                control.skip = Skip(label, ("endrepeat",), "while-false", index)
                return index + 1
            loop = Loop(label, "repeat", index, remaining=count)
            loops.append(loop)
            return index + 1
        if kw == "endrepeat":
            if not loops or loops[-1].label != label or loops[-1].kind != "repeat":
                raise self.error(f"o{label} endrepeat without a matching repeat", 0)
            loop = loops[-1]
            loop.remaining -= 1
            if loop.remaining > 0:
                self._count(loop)
                return loop.start + 1
            loops.pop()
            return index + 1
        if kw in ("break", "continue"):
            loop = next((item for item in reversed(loops) if item.label == label), None)
            if loop is None:
                raise self.error(f"o{label} {kw} outside a loop with that label", 0)
            if loop.kind == "repeat":
                raise self.error(
                    f"no matching while/do label: o{label} {kw} (o{label} is a repeat loop; LinuxCNC "
                    "allows break and continue only in while and do loops)",
                    0,
                )
            while loops[-1] is not loop:
                loops.pop()
            if kw == "continue":
                if loop.kind == "while":
                    return loop.start
                # do: continue re-evaluates the while at the end
                control.skip = Skip(label, ("while",), "continue-do", index)
                return index + 1
            loops.pop()
            end = "endwhile" if loop.kind == "while" else "while"
            control.skip = Skip(label, (end,), "break", index)
            return index + 1
        raise self.error(f"Unknown o-word command {kw}", oword.offset)  # pragma: no cover

    def _subroutine_file(self, label: str) -> tuple[LineSource, int] | None:
        """Find ``o<name> sub`` in ``name.ngc`` in the search directories (read on demand)."""
        if not label.startswith("<"):
            return None
        name = label[1:-1]
        for directory in self.search_dirs:
            path = directory / f"{name}.ngc"
            if not path.is_file():
                continue
            sub_source = self.sub_files.get(str(path))
            if sub_source is None:
                sub_source, handle = LineSource.from_path(path)
                self.handles.append(handle)
                self.sub_files[str(path)] = sub_source
            index = 0
            while (line := sub_source.get(index)) is not None:
                if line.text.startswith("o") and not line.block_delete:
                    oword = read_oword(line.text)
                    if oword.label == label and oword.keyword == "sub":
                        self.control.subs[label] = (sub_source, index)
                        return sub_source, index
                index += 1
            return None
        return None

    def _count(self, loop: Loop) -> None:
        loop.iterations += 1
        if loop.iterations > self.max_loop_iterations:
            self.line_index = loop.start
            raise self.error(
                f"o{loop.label} {loop.kind} loop ran more than {self.max_loop_iterations} iterations "
                "(bound on o-word loops; is the loop condition ever false?)",
                0,
                resource=True,
            )
        self._check_work()

    def _check_work(self) -> None:
        """Bound the work of loops and calls together, and the size of the result."""
        self.passes += 1
        if self.passes > MAX_TOTAL_PASSES:
            raise self.error(f"more than {MAX_TOTAL_PASSES} loop passes and subroutine calls in all "
                             "(bound on the program's work; nested loops or recursion multiply)", 0, resource=True)
        if len(self.items) > MAX_ITEMS:
            raise self.error(f"the program makes more than {MAX_ITEMS} motions and events "
                             "(bound on the program's size)", 0, resource=True)
