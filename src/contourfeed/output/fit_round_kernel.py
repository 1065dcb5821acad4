"""The first round of a part's fit, compiled: what most parts of a long path need, in one call.

:meth:`contourfeed.output.fit._Fitter.fit_part` fits a part in rounds: a weighted, damped
least-squares quintic under P <= v_opt on the dense sample (a small QP), then the exact
P <= v_opt between samples, the limit check on the sample and on points in the gaps next to the
near-active samples; anything found adds rows or points and starts another round. On CAM
programs nearly every part (98 % of the 15 000-block raster's) is done after the first round,
and its cost is numpy's overhead on arrays of a few dozen values, about 0.6 ms per part.

:func:`fit_rounds` is that first round in one compiled function: the same sample, weights,
rows and QP (the Goldfarb-Idnani kernel of :mod:`contourfeed.output.qp_kernel`), the same
end-value pinning, excess search, limit kernel and gap points, and the rounds that add rows:
P <= v_opt between samples, and the sddot bound where a sample breaks a limit (bracketed by
bisection, as ``_Fitter._probe``), the QP resumed from its state as the Python rounds do. It
accepts the part only when these rounds finish it (no excess, no sample over its allowed utilisation, no gap point over
``1 + util_tol`` and its optimum's utilisation there, every gap point's dynamics already
evaluated); otherwise it says so and
the part is fitted by the Python rounds from the start. So a part it accepts keeps every check
of the Python fit. Its numbers are the Python round's up to rounding: the sums here run in
loop order where numpy's matrix products and sums use BLAS and pairwise summation, so the
coefficients may differ in the last bits (measured: durations within 1e-13 relative,
``tests/fit/test_fit_round_kernel.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contourfeed.output.fit_kernels import _horner, interval_excess
from contourfeed.output.limits_kernel import locate_samples, max_utilisation
from contourfeed.output.qp_kernel import OPTIMAL, solve_active_set

#: :func:`fit_rounds` finished the part: the coefficients and the largest utilisation hold.
DONE = 0
#: The part needs the Python rounds, because: the QP (a zero row, not optimal) ...
FALLBACK = 1
#: ... P > v_opt between samples (a row to add) ...
FALLBACK_EXCESS = 2
#: ... a sample above its allowed utilisation (rows to add), or not finite ...
FALLBACK_SAMPLE = 3
#: ... a gap point above 1 + util_tol and the optimum's utilisation there (points to add) ...
FALLBACK_GAP = 4
#: ... or a sample whose dynamics were not evaluated yet.
FALLBACK_UNEVALUATED = 5

_EPS = float(np.finfo(float).eps)
_GAP_FRACTIONS = (0.25, 0.5, 0.75)


@njit(cache=True)
def _pin_end(c, value):  # noqa: ANN001, ANN202
    """``fit._pin_end`` with every coefficient but c0 free (in place)."""
    free = np.arange(1, c.size)
    order = free[np.argsort(np.abs(c[free]), kind="mergesort")]
    for k in order:
        for _ in range(4):
            r = value - _horner(c, 1.0)
            if r == 0.0:
                return
            c[k] += r
        for _ in range(16):
            r = value - _horner(c, 1.0)
            if r == 0.0:
                return
            c[k] = np.nextafter(c[k], np.inf if r > 0 else -np.inf)
    k = order[-1]
    step = np.spacing(abs(value)) if value != 0.0 else np.spacing(abs(c[k]))
    for _ in range(64):
        if value - _horner(c, 1.0) >= 0.0:
            break
        c[k] -= step
        step *= 2.0


@njit(cache=True)
def _utilisation(s, side, grid_s, checker, v, u):  # noqa: ANN001, ANN202
    """Largest utilisation per sample as ``LimitChecker.bind(s, side)(v, u)`` gives it, or an
    empty array when a sample is neither stored nor among the evaluated extra samples
    (``checker``: ``LimitChecker.kernel_view()``)."""
    window_start, window_count, sub_base, sub_sorted, sub_order, extra_s, extra_row, store, extra, limits = checker
    n = s.size
    first = np.zeros(n, dtype=np.int64)
    second = np.empty(n, dtype=np.int64)
    stored = np.empty(n, dtype=np.bool_)
    locate_samples(s, side, grid_s, sub_sorted, sub_order, window_start, window_count, sub_base,
                   first, second, stored)
    out = np.empty(n)
    miss = 0
    for i in range(n):
        if not stored[i]:
            miss += 1
    at = np.empty(n - miss, dtype=np.int64)
    rows = np.empty(miss, dtype=np.int64)
    missed = np.empty(miss, dtype=np.int64)
    ia, im = 0, 0
    for i in range(n):
        if stored[i]:
            at[ia] = i
            ia += 1
            continue
        if extra_s.size == 0:
            return np.empty(0)
        j = np.searchsorted(extra_s, s[i])
        if j >= extra_s.size or extra_s[j] != s[i]:
            return np.empty(0)
        rows[im] = extra_row[j]
        missed[im] = i
        im += 1
    dq, ddq, m, b, g, sign, feed = store
    speed, force, acceleration, viscous, coulomb = limits
    part = np.empty(at.size)
    max_utilisation(first[at], second[at], v[at], u[at], dq, ddq, m, b, g, sign, feed, speed, force, acceleration,
                    viscous, coulomb, part)
    out[at] = part
    if miss:
        dq, ddq, m, b, g, sign, feed = extra
        part = np.empty(miss)
        max_utilisation(rows, np.full(miss, -1, dtype=np.int64), v[missed], u[missed], dq, ddq, m, b, g, sign, feed,
                        speed, force, acceleration, viscous, coulomb, part)
        out[missed] = part
    return out


@njit(cache=True)
def _normalise_row(G, h, m, bound):  # noqa: ANN001, ANN202
    """Row m of G (unnormalised) with right-hand side ``bound``, normalised as
    ``DualActiveSetQP.add`` does; False for a zero row (the Python rounds handle it)."""
    norm = 0.0
    for j in range(G.shape[1]):
        norm += G[m, j] * G[m, j]
    norm = math.sqrt(norm)
    if not norm > 0.0:
        return False
    for j in range(G.shape[1]):
        G[m, j] /= norm
    h[m] = bound / norm
    return True


@njit(cache=True)
def _probe(s, side, P, u_cur, v_opt, u_opt, allowed, util_tol, grid_s, checker):  # noqa: ANN001, ANN202
    """``_Fitter._probe``: rows (2, K) of the sign and the admissible sddot bound at the K
    samples, bracketed by bisection between a known good sddot and the current (bad) one;
    empty where no good one is known (or a sample is not evaluated)."""
    k = s.size
    u_good = np.empty(k)
    for i in range(k):
        if v_opt[i] > 0:
            u_good[i] = min(max(P[i] / v_opt[i], 0.0), 1.0) * u_opt[i]
        else:
            u_good[i] = 0.0
    limit = allowed + 0.5 * util_tol
    util = _utilisation(s, side, grid_s, checker, P, u_good)
    if util.size == 0 or not np.all(np.isfinite(util)):
        return np.empty((0, 0))
    ok = util <= limit
    if not np.all(ok):
        zero = np.zeros(k)
        util0 = _utilisation(s, side, grid_s, checker, P, zero)
        if not np.all(np.isfinite(util0)):
            return np.empty((0, 0))
        for i in range(k):
            if not ok[i]:
                if not util0[i] <= limit[i]:
                    return np.empty((0, 0))
                u_good[i] = 0.0
    lo, hi = u_good.copy(), u_cur.copy()
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        util = _utilisation(s, side, grid_s, checker, P, mid)
        if not np.all(np.isfinite(util)):
            return np.empty((0, 0))
        for i in range(k):
            if util[i] <= limit[i]:
                lo[i] = mid[i]
            else:
                hi[i] = mid[i]
    out = np.empty((2, k))
    for i in range(k):
        out[0, i] = 1.0 if u_cur[i] > u_good[i] else -1.0
        out[1, i] = lo[i]
    return out


@njit(cache=True)
def _dense_sample(i0, i1, s, v, u, sub_s, sub_v, node_right, node_left, sub_allowed):  # noqa: ANN001, ANN202
    """``_Fitter._samples`` and the optimum's sddot there: s, v_opt, u_opt and the allowed
    utilisation (size,) each, the part's nodes first, then the sub-samples interval by interval."""
    ns = sub_s.shape[1]
    n_nodes, n_int = i1 - i0 + 1, i1 - i0
    size = n_nodes + n_int * ns
    s_d = np.empty(size)
    v_d = np.empty(size)
    allowed = np.empty(size)
    u_opt = np.empty(size)
    for k in range(n_nodes):
        s_d[k] = s[i0 + k]
        v_d[k] = v[i0 + k]
        u_opt[k] = u[min(i0 + k, i1 - 1)]  # a node with the interval to its right
        allowed[k] = 1.0
    for k in range(n_int):
        allowed[k] = node_right[i0 + k]
    for k in range(n_int):
        allowed[k + 1] = max(allowed[k + 1], node_left[i0 + k])
    for k in range(n_int):
        for j in range(ns):
            at = n_nodes + k * ns + j
            s_d[at] = sub_s[i0 + k, j]
            v_d[at] = sub_v[i0 + k, j]
            u_opt[at] = u[i0 + k]
            allowed[at] = sub_allowed[i0 + k, j]
    return s_d, v_d, u_opt, allowed


