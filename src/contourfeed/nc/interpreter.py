"""The built-in RS274/NGC interpreter: modal state and block execution with LinuxCNC 2.9 rules.

Positions are kept as LinuxCNC's canonical interface sees them: program coordinates (after
the G5x and G92 offsets) in the units in force; the offsets themselves are kept in the
numbered parameters where LinuxCNC keeps them (5211-5216 G92, 5221+20(n-1) G5x) and only
matter for G53, G28/G30, G10 L20 and a change of coordinate system. A change of units
converts the position and all stored offsets, as LinuxCNC's ``convert_length_units`` does.

Within a block the order of execution is LinuxCNC's: comments, feed mode, F, S, T, M6,
spindle, coolant, G4, plane, units, cutter radius compensation, tool length, coordinate
system, path control, distance modes, retract mode, G10/G28/G30/G92, motion, stops.

The :class:`Interpreter` is assembled from mixins with one job each:
:class:`~contourfeed.nc.modal.ModalMixin` (units, offsets, path control, non-modal codes),
:class:`~contourfeed.nc.motion.MotionMixin` (targets, straight moves, arcs),
:class:`~contourfeed.nc.control_flow.ControlFlowMixin` (o-words),
:class:`~contourfeed.nc.fast_path.FastPathMixin` (plain motion lines),
:class:`~contourfeed.nc.cycles.CannedCycleMixin` (G73, G81-G83, G85, G89),
:class:`~contourfeed.nc.cutter_comp.CutterCompMixin` (G40-G42.1, LinuxCNC's compensation queue)
and :class:`~contourfeed.nc.splines.SplineMixin` (G5, G5.1, G5.2/G5.3).

Features that need a machine configuration or feedback (probing, threading, spindle-synced
and lathe cycles, feed per revolution) are rejected with an error naming the line and pointing
to ``--frontend rs274``.
"""

from __future__ import annotations

import gc
import math
from collections.abc import Mapping, Sequence
from itertools import chain, compress, repeat
from operator import attrgetter, is_
from pathlib import Path

from contourfeed.errors import ConfigurationError, NCError, ResourceLimitError, SourceLocation
from contourfeed.nc.blocks import Block, BlockError, read_block
from contourfeed.nc.control_flow import DEFAULT_MAX_ITERATIONS, ControlFlowMixin, ControlState
from contourfeed.nc.cutter_comp import CutterCompMixin
from contourfeed.nc.cycles import CannedCycleMixin
from contourfeed.nc.expressions import ExpressionError, ValueReader
from contourfeed.nc.fast_reader import FastReader
from contourfeed.nc.codes import (
    AXES,
    AXES_AND_POLAR,
    COORD_SYSTEMS,
    CYCLES,
    PROBING,
    REJECTED_G,
    RS274_DEFAULT_TOOLS_MM,  # noqa: F401 - re-exported: the table of rs274 for callers and tests
)
from contourfeed.nc.fast_path import _FAST_CODES, _FAST_LETTERS, FastPathMixin
from contourfeed.nc.lexer import raw_column
from contourfeed.nc.modal import ModalMixin
from contourfeed.nc.motion import MotionMixin
from contourfeed.nc.parameters import ParameterError, Parameters
from contourfeed.nc.tool_length import ZERO6
from contourfeed.nc.program import Event, Motion, PathControl, Program
from contourfeed.nc.records import new_event
from contourfeed.nc.source import LineSource
from contourfeed.nc.straight_runs import FIRST_WINDOW, Numbers
from contourfeed.nc.tool_length import ToolLengthMixin
from contourfeed.nc.tool_table import ToolTable, as_tool_table
from contourfeed.nc.var_file import ParameterFile
from contourfeed.nc.splines import NURBS_MODES, SplineMixin

