"""A safe reader and evaluator of LinuxCNC values and ``[ ]`` expressions (never Python's eval).

Reads from a cleaned line (lower case, no white space) at a position, as LinuxCNC's
``read_real_value`` does: a number (with its own sign), ``#n`` / ``#<name>`` parameters,
``[expr]``, unary ``-``/``+`` before a non-number, and the functions
ABS ACOS ASIN ATAN[a]/[b] COS EXP EXISTS FIX FUP LN ROUND SIN SQRT TAN (angles in degrees).

Binary operators, with LinuxCNC's precedence (higher binds tighter, all left-associative):

====  ==========================================
6     ``**``
5     ``*``  ``/``  ``MOD``
4     ``+``  ``-``
3     ``EQ NE GT GE LT LE``  (EQ/NE within 1e-4)
2     ``AND OR XOR``
====  ==========================================

Bound: brackets nest at most :data:`MAX_DEPTH` deep (ResourceLimitError upstream).
"""

from __future__ import annotations

import math
import re

from contourfeed.nc.parameters import ParameterError, Parameters

MAX_DEPTH = 64
TOLERANCE_EQUAL = 0.0001

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)")


class ExpressionError(Exception):
    """An expression failure at a 0-based index of the cleaned text."""

    def __init__(self, message: str, index: int, *, resource: bool = False) -> None:
        super().__init__(message)
        self.message = message
        self.index = index
        self.resource = resource


# operator token -> (precedence, code)
_OPERATORS: dict[str, int] = {
    "**": 6, "*": 5, "/": 5, "mod": 5, "+": 4, "-": 4,
    "eq": 3, "ne": 3, "gt": 3, "ge": 3, "lt": 3, "le": 3,
    "and": 2, "or": 2, "xor": 2,
}
_WORD_OPERATORS = ("mod", "eq", "ne", "gt", "ge", "lt", "le", "and", "or", "xor")
_FUNCTIONS = ("abs", "acos", "asin", "atan", "cos", "exists", "exp", "fix", "fup", "ln", "round", "sin", "sqrt", "tan")


def apply_operator(op: str, left: float, right: float, index: int) -> float:
    """One binary operation with LinuxCNC's rules (errors name the rule)."""
    if op == "+":
        return left + right
    if op == "-":
        return left - right
    if op == "*":
        return left * right
    if op == "/":
        if right == 0.0:
            raise ExpressionError("Attempt to divide by zero", index)
        return left / right
    if op == "**":
        if left < 0.0 and math.floor(right) != right:
            raise ExpressionError("Attempt to raise negative to non integer power", index)
        try:
            return math.pow(left, right)
        except (OverflowError, ValueError):
            raise ExpressionError("Result of ** is out of range", index) from None
    if op == "mod":
        if right == 0.0:
            raise ExpressionError("Attempt to divide by zero (MOD)", index)
        result = math.fmod(left, right)
        if result < 0.0:
            result += abs(right)
        return result
    if op == "eq":
        return 1.0 if abs(left - right) < TOLERANCE_EQUAL else 0.0
    if op == "ne":
        return 1.0 if abs(left - right) >= TOLERANCE_EQUAL else 0.0
    if op == "gt":
        return 1.0 if left > right else 0.0
    if op == "ge":
        return 1.0 if left >= right else 0.0
    if op == "lt":
        return 1.0 if left < right else 0.0
    if op == "le":
        return 1.0 if left <= right else 0.0
    if op == "and":
        return 0.0 if (left == 0.0 or right == 0.0) else 1.0
    if op == "or":
        return 1.0 if (left != 0.0 or right != 0.0) else 0.0
    if op == "xor":
        return 1.0 if ((left == 0.0) != (right == 0.0)) else 0.0
    raise ExpressionError(f"Unknown operation {op!r}", index)  # pragma: no cover


