"""An accelerated reader for lines with parameters and expressions.

:func:`read_block_fast` reads the same language as :func:`contourfeed.nc.blocks.read_block`
with :class:`~contourfeed.nc.expressions.ValueReader`, but from a token list (one regular
expression pass, cached per distinct line, so loop bodies are tokenised once) with an
iterative operator-precedence evaluator. It never reports an error itself: on anything
unusual or wrong it returns ``None`` and the caller reads the line with the reference reader,
which raises LinuxCNC's message with the column. Agreement of both readers is tested.
"""

from __future__ import annotations

import math
import re

from contourfeed.nc.blocks import Block, BlockError, _store
from contourfeed.nc.expressions import _OPERATORS, ExpressionError, apply_function, apply_operator
from contourfeed.nc.parameters import MAX_PARAMETERS, ParameterError, Parameters

#: Numbers, #<names>, **, the operator and function names, else one character (so word
#: letters are single tokens; an odd spelling simply makes the walk decline).
_TOKEN = re.compile(
    r"\d+\.?\d*|\.\d+|#<[^>]*>|\*\*"
    r"|mod|eq|ne|gt|ge|lt|le|and|xor|or|abs|acos|asin|atan|cos|exists|exp|fix|fup|ln|round|sin|sqrt|tan|."
)
_FUNCTIONS = frozenset(("abs", "acos", "asin", "cos", "exp", "fix", "fup", "ln", "round", "sin", "sqrt", "tan"))
_WORD_LETTERS = frozenset("abcdfghijklmpqrstxyz")
_CACHE_SIZE = 4096


class _Fallback(Exception):
    """Use the reference reader for this line."""


def tokenize(text: str) -> list[str] | None:
    """Tokens of a cleaned line (see :data:`_TOKEN`)."""
    return _TOKEN.findall(text)


