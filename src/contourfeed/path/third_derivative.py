"""The third derivative x''' of the path with respect to arc length, analytic per segment kind.

The tool jerk along a path is ``x' sddd + 3 x'' sd sdd + x''' sd^3``, so a jerk limit needs
x''' besides the x' and x'' every segment gives.

- Line: x''' = 0 (x' is constant).
- Helical arc (also with a linearly varying radius) and quintic blend: both are curves
  ``q(u)`` in a parameter u with arc length ``ds = w du``, ``w = |q'_xyz(u)|``.  With
  ``d/ds = (1/w) d/du``::

      x'   = q' / w
      x''  = q'' / w^2 - q' w_u / w^3
      x''' = (q''' / w^2 - 3 q'' w_u / w^3 - q' w_uu / w^3 + 3 q' w_u^2 / w^4) / w

  with ``w_u = q'.q'' / w`` and ``w_uu = (q''.q'' + q'.q''') / w - (q'.q'')^2 / w^3`` (dot
  products over x, y, z; the rotary components are carried along in q).  For the arc,
  u is the angle phi: ``q' = k e_r + r e_t + p n``, ``q'' = 2 k e_t - r e_r``,
  ``q''' = -3 k e_r - r e_t`` (r = r0 + k phi, p the pitch per rad); the orientation is
  linear in s and has no third derivative.  For the blend, u is the quintic's own parameter;
  for the exact NURBS (G5.2/G5.3) its knot parameter, with the rational curve's q'''
  (:meth:`~contourfeed.path.nurbs.Nurbs.third_derivative`).

Other segment kinds raise :class:`~contourfeed.errors.GeometryError`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from contourfeed.errors import GeometryError, SourceLocation
from contourfeed.path.blend import Blend
from contourfeed.path.nurbs import Nurbs
from contourfeed.path.path import Path
from contourfeed.path.segments import HelicalArc, Line, Segment

FloatArray = NDArray[np.float64]

__all__ = ["curve_third_derivative", "segment_third_derivative", "path_third_derivative"]


def curve_third_derivative(dq: FloatArray, ddq: FloatArray, dddq: FloatArray) -> FloatArray:
    """x''' w.r.t. arc length of a curve q(u) from its u-derivatives (N, 6) each: (N, 6).

    The arc length counts x, y, z only (columns 0..2), as everywhere in :mod:`contourfeed.path`.
    """
    d3 = dq[:, :3]
    w2 = np.einsum("ij,ij->i", d3, d3)
    w = np.sqrt(w2)
    d12 = np.einsum("ij,ij->i", d3, ddq[:, :3])
    d22 = np.einsum("ij,ij->i", ddq[:, :3], ddq[:, :3])
    d13 = np.einsum("ij,ij->i", d3, dddq[:, :3])
    w_u = d12 / w
    w_uu = (d22 + d13) / w - d12**2 / (w2 * w)
    col = lambda a: a[:, None]  # noqa: E731 - broadcast a per-sample scalar over the pose
    return (dddq / col(w2) - 3.0 * ddq * col(w_u / (w2 * w)) - dq * col(w_uu / (w2 * w))
            + 3.0 * dq * col(w_u**2 / (w2 * w2))) / col(w)


def _arc(segment: HelicalArc, s: FloatArray) -> FloatArray:
    _, radius, k, p, e_r, e_t = segment.frame(s + segment.offset)
    n = s.size
    dq, ddq, dddq = (np.zeros((n, 6)) for _ in range(3))
    dq[:, :3] = k * e_r + radius * e_t + p * segment.normal
    ddq[:, :3] = 2.0 * k * e_t - radius * e_r
    dddq[:, :3] = -3.0 * k * e_r - radius * e_t
    out = curve_third_derivative(dq, ddq, dddq)
    out[:, 3:] = 0.0  # orientation linear in s
    return out


def _blend(segment: Blend, s: FloatArray) -> FloatArray:
    u = segment.parameter(s)[:, None]
    c = segment.coefficients  # (6 powers, 6 pose components)
    powers = np.arange(c.shape[0])
    falling = lambda m: np.prod([np.maximum(powers - j, 0) for j in range(m)], axis=0)  # noqa: E731
    dq, ddq, dddq = ((falling(m) * u ** np.maximum(powers - m, 0)) @ c for m in (1, 2, 3))
    return curve_third_derivative(dq, ddq, dddq)


def segment_third_derivative(segment: Segment, s: FloatArray) -> FloatArray:
    """x''' (N, 6) of one segment at local arc length s (N,) (m; rad for rotary-only lines)."""
    s = np.asarray(s, dtype=float).reshape(-1)
    if isinstance(segment, Line):
        return np.zeros((s.size, 6))
    if isinstance(segment, HelicalArc):
        return _arc(segment, s)
    if isinstance(segment, Blend):
        return _blend(segment, s)
    if isinstance(segment, Nurbs):
        return curve_third_derivative(*segment.third_derivative(segment.parameter(s)))
    raise GeometryError(f"jerk limits need x''' of the path; a {segment.kind} segment "
                        f"({type(segment).__name__}, block {segment.block}) does not provide it",
                        location=SourceLocation(segment.info.source, segment.line))


def path_third_derivative(path: Path, s: FloatArray, segment: NDArray[np.int64]) -> FloatArray:
    """x''' (K, 6) at global s (K,), each sample with the geometry of ``segment`` (K,)."""
    s = np.asarray(s, dtype=float).reshape(-1)
    segment = np.asarray(segment, dtype=np.int64).reshape(-1)
    out = np.zeros((s.size, 6))
    order = np.argsort(segment, kind="stable")
    cuts = np.flatnonzero(np.diff(segment[order])) + 1
    for chosen in np.split(order, cuts):
        if chosen.size:
            j = int(segment[chosen[0]])
            out[chosen] = segment_third_derivative(path.segments[j], s[chosen] - path.offsets[j])
    return out