_CLASS, _END, _FEED, _CENTER = map(attrgetter, ("__class__", "end", "feed", "center"))
_AXIS_LETTERS_POLAR = frozenset("xyzabc@^")
_CHECKED_WORDS = frozenset("dehijklpqr")
_CHECKED_ORDER = "dehijklpqr"
#: LinuxCNC's messages for a word no code of the block uses.
_UNUSED_WORD = {
    "d": "D word with no G41, G41.1, G42, G42.1, G71, G71.1, G71.2 or G96 to use it",
    "e": "E word with no G70, G76, M66, M67 or M68 to use it",
    "h": "H word with no G43 or G76 to use it",
    "i": "I word with no G2, G3, G5, G5.1, G10, G33.1, G76, or G87 to use it",
    "j": "J word with no G2, G3, G5, G5.1, G10, G76 or G87 to use it",
    "k": "K word with no G2, G3, G33, G33.1, G76, or G87 to use it",
    "l": "L word with no G10, cutter compensation, canned cycle, digital/analog input, M98 or NURBS code",
    "p": "P word with no G2 G3 G4 G10 G64 G5 G5.2 G76 G82 G86 G88 G89 or M50 M51 M52 M53 M62 M63 M64 M65 M66 "
         "M98 or user M code to use it",
    "q": "Q word with no G5, G10, G64, G73, G76, G83, M19, M66, M67, M68 or user M code that uses it",
    "r": "R word with no g code that uses it",
}