class FastReader:
    """Reads blocks from token lists (see module docstring).

    Parameters
    ----------
    parameters : Parameters
        The store to read ``#`` values from.
    """

    __slots__ = ("parameters", "_cache", "_compiled")

    def __init__(self, parameters: Parameters) -> None:
        self.parameters = parameters
        self._cache: dict[str, list[str] | None] = {}
        self._compiled: dict[str, object] = {}

    def read_block(self, text: str) -> Block | None:
        """The block of ``text``, or None to use the reference reader.

        A line seen for the first time is tokenised and walked; a line seen again (a loop or
        subroutine body, a repeated block) is compiled into closures once and then run.
        """
        compiled = self._compiled.get(text)
        if compiled is not None:
            return run_compiled(compiled)
        cache = self._cache
        tokens = cache.get(text, False)
        if tokens is False:
            tokens = tokenize(text)
            if len(cache) >= _CACHE_SIZE:
                cache.clear()
            cache[text] = tokens
        elif tokens is not None:
            compiled = compile_line(self.parameters, tokens)
            if compiled is not None:
                if len(self._compiled) >= _CACHE_SIZE:
                    self._compiled.clear()
                self._compiled[text] = compiled
                return run_compiled(compiled)
        if tokens is None:
            return None
        block = Block()
        n = len(tokens)
        i = 0
        try:
            while i < n:
                token = tokens[i]
                if token == "#":
                    i = self._assignment(block, tokens, i)
                    continue
                if token[0] == "#":  # "#<name>=value"
                    if tokens[i + 1] != "=":
                        return None
                    value, i = self._value(tokens, i + 2, 0)
                    block.assignments.append((token[2:-1], value))
                    continue
                if len(token) != 1 or token not in _WORD_LETTERS or i + 1 >= n:
                    return None
                value, i = self._value(tokens, i + 1, 0)
                _store(block, token, value, 0)
        except (_Fallback, BlockError, ExpressionError, ParameterError, IndexError, ValueError, OverflowError):
            return None
        return block

    def _assignment(self, block: Block, tokens: list[str], i: int) -> int:
        key: int | str
        nxt = tokens[i + 1]
        if nxt.startswith("#<"):
            raise _Fallback  # "#" then "#<name>" is an indirect read, not a named assignment
        if nxt[0].isdigit():
            key = int(nxt) if nxt.isdigit() else self._integer(float(nxt))
            i += 2
        else:
            value, i = self._value(tokens, i + 1, 0)
            key = self._integer(value)
        if key < 1 or key >= MAX_PARAMETERS or tokens[i] != "=":
            raise _Fallback
        value, i = self._value(tokens, i + 1, 0)
        block.assignments.append((key, value))
        return i

    @staticmethod
    def _integer(value: float) -> int:
        rounded = math.floor(value + 0.5)
        if abs(value - rounded) > 0.0001:
            raise _Fallback
        return int(rounded)

    def _value(self, tokens: list[str], i: int, depth: int) -> tuple[float, int]:
        """One value at token ``i`` (as ``ValueReader.real``); returns (value, next index)."""
        if depth > 60:
            raise _Fallback
        token = tokens[i]
        first = token[0]
        if first.isdigit() or first == ".":
            if i + 1 < len(tokens) and tokens[i + 1][0] in "0123456789.":
                raise _Fallback  # "1.2.3": the reference reader reports the bad number
            return float(token), i + 1
        if token == "[":
            return self._expression(tokens, i, depth + 1)
        if token == "#":
            index, j = self._value(tokens, i + 1, depth + 1)
            return self.parameters.get(self._integer(index)), j
        if first == "#":  # "#<name>"
            return self.parameters.get_named(token[2:-1]), i + 1
        if token == "-" or token == "+":
            # a sign belongs to the one value after it (a signed number binds tighter than **)
            value, j = self._value(tokens, i + 1, depth + 1)
            return (-value if token == "-" else value), j
        if token in _FUNCTIONS:
            if tokens[i + 1] != "[":
                raise _Fallback
            value, j = self._expression(tokens, i + 1, depth + 1)
            return apply_function(token, value, 0), j
        if token == "atan":
            if tokens[i + 1] != "[":
                raise _Fallback
            y, j = self._expression(tokens, i + 1, depth + 1)
            if tokens[j] != "/" or tokens[j + 1] != "[":
                raise _Fallback
            x, j = self._expression(tokens, j + 1, depth + 1)
            return math.degrees(math.atan2(y, x)), j
        raise _Fallback  # exists[...] and anything else: the reference reader

    def _expression(self, tokens: list[str], i: int, depth: int) -> tuple[float, int]:
        """``[ ... ]`` starting at token ``i``: LinuxCNC's left-associative precedence."""
        values: list[float] = []
        ops: list[str] = []
        value, i = self._value(tokens, i + 1, depth)
        values.append(value)
        operators = _OPERATORS
        while True:
            op = tokens[i]
            i += 1
            precedence = 1 if op == "]" else operators.get(op)
            if precedence is None:
                raise _Fallback
            while ops and precedence <= operators[ops[-1]]:
                right = values.pop()
                values[-1] = apply_operator(ops.pop(), values[-1], right, 0)
            if op == "]":
                if not math.isfinite(values[0]):
                    raise _Fallback  # the reference reader reports it with the column
                return values[0], i
            ops.append(op)
            value, i = self._value(tokens, i, depth)
            values.append(value)


