"""Reference for the third-order feed problem: sequential convex programming with cvxpy + Clarabel.

Each step solves the convex problem with the *true* time objective
``sum 2 h_k inv_pos(sqrt(v_k) + sqrt(v_k+1))`` (no linearisation), the second-order rows
(``c sqrt(v)`` kept exact where it is convex in the row's sense, the tangent at the iterate
where it is concave), and every product row ``|sqrt(v_p) L(v)| <= J`` as
``|L(v)| <= J (1.5 - 0.5 v_p / v0_p) / sqrt(v0_p)`` (the tangent of the convex J / sqrt(v)
at the iterate: conservative), on the trust region ``|v - v0| <= rho v0``.  Only rows
without the linear part M (tool jerk; force rate without viscous friction) are supported.
Several starts: the second-order optimum scaled by the largest feasible factor and by
smaller factors.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import scipy.sparse as sparse

from contourfeed.topp import BoundaryConditions, ConstraintRows
from contourfeed.topp.third_order import check_feasible, profile_time
from contourfeed.topp.third_order_rows import ProductRows


#: Relative margin on every bound (Clarabel's solutions keep rows to about 1e-8).
MARGIN = 1e-7


def _scaled_start(s, v2, rows, product, cap, factor):
    lo, hi = 1e-4, 1.0
    ok = lambda lam: check_feasible(s, lam * lam * v2, rows, product, cap)[0]  # noqa: E731
    if ok(hi):
        return v2 * factor**2
    for _ in range(60):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return (lo * factor) ** 2 * v2


def scp_solve(s: np.ndarray, rows: ConstraintRows, product: ProductRows, boundary: BoundaryConditions,
              v_start: np.ndarray, *, rho: float = 0.5, iterations: int = 200, tol: float = 1e-9,
              jerk_start: np.ndarray | None = None) -> np.ndarray:
    """One SCP run from a feasible v_start (N+1,); returns the final v.

    ``jerk_start``: intervals timed as the jerk-limited start (``3 h / (a^2 + a b + b^2)``,
    a, b = v^(1/4), as :func:`contourfeed.topp.third_order.profile_time`), default none."""
    power = np.zeros(s.size - 1, bool)
    if jerk_start is not None:
        power[jerk_start] = True
    timed = lambda v: profile_time(s, v, np.flatnonzero(power))  # noqa: E731
    assert not np.any(product.M), "the reference supports rows without M only"
    n1 = s.size
    h = np.diff(s)
    cap = boundary.caps(n1)
    cap[0], cap[-1] = boundary.sd_start**2, boundary.sd_end**2
    free = np.ones(n1, bool)
    free[[0, -1]] = False
    free &= cap > 0
    v0 = v_start.copy()
    t0 = timed(v0)[-1]
    idx = np.flatnonzero(free)
    embed = sparse.csr_matrix((np.ones(idx.size), (idx, np.arange(idx.size))), shape=(n1, idx.size))
    x = cp.Variable(idx.size)
    for _ in range(iterations):
        r = rho * v0
        lo = np.where(free, np.maximum(v0 - r, 0), v0)
        hi = np.where(free, np.minimum(v0 + r, cap), v0)
        # scaled variable x = v / v0 (1 at fixed points): Clarabel fails on the raw v (1e-12 .. 1)
        # (free points only: a fixed point is a constant, an empty cone would stall Clarabel)
        sc = np.where(v0 > 0, v0, 1.0)[idx]
        fixed = np.where(free, 0.0, v0)
        v = embed @ cp.multiply(sc, x) + fixed
        root = embed @ cp.multiply(np.sqrt(sc), cp.sqrt(x)) + np.sqrt(fixed)
        # each interval's time relative to its time at v0 (terms of size 1 for Clarabel)
        pair = np.sqrt(v0[:-1]) + np.sqrt(v0[1:])
        lin = np.flatnonzero(~power)
        objective = cp.sum(cp.multiply(2 * h[lin] / pair[lin],
                                       cp.inv_pos(cp.multiply(1 / pair[lin], root[lin] + root[lin + 1]))))
        # on the variable itself (slices of the embedded expression make cvxpy's compile slow)
        pos = np.full(n1, -1)
        pos[idx] = np.arange(idx.size)
        sc_all = np.where(free, np.where(v0 > 0, v0, 1.0), 0.0)

        def quarter(k: int):
            """v_k^(1/4) / sc_k^(1/4) ... as (scale, expression or constant)."""
            if pos[k] < 0:
                return v0[k] ** 0.25, 1.0
            return sc_all[k] ** 0.25, x[pos[k]]

        for k in np.flatnonzero(power):
            (ca, xa), (cb, xb) = quarter(k), quarter(k + 1)
            ra = ca**2 * (cp.sqrt(xa) if pos[k] >= 0 else 1.0)
            rb = cb**2 * (cp.sqrt(xb) if pos[k + 1] >= 0 else 1.0)
            # (v_k v_k+1)^(1/4), concave; 0 next to a rest point
            if v0[k] > 0 and v0[k + 1] > 0:
                if pos[k] >= 0 and pos[k + 1] >= 0:
                    cross = ca * cb * cp.sqrt(cp.geo_mean(cp.hstack([xa, xb])))
                else:
                    cross = ca * cb * cp.power(xa if pos[k] >= 0 else xb, 0.25)
            else:
                cross = 0.0
            size = pair[k] + (v0[k] * v0[k + 1]) ** 0.25
            objective += 3 * h[k] / size * cp.inv_pos((ra + rb + cross) / size)
        cons = [x >= lo[idx] / sc, x <= hi[idx] / sc]
        u = cp.multiply(v[1:] - v[:-1], 1 / (2 * h))
        for end in (0, 1):
            ve = v[:-1] if end == 0 else v[1:]
            v0e = v0[:-1] if end == 0 else v0[1:]
            for k in range(rows.n_rows):
                a, b, c, d = (getattr(rows, x)[:, end, k] for x in "abcd")
                up, low = rows.upper[:, end, k], rows.lower[:, end, k]
                lin = cp.multiply(a, u) + cp.multiply(b, ve) + d
                tangent = np.sqrt(np.maximum(v0e, 1e-300)) + (ve - v0e) / (2 * np.sqrt(np.maximum(v0e, 1e-300)))
                if np.any(c):
                    plus, minus = np.maximum(c, 0), np.minimum(c, 0)
                    re = root[:-1] if end == 0 else root[1:]
                    upper_expr = lin + cp.multiply(plus, tangent) + cp.multiply(minus, re)
                    lower_expr = lin + cp.multiply(plus, re) + cp.multiply(minus, tangent)
                else:
                    upper_expr = lower_expr = lin
                fu, fl = np.isfinite(up), np.isfinite(low)
                # a margin of MARGIN of the bound: Clarabel holds rows to its tolerance only
                # rows divided by their bound's size (1 where it is 0)
                if fu.any():
                    w = 1 / np.where(up[fu] != 0, np.abs(up[fu]), 1.0)
                    cons.append(cp.multiply(w, upper_expr[np.flatnonzero(fu)]) <= w * up[fu] - MARGIN)
                if fl.any():
                    w = 1 / np.where(low[fl] != 0, np.abs(low[fl]), 1.0)
                    cons.append(cp.multiply(w, lower_expr[np.flatnonzero(fl)]) >= w * low[fl] + MARGIN)
        if product.size:
            p = product.p
            keep = v0[p] > 0
            pk, ck = p[keep], product.cols[keep]
            Lv = cp.sum(cp.multiply(product.L[keep], cp.hstack([cp.reshape(v[ck[:, j]], (keep.sum(), 1), order="C")
                                                              for j in range(3)])), axis=1) + product.l0[keep]
            w = np.sqrt(v0[pk]) / product.limit[keep]  # rows of size 1
            bound = 1.5 - 0.5 * cp.multiply(v[pk], 1 / v0[pk]) - MARGIN
            cons += [cp.multiply(w, Lv) <= bound, -cp.multiply(w, Lv) <= bound]
        problem = cp.Problem(cp.Minimize(objective), cons)
        try:
            problem.solve(solver=cp.CLARABEL)
        except cp.SolverError as error:  # noqa: F841
            rho *= 0.25
            continue
        if x.value is None or problem.status not in ("optimal", "optimal_inaccurate"):
            rho *= 0.25
            continue
        cand = np.clip(embed @ (sc * x.value) + fixed, lo, hi)
        t1 = timed(cand)[-1]
        if check_feasible(s, cand, rows, product, cap)[0] and t1 < t0:
            done = t0 - t1 < tol * t1
            v0, t0 = cand, t1
            if done:
                break
        else:
            # Clarabel's solution may break a row by its tolerance: pull it towards the feasible iterate
            for theta in (0.999, 0.99, 0.9):
                trial = v0 + theta * (cand - v0)
                if check_feasible(s, trial, rows, product, cap)[0] and timed(trial)[-1] < t0:
                    t_new = timed(trial)[-1]
                    done = t0 - t_new < tol * t_new
                    v0, t0 = trial, t_new
                    break
            else:
                rho *= 0.25
                if rho < 1e-6:
                    break
    return v0


def scp_best(s, rows, product, boundary, second_order_v, factors=(1.0, 0.7, 0.4), **kw):
    """The best of several SCP runs (starts: the scaled-down second-order optimum, times factors;
    ``kw`` to :func:`scp_solve`)."""
    cap = boundary.caps(s.size)
    best = None
    for f in factors:
        start = _scaled_start(s, second_order_v, rows, product, cap, f)
        v = scp_solve(s, rows, product, boundary, start, **kw)
        t = profile_time(s, v, kw.get("jerk_start"))[-1]
        if best is None or t < best[0]:
            best = (t, v)
    return best
