"""Motions and events built without their frozen dataclasses' ``__init__``.

The interpreter makes one :class:`~contourfeed.nc.program.Motion` per motion line, 10^5 and
more on CAM programs: the frozen ``__init__`` (``object.__setattr__`` per field) costs a sixth
of the time per line there, so the fast paths build them with the functions here (equal
results, tested).
"""

from __future__ import annotations

from contourfeed.nc.program import Event, Motion, PathControl


class MotionFields:
    """A :class:`Motion` under construction: the same slots, a plain (not frozen) ``__init__``.

    :func:`new_motion` fills one and then gives it the class ``Motion`` (the layouts are the
    same, so CPython allows the assignment): plain slot stores cost half of what calling the
    slot descriptors does, and the frozen ``__init__`` (``object.__setattr__`` per field)
    twice as much again.
    """

    __slots__ = Motion.__slots__

    def __init__(
        self, line: int, kind: str, start: tuple[float, ...], end: tuple[float, ...], feed: float | None,
        units: str, center: tuple[float, float, float] | None, normal: tuple[float, float, float] | None,
        turns: int, path_control: PathControl, inverse_time: bool, tool_offset: tuple[float, ...],
        work_offset: tuple[float, ...],
    ) -> None:
        self.line = line
        self.kind = kind
        self.start = start
        self.end = end
        self.feed = feed
        self.units = units
        self.center = center
        self.normal = normal
        self.turns = turns
        self.path_control = path_control
        self.inverse_time = inverse_time
        self.tool_offset = tool_offset
        self.control_points = None
        self.order = 0
        self.work_offset = work_offset


def new_motion(
    line: int, kind: str, start: tuple[float, ...], end: tuple[float, ...], feed: float | None, units: str,
    center: tuple[float, float, float] | None, normal: tuple[float, float, float] | None, turns: int,
    path_control: PathControl, inverse_time: bool, tool_offset: tuple[float, ...],
    work_offset: tuple[float, ...],
    _fields: type = MotionFields, _motion: type = Motion,
) -> Motion:
    """``Motion(...)`` with every field given, built without the frozen ``__init__``.

    Equal to the normal constructor's result (tested); the frozen dataclass's ``__init__``
    assigns each slot through ``object.__setattr__`` and costs about 1 us more per motion,
    which is a sixth of the interpreter's time per line on long programs.
    """
    motion = _fields(line, kind, start, end, feed, units, center, normal, turns, path_control, inverse_time,
                     tool_offset, work_offset)
    motion.__class__ = _motion
    return motion  # type: ignore[return-value]

_EVENT_SLOTS = [getattr(Event, name).__set__ for name in ("line", "kind", "seconds", "text")]

def new_event(line: int, kind: str, seconds: float, text: str,
              _new: object = Event.__new__, _set: list = _EVENT_SLOTS) -> Event:  # type: ignore[type-arg]
    """``Event(line, kind, seconds, text)`` built without the frozen ``__init__`` (see new_motion)."""
    event = _new(Event)  # type: ignore[operator]
    _set[0](event, line)
    _set[1](event, kind)
    _set[2](event, seconds)
    _set[3](event, text)
    return event
