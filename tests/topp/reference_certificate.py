"""The per-constraint certificate in numpy as it was before it was compiled (issue 16), kept as
the reference of ``contourfeed.topp.kernels.certificate``. Not to be imported by the package."""

from __future__ import annotations

import numpy as np


def _parabola_extremes(qa, qb, w1, w2):  # noqa: ANN001, ANN202
    """min and max of qa w^2 + qb w over [w1, w2] (w2 may be +inf), elementwise."""
    with np.errstate(invalid="ignore", over="ignore"):
        f1 = qa * w1 * w1 + qb * w1
        finite = np.isfinite(w2)
        w2f = np.where(finite, w2, 0.0)
        f2 = np.where(finite, qa * w2f * w2f + qb * w2f,
                      np.where(qa > 0, np.inf, np.where(qa < 0, -np.inf,
                                                        np.sign(qb) * np.inf)))
        vert = np.where(qa != 0.0, -qb / np.where(qa != 0.0, 2.0 * qa, 1.0), -1.0)
        inside = (vert > w1) & (vert < w2)
        fv = np.where(inside, qa * vert * vert + qb * vert, np.nan)
    lo = np.fmin(np.minimum(f1, f2), fv)
    hi = np.fmax(np.maximum(f1, f2), fv)
    return lo, hi


def uncertified_intervals(al, be, cs, ga, end, v, klo, khi, intervals=None):  # noqa: ANN001, ANN201
    """``viscous_sets.uncertified_intervals`` in numpy (see there)."""
    k = np.arange(al.shape[0]) if intervals is None else np.asarray(intervals)
    if k.size == 0:
        return np.zeros(0, bool)
    al, be, cs, ga = al[k], be[k], cs[k], ga[k]
    e1 = (end == 1)[None, :]
    c0 = np.where(e1, 0.0, cs)
    c1 = np.where(e1, cs, 0.0)
    with np.errstate(invalid="ignore"):
        sv0 = np.sqrt(np.maximum(v[k], 0.0))[:, None]
        sv1 = np.sqrt(np.maximum(v[k + 1], 0.0))[:, None]
        slo = np.sqrt(np.maximum(np.minimum(klo[k], v[k]), 0.0))[:, None]
        shi = np.sqrt(np.maximum(khi[k + 1], v[k + 1]))[:, None]
    f_v = al * sv0 * sv0 + c0 * sv0
    h_v = be * sv1 * sv1 + c1 * sv1
    f_min, _ = _parabola_extremes(al, c0, np.broadcast_to(slo, al.shape), np.broadcast_to(sv0, al.shape))
    _, h_max = _parabola_extremes(be, c1, np.broadcast_to(sv1, al.shape), np.broadcast_to(shi, al.shape))
    with np.errstate(invalid="ignore"):
        tol = 1e-12 * (np.abs(f_v) + np.abs(h_v) + np.where(np.isfinite(ga), np.abs(ga), 0.0)) + 1e-300
        ok = ((f_v <= f_min + tol) | (h_max <= h_v + tol) | (f_v + h_max <= ga + tol)
              | ~(ga < np.inf))
    return ~np.all(ok, axis=1)


def linear_relaxation_arrays(rows, v, top=None):  # noqa: ANN001, ANN201
    """The arrays (a, b, c, d, lower, upper) of ``solver._linear_relaxation`` in numpy."""
    pair = lambda x: np.maximum(np.stack([x[:-1], x[1:]], axis=1), 0.0)[:, :, None]  # noqa: E731
    x0 = np.maximum(pair(v), max(float(np.max(v)), 1.0) * 1e-12)
    slope, offset = 0.5 / np.sqrt(x0), 0.5 * np.sqrt(x0)
    if top is None:
        chord = np.zeros_like(x0)
    else:
        with np.errstate(divide="ignore"):
            x1 = pair(top)
            chord = np.where((x1 > 0) & np.isfinite(x1), 1.0 / np.sqrt(np.where(x1 > 0, x1, 1.0)), 0.0)
    c = rows.c
    tangent_up, tangent_lo = c < 0.0, c > 0.0
    no_c = np.zeros_like(c)
    b_up = rows.b + np.where(tangent_up, c * slope, c * chord)
    d_up = rows.d + np.where(tangent_up, c * offset, 0.0)
    b_lo = rows.b + np.where(tangent_lo, c * slope, c * chord)
    d_lo = rows.d + np.where(tangent_lo, c * offset, 0.0)
    inf = np.full_like(c, np.inf)
    cat = lambda x, y: np.concatenate([x, y], axis=2)  # noqa: E731
    return (cat(rows.a, rows.a), cat(b_up, b_lo), cat(no_c, no_c), cat(d_up, d_lo),
            cat(-inf, rows.lower), cat(rows.upper, inf))