@njit(cache=True)
def _basis(sig, bubble):  # noqa: ANN001, ANN202
    """The bubble basis at sig (size,): (size, 4), ``fit._phi``."""
    nb, degree = bubble.shape[0], bubble.shape[1] - 1
    phi = np.zeros((sig.size, nb))
    for i in range(sig.size):
        x = sig[i]
        power = 1.0
        for d in range(degree + 1):
            for j in range(nb):
                phi[i, j] += power * bubble[j, d]
            power *= x
    return phi


@njit(cache=True)
def _normal_equations(phi, lin, target, u_opt, n_nodes, L, vs, damping):  # noqa: ANN001, ANN202
    """The damped, weighted normal equations (H (4, 4), f (4,)) of ``_Fitter.fit_part``: weights
    on the sub-samples, growing where the feed is low (dt ~ v^-3/2 dv) and where it changes fast."""
    size, nb = phi.shape
    w = np.zeros(size)
    total = 0.0
    for i in range(n_nodes, size):
        low = max(target[i], 1e-3) ** -1.5
        fast = 1.0 + 2.0 * abs(u_opt[i]) * L / vs
        w[i] = low * fast
        total += w[i]
    w /= total
    H = np.zeros((nb, nb))
    f = np.zeros(nb)
    for i in range(size):
        if w[i] == 0.0:
            continue
        r = lin[i] - target[i]
        for j in range(nb):
            wj = phi[i, j] * w[i]
            f[j] += wj * r
            for k in range(nb):
                H[j, k] += wj * phi[i, k]
    trace = 0.0
    for j in range(nb):
        trace += H[j, j]
    for j in range(nb):
        H[j, j] += damping * trace / nb + 1e-14
    return H, f