def apply_function(name: str, value: float, index: int) -> float:
    """A unary function with LinuxCNC's domain checks; trigonometry in degrees."""
    if name == "abs":
        return abs(value)
    if name == "acos":
        if value < -1.0 or value > 1.0:
            raise ExpressionError("Argument to ACOS out of range", index)
        return math.degrees(math.acos(value))
    if name == "asin":
        if value < -1.0 or value > 1.0:
            raise ExpressionError("Argument to ASIN out of range", index)
        return math.degrees(math.asin(value))
    if name == "cos":
        return math.cos(math.radians(value))
    if name == "sin":
        return math.sin(math.radians(value))
    if name == "tan":
        return math.tan(math.radians(value))
    if name == "exp":
        try:
            return math.exp(value)
        except OverflowError:
            raise ExpressionError("Result of EXP is out of range", index) from None
    if name == "fix":
        return float(math.floor(value))
    if name == "fup":
        return float(math.ceil(value))
    if name == "ln":
        if value <= 0.0:
            raise ExpressionError("Zero or negative argument to LN", index)
        return math.log(value)
    if name == "round":
        return float(int(value + (-0.5 if value < 0.0 else 0.5)))
    if name == "sqrt":
        if value < 0.0:
            raise ExpressionError("Negative argument to SQRT", index)
        return math.sqrt(value)
    raise ExpressionError(f"Unknown function {name!r}", index)  # pragma: no cover


