"""Compiled path terms of the Hexaglide: q, q', q'', m, b, c, g, w and the twist Jacobian's condition.

The same virtual-power model as :meth:`Hexaglide.inverse_dynamics` (the numpy reference,
which the energy and Lagrange checks verify), fused per grid point so that the inverse-dynamics
evaluations of the path reduction share the pose-dependent work (rotation, joints, Jacobian
and its LU factors) and stay in registers: numpy's elementwise passes over (N, 6, 3) arrays
cost about 8 us per grid point, this kernel under 1 us. g = ID(x, 0, 0) needs only the weights,
m = ID(x, 0, x') - g and b = ID(x, x', x'') - g each with the operations of a full evaluation
of one motion in their order (so the terms do not change, to the last bit, with how the
evaluations are fused: the solver and the fit downstream see the same numbers), and the three
wrenches are mapped to the sliders by one solve; the friction terms are written with q', so
every output array is written exactly once. The tests hold it to the numpy reference within
1e-12 (relative)."""

from __future__ import annotations

import numba
import numpy as np

from contourfeed.machines.linalg import _lu_inplace


@numba.njit(cache=True, inline="always", error_model="numpy")
def _cross(a: tuple, b: tuple) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@numba.njit(cache=True, inline="always", error_model="numpy")
def _sign(value: float) -> float:
    """numpy's sign: -1, 0 or +1 (0 at +-0, NaN stays NaN)."""
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    return value if value != value else 0.0


@numba.njit(cache=True, inline="always", error_model="numpy")
def _solve6(lu: np.ndarray, perm: np.ndarray, recip: np.ndarray, rhs: np.ndarray, out: np.ndarray) -> None:
    """:func:`~contourfeed.machines.linalg._lu_solve_columns` for 6 x 6 factors (fixed loop
    bounds, which the compiler unrolls)."""
    for col in range(rhs.shape[1]):
        for i in range(6):
            total = rhs[perm[i], col]
            for j in range(i):
                total -= lu[i, j] * out[j, col]
            out[i, col] = total
        for i in range(5, -1, -1):
            total = out[i, col]
            for j in range(i + 1, 6):
                total -= lu[i, j] * out[j, col]
            out[i, col] = total * recip[i]


@numba.njit(cache=True, inline="always", error_model="numpy")
def _inverse_norm_squared(lu: np.ndarray, recip: np.ndarray, inverse: np.ndarray) -> float:
    """Squared Frobenius norm of A^-1 from the 6 x 6 LU factors of P A: that of (LU)^-1, whose
    columns are A^-1's permuted; the forward pass skips the identity's leading zeros."""
    for col in range(6):
        for i in range(col):
            inverse[i, col] = 0.0
        inverse[col, col] = 1.0
        for i in range(col + 1, 6):
            total = -lu[i, col]
            for j in range(col + 1, i):
                total -= lu[i, j] * inverse[j, col]
            inverse[i, col] = total
    norm = 0.0
    for col in range(6):
        for i in range(5, -1, -1):
            total = inverse[i, col]
            for j in range(i + 1, 6):
                total -= lu[i, j] * inverse[j, col]
            total *= recip[i]
            inverse[i, col] = total
            norm += total * total
    return norm


