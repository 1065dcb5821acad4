"""Geometry check of an annotated output against LinuxCNC's ``rs274``.

``rs274 -g`` interprets the written program (it must, without error); its canonical motions are
compared, block by block, with the path the feed was optimised on (in program units, per
coordinate, so that rs274's 4-decimal print stays inside 1e-4), and every point of a block that
is not a smoothing chord is compared with the *input* program's own motion of that source line
as rs274 gives it (the input run through rs274 too, placed the same way). Chords must stay
within a tenth of their blend tolerance of the smoothing block (measured at full precision on
the written coordinates, read by the built-in interpreter: rs274's print has 4 decimals).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from contourfeed.nc import interpret
from contourfeed.nc.program import Motion, Program
from contourfeed.nc.rs274_frontend import interpret_rs274
from contourfeed.path.build import build_path, unit_scale
from contourfeed.path.corners import DEFAULT_BLEND_TOLERANCE

FRACTIONS = np.linspace(0.0, 1.0, 9)


def _scaled(program: Program, factor: float) -> Program:
    from contourfeed.planning.placement import _scaled as scale_motion

    if factor == 1.0:
        return program
    return Program(program.source, tuple(scale_motion(m, factor) if isinstance(m, Motion) else m for m in program.items))


class _Sampled:
    """A segment with a coarse sample, for nearest-point searches."""

    def __init__(self, segment, count: int = 65) -> None:  # noqa: ANN001
        self.segment = segment
        self.s = np.linspace(0.0, segment.length, count)
        self.x = segment.evaluate(self.s)[0][:, :3]
        self.spacing = float(np.max(np.linalg.norm(np.diff(self.x, axis=0), axis=1), initial=0.0))

    def coarse(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance to the nearest sample and the s of the 3 nearest samples (K, 3): a closed
        curve (a full circle) has its nearest point on either side of the seam."""
        d = np.linalg.norm(points[:, None, :] - self.x[None, :, :], axis=2)
        k = np.argsort(d, axis=1)[:, :3]
        return d[np.arange(points.shape[0]), k[:, 0]], self.s[k]

    def refine(self, points: np.ndarray, start: np.ndarray) -> np.ndarray:
        """Distance from points to the segment: Newton on |x(s) - p|^2 from the coarse start."""
        seg, best = self.segment, start.copy()
        step = self.s[1] - self.s[0] if self.s.size > 1 else 0.0
        for _ in range(8):
            xs, dx, ddx = seg.evaluate(best)
            r = xs[:, :3] - points
            f1 = np.einsum("ij,ij->i", r, dx[:, :3])
            f2 = np.einsum("ij,ij->i", dx[:, :3], dx[:, :3]) + np.einsum("ij,ij->i", r, ddx[:, :3])
            move = np.clip(-f1 / np.where(f2 > 0, f2, 1.0), -step, step)
            best = np.clip(best + move, 0.0, seg.length)
        return np.linalg.norm(seg.evaluate(best)[0][:, :3] - points, axis=1)


def _nearest(candidates: list[_Sampled], points: np.ndarray) -> np.ndarray:
    """Distance (m, per point) from points (K, 3) to the nearest of the candidate segments:
    coarse distances to every candidate's samples at once, then Newton (from the 3 nearest
    samples) on every candidate whose coarse distance is within its sample spacing of the best."""
    x = np.stack([c.x for c in candidates])  # (C, S, 3), the same S for all
    d = np.linalg.norm(points[:, None, None, :] - x[None, :, :, :], axis=3)  # (K, C, S)
    per = d.min(axis=2)  # (K, C)
    floor = per.min(axis=1)
    spacing = np.array([c.spacing for c in candidates])
    close = per <= floor[:, None] + spacing[None, :] + 1e-9
    out = np.full(points.shape[0], np.inf)
    for j in np.flatnonzero(np.any(close, axis=0)):
        c = candidates[int(j)]
        near = close[:, j]
        order = np.argsort(d[near, j, :], axis=1)[:, :3]
        for k in range(order.shape[1]):
            out[near] = np.minimum(out[near], c.refine(points[near], c.s[order[:, k]]))
    return out