class ValueReader:
    """Reads values from one cleaned line; parameter reads go to a :class:`Parameters`.

    Parameters
    ----------
    parameters : Parameters
        The store to read ``#`` values from.
    """

    __slots__ = ("parameters",)

    def __init__(self, parameters: Parameters) -> None:
        self.parameters = parameters

    def real(self, text: str, pos: int, depth: int = 0) -> tuple[float, int]:
        """Read a real value at ``pos``; returns (value, position after it)."""
        if pos >= len(text):
            raise ExpressionError("bad number format (conversion failed) parsing ''", pos)
        ch = text[pos]
        if ch == "[":
            return self.expression(text, pos, depth + 1)
        if ch == "#":
            return self.parameter(text, pos, depth)
        if ch in "+-" and pos + 1 < len(text) and not (text[pos + 1].isdigit() or text[pos + 1] == "."):
            value, end = self.real(text, pos + 1, depth + 1)
            return (-value if ch == "-" else value), end
        if "a" <= ch <= "z":
            return self.function(text, pos, depth)
        match = _NUMBER.match(text, pos)
        if match is None:
            raise ExpressionError(f"bad number format (conversion failed) parsing '{_word(text, pos)}'", pos)
        end = match.end()
        if end < len(text) and (text[end] == "." or text[end].isdigit()):
            raise ExpressionError(
                f"bad number format (trailing characters) parsing '{_word(text, pos)}'", pos
            )
        return float(match.group()), end

    def integer(self, text: str, pos: int, depth: int = 0) -> tuple[int, int]:
        """Read a value that must be an integer (within 1e-4, as LinuxCNC)."""
        value, end = self.real(text, pos, depth)
        rounded = math.floor(value + 0.5)
        if abs(value - rounded) > 0.0001:
            raise ExpressionError("Non-integer value for integer", pos)
        return int(rounded), end

    def parameter(self, text: str, pos: int, depth: int) -> tuple[float, int]:
        """Read ``#n``, ``##n``, ``#[expr]`` or ``#<name>`` at ``pos`` (which holds ``#``)."""
        if depth > MAX_DEPTH:
            raise ExpressionError(f"Expression nested deeper than {MAX_DEPTH} levels", pos, resource=True)
        if pos + 1 < len(text) and text[pos + 1] == "<":
            name, end = read_name(text, pos + 1)
            try:
                return self.parameters.get_named(name), end
            except ParameterError as error:
                raise ExpressionError(str(error), pos) from None
        index, end = self.integer(text, pos + 1, depth + 1)
        try:
            return self.parameters.get(index), end
        except ParameterError as error:
            raise ExpressionError(str(error), pos) from None

    def function(self, text: str, pos: int, depth: int) -> tuple[float, int]:
        for name in _FUNCTIONS:
            if text.startswith(name, pos):
                break
        else:
            raise ExpressionError(f"Unknown word starting with '{_word(text, pos)}'", pos)
        end = pos + len(name)
        if end >= len(text) or text[end] != "[":
            raise ExpressionError(f"Left bracket missing after unary operation name '{name}'", end)
        if name == "exists":
            if not text.startswith("#<", end + 1):
                raise ExpressionError("EXISTS needs a named parameter: EXISTS[#<name>]", end + 1)
            pname, after = read_name(text, end + 2)
            if after >= len(text) or text[after] != "]":
                raise ExpressionError("Unclosed expression", after)
            return (1.0 if self.parameters.exists(pname) else 0.0), after + 1
        value, after = self.expression(text, end, depth + 1)
        if name == "atan":
            if after >= len(text) or text[after] != "/":
                raise ExpressionError("Slash missing after first ATAN argument", after)
            if after + 1 >= len(text) or text[after + 1] != "[":
                raise ExpressionError("Left bracket missing after slash with ATAN", after + 1)
            other, after = self.expression(text, after + 1, depth + 1)
            return math.degrees(math.atan2(value, other)), after
        return apply_function(name, value, pos), after

    def expression(self, text: str, pos: int, depth: int) -> tuple[float, int]:
        """Read ``[ ... ]`` at ``pos`` (which holds ``[``); operator-precedence evaluation."""
        if depth > MAX_DEPTH:
            raise ExpressionError(f"Expression nested deeper than {MAX_DEPTH} levels", pos, resource=True)
        values: list[float] = []
        ops: list[tuple[str, int]] = []
        value, cur = self.real(text, pos + 1, depth)
        values.append(value)
        n = len(text)
        while True:
            if cur >= n:
                raise ExpressionError("Unclosed expression", pos)
            ch = text[cur]
            if ch == "]":
                op = "]"
                precedence = 1
                op_index = cur
                cur += 1
            else:
                op_index = cur
                if ch == "*" and cur + 1 < n and text[cur + 1] == "*":
                    op = "**"
                elif ch in "+-*/":
                    op = ch
                else:
                    for word in _WORD_OPERATORS:
                        if text.startswith(word, cur):
                            op = word
                            break
                    else:
                        raise ExpressionError(f"Unknown operation name starting with '{_word(text, cur)}'", cur)
                cur += len(op)
                precedence = _OPERATORS[op]
            while ops and precedence <= _OPERATORS[ops[-1][0]]:
                top, top_index = ops.pop()
                right = values.pop()
                values[-1] = apply_operator(top, values[-1], right, top_index)
            if op == "]":
                result = values[0]
                if not math.isfinite(result):
                    raise ExpressionError(non_finite_message(result), pos)
                return result, cur
            ops.append((op, op_index))
            value, cur = self.real(text, cur, depth)
            values.append(value)


def non_finite_message(value: float) -> str:
    """LinuxCNC's message for a bracketed expression whose result is not finite."""
    return "Calculation resulted in 'not a number'" if math.isnan(value) else "Calculation resulted in 'infinity'"


def read_name(text: str, pos: int) -> tuple[str, int]:
    """Read ``<name>`` at ``pos`` (which holds ``<``); returns (name, position after ``>``)."""
    end = text.find(">", pos + 1)
    if end < 0:
        raise ExpressionError("Named parameter not terminated with '>'", pos)
    name = text[pos + 1 : end]
    if not name:
        raise ExpressionError("Named parameter has an empty name", pos)
    return name, end + 1


def _word(text: str, pos: int) -> str:
    """The number-like run of characters at ``pos`` (for messages)."""
    end = pos
    while end < len(text) and (text[end] in "0123456789.+-" or (end == pos and text[end].isalpha())):
        end += 1
    return text[pos:end]
