"""Runs of plain straight moves (G0/G1 in canonical word order) taken together.

:meth:`~contourfeed.nc.fast_path.FastPathMixin._fast_run` executes such lines one by one from a
regular-expression match; on CAM programs of 10^5 lines the match, its groups and the number
conversions of each line were most of the interpreter's time. Here a window of lines is read
at once: each line's *shape* (its letters, the numbers deleted, kept by
:class:`~contourfeed.nc.source.LineSource`) says which words it has, the numbers of all the
lines come from one split of the joined text and one ``map`` (through a cache of their texts,
:class:`Numbers`), each end pose is picked from the previous one and the line's numbers by a
precomputed ``itemgetter``, and the lines of one motion mode and feed become motions in one
``map``.

Only what the line-by-line loop would do the same way is done here: a shape with any other
letter or order, a number ``float`` rejects, a G word other than G0/G1 as the regular
expression accepts it, incremental mode, or a feed the loop would refuse, leaves the line
(or the whole window) to that loop, with nothing of it done.
"""

from __future__ import annotations

from itertools import accumulate, combinations, compress, repeat
from operator import itemgetter
from typing import TYPE_CHECKING, Any

from contourfeed.nc.program import Motion
from contourfeed.nc.records import MotionFields, new_event

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

#: The G word's number as the line-by-line regular expression accepts it (``g0?([01])(\.0)?``).
_G_CODES = {b"0": 0, b"00": 0, b"0.0": 0, b"00.0": 0, b"1": 10, b"01": 10, b"1.0": 10, b"01.0": 10}

#: Letters and line ends become spaces: the numbers of a window, split.
_WORD_SPACES = bytes.maketrans(b"gxyzabcf\n", b" " * 9)

#: Lines per window at first and at most (see :func:`run_in_bulk`).
FIRST_WINDOW = 16
_MAX_WINDOW = 4096

#: Distinct numbers kept by a :class:`Numbers` at most (then it starts afresh).
_MAX_NUMBERS = 1 << 16
#: Known numbers from which a window of mostly new ones says the program repeats few, and
#: how many numbers are then converted without the cache.
_WARM_NUMBERS = 4096
_DIRECT_NUMBERS = 1 << 15


class Numbers(dict):  # type: ignore[type-arg]
    """Text of a number (bytes) -> its float, converted on first use.

    CAM programs repeat their coordinates (stellabee1.ngc: 6 624 distinct numbers in 375 718),
    and a look-up costs a third of ``float`` of the text.
    """

    def __missing__(self, text: bytes) -> float:
        value = self[text] = float(text)
        return value


def _plans() -> dict[str, tuple[bool, int, Callable[[tuple[float, ...]], tuple[float, ...]], bool]]:
    """Shape -> (has a G word, count of numbers, end-pose picker, has an F word).

    The shapes of straight moves in canonical order: an optional G, at least one of X Y Z A B
    C in that order, an optional F. The picker takes ``previous end + the line's numbers``
    (a tuple of 6 + count) and returns the new end: a given axis from its number, another
    from the previous end.
    """
    plans = {}
    for size in range(1, 7):
        for axes in combinations(range(6), size):
            for g in (False, True):
                for f in (False, True):
                    shape = ("g" if g else "") + "".join("xyzabc"[axis] for axis in axes) + ("f" if f else "")
                    source = list(range(6))
                    for k, axis in enumerate(axes):
                        source[axis] = 6 + g + k
                    plans[shape] = (g, g + size + f, itemgetter(*source), f)
    return plans


_PLANS = _plans()
#: The shapes without F words -> (count of numbers, picker; it skips a G word's number).
_SIMPLE = {shape: (size, pick) for shape, (g, size, pick, f) in _PLANS.items() if not f}
#: The shapes with a G word.
_G_SHAPES = frozenset(shape for shape, plan in _PLANS.items() if plan[0])


