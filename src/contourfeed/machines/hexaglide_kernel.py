"""Compiled path terms of the Hexaglide: g, m, b, q, q', q'' and the twist Jacobian's condition.

The same virtual-power model as :meth:`Hexaglide.inverse_dynamics` (the numpy reference,
which the energy and Lagrange checks verify), fused per grid point so that the three
inverse-dynamics evaluations of the path reduction share the pose-dependent work (rotation,
joints, Jacobian and its LU factors) and stay in registers: numpy's elementwise passes over
(N, 6, 3) arrays cost about 8 us per grid point, this kernel well under 1 us. The tests hold
it to the numpy reference within 1e-12 (relative).
"""

from __future__ import annotations

import numba
import numpy as np

from contourfeed.machines.linalg import _lu_inplace, _lu_solve_columns


@numba.njit(cache=True, inline="always", error_model="numpy")
def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@numba.njit(cache=True, error_model="numpy")
def _motion(v, rates, acc, accels, trig, offsets, struts, rotation_com, inertia_world, lu, perm, recip,
            strut_mass, slider_mass, platform_mass, gravity, tau, qd, qdd, scratch, wrench, solved):
    """Slider forces (friction off) for one pose and one motion; fills tau, qd, qdd (6,)."""
    sb, cb, sc, cc = trig[0], trig[1], trig[2], trig[3]
    ad, bd, cd = rates[0], rates[1], rates[2]
    omega = scratch[0]
    alpha = scratch[1]
    omega[0] = cc * cb * ad - sc * bd
    omega[1] = sc * cb * ad + cc * bd
    omega[2] = -sb * ad + cd
    alpha[0] = cc * cb * accels[0] - sc * accels[1] + ad * (-sc * cd * cb - cc * sb * bd) - bd * cc * cd
    alpha[1] = sc * cb * accels[0] + cc * accels[1] + ad * (cc * cd * cb - sc * sb * bd) - bd * sc * cd
    alpha[2] = -sb * accels[0] + accels[2] - ad * cb * bd
    t1, t2, t3, vel, accel, end = scratch[2], scratch[3], scratch[4], scratch[5], scratch[6], scratch[7]
    force = scratch[8]
    moment = scratch[9]
    for k in range(3):
        force[k] = 0.0
        moment[k] = 0.0
    third, sixth = strut_mass / 3.0, strut_mass / 6.0
    for i in range(6):
        r = offsets[i]
        d = struts[i]
        _cross(omega, r, t1)
        _cross(alpha, r, t2)
        _cross(omega, t1, t3)
        for k in range(3):
            vel[k] = v[k] + t1[k]
            accel[k] = acc[k] + t2[k] + t3[k]
        rate = (d[0] * vel[0] + d[1] * vel[1] + d[2] * vel[2]) / d[0]
        strut_rate0 = vel[0] - rate
        square = strut_rate0 * strut_rate0 + vel[1] * vel[1] + vel[2] * vel[2]
        rate2 = (d[0] * accel[0] + d[1] * accel[1] + d[2] * accel[2] + square) / d[0]
        qd[i] = rate
        qdd[i] = rate2
        end[0] = third * accel[0] + sixth * rate2
        end[1] = third * accel[1]
        end[2] = third * accel[2] + 0.5 * strut_mass * gravity
        tau[i] = (slider_mass + third) * rate2 + sixth * accel[0]
        _cross(r, end, t1)
        for k in range(3):
            force[k] += end[k]
            moment[k] += t1[k]
    # platform: d'Alembert force at the centre of mass, moment about the TCP
    _cross(alpha, rotation_com, t1)
    _cross(omega, rotation_com, t2)
    _cross(omega, t2, t3)
    for k in range(3):
        end[k] = platform_mass * (acc[k] + t1[k] + t3[k])
    end[2] += platform_mass * gravity
    _cross(rotation_com, end, t1)
    for k in range(3):
        force[k] += end[k]
        vel[k] = inertia_world[k, 0] * omega[0] + inertia_world[k, 1] * omega[1] + inertia_world[k, 2] * omega[2]
        accel[k] = inertia_world[k, 0] * alpha[0] + inertia_world[k, 1] * alpha[1] + inertia_world[k, 2] * alpha[2]
    _cross(omega, vel, t2)
    for k in range(3):
        moment[k] += t1[k] + accel[k] + t2[k]
        wrench[k, 0] = force[k]
        wrench[3 + k, 0] = moment[k]
    _lu_solve_columns(lu, perm, recip, wrench, solved)
    for i in range(6):
        tau[i] += solved[i, 0]


