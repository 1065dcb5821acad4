"""The optimum prepared for the feed fit (:mod:`contourfeed.output.fit`): the grid, its
sddot per interval and the nodes where a part must end (block boundaries, stops, extrema of
the squared feed, kinks, where it starts or stops touching the step-1 curve)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contourfeed.errors import FeedProfileError


@dataclass(frozen=True)
class FitGrid:
    """The optimum prepared for the fit: s (N+1,) m, v = sdot^2 (N+1,) (m/s)^2, u = sddot (N,)
    m/s^2 per interval, ``forced`` (N+1,) the nodes that must be part boundaries."""

    s: NDArray[np.float64]  # (N+1,)
    v: NDArray[np.float64]  # (N+1,)
    u: NDArray[np.float64]  # (N,)
    forced: NDArray[np.bool_]  # (N+1,) nodes that must be part boundaries


def prepare_fit_grid(s: ArrayLike, v: ArrayLike, boundary: ArrayLike | None, blocks: ArrayLike | None,
                     kink_tol: float, touch_tol: float, tiny: float = 1e-12
                     ) -> tuple[FitGrid, NDArray[np.float64] | None]:
    """The solver's optimum as the fit sees it: repeated points merged, block boundaries as
    nodes, and the nodes where a part must end.

    Parameters
    ----------
    s, v : (N+1,) arrays
        Grid in m (non-decreasing) and the optimal sdot^2 in (m/s)^2 there.
    boundary : (N+1,) array or None
        The step-1 boundary curve; where v starts or stops touching it is a part boundary.
    blocks : array or None
        Block boundaries, grid indices (integers) or s values in m.
    kink_tol : float
        A jump of sddot larger than this times max |sddot| is a part boundary.
    touch_tol : float
        v >= (1 - touch_tol) * boundary counts as touching.
    tiny : float
        v <= tiny * max v counts as a stop (0: exact zeros only).

    Returns
    -------
    FitGrid, and the block boundaries in m (sorted, unique) or None.

    Raises
    ------
    FeedProfileError
        On a grid or feed that cannot be fitted (shape, non-finite, decreasing s, no motion).
    """
    s = np.asarray(s, dtype=float)
    v = np.asarray(v, dtype=float)
    if s.ndim != 1 or s.shape != v.shape or s.size < 2:
        raise FeedProfileError(f"s and v must be 1-D arrays of equal length >= 2, got {s.shape} and {v.shape}")
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(v))):
        k = int(np.flatnonzero(~(np.isfinite(s) & np.isfinite(v)))[0])
        raise FeedProfileError(f"non-finite grid value at index {k} (s = {float(s[k])!r}, v = {float(v[k])!r})")
    ds = np.diff(s)
    if np.any(ds < 0):
        k = int(np.flatnonzero(ds < 0)[0])
        raise FeedProfileError(f"s must not decrease: s[{k}] = {float(s[k])!r} m > s[{k + 1}] = {float(s[k + 1])!r} m")
    vmax = float(v.max())
    if vmax <= 0:
        raise FeedProfileError("the optimal feed is zero everywhere: nothing to fit")
    if np.any(v < -1e-9 * vmax):
        k = int(np.argmin(v))
        raise FeedProfileError(f"negative squared feed v = {float(v[k])!r} (m/s)^2 at s = {float(s[k])!r} m")
    v = np.where(v <= tiny * vmax, 0.0, v)  # rounding noise (tiny 0: only exact zeros are stops)
    bnd = None if boundary is None else np.asarray(boundary, dtype=float)
    if bnd is not None and bnd.shape != s.shape:
        raise FeedProfileError(f"boundary must have the shape of s {s.shape}, got {bnd.shape}")

    block_s: NDArray[np.float64] | None = None
    if blocks is not None:
        b = np.asarray(blocks)
        if np.issubdtype(b.dtype, np.integer):
            if np.any((b < 0) | (b > s.size - 1)):
                raise FeedProfileError(f"block boundary index out of range 0..{s.size - 1}")
            block_s = s[b]
        else:
            block_s = b.astype(float)
        block_s = np.unique(block_s)

    # merge repeated points (a join written twice): keep the smaller v, mark a boundary
    dup = np.flatnonzero(ds == 0)
    forced_s = [s[0], s[-1]]
    if dup.size:
        forced_s.extend(s[dup].tolist())
        keep = np.ones(s.size, dtype=bool)
        keep[dup + 1] = False
        group = np.cumsum(keep) - 1
        v_new = np.full(int(keep.sum()), np.inf)
        np.minimum.at(v_new, group, v)
        if bnd is not None:
            b_new = np.full(v_new.size, np.inf)
            np.minimum.at(b_new, group, bnd)
            bnd = b_new
        s, v = s[keep], v_new
    h = np.diff(s)
    zero = np.flatnonzero((v[:-1] == 0) & (v[1:] == 0))
    if zero.size:
        k = int(zero[0])
        raise FeedProfileError(f"zero feed over the whole interval [{float(s[k])!r}, {float(s[k + 1])!r}] m: the path never moves")
    u = np.diff(v) / (2.0 * h)

    if block_s is not None:
        # a block boundary between grid nodes becomes a node (v is linear there, so the
        # optimum is unchanged); one within rounding of a node is that node
        inside = block_s[(block_s > s[0]) & (block_s < s[-1])]
        idx = np.searchsorted(s, inside)
        near = np.minimum(np.abs(s[idx] - inside), np.abs(s[idx - 1] - inside))
        new = inside[near > 1e-12 * (s[-1] - s[0])]
        if new.size:
            v_new = np.interp(new, s, v)
            at = np.searchsorted(s, new)
            if bnd is not None:
                bnd = np.insert(bnd, at, np.interp(new, s, bnd))
            s, v = np.insert(s, at, new), np.insert(v, at, v_new)
            h = np.diff(s)
            u = np.diff(v) / (2.0 * h)
    forced = np.zeros(s.size, dtype=bool)
    forced[np.searchsorted(s, forced_s)] = True
    if block_s is not None:
        inside = block_s[(block_s > s[0]) & (block_s < s[-1])]
        idx = np.searchsorted(s, inside)
        forced[np.where(np.abs(s[idx - 1] - inside) < np.abs(s[idx] - inside), idx - 1, idx)] = True
    forced |= v == 0.0
    u_ref = float(np.max(np.abs(u)))
    if u_ref > 0:
        sign = np.where(np.abs(u) <= 1e-9 * u_ref, 0, np.sign(u))
        forced[1:-1] |= sign[:-1] != sign[1:]
        forced[1:-1] |= np.abs(np.diff(u)) > kink_tol * u_ref
    if bnd is not None:
        touch = (bnd > 0) & np.isfinite(bnd) & (v >= (1.0 - touch_tol) * bnd)
        change = np.flatnonzero(touch[1:] != touch[:-1])
        # the first touching node of a run and the last one
        forced[np.where(touch[change + 1], change + 1, change)] = True
    return FitGrid(s=s, v=v, u=u, forced=forced), block_s
