"""BlendBatch's compiled evaluation against the numpy batch code it replaced (kept here as the
reference) and against each blend's own :meth:`Blend.evaluate`."""

from __future__ import annotations

import numpy as np

from contourfeed.nc.program import Motion, PathControl, Program
from contourfeed.path.arclength import _NEWTON_ITERATIONS, _NEWTON_TOLERANCE, _NODES, _WEIGHTS
from contourfeed.path.batch import BlendBatch
from contourfeed.path.blend import Blend
from contourfeed.path.build import build_path
from contourfeed.path.corners import smooth_corners


def _numpy_evaluate(batch: BlendBatch, row: np.ndarray, s: np.ndarray):  # noqa: ANN202
    """The numpy batch evaluation before it was compiled: binary search, Newton on the
    samples not yet converged, einsum."""
    def speed(r, u):  # noqa: ANN001, ANN202
        c = batch.velocity[r][:, :, :, None]
        xyz = [c[:, 0, j] * u + c[:, 1, j] for j in range(3)]
        for k in range(2, 5):
            xyz = [p * u + c[:, k, j] for j, p in enumerate(xyz)]
        return np.sqrt(xyz[0] ** 2 + xyz[1] ** 2 + xyz[2] ** 2)

    def integral(r, a, b):  # noqa: ANN001, ANN202
        half = 0.5 * (b - a)
        nodes = (0.5 * (a + b))[:, None] + half[:, None] * _NODES[None, :]
        return half * (speed(r, nodes) @ _WEIGHTS)

    s = np.clip(s, 0.0, batch.length[row])
    lo = np.zeros(len(s), dtype=np.int64)
    hi = batch.panels[row].copy()
    for _ in range(int(np.ceil(np.log2(batch.breaks.shape[1]))) + 1):
        mid = (lo + hi) // 2
        below = batch.cumulative[row, mid] <= s
        lo = np.where(below & (mid > lo), mid, lo)
        hi = np.where(below, hi, mid)
    t_lo, t_hi = batch.breaks[row, lo], batch.breaks[row, lo + 1]
    s_lo, s_hi = batch.cumulative[row, lo], batch.cumulative[row, lo + 1]
    t = t_lo + (s - s_lo) / (s_hi - s_lo) * (t_hi - t_lo)
    tolerance = _NEWTON_TOLERANCE * batch.length[row]
    active = np.arange(len(s))
    for _ in range(_NEWTON_ITERATIONS):
        r, a = row[active], t[active]
        residual = s_lo[active] + integral(r, t_lo[active], a) - s[active]
        t[active] = np.clip(a - residual / speed(r, a[:, None])[:, 0], t_lo[active], t_hi[active])
        active = active[np.abs(residual) > tolerance[active]]
        if active.size == 0:
            break
    k = np.arange(6)
    c = batch.coefficients[row]
    q = np.einsum("nk,nkd->nd", t[:, None] ** k, c)
    dq = np.einsum("nk,nkd->nd", k * t[:, None] ** np.maximum(k - 1, 0), c)
    ddq = np.einsum("nk,nkd->nd", k * (k - 1) * t[:, None] ** np.maximum(k - 2, 0), c)
    speed2 = np.einsum("ij,ij->i", dq[:, :3], dq[:, :3])[:, None]
    along = np.einsum("ij,ij->i", dq[:, :3], ddq[:, :3])[:, None] / speed2
    return q, dq / np.sqrt(speed2), (ddq - dq * along) / speed2


def _blends() -> list[Blend]:
    """The blends of a CAM-like helical polyline, 0.05 mm chords with 1 um tolerance, and of a
    coarse zig-zag with large ones (tables of many panels)."""
    radius, count = 5.0, 60
    phi = np.linspace(0, count * 0.01, count + 1)
    fine = np.c_[radius * np.cos(phi), radius * np.sin(phi), 0.3 * phi]
    rng = np.random.default_rng(3)
    coarse = np.cumsum(rng.normal(0, 1, (40, 3)) * [2.0, 2.0, 0.3], axis=0)
    blends = []
    for points, tolerance in ((fine, 0.001), (coarse, 0.5)):
        control = PathControl("G64", tolerance, 0.0)
        motions = tuple(Motion(k + 1, "line", (*points[k], 0, 0, 0), (*points[k + 1], 0, 0, 0), 900.0, "mm",
                               path_control=control) for k in range(len(points) - 1))
        blends += [seg for seg in smooth_corners(build_path(Program("cam.ngc", motions))).segments
                   if isinstance(seg, Blend)]
    return blends


def test_compiled_blend_evaluation_is_the_numpy_one_and_the_blends_own() -> None:
    blends = _blends()
    batch = BlendBatch(blends)
    rng = np.random.default_rng(5)
    row = rng.integers(0, len(blends), 2000)
    s = rng.random(row.size) * batch.length[row]
    s[:20] = 0.0
    s[20:40] = batch.length[row[20:40]]  # the ends, and beyond them (clipped)
    s[40:50] = -1e-3
    s[50:60] = batch.length[row[50:60]] + 1e-3
    got = batch.evaluate(row, s)
    reference = _numpy_evaluate(batch, row, s)
    own = [np.concatenate([blends[r].evaluate(np.array([v]))[n] for r, v in zip(row, s)]) for n in range(3)]
    for order, (g, want, single) in enumerate(zip(got, reference, own)):
        scale = np.abs(want).max(axis=0)
        # rounding only (measured: 3.6e-16, 6.4e-15, 8.2e-15 of each column's largest; the
        # numpy code and Blend.evaluate differ by as much); a parameter left 1e-8 of the length
        # off (a missing last Newton step) would show in x at ~3e-9
        bound = (1e-15, 2e-14, 2e-14)[order]
        assert np.all(np.abs(g - want) <= bound * np.maximum(scale, 1e-300) + 1e-300), order
        assert np.all(np.abs(g - single) <= bound * np.maximum(scale, 1e-300) + 1e-300), order
