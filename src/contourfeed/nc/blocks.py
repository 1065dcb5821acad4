"""Reading the words of one cleaned line into a :class:`Block` (LinuxCNC's ``read_items``).

G codes are kept as integers in tenths (G59.3 -> 593) with their modal group; M codes as
integers with theirs. Two codes of one group, a repeated word or an unknown letter are errors
with LinuxCNC's wording. Parameter assignments are collected and applied by the interpreter
after the whole line has been read (LinuxCNC's rule: ``#1=2 #2=#1`` reads the old ``#1``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from contourfeed.nc.expressions import ExpressionError, ValueReader, read_name

#: G code (tenths) -> modal group, LinuxCNC 2.9.
G_GROUPS: dict[int, int] = {
    40: 0, 100: 0, 280: 0, 281: 0, 300: 0, 301: 0, 520: 0, 530: 0, 920: 0, 921: 0, 922: 0, 923: 0,
    0: 1, 10: 1, 20: 1, 30: 1, 50: 1, 51: 1, 52: 1, 53: 1, 330: 1, 331: 1, 382: 1, 383: 1, 384: 1, 385: 1,
    730: 1, 740: 1, 760: 1, 800: 1, 810: 1, 820: 1, 830: 1, 840: 1, 850: 1, 860: 1, 870: 1, 880: 1, 890: 1,
    170: 2, 180: 2, 190: 2, 171: 2, 181: 2, 191: 2,
    900: 3, 910: 3,
    901: 4, 911: 4,
    930: 5, 940: 5, 950: 5,
    200: 6, 210: 6,
    400: 7, 410: 7, 411: 7, 420: 7, 421: 7,
    430: 8, 431: 8, 432: 8, 490: 8,
    980: 10, 990: 10,
    540: 12, 550: 12, 560: 12, 570: 12, 580: 12, 590: 12, 591: 12, 592: 12, 593: 12,
    610: 13, 611: 13, 640: 13,
    960: 14, 970: 14,
    70: 15, 80: 15,
    700: 1, 710: 1, 711: 1, 712: 1, 720: 1, 721: 1, 722: 1,
}

#: M code -> modal group, LinuxCNC 2.9 (user M100..M199 are group 10).
M_GROUPS: dict[int, int] = {
    0: 4, 1: 4, 2: 4, 30: 4, 60: 4,
    6: 6, 61: 6,
    3: 7, 4: 7, 5: 7, 19: 7,
    7: 8, 8: 8, 9: 8,
    48: 9, 49: 9, 50: 9, 51: 9, 52: 9, 53: 9,
    62: 5, 63: 5, 64: 5, 65: 5, 66: 5, 67: 5, 68: 5,
    70: 10, 71: 10, 72: 10, 73: 10,
}

#: Letters that take a real value.
VALUE_LETTERS = frozenset("abcdefhijklpqrstxyz@^")

_SIMPLE_WORDS = re.compile(r"(?:[a-z][-+]?(?:\d+\.?\d*|\.\d+))*")
_SIMPLE_WORD = re.compile(r"([a-z])([-+]?(?:\d+\.?\d*|\.\d+))")

O_KEYWORDS = (
    "sub", "endsub", "call", "do", "while", "endwhile", "if", "elseif", "else", "endif",
    "break", "continue", "repeat", "endrepeat", "return",
)


class BlockError(Exception):
    """A word-reading failure at a 0-based index of the cleaned text."""

    def __init__(self, message: str, index: int) -> None:
        super().__init__(message)
        self.message = message
        self.index = index


@dataclass(slots=True)
class OWord:
    """An o-word command: ``o<label> keyword [expr] [args...]``.

    ``label`` is the normalised label (``"100"`` or ``"<name>"``); ``text`` is the rest of the
    cleaned line after the keyword (condition / arguments, evaluated when executed).
    """

    label: str
    keyword: str
    text: str
    offset: int


@dataclass(slots=True)
class Block:
    """The words of one line.

    ``words`` maps a letter to its value; ``where`` maps it to the 0-based index in the
    cleaned text (for error columns); ``g`` maps modal group -> G code in tenths, ``g_where``
    the index; ``m`` maps group -> M code; ``assignments`` holds (numbered index or name, value).
    """

    words: dict[str, float] = field(default_factory=dict)
    where: dict[str, int] = field(default_factory=dict)
    g: dict[int, int] = field(default_factory=dict)
    g_where: dict[int, int] = field(default_factory=dict)
    m: dict[int, int] = field(default_factory=dict)
    m_where: dict[int, int] = field(default_factory=dict)
    assignments: list[tuple[int | str, float]] = field(default_factory=list)
    oword: OWord | None = None


def read_oword(text: str) -> OWord:
    """Read an o-word line (``text`` starts with ``o``); only its label and keyword."""
    pos = 1
    if text.startswith("<", pos):
        try:
            name, pos = read_name(text, pos)
        except ExpressionError as error:
            raise BlockError(error.message, error.index) from None
        label = f"<{name}>"
    else:
        start = pos
        while pos < len(text) and text[pos].isdigit():
            pos += 1
        if pos == start:
            raise BlockError("Bad o-word label: expected a number or <name> after 'o'", pos)
        label = str(int(text[start:pos]))
    for keyword in sorted(O_KEYWORDS, key=len, reverse=True):
        if text.startswith(keyword, pos):
            return OWord(label, keyword, text[pos + len(keyword) :], pos + len(keyword))
    raise BlockError("Unknown control word in o-word line" if pos < len(text) else "O-word without a command", pos)


def read_block(text: str, reader: ValueReader) -> Block:
    """Read all words of a cleaned line (not an o-word line).

    Raises
    ------
    BlockError, ExpressionError
        With LinuxCNC's message and the index in ``text``.
    """
    block = Block()
    words = block.words
    where = block.where
    if _SIMPLE_WORDS.fullmatch(text):
        for match in _SIMPLE_WORD.finditer(text):
            _store(block, match.group(1), float(match.group(2)), match.start())
        return block
    pos = 0
    n = len(text)
    while pos < n:
        letter = text[pos]
        if letter == "#":
            pos = _read_assignment(block, text, pos, reader)
            continue
        if letter in "uvw":
            raise BlockError(f"Bad character '{letter}' used (U, V and W axes are not supported)", pos)
        if letter == "o":
            raise BlockError("O-word command must be alone on its line (only comments may follow)", pos)
        if letter not in VALUE_LETTERS and letter not in "gm":
            raise BlockError(f"Bad character '{letter}' used", pos)
        value, end = reader.real(text, pos + 1)
        _store(block, letter, value, pos)
        pos = end
    del words, where
    return block


def _store(block: Block, letter: str, value: float, index: int) -> None:
    if letter == "g":
        code = round(value * 10.0)
        if code not in G_GROUPS or abs(value * 10.0 - code) > 1e-6:
            # LinuxCNC's read_g: a fraction finer than tenths or a code above G99.9 is out of
            # range, a negative code is its own error, the rest unknown
            if value < 0.0:
                raise BlockError("Negative g code used", index)
            if code > 999 or abs(value * 10.0 - code) > 1e-3:
                raise BlockError(f"G-code out of range: G{_fmt(value)}", index)
            raise BlockError(f"Unknown g code used: G{_fmt(value)}", index)
        group = G_GROUPS[code]
        if group in block.g:
            # LinuxCNC's read_g: G80 with another motion code in one block gives way to it
            if code == 800:
                return
            if block.g[group] != 800:
                raise BlockError("Two g codes used from same modal group", index)
        block.g[group] = code
        block.g_where[group] = index
        return
    if letter == "m":
        code = round(value)
        if abs(value - code) > 1e-6:
            raise BlockError(f"Unknown m code used: M{_fmt(value)}", index)
        group = M_GROUPS.get(code, 10 if 100 <= code <= 199 else -1)
        if group < 0:
            raise BlockError(f"Unknown m code used: M{code}", index)
        if group in block.m:
            raise BlockError("Two m codes used from same modal group", index)
        if len(block.m) >= 5:
            raise BlockError("Too many m codes on line", index)
        block.m[group] = code
        block.m_where[group] = index
        return
    if letter in "uvw":
        raise BlockError(f"Bad character '{letter}' used (U, V and W axes are not supported)", index)
    if letter not in VALUE_LETTERS:
        raise BlockError(f"Bad character '{letter}' used", index)
    if letter in block.words:
        raise BlockError(f"Multiple {letter} words on one line", index)
    block.words[letter] = value
    block.where[letter] = index


def _read_assignment(block: Block, text: str, pos: int, reader: ValueReader) -> int:
    """``#n=value`` or ``#<name>=value`` at ``pos``; returns the position after it."""
    key: int | str
    if text.startswith("#<", pos):
        try:
            key, cur = read_name(text, pos + 1)
        except ExpressionError as error:
            raise BlockError(error.message, error.index) from None
    else:
        key, cur = reader.integer(text, pos + 1)
        if key < 1 or key >= 5602:
            raise BlockError("Parameter number out of range", pos)
    if cur >= len(text) or text[cur] != "=":
        raise BlockError("Equal sign missing in parameter setting", cur)
    value, end = reader.real(text, cur + 1)
    block.assignments.append((key, value))
    return end


def _fmt(value: float) -> str:
    return f"{value:g}"