class Interpreter(ToolLengthMixin, ModalMixin, MotionMixin, ControlFlowMixin, FastPathMixin, CannedCycleMixin,
                  CutterCompMixin, SplineMixin):
    """Interprets one program into a :class:`Program`.

    Parameters
    ----------
    source : LineSource
        The program's lines.
    max_loop_iterations : int
        Bound on the passes of any one o-word loop (ResourceLimitError when exceeded).
    tools : ToolTable or mapping of int to float or (z, diameter[, orientation]), optional
        Tool table (:class:`~contourfeed.nc.tool_table.ToolTable`, or tool number -> Z length
        offset in mm, or (Z length, diameter[, lathe orientation]) in mm: cutter compensation by
        D word or by the loaded tool). ``None`` (default): every tool number is accepted and all
        offsets and diameters are zero. With a table, selecting a tool that is not in it is an
        error, as in LinuxCNC (:data:`RS274_DEFAULT_TOOLS_MM` is the table ``rs274`` uses
        without a tool file).
    parameters : ParameterFile or mapping of int to float, optional
        Numbered parameters at the start (a LinuxCNC ``.var`` file: G54-G59.3, G92, G28/G30;
        a mapping holds lengths in mm). ``None``: all zero, G54, as ``rs274`` without ``-v``.
    search_dirs : sequence of Path, optional
        Where ``o<name> call`` of a subroutine not defined in the program looks for the file
        ``name.ngc`` (as LinuxCNC's subroutine path). Motions of such a subroutine carry the
        line of the call in the main program.
    nurbs : {"exact", "biarcs"}
        G5.2/G5.3 as one exact NURBS motion (default) or as the biarcs LinuxCNC's task runs
        (:mod:`contourfeed.nc.splines`).
    """

    def __init__(
        self,
        source: LineSource,
        *,
        max_loop_iterations: int = DEFAULT_MAX_ITERATIONS,
        tools: ToolTable | Mapping[int, float] | None = None,
        search_dirs: Sequence[Path] | None = None,
        parameters: ParameterFile | Mapping[int, float] | None = None,
        nurbs: str = "exact",
    ) -> None:
        if nurbs not in NURBS_MODES:
            raise ConfigurationError(f"nurbs {nurbs!r}: expected one of {', '.join(NURBS_MODES)}")
        self.nurbs_mode = nurbs
        self.source = source
        self.main_source = source
        self.max_loop_iterations = max_loop_iterations
        self.tools = as_tool_table(tools)
        self.search_dirs = list(search_dirs) if search_dirs is not None else []
        self.sub_files: dict[str, LineSource] = {}
        self.handles: list[object] = []
        self.call_line = 0  # line in the main file of the call into a subroutine file
        self.params = Parameters(self._predefined)
        self.reader = ValueReader(self.params)
        self.fast_reader = FastReader(self.params)
        self.control = ControlState()
        self.items: list[Motion | Event] = []
        self.passes = 0  # loop passes and subroutine calls so far (bounded by MAX_TOTAL_PASSES)
        self.pos: list[float] = [0.0] * 6
        # the end tuple of the last fast-path motion and the list it was made from: the next
        # motion's start shares it (fewer objects); any general block invalidates it
        self._pos_tuple: tuple[float, ...] = (0.0,) * 6
        self._pos_tuple_of: list[float] | None = self.pos
        #: Lines per window of :func:`~contourfeed.nc.straight_runs.run_in_bulk` (adapts).
        self.bulk_window = FIRST_WINDOW
        self.bulk_numbers = Numbers()
        self.bulk_direct = 0  # numbers to convert without bulk_numbers (see straight_runs._values)
        self.inch = False
        self.absolute = True
        self.arc_absolute = False
        self.plane = 170
        self.inverse_time = False
        self.feed = 0.0
        self.speed = 0.0
        self.motion_mode: int | None = 800
        self.previous_motion: int | None = 800
        self.cycle_initial: float | None = None  # height when the canned cycle mode began
        self.coord_system = 1
        self.path_control = PathControl("G64", None, None)
        self.retract_r = True  # G99: rs274 starts in R-plane retract mode
        self.diameter_mode = False
        self.cycle_r = 0.0
        self.cycle_cc = 0.0
        self.tool = 0
        self._init_tools(self.tools)
        self.g92 = [0.0] * 6  # G92 offsets in force (parameters 5211-5216 keep them for G92.3)
        self.selected_tool = 0
        self.spindle_on = 0
        self.saved_state: dict[str, object] | None = None
        self.line_index = 0
        self.ended = False
        self.value = 0.0
        self.value_returned = 0.0
        self.params.numbered[5220] = 1.0
        if parameters is not None:
            self._restore_parameters(parameters)
        # the program's start system: motions record how far the system in force is from it
        self._start_offset_mm = self._offset_mm()
        self.work_offset_tuple = ZERO6
        self._check_rotation()

    def _restore_parameters(self, parameters: ParameterFile | Mapping[int, float]) -> None:
        """The parameter file's values; G5x from 5220, G92 from 5211-5216 when 5210 is set, the
        position at machine zero (LinuxCNC's ``init``)."""
        values = parameters.program_values() if isinstance(parameters, ParameterFile) else dict(parameters)
        numbered = self.params.numbered
        for index, value in values.items():
            numbered[index] = value
        system = int(numbered[5220] + 0.0001)
        if not 1 <= system <= 9:
            system = 1
            numbered[5220] = 1.0
        self.coord_system = system
        self.g92 = list(numbered[5211:5217]) if numbered[5210] else [0.0] * 6
        g5x = self._g5x(system)
        self.pos = [-(g5x[i] + self.g92[i]) for i in range(6)]
        self._pos_tuple_of = None

    # ---------------------------------------------------------------- errors
    def error(self, message: str, index: int | None = None, *, resource: bool = False) -> NCError:
        col = 1 if index is None else raw_column(self.source.raw[self.line_index], index)
        location = SourceLocation(self.source.filename, self.line_index + 1, col)
        if resource:
            return ResourceLimitError(message, location=location)
        return NCError(message, location=location)

    def unsupported(self, what: str, index: int | None) -> NCError:
        return self.error(f"{what} is not supported by the built-in interpreter; use --frontend rs274", index)

    # ---------------------------------------------------------------- predefined parameters
    def _predefined(self, name: str) -> float | None:
        if len(name) == 2 and name[1] in AXES:
            return self.pos[AXES.index(name[1])]
        table = {
            "_metric": 0.0 if self.inch else 1.0,
            "_imperial": 1.0 if self.inch else 0.0,
            "_absolute": 1.0 if self.absolute else 0.0,
            "_incremental": 0.0 if self.absolute else 1.0,
            "_inverse_time": 1.0 if self.inverse_time else 0.0,
            "_units_per_minute": 0.0 if self.inverse_time else 1.0,
            "_units_per_rev": 0.0,
            "_feed": self.feed,
            "_rpm": self.speed,
            "_line": float(self.line_index + 1),
            "_plane": float(self.plane) / 10.0,
            "_motion_mode": float(self.motion_mode or 0) / 10.0,
            "_coord_system": float([k for k, v in COORD_SYSTEMS.items() if v == self.coord_system][0]) / 10.0,
            "_current_tool": float(self.tool),
            "_selected_tool": float(self.selected_tool),
            "_current_pocket": float(self.tool),
            "_selected_pocket": float(self.selected_tool),
            "_ccomp": {1: 410.0, 2: 420.0}.get(self.comp_side, 400.0),
            "_spindle_on": 1.0 if self.spindle_on else 0.0,
            "_spindle_cw": 1.0 if self.spindle_on > 0 else 0.0,
            "_value": self.value,
            "_value_returned": self.value_returned,
            "_call_level": float(len(self.control.frames)),
            "_remap_level": 0.0,
            "_task": 0.0,
            "_vmajor": 2.0,
            "_vminor": 9.0,
            "_flood": 0.0,
            "_mist": 0.0,
            "_speed_override": 0.0,
            "_feed_override": 0.0,
            "_adaptive_feed": 0.0,
            "_feed_hold": 0.0,
            "_retract_r": 1.0 if self.retract_r else 0.0,
            "_retract_old_z": 0.0 if self.retract_r else 1.0,
            "_lathe_diameter_mode": 1.0 if self.diameter_mode else 0.0,
            "_lathe_radius_mode": 0.0 if self.diameter_mode else 1.0,
            "_spindle_css_mode": 0.0,
            "_ijk_absolute_mode": 1.0 if self.arc_absolute else 0.0,
            "_tool_offset": 1.0 if any(self.tool_offset) else 0.0,
        }
        return table.get(name)

    # ---------------------------------------------------------------- main loop
    def run(self) -> Program:
        """Interpret to the program end (M2, M30 or the closing %)."""
        # The interpreter makes many small objects and no reference cycles: the cyclic garbage
        # collector only costs time here (about a third of the run time on long programs).
        # Afterwards the new objects (the result, long-lived by nature) go straight to the
        # oldest generation instead of being scanned by the next young-generation collection;
        # skipped if the caller uses gc.freeze itself.
        collecting = gc.isenabled()
        gc.disable()
        try:
            return self._run()
        finally:
            if collecting:
                if gc.get_freeze_count() == 0:
                    gc.freeze()
                    gc.unfreeze()
                gc.enable()
            for handle in self.handles:
                handle.close()  # type: ignore[attr-defined]

    def _line(self) -> int:
        """The main-program line that motions and events of the current block report."""
        if self.source is self.main_source:
            return self.line_index + 1
        return self.call_line

    def _run(self) -> Program:
        control = self.control
        index = 0
        percent_started = False
        first_seen = False
        while True:
            source = self.source
            entries = source.entries
            if index >= len(entries) and not source.fill(index):
                self.line_index = max(index - 1, 0)
                if control.skip is not None:
                    skip = control.skip
                    self.line_index = skip.start
                    raise self.error(f"o{skip.label} {skip.reason} without matching {' / '.join(skip.targets)}")
                if source is not self.main_source:
                    raise self.error("Subroutine file ended inside the subroutine (no endsub)")
                raise self.error("File ended with no percent sign or program end")
            self.line_index = index
            entry = entries[index]
            if entry.__class__ is str:
                # hot path: a plain line (no comments, flags, or line number)
                if not entry:
                    index += 1
                    continue
                first_seen = True
                if control.skip is not None:
                    index = self._skipping(entry, index) if entry[0] == "o" else index + 1  # type: ignore[index]
                    continue
                if entry[0] == "o":  # type: ignore[index]
                    index = self._oword(entry, index)  # type: ignore[arg-type]
                elif self._fast(entry):  # type: ignore[arg-type]
                    # run the following plain lines without the outer loop's bookkeeping: straight
                    # moves in one run (state in local variables), others (arcs) one by one
                    index += 1
                    fast = self._fast
                    count = len(entries)
                    while index < count:
                        index = self._fast_run(entries, index)  # type: ignore[arg-type]
                        if index >= count:
                            break
                        entry = entries[index]
                        if entry.__class__ is not str or not entry or entry[0] == "o":  # type: ignore[index]
                            break
                        self.line_index = index
                        if not fast(entry):  # type: ignore[arg-type]
                            break
                        index += 1
                    continue
                else:
                    self._general(entry, ())  # type: ignore[arg-type]
                    index += 1
                if self.ended:
                    break
                continue
            line = entry if entry is not None else source.clean(index)
            text = line.text
            if line.percent and not line.block_delete:
                if not first_seen:
                    percent_started = True
                    first_seen = True
                    index += 1
                    continue
                if percent_started and control.skip is None:
                    break
                index += 1
                continue
            if text or line.comments:
                first_seen = True
            if control.skip is not None:
                if text.startswith("o"):
                    index = self._skipping(text, index)
                else:
                    index += 1
                continue
            if not text:
                for comment in line.comments:
                    self.items.append(new_event(self._line(), "comment", 0.0, comment))
                index += 1
                continue
            if text[0] == "o":
                index = self._oword(text, index)
            elif not line.comments and self._fast(text):
                index += 1
                continue
            else:
                for comment in line.comments:
                    self.items.append(new_event(self._line(), "comment", 0.0, comment))
                if not self._fast(text):
                    self._general(text, ())
                index += 1
            if self.ended:
                break
        self._check_finite()
        if self._resync_marks:
            self._fix_resync_starts()
        return Program(self.main_source.filename, tuple(self.items))

    def _check_finite(self) -> None:
        """Reject a motion whose coordinates overflowed (huge G91 steps, offsets, polar moves).

        Values read from the program are finite (a bracket that overflows is an error), but
        sums of them can still reach infinity; LinuxCNC would pass that on to the motion
        planner. One summing pass finds whether any value is not finite (a few % of the run
        time); only then the motions are searched for the first one.
        """
        items = self.items
        motions = list(compress(items, map(is_, map(_CLASS, items), repeat(Motion))))
        total = sum(chain.from_iterable(map(_END, motions))) + sum(filter(None, map(_FEED, motions)))
        total += sum(chain.from_iterable(filter(None, map(_CENTER, motions))))
        if total - total == 0.0:
            return
        for motion in motions:
            values = (*motion.end, motion.feed or 0.0, *(motion.center or ()))
            if not all(map(math.isfinite, values)):
                raise NCError(
                    "Coordinate or feed out of range (not finite after offsets and incremental moves): "
                    f"end {motion.end}, feed {motion.feed}",
                    location=SourceLocation(self.main_source.filename, motion.line, 1),
                )

    def _general(self, text: str, comments: tuple[str, ...]) -> None:
        """Read and execute one block with the full reader (any words, expressions)."""
        for comment in comments:
            self.items.append(new_event(self._line(), "comment", 0.0, comment))
        if "#" in text or "[" in text:
            block = self.fast_reader.read_block(text)
            if block is not None:
                self._assign(block)
                g = block.g
                if (not block.m and not self.diameter_mode and not self.inverse_time and not self.comp_side and not self.arc_not_allowed
                        and block.words.keys() <= _FAST_LETTERS and (not g or (len(g) == 1 and g.get(1) in _FAST_CODES))):
                    if self._fast_words(dict(block.words), g.get(1)):
                        return
                self._execute(block)
                return
        try:
            block = read_block(text, self.reader)
        except BlockError as error:
            raise self.error(error.message, error.index) from None
        except ExpressionError as error:
            raise self.error(error.message, error.index, resource=error.resource) from None
        self._assign(block)
        self._execute(block)

    def _assign(self, block: Block) -> None:
        for key, value in block.assignments:
            try:
                if isinstance(key, int):
                    self.params.set(key, value)
                else:
                    self.params.set_named(key, value)
            except ParameterError as error:
                raise self.error(str(error), 0) from None

    def _execute(self, block: Block) -> None:
        self._pos_tuple_of = None  # the general path may change the position in place
        g = block.g
        m = block.m
        words = block.words
        line = self._line()
        if not g and not m and not words:
            return
        for group, code in g.items():
            if code in REJECTED_G:
                if code in PROBING:
                    raise self.error(f"{REJECTED_G[code]} is not supported: the end point of a probing move is where "
                                     "the probe trips, which no front end can know offline", block.g_where[group])
                raise self.unsupported(REJECTED_G[code], block.g_where[group])
        self._check_word_use(block)
        self._check_codes(block)
        self.comp_check_early(block)
        # feed mode
        if 5 in g:
            inverse = g[5] == 930
            if inverse != self.inverse_time:
                self.feed = 0.0
            self.inverse_time = inverse
        if "f" in words:
            if words["f"] < 0.0:
                raise self.error("Negative F word found", block.where["f"])
            if not self.inverse_time:
                self.feed = words["f"]
                self.items.append(Event(line, "feed_change", text=f"F{words['f']:g}"))
        if "s" in words:
            if words["s"] < 0.0:
                raise self.error("Negative spindle speed used", block.where["s"])
            self.speed = words["s"]
            self.items.append(Event(line, "spindle", text=f"S{words['s']:g}"))
        if "t" in words:
            tool = words["t"]
            if tool < 0 or tool != int(tool):
                raise self.error("Negative tool id used" if tool < 0 else "Non-integer value for integer", block.where["t"])
            if not self._known_tool(int(tool)):
                raise self.error(f"Requested tool {int(tool)} not found in the tool table", block.where["t"])
            self.selected_tool = int(tool)
        mcodes = m
        tool_changed = False
        if 6 in mcodes:
            if mcodes[6] == 6:
                self.tool = self.selected_tool
                self.items.append(Event(line, "tool_change", text=f"M6 T{self.tool}"))
                self.comp_sync()
                self._change_tool(self.tool)
                tool_changed = True
            else:  # M61
                if "q" not in words:
                    raise self.error("Q word missing with M61", block.m_where[6])
                tool = int(words["q"])
                if not self._known_tool(tool):
                    raise self.error(f"Requested tool {tool} not found in the tool table", block.where["q"])
                self.tool = self.selected_tool = tool
                self.pocket_tool = tool
        if 7 in mcodes:
            code = mcodes[7]
            self.spindle_on = {3: 1, 4: -1, 5: 0, 19: 0}[code]
            self.items.append(Event(line, "spindle", text=f"M{code}"))
        if 8 in mcodes:
            self.items.append(Event(line, "coolant", text=f"M{mcodes[8]}"))
        if 10 in mcodes:
            self._modal_state_codes(mcodes[10], block)
        # dwell
        if g.get(0) == 40:
            if "p" not in words:
                raise self.error("Dwell time P word missing with G4", block.g_where[0])
            if words["p"] < 0.0:
                raise self.error("Negative P word used with G4", block.where["p"])
            self.items.append(Event(line, "dwell", seconds=words["p"], text="G4"))
        if 2 in g:
            self.plane = g[2]
        if 6 in g:
            self._set_units(g[6] == 200)
        if 7 in g:
            self._cutter_comp(g[7], block)
        self.comp_check_late(block)
        if 8 in g:
            self._tool_length(g[8], block)
        if 12 in g:
            self._set_coord_system(COORD_SYSTEMS[g[12]])
        if 13 in g:
            self._set_path_control(g[13], block)
        if 3 in g:
            self.absolute = g[3] == 900
        if 4 in g:
            self.arc_absolute = g[4] == 901
        if 10 in g:
            self.retract_r = g[10] == 990
        if 15 in g:
            self.diameter_mode = g[15] == 70
        if 14 in g:
            pass  # G96 / G97: spindle speed mode, no effect on the path
        # non-modal codes using axis words
        group0 = g.get(0)
        axis_words = any(letter in words for letter in AXES_AND_POLAR)
        if group0 in (100, 280, 300, 920, 921, 922, 923, 281, 301):
            if 1 in g and axis_words and group0 in (100, 280, 300, 920):
                raise self.error("Cannot use two g codes that both use axis values", block.g_where[1])
            self._non_modal(group0, block)
        # motion
        self.previous_motion = self.motion_mode
        if 1 in g:
            self.motion_mode = g[1]
            if g[1] != self.previous_motion:
                self.cycle_initial = None  # a new motion mode forgets the cycle's initial level
        motion = self.motion_mode
        if group0 in (100, 280, 300, 920) or g.get(8) == 431:
            pass  # the axis words went to the non-modal code or to G43.1
        elif 1 in g or axis_words:
            if motion == 800:
                if axis_words:
                    raise self.error("Cannot use axis values without a g code that uses them", 0)
            else:
                # an explicit G0/G1/cycle without axis words still moves (to where it is), as rs274
                self._motion(motion, block, group0 == 530)
        elif group0 == 530:
            raise self.error("Must use G0 or G1 with G53", block.g_where[0])
        if tool_changed:
            self._resync_after_tool_change()
        # stops
        if 4 in mcodes:
            code = mcodes[4]
            self.comp_flush()
            if code in (2, 30):
                self.items.append(Event(line, "end", text=f"M{code}"))
                self.ended = True
            else:
                self.items.append(Event(line, "stop", text=f"M{code}"))

    def _check_codes(self, block: Block) -> None:
        """The rest of LinuxCNC's ``check_g_codes`` and ``check_other_codes`` (docs/nc_conformance.md)."""
        g = block.g
        words = block.words
        if g.get(0) == 40 and g.get(1) in (20, 30):
            raise self.error("G4 not allowed with G2 or G3 because they both use P", block.g_where[0])
        if g.get(14) == 960 and "s" not in words:
            raise self.error("S word missing with G96", block.g_where[14])
        if words.keys() & {"a", "b", "c"}:
            motion = g.get(1, self.motion_mode)
            if motion in CYCLES:
                letter = next(letter for letter in "abc" if letter in words)
                article = "an" if letter == "a" else "a"
                raise self.error(f"Cannot put {article} {letter} in canned cycle", block.where[letter])

    def _check_word_use(self, block: Block) -> None:
        """LinuxCNC's rule that every D E H I J K L P Q R word has a code that uses it."""
        words = block.words
        if not words.keys() & _CHECKED_WORDS:
            return
        g = block.g
        m = set(block.m.values())
        axis_words = not _AXIS_LETTERS_POLAR.isdisjoint(words)
        motion = g.get(1, self.motion_mode if axis_words else None)
        arc = motion in (20, 30)
        cycle = motion in CYCLES
        group0 = g.get(0)
        uses = {
            "e": bool(m & {66, 67, 68}),
            "d": g.get(14) == 960 or g.get(7) in (410, 411, 420, 421),
            "h": g.get(8) in (430, 432),
            "q": group0 == 100 or g.get(13) == 640 or motion in (730, 830, 50) or bool(m & {61, 66, 67, 68}),
            "p": arc or group0 in (40, 100) or g.get(13) == 640 or motion in (820, 890, 50, 52)
            or bool(m & {50, 51, 52, 53, 62, 63, 64, 65, 66}),
            "i": arc or group0 == 100 or motion in (50, 51), "j": arc or group0 == 100 or motion in (50, 51),
            "k": arc or group0 == 100,
            "r": arc or cycle or group0 == 100 or g.get(7) in (411, 421),
            "l": group0 == 100 or cycle or 66 in m or g.get(7) in (410, 411, 420, 421) or motion == 52,
        }
        for letter in _CHECKED_ORDER:
            if letter in words and not uses[letter]:
                raise self.error(_UNUSED_WORD[letter], block.where[letter])

    def _modal_state_codes(self, code: int, block: Block) -> None:
        if code == 70 or code == 73:
            self.saved_state = {
                "inch": self.inch, "absolute": self.absolute, "arc_absolute": self.arc_absolute,
                "plane": self.plane, "inverse_time": self.inverse_time, "feed": self.feed,
                "speed": self.speed, "path_control": self.path_control, "retract_r": self.retract_r,
                "motion_mode": self.motion_mode,
            }
        elif code == 71:
            self.saved_state = None
        elif code == 72:
            state = self.saved_state
            if state is None:
                raise self.error("Cannot restore modal state (M72): no state saved with M70", block.m_where[10])
            self._set_units(bool(state["inch"]))
            for key in ("absolute", "arc_absolute", "plane", "inverse_time", "feed", "speed",
                        "path_control", "retract_r", "motion_mode"):
                setattr(self, key, state[key])
        elif 100 <= code <= 199:
            raise self.error(f"Unknown m code used: M{code}", block.m_where[10])
        # M62..M68 digital/analog outputs: no effect on the path
