"""Placing a program in a machine's working volume (for test suites over foreign programs).

Rule: the bounding box of the program's tool path (motion end points; arcs by their full
circle, a conservative box) is translated so that its centre lies at the working-volume
centre; if the box is larger than the working volume in any direction, the program is scaled
uniformly about program zero by the largest factor that makes it fit (translations only, never
an enlargement). Orientations and feeds are kept. The result is a new :class:`Program` and the
origin (machine coordinates of the scaled program's zero) to pass to
:func:`contourfeed.planning.optimize.optimize_program`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from contourfeed.machines.base import Box
from contourfeed.nc.program import Motion, Program
from contourfeed.path.build import unit_scale

FloatArray = NDArray[np.float64]


def program_bounds(program: Program) -> tuple[FloatArray, FloatArray]:
    """Lower and upper corner (3,) in m of the box around the program's motions (program frame)."""
    points = []
    for motion in program.motions:
        scale = unit_scale(motion.units)
        offset = np.asarray(motion.path_offset[:3], float) * scale  # the controlled point's path
        for pose in (motion.start, motion.end):
            points.append(np.asarray(pose[:3], float) * scale + offset)
        if motion.kind == "arc" and motion.center is not None:
            center = np.asarray(motion.center, float) * scale + offset
            radius = float(np.linalg.norm(np.asarray(motion.start[:3], float) * scale - center))
            points.append(center - radius)
            points.append(center + radius)
        if motion.kind == "nurbs" and motion.control_points:
            # the curve lies in the convex hull of its control points (positive weights)
            for x, y, _ in motion.control_points:
                points.append(np.array([x, y, motion.start[2]], float) * scale + offset)
    if not points:
        zero = np.zeros(3)
        return zero, zero
    stacked = np.array(points)
    return stacked.min(axis=0), stacked.max(axis=0)


def _scaled(motion: Motion, factor: float) -> Motion:
    def pose(values: tuple[float, ...]) -> tuple[float, ...]:
        return (values[0] * factor, values[1] * factor, values[2] * factor, *values[3:])

    center = None if motion.center is None else tuple(c * factor for c in motion.center)
    control = None if motion.control_points is None else tuple(
        (x * factor, y * factor, w) for x, y, w in motion.control_points)
    return replace(motion, start=pose(motion.start), end=pose(motion.end), center=center,  # type: ignore[arg-type]
                   tool_offset=pose(motion.tool_offset), work_offset=pose(motion.work_offset),
                   control_points=control)  # type: ignore[arg-type]


def fit_program(program: Program, box: Box, *, fill: float = 1.0) -> tuple[Program, FloatArray, float]:
    """The program scaled to fit ``box`` (if needed) and the origin that centres it there.

    Parameters
    ----------
    program : Program
    box : Box
        The working volume (m).
    fill : float
        Share of the box the program may use (0 < fill <= 1).

    Returns
    -------
    program : Program
        Scaled (or the same object when it fits).
    origin : ndarray (3,)
        Machine coordinates (m) of program zero.
    scale : float
        The uniform factor applied (1.0 when none).
    """
    lower, upper = program_bounds(program)
    size = upper - lower
    room = fill * (np.asarray(box.upper) - np.asarray(box.lower))
    with np.errstate(divide="ignore"):
        ratio = np.where(size > 0, room / np.where(size > 0, size, 1.0), np.inf)
    factor = float(min(1.0, ratio.min()))
    if factor < 1.0:
        items = tuple(_scaled(item, factor) if isinstance(item, Motion) else item for item in program.items)
        program = Program(program.source, items)
        lower, upper = lower * factor, upper * factor
    centre = 0.5 * (np.asarray(box.lower) + np.asarray(box.upper))
    origin = centre - 0.5 * (lower + upper)
    return program, origin, factor