@njit(cache=True)
def fit_rounds(i0, i1, v0, s, v, u, sub_s, sub_v, node_right, node_left, sub_allowed, bubble,
               damping, min_fraction, util_tol, max_rounds, checker):  # noqa: ANN001, ANN201
    """The rounds of ``_Fitter.fit_part(i0, i1, v0)`` that add rows only (see the module notes).

    Parameters
    ----------
    i0, i1 : int
        First and last grid node of the part (i1 - i0 >= 2).
    v0 : float
        Squared feed the part starts with (m/s)^2.
    s, v : ndarray (N+1,); u : ndarray (N,)
        The grid, its squared feed and sddot.
    sub_s, sub_v, sub_allowed : ndarray (N, ns)
        The dense samples, the optimum's squared feed and allowed utilisation there.
    node_right, node_left : ndarray (N,)
        Allowed utilisation of node k with interval k and of node k+1 with interval k.
    bubble : ndarray (4, 6)
        ``fit._BUBBLE``.
    damping, min_fraction, util_tol : float; max_rounds : int
        :class:`contourfeed.output.fit.FitOptions`.
    checker : tuple
        ``LimitChecker.kernel_view()``: the stored terms, the samples evaluated on demand and
        the machine's limits.

    Returns
    -------
    status : int
        :data:`DONE`, else why not (:data:`FALLBACK` ... :data:`FALLBACK_UNEVALUATED`).
    c : ndarray (6,)
        The coefficients (with DONE).
    util_max : float
        The largest utilisation on the sample (with DONE).
    """
    ns = sub_s.shape[1]
    degree = bubble.shape[1] - 1
    nb = bubble.shape[0]
    c = np.zeros(degree + 1)
    a, L = s[i0], s[i1] - s[i0]
    b_end = s[i1]
    v1 = v[i1]
    n_nodes = i1 - i0 + 1
    n_int = i1 - i0
    size = n_nodes + n_int * ns
    vs = v[i0]
    for k in range(i0, i1 + 1):
        if v[k] > vs:
            vs = v[k]
    vs = max(vs, 1e-300)
    s_d, v_d, u_opt, allowed = _dense_sample(i0, i1, s, v, u, sub_s, sub_v, node_right, node_left, sub_allowed)
    sig = (s_d - a) / L
    sig[0], sig[n_int] = 0.0, 1.0
    # least squares in the bubble basis around the linear part
    dlin = (v1 - v0) / vs
    phi = _basis(sig, bubble)
    lin = (v0 * (1 - sig) + v1 * sig) / vs
    target = v_d / vs
    H, f = _normal_equations(phi, lin, target, u_opt, n_nodes, L, vs, damping)
    # the QP state as DualActiveSetQP builds it
    for j in range(nb):
        if not H[j, j] > 0.0:
            return FALLBACK, c, 0.0
    chol = np.linalg.cholesky(H)
    Linv = np.linalg.inv(chol)
    J = np.ascontiguousarray(Linv.T)
    norm2 = 0.0
    for j in range(nb):
        for k in range(nb):
            norm2 += Linv[j, k] * Linv[j, k]
    dependent = 10.0 * nb * _EPS * math.sqrt(norm2)
    y = -(J @ (J.T @ f))
    interior = 0
    for i in range(size):
        if sig[i] > 0 and sig[i] < 1:
            interior += 1
    # the rows, with room for the rows P <= v_opt between samples that the rounds add
    capacity = 4 * interior + 8 * n_int + 32
    G = np.empty((capacity, nb))
    h = np.empty(capacity)
    row = 0
    for i in range(size):
        if not (sig[i] > 0 and sig[i] < 1):
            continue
        norm = 0.0
        for j in range(nb):
            norm += phi[i, j] * phi[i, j]
        norm = math.sqrt(norm)
        if not norm > 0.0:
            return FALLBACK, c, 0.0
        for j in range(nb):
            G[row, j] = phi[i, j] / norm
            G[row + interior, j] = -phi[i, j] / norm
        h[row] = (target[i] - lin[i] - 1e-12) / norm
        h[row + interior] = (lin[i] - min_fraction * target[i]) / norm
        row += 1
    m = 2 * interior
    R = np.zeros((nb, nb))
    Rinv = np.zeros((nb, nb))
    active = np.zeros(nb, dtype=np.int64)
    on = np.zeros(capacity, dtype=np.bool_)
    lam = np.zeros(nb)
    q = 0
    sub = np.ascontiguousarray(sig[n_nodes:].reshape(n_int, ns))
    sig_nodes = np.ascontiguousarray(sig[:n_nodes])
    v_nodes = np.ascontiguousarray(v[i0:i1 + 1])
    side = np.zeros(size, dtype=np.int64)
    for i in range(size):
        if s_d[i] == a:
            side[i] = 1
        elif s_d[i] == b_end:
            side[i] = -1
    dc = np.empty(degree)
    P = np.empty(size)
    u_fit = np.empty(size)
    util = np.empty(0)
    finished = False
    for _ in range(max_rounds):
        status, _, q = solve_active_set(y, G[:m], h[:m], J, R, Rinv, active, on[:m], lam, q, 1e-12, 500, dependent)
        if status != OPTIMAL:
            return FALLBACK, c, 0.0
        for d in range(degree + 1):
            term = 0.0
            for j in range(nb):
                term += bubble[j, d] * y[j]
            base = v0 / vs if d == 0 else dlin if d == 1 else 0.0
            c[d] = vs * (base + term)
        c[0] = v0
        _pin_end(c, v1)
        # exact P <= v_opt between samples: where it is broken, a row there and another round
        excess = interval_excess(c, sub, sig_nodes, v_nodes, vs)
        if excess.size:
            if m + excess.size > capacity:
                return FALLBACK_EXCESS, c, 0.0
            for x in excess:
                k = np.searchsorted(sig_nodes, x, side="right") - 1
                k = min(max(k, 0), n_int - 1)
                v_e = ((v_nodes[k + 1] - v_nodes[k]) / (sig_nodes[k + 1] - sig_nodes[k]) * (x - sig_nodes[k])
                       + v_nodes[k]) / vs
                lin_e = (v0 * (1 - x) + v1 * x) / vs
                power = 1.0
                for j in range(nb):
                    G[m, j] = 0.0
                for d in range(degree + 1):
                    for j in range(nb):
                        G[m, j] += power * bubble[j, d]
                    power *= x
                if not _normalise_row(G, h, m, v_e - lin_e - 1e-12):
                    return FALLBACK_EXCESS, c, 0.0
                m += 1
            continue
        # the limits on the sample: where broken, sddot rows from the admissible bound there
        for d in range(degree):
            dc[d] = c[d + 1] * float(d + 1)
        for i in range(size):
            P[i] = _horner(c, sig[i])
            u_fit[i] = _horner(dc, sig[i]) / (2 * L)
        util = _utilisation(s_d, side, s, checker, P, u_fit)
        if util.size == 0:
            return FALLBACK_UNEVALUATED, c, 0.0
        n_bad = 0
        for i in range(size):
            if not math.isfinite(util[i]):
                return FALLBACK_SAMPLE, c, 0.0
            if util[i] > allowed[i] + util_tol:
                n_bad += 1
        if n_bad == 0:
            finished = True
            break
        if m + n_bad > capacity:
            return FALLBACK_SAMPLE, c, 0.0
        bad = np.empty(n_bad, dtype=np.int64)
        at = 0
        for i in range(size):
            if util[i] > allowed[i] + util_tol:
                bad[at] = i
                at += 1
        probed = _probe(s_d[bad], side[bad], P[bad], u_fit[bad], v_d[bad], u_opt[bad], allowed[bad], util_tol, s, checker)
        if probed.size == 0:
            return FALLBACK_SAMPLE, c, 0.0
        for r in range(n_bad):
            sign, bound = probed[0, r], probed[1, r]
            x = sig[bad[r]]
            power = 1.0
            for j in range(nb):
                G[m, j] = 0.0
            for d in range(degree):  # dphi: the bubble basis' derivative
                for j in range(nb):
                    G[m, j] += power * (bubble[j, d + 1] * float(d + 1))
                power *= x
            for j in range(nb):
                G[m, j] *= sign
            if not _normalise_row(G, h, m, sign * (2 * L * bound / vs - dlin)):
                return FALLBACK_SAMPLE, c, 0.0
            m += 1
    if not finished:
        return FALLBACK, c, 0.0
    util_max = -np.inf
    for i in range(size):
        util_max = max(util_max, util[i])
    return _gap_check(c, dc, sig, util, allowed, i0, i1, s, v, u, util_tol, checker), c, util_max