@numba.njit(cache=True, error_model="numpy")
def hexaglide_path_terms(x, dx, ddx, joints, rails, branches, length, travel_min, travel_max, com, inertia,
                         platform_mass, slider_mass, strut_mass, gravity, viscous, coulomb,
                         q, dq, ddq, m, b, c, g, w, condition, reachable):
    """Fill q, dq, ddq, m, b, c, g, w (N, 6), condition (N,), reachable (N, 6) for N path samples.

    joints (6, 3) and com (3,) are relative to the TCP in the platform frame; travel_min/max
    (6,) may be -inf/inf; viscous and coulomb (6,) are the friction coefficients:
    c = viscous q' and w = coulomb sign(q') (numpy's sign: 0 where q' = 0). Each output row is
    written once. Stops at the first unreachable sample (its row of ``reachable``) or singular
    Jacobian (``condition`` inf); the later rows are then undefined.
    """
    rotation = np.empty((3, 3))
    offsets = np.empty((6, 3))
    struts = np.empty((6, 3))
    inertia_world = np.empty((3, 3))
    lu = np.empty((6, 6))
    perm = np.empty(6, dtype=np.int64)
    recip = np.empty(6)
    inverse = np.empty((6, 6))
    wrench = np.empty((6, 3))
    solved = np.empty((6, 3))
    direct_m = np.empty(6)
    direct_b = np.empty(6)
    third, sixth = strut_mass / 3.0, strut_mass / 6.0
    slider_total = slider_mass + third
    strut_weight = 0.5 * strut_mass * gravity  # vertical load of each strut on each of its ends
    platform_weight = platform_mass * gravity
    for p in range(x.shape[0]):
        sa, ca = np.sin(x[p, 3]), np.cos(x[p, 3])
        sb, cb = np.sin(x[p, 4]), np.cos(x[p, 4])
        sc, cc = np.sin(x[p, 5]), np.cos(x[p, 5])
        rotation[0, 0], rotation[0, 1], rotation[0, 2] = cc * cb, cc * sb * sa - sc * ca, cc * sb * ca + sc * sa
        rotation[1, 0], rotation[1, 1], rotation[1, 2] = sc * cb, sc * sb * sa + cc * ca, sc * sb * ca - cc * sa
        rotation[2, 0], rotation[2, 1], rotation[2, 2] = -sb, cb * sa, cb * ca
        all_ok = True
        for i in range(6):
            for k in range(3):
                offsets[i, k] = rotation[k, 0] * joints[i, 0] + rotation[k, 1] * joints[i, 1] + rotation[k, 2] * joints[i, 2]
            dy = x[p, 1] + offsets[i, 1] - rails[i, 0]
            dz = x[p, 2] + offsets[i, 2] - rails[i, 1]
            radicand = length * length - dy * dy - dz * dz
            ok = radicand > 0.0
            root = np.sqrt(radicand) if ok else 0.0
            slider = x[p, 0] + offsets[i, 0] + branches[i] * root
            ok = ok and slider >= travel_min[i] and slider <= travel_max[i]
            reachable[p, i] = ok
            all_ok = all_ok and ok
            q[p, i] = slider
            struts[i, 0], struts[i, 1], struts[i, 2] = -branches[i] * root, dy, dz
        if not all_ok:
            return
        # LU factors of the transposed twist Jacobian, whose row i is (1, d1, d2, r x d) / d0
        norm = 0.0
        for i in range(6):
            d0, d1, d2 = struts[i, 0], struts[i, 1], struts[i, 2]
            r0, r1, r2 = offsets[i, 0], offsets[i, 1], offsets[i, 2]
            lu[0, i], lu[1, i], lu[2, i] = 1.0, d1 / d0, d2 / d0
            lu[3, i] = (r1 * d2 - r2 * d1) / d0
            lu[4, i] = (r2 * d0 - r0 * d2) / d0
            lu[5, i] = (r0 * d1 - r1 * d0) / d0
            for k in range(6):
                norm += lu[k, i] * lu[k, i]
        if not _lu_inplace(lu, perm, recip):
            condition[p] = np.inf
            return
        # condition number (Frobenius) of the twist Jacobian from the LU factors of its transpose
        condition[p] = np.sqrt(norm * _inverse_norm_squared(lu, recip, inverse))

        # The reduction's three inverse-dynamics evaluations share the pose's work: g (at rest),
        # m + g (velocity 0, acceleration x') and b + g (velocity x', acceleration x''), each
        # with the operations of a full evaluation of that motion in their order (the terms do
        # not change with the fusion); their wrenches are mapped by one three-column solve.
        ad, bd, cd = dx[p, 3], dx[p, 4], dx[p, 5]
        aa, ba, ca_ = ddx[p, 3], ddx[p, 4], ddx[p, 5]
        alpha_m = (cc * cb * ad - sc * bd, sc * cb * ad + cc * bd, -sb * ad + cd)
        omega = alpha_m  # the angular velocity of the b motion is the m motion's acceleration
        alpha = (cc * cb * aa - sc * ba + ad * (-sc * cd * cb - cc * sb * bd) - bd * cc * cd,
                 sc * cb * aa + cc * ba + ad * (cc * cd * cb - sc * sb * bd) - bd * sc * cd,
                 -sb * aa + ca_ - ad * cb * bd)
        fg2 = mg0 = mg1 = 0.0
        fm0 = fm1 = fm2 = mm0 = mm1 = mm2 = 0.0
        fb0 = fb1 = fb2 = mb0 = mb1 = mb2 = 0.0
        for i in range(6):
            r = (offsets[i, 0], offsets[i, 1], offsets[i, 2])
            d0, d1, d2 = struts[i, 0], struts[i, 1], struts[i, 2]
            # g: each strut end carries (0, 0, strut_weight); r x that is (r1, -r0, 0) strut_weight
            fg2 += strut_weight
            mg0, mg1 = mg0 + r[1] * strut_weight, mg1 - r[0] * strut_weight
            # m: joint acceleration x' + alpha_m x r, velocity 0
            t2 = _cross(alpha_m, r)
            e0, e1, e2 = dx[p, 0] + t2[0], dx[p, 1] + t2[1], dx[p, 2] + t2[2]
            rate2 = (d0 * e0 + d1 * e1 + d2 * e2) / d0
            end = (third * e0 + sixth * rate2, third * e1, third * e2 + strut_weight)
            direct_m[i] = slider_total * rate2 + sixth * e0
            t1 = _cross(r, end)
            fm0, fm1, fm2 = fm0 + end[0], fm1 + end[1], fm2 + end[2]
            mm0, mm1, mm2 = mm0 + t1[0], mm1 + t1[1], mm2 + t1[2]
            # b: joint velocity x' + omega x r, acceleration x'' + alpha x r + omega x (omega x r)
            t1 = _cross(omega, r)
            t2 = _cross(alpha, r)
            t3 = _cross(omega, t1)
            v0, v1, v2 = dx[p, 0] + t1[0], dx[p, 1] + t1[1], dx[p, 2] + t1[2]
            e0, e1, e2 = ddx[p, 0] + t2[0] + t3[0], ddx[p, 1] + t2[1] + t3[1], ddx[p, 2] + t2[2] + t3[2]
            rate = (d0 * v0 + d1 * v1 + d2 * v2) / d0
            strut_rate0 = v0 - rate
            square = strut_rate0 * strut_rate0 + v1 * v1 + v2 * v2
            rate2 = (d0 * e0 + d1 * e1 + d2 * e2 + square) / d0
            dq[p, i] = rate
            ddq[p, i] = rate2
            c[p, i] = viscous[i] * rate
            w[p, i] = coulomb[i] * _sign(rate)
            end = (third * e0 + sixth * rate2, third * e1, third * e2 + strut_weight)
            direct_b[i] = slider_total * rate2 + sixth * e0
            t1 = _cross(r, end)
            fb0, fb1, fb2 = fb0 + end[0], fb1 + end[1], fb2 + end[2]
            mb0, mb1, mb2 = mb0 + t1[0], mb1 + t1[1], mb2 + t1[2]
        # platform: d'Alembert force at the centre of mass, moment about the TCP
        rc = (rotation[0, 0] * com[0] + rotation[0, 1] * com[1] + rotation[0, 2] * com[2],
              rotation[1, 0] * com[0] + rotation[1, 1] * com[1] + rotation[1, 2] * com[2],
              rotation[2, 0] * com[0] + rotation[2, 1] * com[1] + rotation[2, 2] * com[2])
        for i in range(3):
            for k in range(3):
                total = 0.0
                for j in range(3):
                    for l in range(3):
                        total += rotation[i, j] * inertia[j, l] * rotation[k, l]
                inertia_world[i, k] = total
        wrench[0, 0], wrench[1, 0], wrench[2, 0] = 0.0, 0.0, fg2 + platform_weight
        wrench[3, 0], wrench[4, 0], wrench[5, 0] = mg0 + rc[1] * platform_weight, mg1 - rc[0] * platform_weight, 0.0
        # m: I alpha_m, no velocity terms
        t1 = _cross(alpha_m, rc)
        end = (platform_mass * (dx[p, 0] + t1[0]), platform_mass * (dx[p, 1] + t1[1]),
               platform_mass * (dx[p, 2] + t1[2]) + platform_weight)
        t1 = _cross(rc, end)
        wrench[0, 1], wrench[1, 1], wrench[2, 1] = fm0 + end[0], fm1 + end[1], fm2 + end[2]
        for k in range(3):
            spin = (inertia_world[k, 0] * alpha_m[0] + inertia_world[k, 1] * alpha_m[1]
                    + inertia_world[k, 2] * alpha_m[2])
            wrench[3 + k, 1] = (mm0, mm1, mm2)[k] + (t1[k] + spin)
        # b: I alpha + omega x (I omega)
        t1 = _cross(alpha, rc)
        t3 = _cross(omega, _cross(omega, rc))
        end = (platform_mass * (ddx[p, 0] + t1[0] + t3[0]), platform_mass * (ddx[p, 1] + t1[1] + t3[1]),
               platform_mass * (ddx[p, 2] + t1[2] + t3[2]) + platform_weight)
        t1 = _cross(rc, end)
        wrench[0, 2], wrench[1, 2], wrench[2, 2] = fb0 + end[0], fb1 + end[1], fb2 + end[2]
        momentum = (inertia_world[0, 0] * omega[0] + inertia_world[0, 1] * omega[1] + inertia_world[0, 2] * omega[2],
                    inertia_world[1, 0] * omega[0] + inertia_world[1, 1] * omega[1] + inertia_world[1, 2] * omega[2],
                    inertia_world[2, 0] * omega[0] + inertia_world[2, 1] * omega[1] + inertia_world[2, 2] * omega[2])
        t2 = _cross(omega, momentum)
        for k in range(3):
            spin = inertia_world[k, 0] * alpha[0] + inertia_world[k, 1] * alpha[1] + inertia_world[k, 2] * alpha[2]
            wrench[3 + k, 2] = (mb0, mb1, mb2)[k] + (t1[k] + spin + t2[k])
        _solve6(lu, perm, recip, wrench, solved)
        for i in range(6):
            gi = solved[i, 0]
            g[p, i] = gi
            m[p, i] = (direct_m[i] + solved[i, 1]) - gi
            b[p, i] = (direct_b[i] + solved[i, 2]) - gi