# ------------------------------------------------------------------ compiled lines
class _Compiler:
    """Turns a token list into closures (no Python eval/compile of program text)."""

    __slots__ = ("parameters", "tokens")

    def __init__(self, parameters: Parameters, tokens: list[str]) -> None:
        self.parameters = parameters
        self.tokens = tokens

    def value(self, i: int, depth: int):  # noqa: ANN201 - returns (thunk, next index)
        if depth > 60:
            raise _Fallback
        tokens = self.tokens
        token = tokens[i]
        first = token[0]
        if first.isdigit() or first == ".":
            if i + 1 < len(tokens) and tokens[i + 1][0] in "0123456789.":
                raise _Fallback
            constant = float(token)
            return (lambda: constant), i + 1
        if token == "[":
            return self.expression(i, depth + 1)
        if token == "#":
            get = self.parameters.get
            nxt = tokens[i + 1]
            if nxt.isdigit():
                index = int(nxt)
                return (lambda: get(index)), i + 2
            inner, j = self.value(i + 1, depth + 1)
            return (lambda: get(FastReader._integer(inner()))), j
        if first == "#":
            get_named = self.parameters.get_named
            name = token[2:-1]
            return (lambda: get_named(name)), i + 1
        if token == "-" or token == "+":
            inner, j = self.value(i + 1, depth + 1)
            if token == "+":
                return inner, j
            return (lambda: -inner()), j
        if token in _FUNCTIONS:
            if tokens[i + 1] != "[":
                raise _Fallback
            inner, j = self.expression(i + 1, depth + 1)
            name = token
            return (lambda: apply_function(name, inner(), 0)), j
        if token == "atan":
            if tokens[i + 1] != "[":
                raise _Fallback
            y, j = self.expression(i + 1, depth + 1)
            if tokens[j] != "/" or tokens[j + 1] != "[":
                raise _Fallback
            x, j = self.expression(j + 1, depth + 1)
            return (lambda: math.degrees(math.atan2(y(), x()))), j
        raise _Fallback

    def expression(self, i: int, depth: int):  # noqa: ANN201
        tokens = self.tokens
        values = []
        ops: list[str] = []
        thunk, i = self.value(i + 1, depth)
        values.append(thunk)
        ops_seen = False
        while True:
            op = tokens[i]
            i += 1
            precedence = 1 if op == "]" else _OPERATORS.get(op)
            if precedence is None:
                raise _Fallback
            while ops and precedence <= _OPERATORS[ops[-1]]:
                right = values.pop()
                values[-1] = _binary(ops.pop(), values[-1], right)
            if op == "]":
                # a bracket with operators may overflow (LinuxCNC rejects a non-finite result)
                return (_finite(values[0]) if ops_seen else values[0]), i
            ops.append(op)
            ops_seen = True
            thunk, i = self.value(i, depth)
            values.append(thunk)


def _finite(inner):  # noqa: ANN001, ANN202
    """A closure that raises (so the reference reader reports it) where ``inner`` is not finite."""

    def checked() -> float:
        value = inner()
        if value - value != 0.0:  # inf - inf and nan - nan are nan
            raise _Fallback
        return value

    return checked


def _binary(op: str, left, right):  # noqa: ANN001, ANN202
    """A closure for ``left op right``; + - * inline, the rest through apply_operator."""
    if op == "+":
        return lambda: left() + right()
    if op == "-":
        return lambda: left() - right()
    if op == "*":
        return lambda: left() * right()
    return lambda: apply_operator(op, left(), right(), 0)


def compile_line(parameters: Parameters, tokens: list[str]):  # noqa: ANN201
    """Compile a line's tokens into (words, assignments) closure lists, or None."""
    compiler = _Compiler(parameters, tokens)
    words = []
    assignments = []
    n = len(tokens)
    i = 0
    try:
        while i < n:
            token = tokens[i]
            if token == "#":
                nxt = tokens[i + 1]
                if nxt.startswith("#<"):
                    return None
                if nxt.isdigit():
                    key_thunk = None
                    key = int(nxt)
                    i += 2
                else:
                    key_thunk, i = compiler.value(i + 1, 0)
                    key = 0
                if tokens[i] != "=":
                    return None
                thunk, i = compiler.value(i + 1, 0)
                assignments.append((key, key_thunk, thunk))
                continue
            if token[0] == "#":
                if tokens[i + 1] != "=":
                    return None
                thunk, i = compiler.value(i + 2, 0)
                assignments.append((token[2:-1], None, thunk))
                continue
            if len(token) != 1 or token not in _WORD_LETTERS or i + 1 >= n:
                return None
            thunk, i = compiler.value(i + 1, 0)
            words.append((token, thunk))
    except (_Fallback, IndexError, ValueError):
        return None
    return words, assignments


def run_compiled(compiled) -> Block | None:  # noqa: ANN001
    """Evaluate a compiled line into a Block; None on any error (use the reference reader)."""
    words, assignments = compiled
    block = Block()
    try:
        for key, key_thunk, thunk in assignments:
            if key_thunk is not None:
                key = FastReader._integer(key_thunk())
                if key < 1 or key >= MAX_PARAMETERS:
                    return None
            block.assignments.append((key, thunk()))
        for letter, thunk in words:
            _store(block, letter, thunk(), 0)
    except (_Fallback, BlockError, ExpressionError, ParameterError, ValueError, OverflowError, ZeroDivisionError):
        return None
    return block
