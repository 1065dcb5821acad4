"""Join classification, G64 P smoothing blocks and G64 Q merging on seeded random corners."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from contourfeed.nc.program import Motion, PathControl, Program
from contourfeed.path.blend import Blend
from contourfeed.path.build import build_path
from contourfeed.path.corners import (
    DEFAULT_BLEND_TOLERANCE,
    MAX_BLEND_ANGLE,
    classify_joins,
    corner_joins,
    merge_collinear,
    smooth_corners,
)
from contourfeed.path.path import Path
from contourfeed.path.segments import HelicalArc

from .checks import derivative_errors, speed_error

G64 = PathControl("G64", 0.01, 0.0)  # P0.01 Q0 (mm): blending, no merging


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perpendicular(t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return _unit(v - (v @ t) * t)


def _arc_motion(line: int, corner: np.ndarray, tangent: np.ndarray, radius: float, sweep: float, arriving: bool,
                rng: np.random.Generator, abc0: np.ndarray, abc1: np.ndarray, control: PathControl) -> Motion:
    """An arc (helical half of the time) of the given sweep arriving at (or leaving) ``corner`` with ``tangent``."""
    pitch_angle = rng.uniform(-0.3, 0.3) if rng.random() < 0.5 else 0.0
    n = math.cos(pitch_angle) * _perpendicular(tangent, rng) + math.sin(pitch_angle) * tangent
    e_t = _unit(tangent - (tangent @ n) * n)  # circular part of the tangent
    e_r = np.cross(e_t, n)  # radial direction at the corner (n x e_r = e_t)
    centre = corner - radius * e_r
    rise = radius * math.tan(pitch_angle) * sweep  # axial advance over the sweep
    sign = -1.0 if arriving else 1.0
    c, s = math.cos(sign * sweep), math.sin(sign * sweep)
    other = centre + radius * (c * e_r + s * np.cross(n, e_r)) + sign * rise * n
    start, end = (other, corner) if arriving else (corner, other)
    axis_point = centre - rise * n if arriving else centre
    return Motion(line, "arc", (*start, *abc0), (*end, *abc1), 600.0, "mm", center=tuple(axis_point),
                  normal=tuple(n), path_control=control)


def random_corner(rng: np.random.Generator, angle: float, *, tiny: bool = False,
                  control: PathControl = G64, at_origin: bool = False) -> Program:
    """Two blocks (line or arc each) meeting at a corner that turns by ``angle`` (rad), in mm.

    ``tiny``: blocks of 1 um to 0.1 mm; ``at_origin``: the corner at program zero (so that
    finite differences of sub-micrometre segments are not drowned by coordinate rounding).
    """
    corner = np.zeros(3) if at_origin else rng.uniform(-50, 50, 3)
    t_in = _unit(rng.normal(size=3))
    t_out = math.cos(angle) * t_in + math.sin(angle) * _perpendicular(t_in, rng)
    abc = [np.zeros(3), rng.uniform(-5, 5, 3) * (rng.random() < 0.5), rng.uniform(-5, 5, 3) * (rng.random() < 0.5)]
    motions = []
    for which, tangent in (("in", t_in), ("out", t_out)):
        length = 10 ** rng.uniform(-3, -1) if tiny else 10 ** rng.uniform(-1.5, 1.5)
        a0, a1 = (abc[0], abc[1]) if which == "in" else (abc[1], abc[2])
        if rng.random() < 0.5:
            radius = 10 ** rng.uniform(-0.5, 1.5) * (0.05 if tiny else 1.0)
            sweep = min(length / radius, 1.5 * math.pi)
            motions.append(_arc_motion(len(motions) + 1, corner, tangent, radius, sweep, which == "in", rng,
                                       a0, a1, control))
        else:
            other = corner - length * tangent if which == "in" else corner + length * tangent
            start, end = (other, corner) if which == "in" else (corner, other)
            motions.append(Motion(len(motions) + 1, "line", (*start, *a0), (*end, *a1), 600.0, "mm",
                                  path_control=control))
    return Program("corner.ngc", tuple(motions))


def _polyline_distance(points: np.ndarray, polyline: np.ndarray, tree: cKDTree) -> np.ndarray:
    """Distance of points (P, 3) to a dense polyline (K, 3): exact projection on the segments
    adjacent to the 6 nearest vertices."""
    _, nearest = tree.query(points, k=min(6, len(polyline)))
    best = np.full(len(points), np.inf)
    for offset in (-1, 0):
        i = np.clip(nearest + offset, 0, len(polyline) - 2)
        a, b = polyline[i], polyline[i + 1]
        ab = b - a
        t = np.clip(np.einsum("pkj,pkj->pk", points[:, None] - a, ab) / np.maximum(np.einsum("pkj,pkj->pk", ab, ab),
                                                                                     1e-300), 0, 1)
        d = np.linalg.norm(points[:, None] - (a + t[..., None] * ab), axis=2)
        best = np.minimum(best, d.min(axis=1))
    return best


def measured_deviation(blend: Blend, before, after, samples: int = 4001) -> float:
    """Two-sided distance between a blend and the programmed path it replaces, on dense samples."""
    d_in, d_out = blend.trim
    q, _, _ = blend.evaluate(np.linspace(0, blend.length, samples))
    p_in, _, _ = before.evaluate(np.linspace(before.length - d_in, before.length, samples))
    p_out, _, _ = after.evaluate(np.linspace(0, d_out, samples))
    programmed = np.vstack([p_in[:, :3], p_out[1:, :3]])
    blend_pts = q[:, :3]
    there = _polyline_distance(blend_pts, programmed, cKDTree(programmed))
    back = _polyline_distance(programmed, blend_pts, cKDTree(blend_pts))
    return float(max(there.max(), back.max()))


def _joins_are_g2(path: Path) -> tuple[float, float, float]:
    """Max position gap (m), relative tangent jump (to max(|x'|, 1)) and relative curvature jump."""
    gap = np.abs(path.end_pose[:-1] - path.start_pose[1:]).max()
    tangent = (np.abs(path.end_tangent[:-1] - path.start_tangent[1:]).max(axis=1)
               / np.maximum(np.abs(path.end_tangent[:-1]).max(axis=1), 1.0)).max()
    k_in, k_out = path.end_curvature[:-1, :3], path.start_curvature[1:, :3]
    scale = np.array([max(np.abs(_curvature_scale(path, j)), 1e-300) for j in range(len(path) - 1)])
    rel = (np.linalg.norm(k_out - k_in, axis=1) / scale).max()
    return float(gap), float(tangent), float(rel)


def _curvature_scale(path: Path, j: int) -> float:
    """Largest curvature on the two segments of join j (dense samples): the relative-jump scale."""
    scale = 0.0
    for seg in path.segments[j : j + 2]:
        _, _, ddx = seg.evaluate(np.linspace(0, seg.length, 65))
        scale = max(scale, float(np.linalg.norm(ddx[:, :3], axis=1).max()))
    return scale


ANGLES = np.radians([0.01, 1.0, 10.0, 45.0, 90.0, 135.0, 170.0, 177.0, 179.0, 179.5, 179.8])


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("tiny", [False, True], ids=["blocks", "tiny"])
def test_random_corners_blend_within_tolerance_and_g2(seed: int, tiny: bool) -> None:
    rng = np.random.default_rng(1000 * seed + tiny)
    tol = 0.01e-3
    worst = {"ratio": 0.0, "gap": 0.0, "tangent": 0.0, "curvature": 0.0}
    for angle in ANGLES:
        program = random_corner(rng, float(angle), tiny=tiny)
        path = build_path(program, (0.1, 0.2, 0.3))
        smoothed = smooth_corners(path)
        blends = [seg for seg in smoothed.segments if isinstance(seg, Blend)]
        assert len(blends) == 1, f"corner of {math.degrees(angle):.2f} deg not blended"
        blend = blends[0]
        before, after = path.segments
        ratio = measured_deviation(blend, before, after) / tol
        assert ratio <= 1.0, f"deviation {ratio:.4f} tol at {math.degrees(angle):.2f} deg"
        # safe shares: at most half a line, a quarter of an arc
        for seg, d in zip((before, after), blend.trim):
            share = 0.25 if isinstance(seg, HelicalArc) else 0.5
            assert d <= share * seg.length * (1 + 1e-12)
        gap, tangent, curvature = _joins_are_g2(smoothed)
        assert gap < 1e-12 and tangent < 1e-9 and curvature <= 1e-6
        assert all(j.kind != "corner" for j in classify_joins(smoothed))
        # trimmed neighbours keep their form: an arc stays an arc
        kept = [seg for seg in smoothed.segments if not isinstance(seg, Blend)]
        assert [type(seg) for seg in kept] == [type(seg) for seg in path.segments]
        current = {"ratio": ratio, "gap": gap, "tangent": tangent, "curvature": curvature}
        worst = {k: max(v, current[k]) for k, v in worst.items()}
    print(f"seed {seed} tiny {tiny}: " + ", ".join(f"{k} {v:.3g}" for k, v in worst.items()))


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("tiny", [False, True], ids=["blocks", "tiny"])
def test_blend_derivatives_and_arc_length(seed: int, tiny: bool) -> None:
    rng = np.random.default_rng(77 + seed)
    for angle in np.radians([5.0, 60.0, 120.0, 175.0, 179.5]):
        # at program zero: a near-reversal blend is ~0.1 um wide, finer than differences of
        # coordinates of ~50 mm can resolve
        path = build_path(random_corner(rng, float(angle), tiny=tiny, at_origin=True))
        blend = next(seg for seg in smooth_corners(path).segments if isinstance(seg, Blend))
        err1, err2 = derivative_errors(blend)
        assert err1 < 1e-7 and err2 < 1e-7, (math.degrees(angle), err1, err2)
        assert speed_error(blend) < 1e-12


def test_blend_carries_orientation_with_continuous_rate() -> None:
    rng = np.random.default_rng(5)
    program = random_corner(rng, math.radians(80.0))
    motions = list(program.items)
    a = motions[0]
    motions[0] = Motion(a.line, a.kind, a.start[:3] + (0, 0, 0), a.end[:3] + (10, 0, 0), a.feed, a.units, a.center,
                        a.normal, path_control=G64)
    b = motions[1]
    motions[1] = Motion(b.line, b.kind, b.start[:3] + (10, 0, 0), b.end[:3] + (10, 20, -5), b.feed, b.units, b.center,
                        b.normal, path_control=G64)
    smoothed = smooth_corners(build_path(Program("o.ngc", tuple(motions))))
    assert len(smoothed) == 3
    gap = np.abs(smoothed.end_pose[:-1] - smoothed.start_pose[1:]).max()
    rate = np.abs(smoothed.end_tangent[:-1, 3:] - smoothed.start_tangent[1:, 3:]).max()
    assert gap < 1e-12 and rate < 1e-9 * np.abs(smoothed.start_tangent[:, 3:]).max()


def test_near_reversal_beyond_limit_and_exact_reversal_stay_corners() -> None:
    rng = np.random.default_rng(3)
    for angle in (MAX_BLEND_ANGLE + 1e-4, math.pi):
        path = build_path(random_corner(rng, angle))
        smoothed = smooth_corners(path)
        assert not any(isinstance(seg, Blend) for seg in smoothed.segments)
        (join,) = classify_joins(smoothed)
        assert join.kind == "corner" and join.angle == pytest.approx(angle, abs=1e-9)


def test_tiny_cam_polyline_is_blended_everywhere_within_tolerance() -> None:
    # 200 chords of 0.05 mm on a circle of 5 mm radius: every join a 0.57 degree corner
    radius, count, tol = 5.0, 200, 0.001
    phi = np.linspace(0, count * 0.01, count + 1)
    pts = np.c_[radius * np.cos(phi), radius * np.sin(phi), np.zeros_like(phi)]
    control = PathControl("G64", tol, 0.0)  # Q0: no merging
    motions = tuple(Motion(k + 1, "line", (*pts[k], 0, 0, 0), (*pts[k + 1], 0, 0, 0), 900.0, "mm",
                           path_control=control) for k in range(count))
    path = build_path(Program("cam.ngc", motions))
    smoothed = smooth_corners(path)
    blends = [seg for seg in smoothed.segments if isinstance(seg, Blend)]
    assert len(blends) == count - 1
    gap, tangent, curvature = _joins_are_g2(smoothed)
    assert gap < 1e-12 and tangent < 1e-9 and curvature <= 1e-6
    by_block = {seg.block: seg for seg in blends}
    worst = max(measured_deviation(by_block[k], path.segments[k], path.segments[k + 1], 801)
                for k in range(0, count - 1, 7))
    assert worst <= tol * 1e-3


def test_exact_path_modes_keep_corners_and_list_them() -> None:
    rng = np.random.default_rng(11)
    for mode in ("G61", "G61.1"):
        program = random_corner(rng, math.radians(60.0), control=PathControl(mode))
        path = build_path(program)
        smoothed = smooth_corners(path)
        assert len(smoothed) == 2
        (join,) = corner_joins(smoothed)
        assert join.angle == pytest.approx(math.radians(60.0), abs=1e-9)
        assert join.s == pytest.approx(path.segments[0].length)
        assert (join.line_before, join.line_after) == (1, 2)


def test_g64_without_p_uses_the_default_tolerance() -> None:
    motions = (
        Motion(1, "line", (0, 0, 0, 0, 0, 0), (20, 0, 0, 0, 0, 0), 600.0, "mm"),
        Motion(2, "line", (20, 0, 0, 0, 0, 0), (20, 20, 0, 0, 0, 0), 600.0, "mm"),
    )
    path = build_path(Program("p.ngc", motions))
    blend = next(seg for seg in smooth_corners(path).segments if isinstance(seg, Blend))
    ratio = measured_deviation(blend, *path.segments) / DEFAULT_BLEND_TOLERANCE
    assert 0.9 <= ratio <= 1.0


def test_rapids_stop_unless_blending_them_is_allowed() -> None:
    motions = (
        Motion(1, "rapid", (0, 0, 10, 0, 0, 0), (0, 0, 0, 0, 0, 0), None, "mm"),
        Motion(2, "line", (0, 0, 0, 0, 0, 0), (20, 0, 0, 0, 0, 0), 600.0, "mm", path_control=G64),
    )
    path = build_path(Program("r.ngc", motions))
    assert len(smooth_corners(path)) == 2
    blended = smooth_corners(path, 0.01e-3, blend_rapids=True)
    assert len(blended) == 3 and blended.segments[1].feed == pytest.approx(0.01)


def test_classification_of_joins() -> None:
    motions = (
        Motion(1, "line", (0, 0, 0, 0, 0, 0), (10, 0, 0, 0, 0, 0), 600.0, "mm"),
        Motion(2, "line", (10, 0, 0, 0, 0, 0), (20, 0, 0, 0, 0, 0), 600.0, "mm"),  # collinear: smooth
        Motion(3, "arc", (20, 0, 0, 0, 0, 0), (20, 10, 0, 0, 0, 0), 600.0, "mm", center=(20, 5, 0),
               normal=(0, 0, 1)),  # tangent arc: C2
        Motion(4, "line", (20, 10, 0, 0, 0, 0), (30, 20, 0, 0, 0, 0), 600.0, "mm"),  # 135 degree corner
        Motion(5, "line", (30, 20, 0, 0, 0, 0), (40, 30, 0, 0, 0, 45), 600.0, "mm"),  # orientation kink
        Motion(6, "line", (40, 30, 0, 0, 0, 45), (40, 30, 0, 0, 0, 90), 600.0, "mm"),  # rotary only
    )
    joins = classify_joins(build_path(Program("c.ngc", motions)))
    assert [j.kind for j in joins] == ["smooth", "c2", "corner", "corner", "corner"]
    assert joins[1].curvature_jump == pytest.approx(200.0)
    assert joins[2].angle == pytest.approx(math.radians(135.0))
    assert joins[3].angle == pytest.approx(0.0, abs=1e-12) and joins[3].rate_jump > 1.0
    assert joins[4].angle == pytest.approx(math.pi)


def _polyline_program(points: np.ndarray, q: float | None, feeds=None, p: float | None = 0.01) -> Program:
    control = PathControl("G64", p, q)
    feeds = feeds if feeds is not None else [600.0] * (len(points) - 1)
    return Program("q.ngc", tuple(Motion(k + 1, "line", (*points[k], 0, 0, 0), (*points[k + 1], 0, 0, 0), feeds[k],
                                         "mm", path_control=control) for k in range(len(points) - 1)))


def test_naive_cam_merges_nearly_collinear_lines_within_q() -> None:
    rng = np.random.default_rng(9)
    x = np.linspace(0, 30, 301)
    points = np.c_[x, 0.002 * np.sin(x) + rng.uniform(-5e-4, 5e-4, x.size), np.zeros_like(x)]
    points[150:, 1] += 0.2 * (x[150:] - x[150])  # a 11 degree kink in the middle
    q = 0.005
    merged = merge_collinear(build_path(_polyline_program(points, q)))
    assert 2 <= len(merged) < 20
    # every programmed vertex lies within Q of the merged path
    poly = np.vstack([merged.start_pose[:, :3], merged.end_pose[-1:, :3]])
    dist = _polyline_distance(points * 1e-3, poly, cKDTree(poly))
    assert dist.max() <= q * 1e-3
    assert merged.segments[0].block == 0 and merged.segments[-1].info.last_block == 299
    # G64 P without Q merges with Q = P (LinuxCNC); plain G64, or across a feed change, does not
    with_p = merge_collinear(build_path(_polyline_program(points, None, p=q)))
    assert [seg.info.last_block for seg in with_p.segments] == [seg.info.last_block for seg in merged.segments]
    assert len(merge_collinear(build_path(_polyline_program(points, None, p=None)))) == 300
    feeds = [600.0] * 100 + [300.0] * 200
    assert len(merge_collinear(build_path(_polyline_program(points, q, feeds)))) >= 3


def test_line_blend_deviation_formula_matches_the_sampled_measure() -> None:
    from contourfeed.path.blend import Blend as _Blend
    from contourfeed.path.corners import blend_deviation, line_blend_deviation
    from contourfeed.path.segments import Line, SegmentInfo

    info = SegmentInfo(block=0, line=1, kind="line", feed=0.01)
    worst = 0.0
    for angle in np.linspace(0.001, MAX_BLEND_ANGLE, 60):
        t0 = np.array([1.0, 0.0, 0.0])
        t1 = np.array([math.cos(angle), math.sin(angle), 0.0])
        before = Line(np.r_[-t0, 0, 0, 0], np.zeros(6), info)
        after = Line(np.zeros(6), np.r_[t1, 0, 0, 0], info)
        d = 0.5
        a, b = before.evaluate(np.array([1 - d])), after.evaluate(np.array([d]))
        blend = _Blend(tuple(v[0] for v in a), tuple(v[0] for v in b), info, (d, d))
        sampled = blend_deviation(blend, before, 1 - d, after, d)
        formula = d * line_blend_deviation(angle)
        assert sampled <= formula * (1 + 1e-6)
        worst = max(worst, abs(sampled / formula - 1))
    assert worst < 1e-3


def test_merged_and_smoothed_polyline_stays_within_p_plus_q() -> None:
    rng = np.random.default_rng(21)
    x = np.linspace(0, 20, 401)
    points = np.c_[x, 3 * np.sin(x / 3) + rng.uniform(-2e-3, 2e-3, x.size), 0.1 * np.cos(x)]
    p_tol, q_tol = 0.01, 0.005
    path = build_path(_polyline_program(points, q_tol, p=p_tol))
    smoothed = smooth_corners(path)
    assert len(merge_collinear(path)) < len(path)
    gap, tangent, curvature = _joins_are_g2(smoothed)
    assert gap < 1e-12 and tangent < 1e-9 and curvature <= 1e-6
    assert not corner_joins(smoothed)
    s = np.linspace(0, smoothed.length, 40001)
    pts, _, _ = smoothed.evaluate(s)
    programmed = points * 1e-3
    dense = np.vstack([np.linspace(programmed[k], programmed[k + 1], 20, endpoint=False)
                       for k in range(len(programmed) - 1)] + [programmed[-1:]])
    there = _polyline_distance(pts[:, :3], dense, cKDTree(dense))
    back = _polyline_distance(programmed, pts[:, :3], cKDTree(pts[:, :3]))
    assert max(there.max(), back.max()) <= (p_tol + q_tol) * 1e-3


def _reference_runs(path) -> list[tuple[int, int]]:  # noqa: ANN001
    """The former numpy implementation of the G64 Q runs (first and last segment of each run)."""
    from contourfeed.path.corners import MAX_MERGED_BLOCKS, _mergeable

    def fits(vertices: np.ndarray, tolerance: float) -> bool:
        a, b = vertices[0], vertices[-1]
        chord = b - a
        length2 = float(chord @ chord)
        if length2 == 0.0:
            return False
        t = (vertices[1:-1] - a) @ chord / length2
        if np.any(t < 0.0) or np.any(t > 1.0) or np.any(np.diff(t) < 0.0):
            return False
        return bool(np.all(np.linalg.norm(vertices[1:-1] - (a + t[:, None] * chord), axis=1) <= tolerance))

    segments, runs, i = path.segments, [], 0
    while i < len(segments):
        seg, j = segments[i], i
        if _mergeable(seg):
            vertices = [seg.start[:3], seg.end[:3]]
            while j + 1 < len(segments) and j + 1 - i < MAX_MERGED_BLOCKS:
                nxt = segments[j + 1]
                if not (_mergeable(nxt) and nxt.feed == seg.feed and np.array_equal(nxt.start[3:], seg.start[3:])):
                    break
                if not fits(np.array(vertices + [nxt.end[:3]]), seg.info.control.naive_cam_tolerance):
                    break
                vertices.append(nxt.end[:3])
                j += 1
        runs.append((i, j))
        i = j + 1
    return runs


@pytest.mark.parametrize("seed", range(12))
def test_compiled_q_runs_equal_the_reference(seed: int) -> None:
    """Seeded noisy polylines (straight stretches, kinks, back-steps, feed changes, several Q):
    the compiled sweep merges exactly the runs the reference implementation merges."""
    rng = np.random.default_rng(seed)
    n = 400
    steps = rng.uniform(0.05, 0.5, n)
    heading = np.cumsum(rng.choice([0.0, 0.0, 0.0, 0.02, 0.3, np.pi * 0.97, np.pi], n) * rng.choice([-1, 1], n))
    points = np.zeros((n + 1, 3))
    points[1:, 0] = np.cumsum(steps * np.cos(heading))
    points[1:, 1] = np.cumsum(steps * np.sin(heading))
    points[1:, 2] = rng.normal(0, 2e-3, n)
    q = float(rng.choice([0.001, 0.005, 0.02]))
    feeds = list(np.where(rng.uniform(size=n) < 0.05, 300.0, 600.0))
    path = build_path(_polyline_program(points, q, feeds))
    merged = merge_collinear(path)
    runs = _reference_runs(path)
    assert len(merged) == len(runs) < len(path)  # something merges, and as much as the reference
    for seg, (i, j) in zip(merged.segments, runs):
        assert np.array_equal(seg.start, path.segments[i].start) and np.array_equal(seg.end, path.segments[j].end)
        assert (seg.info.block, seg.info.last_block) == (path.segments[i].info.block, path.segments[j].info.last_block)


def test_q_runs_stop_where_the_vertices_step_back_along_the_chord() -> None:
    """Vertices on the chord but out of order (a back-step along the line) end a run: LinuxCNC
    would otherwise skip the back-and-forth motion."""
    x = np.array([0.0, 1.0, 2.0, 1.5, 3.0, 4.0, 5.0])
    points = np.c_[x, np.zeros_like(x), np.zeros_like(x)]
    path = build_path(_polyline_program(points, 0.005))
    merged = merge_collinear(path)
    assert [(s.info.block, s.info.last_block) for s in merged.segments] == [(i, j) for i, j in _reference_runs(path)]
    assert [(s.info.block, s.info.last_block) for s in merged.segments] == [(0, 1), (2, 2), (3, 5)]