@njit(cache=True)
def _gap_check(c, dc, sig, util, allowed, i0, i1, s, v, u, util_tol, checker):  # noqa: ANN001, ANN202
    """``_Fitter._gap_points`` when it finds nothing to add: 3 points in each gap next to a
    near-active sample (utilisation above its allowed one - 1e-3), none above 1 + util_tol or,
    where one is, above the optimum's own utilisation there (at least 1). DONE, or why not."""
    size = sig.size
    a, L, b_end = s[i0], s[i1] - s[i0], s[i1]
    order = np.argsort(sig, kind="mergesort")
    ss = sig[order]
    mark = np.zeros(size + 1, dtype=np.bool_)
    for k in range(size):
        if util[order[k]] > allowed[order[k]] - 1e-3:
            mark[k] = True
            mark[k + 1] = True
    count = 0
    for k in range(size - 1):
        if mark[k + 1] and ss[k + 1] > ss[k]:
            count += 1
    if count == 0:
        return DONE
    gs = np.empty(3 * count)
    at = 0
    for k in range(size - 1):
        if mark[k + 1] and ss[k + 1] > ss[k]:
            for q in range(3):
                gs[at] = ss[k] + (ss[k + 1] - ss[k]) * _GAP_FRACTIONS[q]
                at += 1
    s_gap = a + gs * L
    P_gap = np.empty(gs.size)
    u_gap = np.empty(gs.size)
    side_gap = np.zeros(gs.size, dtype=np.int64)
    for i in range(gs.size):
        P_gap[i] = _horner(c, gs[i])
        u_gap[i] = _horner(dc, gs[i]) / (2 * L)
        if s_gap[i] == a:
            side_gap[i] = 1
        elif s_gap[i] == b_end:
            side_gap[i] = -1
    util_gap = _utilisation(s_gap, side_gap, s, checker, P_gap, u_gap)
    if util_gap.size == 0:
        return FALLBACK_UNEVALUATED
    over = 0
    for i in range(gs.size):
        if not math.isfinite(util_gap[i]):
            return FALLBACK_SAMPLE
        if util_gap[i] > 1.0 + util_tol:
            over += 1
    if over == 0:
        return DONE
    # where the fit goes above 1 + util_tol, the optimum's own utilisation there is allowed
    # (at least 1): the optimum's squared feed interpolated as np.interp does, its sddot
    s_over = np.empty(over)
    v_over = np.empty(over)
    u_over = np.empty(over)
    side_over = np.zeros(over, dtype=np.int64)
    fit_over = np.empty(over)
    at = 0
    for i in range(gs.size):
        if not util_gap[i] > 1.0 + util_tol:
            continue
        x = s_gap[i]
        s_over[at], fit_over[at], side_over[at] = x, util_gap[i], side_gap[i]
        k = np.searchsorted(s[i0:i1 + 1], x, side="right") - 1 + i0
        k = min(max(k, i0), i1 - 1)
        u_over[at] = u[k]
        if x >= s[i1]:
            v_over[at] = v[i1]
        elif x <= s[i0]:
            v_over[at] = v[i0]
        else:
            slope = (v[k + 1] - v[k]) / (s[k + 1] - s[k])
            v_over[at] = slope * (x - s[k]) + v[k]
        at += 1
    optimum = _utilisation(s_over, side_over, s, checker, v_over, u_over)
    if optimum.size == 0:
        return FALLBACK_UNEVALUATED
    for i in range(over):
        if not math.isfinite(optimum[i]):
            return FALLBACK_SAMPLE
        if fit_over[i] > max(optimum[i], 1.0) + util_tol:
            return FALLBACK_GAP
    return DONE