def run_in_bulk(interp: Any, entries: list[object], shapes: list[str | None], index: int) -> int | None:  # noqa: ANN401 - the Interpreter
    """Execute the plain straight moves from ``entries[index]`` on; the index of the first not run.

    Parameters
    ----------
    interp : Interpreter
        Its state is read and, for the lines run, updated as the line-by-line loop does.
    entries, shapes : list
        The current source's entries and their shapes (aligned).
    index : int
        The first line to run.

    Returns
    -------
    int or None
        The index of the first line not run (``index`` when none was); None when the window
        cannot be read at once (a malformed number, an empty word): nothing was run, and the
        line-by-line loop is to take the lines (it reports nothing, it stops where they
        stop being plain moves).

    Notes
    -----
    The window grows (doubling, from 16 to 4096 lines) while windows are run to their end and
    shrinks to 16 lines when one stops early, so that a program whose lines stop the run often
    reads few lines in vain.
    """
    plans = _PLANS
    count = len(shapes)
    if index >= count:
        return index
    plan = plans.get(shapes[index])  # type: ignore[arg-type]
    if plan is None:
        return index
    if not interp.absolute:
        return None  # G91: rare in long CAM programs, left to the line-by-line loop
    mode = interp.motion_mode
    if not plan[0] and mode != 10 and mode != 0:
        return index  # a modal arc or cycle: the general path
    limit = min(count, index + interp.bulk_window)
    # the window: its lines up to the last with an F word, or with a G word that changes the
    # motion mode after the first line, are run one by one; the rest, together (usually all
    # of it: G1 after an arc, then plain coordinates)
    stop = index
    general = index
    later_g = False
    get = plans.get
    while stop < limit:
        plan = get(shapes[stop])  # type: ignore[arg-type]
        if plan is None:
            break
        stop += 1
        if plan[3]:
            general = stop
        elif plan[0] and stop > index + 1:
            later_g = True
    window = shapes[index:stop]
    # bytes: their translate is several times faster than str's
    tokens = "\n".join(entries[index:stop]).encode("ascii").translate(_WORD_SPACES).split()  # type: ignore[arg-type]
    # one number per letter of a shape: fewer tokens when a word has no number
    if len(tokens) != sum(map(len, window)):  # type: ignore[arg-type]
        return None
    try:
        values = _values(interp, tokens)
    except ValueError:
        return None  # a malformed number: reported by the general path
    general -= index
    code = mode  # the motion mode of the lines run together when they start the window
    if window[0] in _G_SHAPES:
        code = _G_CODES.get(tokens[0])  # type: ignore[assignment]
        if code is None:
            general = max(general, 1)  # the loop stops there
    if later_g:
        general = _general_part(window, tokens, code, general)
    done = _lines(interp, window[:general], tokens, values, index) if general else index
    if done == index + general < stop:
        at = sum(map(len, window[:general]))  # type: ignore[arg-type]
        done = _simple_lines(interp, window[general:], values, at, done, None if general else code)
    if done < stop:
        interp.bulk_window = FIRST_WINDOW
    elif stop - index == interp.bulk_window and stop - index < _MAX_WINDOW:
        interp.bulk_window *= 2
    return done


def _values(interp: Any, tokens: list[bytes]) -> tuple[float, ...]:  # noqa: ANN401
    """The numbers of a window, through the interpreter's :class:`Numbers` while it finds most
    of them there; after a window where it did not, with a few thousand numbers known
    (programs with 8 decimals: trochoidal.ngc repeats a third of its numbers), the next
    :data:`_DIRECT_NUMBERS` are converted directly."""
    direct = interp.bulk_direct
    if direct > 0:
        interp.bulk_direct = direct - len(tokens)
        return tuple(map(float, tokens))
    numbers = interp.bulk_numbers
    if len(numbers) > _MAX_NUMBERS:
        numbers.clear()
    known = len(numbers)
    values = tuple(map(numbers.__getitem__, tokens))
    if known > _WARM_NUMBERS and 2 * (len(numbers) - known) > len(tokens):
        interp.bulk_direct = _DIRECT_NUMBERS
    return values


def _general_part(window: list[str], tokens: list[bytes], mode: int, general: int) -> int:
    """How many of the window's first lines to run one by one: at least ``general``, and up to
    the last with a G word that changes the motion mode (or one the loop stops at); the G1 of
    ``G1 X.. Y..`` on every line of a G1 run changes nothing and joins the simple part."""
    offsets = list(accumulate(map(len, window), initial=0))
    codes = _G_CODES
    for k in compress(range(len(window)), map(_G_SHAPES.__contains__, window)):
        code = codes.get(tokens[offsets[k]])
        if code != mode:
            general = max(general, k + 1)
            mode = code  # type: ignore[assignment]
    return general