@numba.njit(cache=True, error_model="numpy")
def hexaglide_path_terms(x, dx, ddx, joints, rails, branches, length, travel_min, travel_max, com, inertia,
                         platform_mass, slider_mass, strut_mass, gravity,
                         q, dq, ddq, m, b, g, condition, reachable):
    """Fill q, dq, ddq, m, b, g (N, 6), condition (N,), reachable (N, 6) for N path samples.

    joints (6, 3) and com (3,) are relative to the TCP in the platform frame; travel_min/max
    (6,) may be -inf/inf. Stops at the first unreachable sample (its row of ``reachable``).
    """
    rotation = np.empty((3, 3))
    offsets = np.empty((6, 3))
    struts = np.empty((6, 3))
    twist = np.empty((6, 6))
    lu = np.empty((6, 6))
    perm = np.empty(6, dtype=np.int64)
    recip = np.empty(6)
    inverse = np.empty((6, 6))
    eye = np.eye(6)
    rotation_com = np.empty(3)
    inertia_world = np.empty((3, 3))
    scratch = np.empty((10, 3))
    wrench = np.empty((6, 1))
    solved = np.empty((6, 1))
    zero3 = np.zeros(3)
    trig = np.empty(4)
    tau = np.empty(6)
    rate = np.empty(6)
    rate2 = np.empty(6)
    for p in range(x.shape[0]):
        a, bb, c = x[p, 3], x[p, 4], x[p, 5]
        sa, ca, sb, cb, sc, cc = np.sin(a), np.cos(a), np.sin(bb), np.cos(bb), np.sin(c), np.cos(c)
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
        for i in range(6):
            d, r = struts[i], offsets[i]
            twist[i, 0], twist[i, 1], twist[i, 2] = 1.0, d[1] / d[0], d[2] / d[0]
            twist[i, 3] = (r[1] * d[2] - r[2] * d[1]) / d[0]
            twist[i, 4] = (r[2] * d[0] - r[0] * d[2]) / d[0]
            twist[i, 5] = (r[0] * d[1] - r[1] * d[0]) / d[0]
        norm = 0.0
        for i in range(6):
            for k in range(6):
                lu[i, k] = twist[k, i]
                norm += twist[k, i] * twist[k, i]
        if not _lu_inplace(lu, perm, recip):
            condition[p] = np.inf
            return
        # condition number (Frobenius) of the twist Jacobian from the LU factors of its transpose
        _lu_solve_columns(lu, perm, recip, eye, inverse)
        inverse_norm = 0.0
        for i in range(6):
            for k in range(6):
                inverse_norm += inverse[i, k] * inverse[i, k]
        condition[p] = np.sqrt(norm * inverse_norm)
        for k in range(3):
            rotation_com[k] = rotation[k, 0] * com[0] + rotation[k, 1] * com[1] + rotation[k, 2] * com[2]
        for i in range(3):
            for k in range(3):
                total = 0.0
                for j in range(3):
                    for l in range(3):
                        total += rotation[i, j] * inertia[j, l] * rotation[k, l]
                inertia_world[i, k] = total
        trig[0], trig[1], trig[2], trig[3] = sb, cb, sc, cc
        _motion(zero3, zero3, zero3, zero3, trig, offsets, struts, rotation_com, inertia_world, lu, perm,
                recip, strut_mass, slider_mass, platform_mass, gravity, tau, rate, rate2, scratch, wrench,
                solved)
        for i in range(6):
            g[p, i] = tau[i]
        _motion(zero3, zero3, dx[p, 0:3], dx[p, 3:6], trig, offsets, struts, rotation_com, inertia_world,
                lu, perm, recip, strut_mass, slider_mass, platform_mass, gravity, tau, rate, rate2, scratch,
                wrench, solved)
        for i in range(6):
            m[p, i] = tau[i] - g[p, i]
        _motion(dx[p, 0:3], dx[p, 3:6], ddx[p, 0:3], ddx[p, 3:6], trig, offsets, struts, rotation_com,
                inertia_world, lu, perm, recip, strut_mass, slider_mass, platform_mass, gravity, tau, rate, rate2,
                scratch, wrench, solved)
        for i in range(6):
            b[p, i] = tau[i] - g[p, i]
            dq[p, i] = rate[i]
            ddq[p, i] = rate2[i]
