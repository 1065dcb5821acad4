"""Modal state of the interpreter: units, offsets, coordinate systems, path control, non-modal codes."""

from __future__ import annotations

from contourfeed.nc.blocks import Block
from contourfeed.nc.codes import AXES, MM_PER_INCH
from contourfeed.nc.program import PathControl
from contourfeed.nc.tool_length import ZERO6


class ModalMixin:
    """Modal state of the interpreter: units, offsets, coordinate systems, path control, non-modal codes (mixed into :class:`~contourfeed.nc.interpreter.Interpreter`)."""

    # ---------------------------------------------------------------- modal helpers
    def _set_units(self, inch: bool) -> None:
        if inch == self.inch:
            return
        factor = 1.0 / MM_PER_INCH if inch else MM_PER_INCH
        for i in range(3):
            self.pos[i] *= factor
        numbered = self.params.numbered
        for base in [5161, 5181, 5211] + [5221 + 20 * k for k in range(9)]:
            for i in range(3):
                numbered[base + i] *= factor
        for i in range(3):
            self.g92[i] *= factor
        self.cycle_r *= factor
        for i in range(3):
            self.tool_offset[i] *= factor
            self._unsynced[i] *= factor
        if any(self.tool_offset):
            self.tool_offset_tuple = tuple(self.tool_offset)
        self.cycle_cc *= factor
        if self.comp_side:
            self.comp_scale(factor)
        self.inch = inch
        self._update_work_offset()

    def _offset_mm(self) -> list[float]:
        """The work offset in force, G5x of the active system plus G92 (mm, degrees)."""
        g5x = self._g5x(self.coord_system)
        unit = MM_PER_INCH if self.inch else 1.0
        return [(g5x[i] + self.g92[i]) * (unit if i < 3 else 1.0) for i in range(6)]

    def _update_work_offset(self) -> None:
        """``work_offset_tuple``: the work offset in force less the one at the program's start,
        in program units (see ``Motion.work_offset``); exactly zero while unchanged (rounding
        of unit changes below 1e-12 relative)."""
        self._check_rotation()
        now, start = self._offset_mm(), self._start_offset_mm
        unit = MM_PER_INCH if self.inch else 1.0
        delta = [0.0 if abs(now[i] - start[i]) <= 1e-12 * (1.0 + abs(start[i]))
                 else (now[i] - start[i]) / (unit if i < 3 else 1.0) for i in range(6)]
        self.work_offset_tuple = tuple(delta) if any(delta) else ZERO6

    def _check_rotation(self) -> None:
        """An XY rotation of the system in force (its R, parameter #5230 + 20 (n - 1), e.g. from
        a parameter file) is not modelled: refused rather than ignored."""
        index = 5230 + 20 * (self.coord_system - 1)
        if self.params.numbered[index] != 0.0:
            names = ("G54", "G55", "G56", "G57", "G58", "G59", "G59.1", "G59.2", "G59.3")
            raise self.error(f"an XY rotation of a coordinate system ({names[self.coord_system - 1]}: "
                             f"#{index} = {self.params.numbered[index]:g} degrees) is not supported")

    def _g5x(self, system: int) -> list[float]:
        base = 5221 + 20 * (system - 1)
        return self.params.numbered[base : base + 6]

    def _g92(self) -> list[float]:
        return self.g92

    def _set_coord_system(self, system: int) -> None:
        old = self._g5x(self.coord_system)
        new = self._g5x(system)
        for i in range(6):
            self.pos[i] += old[i] - new[i]
        self.coord_system = system
        self.params.numbered[5220] = float(system)
        self._update_work_offset()

    def _set_path_control(self, code: int, block: Block) -> None:
        words = block.words
        if code == 610:
            self.path_control = PathControl("G61", None, None)
        elif code == 611:
            self.path_control = PathControl("G61.1", None, None)
        else:
            p = words.get("p")
            q = words.get("q")
            if p is not None and p < 0.0:
                raise self.error("Negative P word used with G64", block.where["p"])
            if q is not None and p is None:
                q = None
            self.path_control = PathControl("G64", p if p else None, q)

    def _non_modal(self, code: int, block: Block) -> None:
        words = block.words
        where = block.where
        pos = self.pos
        numbered = self.params.numbered
        if code == 100:
            if "l" not in words:
                raise self.error("Line number L missing with G10", block.g_where[0])
            level = round(words["l"])
            if level not in (0, 1, 2, 10, 11, 20):
                raise self.error("Line with G10 does not have L0, L1, L10, L11, L2, or L20", where["l"])
            if level in (1, 10, 11) and round(words.get("p", 0.0)) < 1:
                raise self.error(f"P value out of range with G10 L{level}", where.get("p", block.g_where[0]))
            if level in (1, 10, 11):
                self._set_tool_entry(level, block)  # the tool table in memory
                return
            if level not in (2, 20):
                raise self.error(f"Unsupported G10 L{level}", where["l"])
            if "p" not in words:
                raise self.error(f"P word missing with G10 L{level}", block.g_where[0])
            if words.get("r", 0.0) != 0.0:
                # LinuxCNC rotates the system about its Z axis; the canonical coordinates are then
                # in the rotated frame, which the path does not model (it would be silently wrong)
                raise self.error(f"an XY rotation of a coordinate system (G10 L{level} R) is not supported", where["r"])
            system = round(words["p"])
            if system == 0:
                system = self.coord_system
            if not 1 <= system <= 9:
                raise self.error("P value out of range with G10 L2", where["p"])
            base = 5221 + 20 * (system - 1)
            g92 = self._g92()
            active = self._g5x(self.coord_system)
            before = self._g5x(system)
            for i, letter in enumerate(AXES):
                if letter not in words:
                    continue
                value = words[letter]
                if level == 2:
                    numbered[base + i] = value
                else:
                    # the current position becomes `value` in that system
                    machine = pos[i] + active[i] + g92[i]
                    numbered[base + i] = machine - value - g92[i]
            if system == self.coord_system:
                # the machine stays where it is: re-express the position in the changed system
                after = self._g5x(system)
                for i in range(6):
                    pos[i] += before[i] - after[i]
                self._update_work_offset()
            return
        if code in (280, 300):
            home_base = 5161 if code == 280 else 5181
            # rapid to the intermediate point (the current one without axis words), then the
            # given axes (all without axis words) to the stored position
            self._straight(block, self._target(words), rapid=True)
            selected = [letter in words for letter in AXES]
            if not any(selected):
                selected = [True] * 6
            offsets = self._g5x(self.coord_system)
            g92 = self._g92()
            target = list(pos)
            for i in range(6):
                if selected[i]:
                    target[i] = numbered[home_base + i] - offsets[i] - g92[i] - self._tlo(i)
            self._straight(block, target, rapid=True)
            return
        if code in (281, 301):
            home_base = 5161 if code == 281 else 5181
            offsets = self._g5x(self.coord_system)
            g92 = self._g92()
            for i in range(6):
                numbered[home_base + i] = pos[i] + offsets[i] + g92[i] + self._tlo(i)
            return
        if code == 920:
            if not any(letter in words for letter in AXES):
                raise self.error("All axes missing with G92", block.g_where[0])
            for i, letter in enumerate(AXES):
                if letter in words:
                    value = words[letter]
                    if i == 0 and self.diameter_mode:
                        value /= 2.0
                    self.g92[i] = pos[i] + self.g92[i] - value
                    numbered[5211 + i] = self.g92[i]
                    pos[i] = value
            numbered[5210] = 1.0
            self._update_work_offset()
            return
        if code in (921, 922, 923):
            # G92.1: offsets and parameters to zero; G92.2: offsets to zero, parameters kept;
            # G92.3: offsets from the parameters
            old = self.g92
            new = list(numbered[5211:5217]) if code == 923 else [0.0] * 6
            for i in range(6):
                pos[i] += old[i] - new[i]
            self.g92 = new
            if code == 921:
                numbered[5211:5217] = [0.0] * 6
                numbered[5210] = 0.0
            self._update_work_offset()
            return