def _simple_lines(interp: Any, window: list[str], values: tuple[float, ...], at: int, index: int,  # noqa: ANN401
                  code: int | None) -> int:
    """Run lines without F words in one motion mode, G0 or G1, and one feed (their numbers
    from ``values[at]`` on).

    ``code``: the mode, set by the first line's G word (G1 after an arc); None: the mode in
    force, the lines' G words (if any) repeat it.
    """
    mode = interp.motion_mode
    if code is None:
        code = mode
    if code != 0 and code != 10 or code == 10 and interp.feed <= 0.0:
        return index  # the general path runs or reports them
    end = interp._pos_tuple if interp._pos_tuple_of is interp.pos else tuple(interp.pos)
    starts = [end]
    ends = []
    append = ends.append
    for size, pick in map(_SIMPLE.__getitem__, window):
        end = pick(end + values[at:at + size])
        at += size
        append(end)
    starts += ends
    starts.pop()
    count = len(window)
    if interp.source is interp.main_source:
        lines: Iterable[int] = range(index + 1, index + count + 1)
    else:
        lines = repeat(interp.call_line, count)
    rapid = code == 0
    records = list(map(MotionFields, lines, repeat("rapid" if rapid else "line", count), starts, ends,
                       repeat(None if rapid else interp.feed), repeat("inch" if interp.inch else "mm"),
                       repeat(None), repeat(None), repeat(0), repeat(interp.path_control), repeat(False),
                       repeat(interp.tool_offset_tuple), repeat(interp.work_offset_tuple)))
    motion_class = Motion
    for record in records:
        record.__class__ = motion_class
    interp.items += records
    # as line by line: the mode before a line with a G word, else the line's own
    interp.previous_motion = mode if count == 1 else code
    if code != mode:
        interp.motion_mode = code
        interp.cycle_initial = None
    return _moved(interp, index + count, end)


def _moved(interp: Any, index: int, end: tuple[float, ...]) -> int:  # noqa: ANN401
    """The position after the lines before ``index``, as the line-by-line loop leaves it."""
    interp.line_index = index - 1
    target = list(end)
    interp.pos = target
    interp._pos_tuple = end
    interp._pos_tuple_of = target
    return index


def _lines(interp: Any, window: list[str], tokens: list[bytes], values: tuple[float, ...], index: int) -> int:  # noqa: ANN401
    """Run a window of lines line by line (G words, F words); the index of the first not run."""
    plans = _PLANS
    mode = interp.motion_mode
    end = interp._pos_tuple if interp._pos_tuple_of is interp.pos else tuple(interp.pos)
    feed = interp.feed
    previous = interp.previous_motion
    new_mode = False
    units = "inch" if interp.inch else "mm"
    path_control = interp.path_control
    tool_offset = interp.tool_offset_tuple
    work_offset = interp.work_offset_tuple
    call_line = None if interp.source is interp.main_source else interp.call_line
    append = interp.items.append
    fields = MotionFields
    motion_class = Motion
    g_codes = _G_CODES
    first = index
    at = 0
    for shape in window:
        has_g, size, pick, has_f = plans[shape]
        if has_g:
            motion = g_codes.get(tokens[at])
            if motion is None:
                break
        elif mode == 10 or mode == 0:
            motion = mode
        else:
            break
        if has_f:
            given = values[at + size - 1]
            if given < 0.0 or (motion == 10 and given <= 0.0):
                break
        elif motion == 10 and feed <= 0.0:
            break
        line = index + 1 if call_line is None else call_line
        start = end
        end = pick(end + values[at:at + size])
        if has_f:
            feed = given
            append(new_event(line, "feed_change", 0.0, f"F{given:g}"))
        if has_g:
            previous = mode
            if motion != mode:
                new_mode = True
            mode = motion
        else:
            previous = motion
        if motion == 0:
            record = fields(line, "rapid", start, end, None, units, None, None, 0, path_control, False,
                            tool_offset, work_offset)
        else:
            record = fields(line, "line", start, end, feed, units, None, None, 0, path_control, False,
                            tool_offset, work_offset)
        record.__class__ = motion_class
        append(record)
        at += size
        index += 1
    if index == first:
        return index
    interp.feed = feed
    interp.motion_mode = mode
    interp.previous_motion = previous
    if new_mode:
        interp.cycle_initial = None
    return _moved(interp, index, end)