def output_deviation(placed: Program, result, annotated, out: Path, *, scale: float = 1.0,  # noqa: ANN001
                     original: Path | None = None) -> dict[str, object]:
    """Compare rs274's reading of ``out`` with the optimised path and the input's geometry.

    Parameters
    ----------
    placed : Program
        The program as optimised (after placement scaling).
    result : OptimizationResult
    annotated : AnnotatedProgram
        The text written to ``out`` and its blocks.
    out : Path
        The written file.
    scale : float
        Placement scale applied to the input (to compare rs274's reading of the input).
    original : Path, optional
        The input file (default ``placed.source``).

    Returns
    -------
    dict
        ``rs274_ok``, ``motions``, ``max_deviation`` (program units, output vs optimised path,
        largest coordinate error, every block), ``max_input_deviation`` (program units, points of
        non-chord blocks vs the input's motion of the same line), ``max_chord_deviation`` and
        ``chord_limit`` (program units).
    """
    written = interpret_rs274(out, filename=str(out)).motions
    blocks = annotated.blocks
    ok = len(written) == len(blocks)
    path = result.path
    origin = path.origin
    own = {m.line: m for m in interpret(annotated.text, filename=str(out)).motions}
    max_dev = 0.0
    max_chord = 0.0
    chord_limit = np.inf
    for motion, block in zip(written, blocks):
        scale_u = unit_scale(motion.units)
        end = np.array(motion.end[:3]) * scale_u + origin
        x_end = path.evaluate(np.array([block.s_end]), np.array([block.segment]))[0][0, :3]
        max_dev = max(max_dev, float(np.abs(end - x_end).max()) / scale_u)
        if block.kind == "chord":
            # at full precision (rs274 prints 4 decimals, more than a tenth of a fine tolerance)
            blend = path.segments[block.segment]
            tol = blend.info.control.tolerance or result.policy.blend_tolerance or DEFAULT_BLEND_TOLERANCE
            chord_limit = min(chord_limit, 0.1 * tol / scale_u)
            precise = build_path(Program(str(out), (own[block.line],)), origin).segments[0]
            x_precise = precise.evaluate(np.linspace(0.0, precise.length, 33))[0][:, :3]
            max_chord = max(max_chord, float(_nearest([_Sampled(blend, 257)], x_precise).max()) / scale_u)
            continue
        single = build_path(Program(str(out), (motion,)), origin)
        if len(single) == 0 or (block.s_end - block.s_start) / scale_u < 2e-4:
            # about as short as rs274's printed precision (4 decimals; a 2 um arc prints with its
            # start equal to its end, a full circle): the end point (above) must still match
            ok = ok and (block.s_end - block.s_start) / scale_u < 2e-4
            continue
        seg = single.segments[0]
        x_out = seg.evaluate(FRACTIONS * seg.length)[0][:, :3]
        s_opt = block.s_start + FRACTIONS * (block.s_end - block.s_start)
        x_opt = path.evaluate(s_opt, np.full(FRACTIONS.size, block.segment))[0][:, :3]
        max_dev = max(max_dev, float(np.abs(x_out - x_opt).max()) / scale_u)
    # the input's own geometry, as rs274 reads it
    source = Path(original or placed.source)
    input_program = _scaled(interpret_rs274(source, filename=str(source)), scale)
    input_path = build_path(input_program, origin)
    by_line: dict[int, list] = {}
    by_block: dict[int, list] = {}
    for segment in input_path.segments:
        by_line.setdefault(segment.line, []).append(_Sampled(segment))
        by_block.setdefault(segment.block, []).append(by_line[segment.line][-1])
    # the same motions in the same order (the built-in interpreter agrees with rs274): compare
    # block by block; rs274 prints a move queued by cutter compensation with the line of the
    # block that flushes it, so its lines cannot pair them
    same_motions = len(input_program.motions) == len(placed.motions)
    max_input = 0.0
    for motion, block in zip(written, blocks):
        if block.kind == "chord":
            continue
        single = build_path(Program(str(out), (motion,)), origin)
        if len(single) == 0 or (block.s_end - block.s_start) / unit_scale(motion.units) < 2e-4:
            continue
        seg = single.segments[0]
        points = seg.evaluate(FRACTIONS * seg.length)[0][:, :3]
        if same_motions:
            info = path.segments[block.segment].info
            candidates = [c for b in range(info.block, info.last_block + 1) for c in by_block.get(b, [])]
        else:
            candidates = by_line.get(block.source_line, [])
        if not candidates:
            ok = False
            continue
        d = _nearest(candidates, points)
        max_input = max(max_input, float(d.max()) / unit_scale(motion.units))
    return {"rs274_ok": ok, "motions": len(written), "max_deviation": max_dev, "max_input_deviation": max_input,
            "max_chord_deviation": max_chord, "chord_limit": chord_limit if np.isfinite(chord_limit) else 0.0}
