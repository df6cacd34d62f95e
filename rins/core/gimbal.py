"""Kernels of the two-axis turntable (numba): gimbal angles, rates and accelerations of
the quintic-ramp profiles, and the IMU point rates on the gimbal (omega_is^s, f^s and
the lever-arm term) from the body rates.

The tables they read (``PR_*`` columns of the move profile, ``MT_*`` entries of the
meta vector) are built by ``rins.truth.turntable.kernel_tables``."""
import math

from numba import njit

from .smootherstep import smootherstep
from .vehicle import segment_index


# columns of the move table ``prof``
PR_T0, PR_DUR, PR_KIND, PR_AXIS, PR_A, PR_W, PR_TA, PR_TP, PR_A0, PR_B0 = range(10)

PR_COLS = 10

# entries of ``meta``: period [s], net angles over a period, start angles, continuous
# axis (-1: none) and rate [rad/s], 1.0 when the inner axis moves
MT_P, MT_NETA, MT_NETB, MT_STA, MT_STB, MT_CAX, MT_CRATE, MT_INNER = range(8)

MT_SIZE = 8


@njit(cache=True, nogil=True, error_model="numpy")
def gimbal_motion(t, prof, meta):
    """Gimbal angles, rates and accelerations (alpha, beta, alpha', beta', alpha'', beta'')
    [rad, rad/s, rad/s^2] at time t [s]: the quintic-ramp profiles of ``rins.truth.schemes``."""
    a = meta[MT_STA]
    b = meta[MT_STB]
    cax = meta[MT_CAX]
    if cax >= 0.0:
        r = meta[MT_CRATE]
        if cax == 0.0:
            return a + r * t, b, r, 0.0, 0.0, 0.0
        return a, b + r * t, 0.0, r, 0.0, 0.0
    n_mv = prof.shape[0]
    if n_mv == 0:
        return a, b, 0.0, 0.0, 0.0, 0.0
    P = meta[MT_P]
    n = math.floor(t / P)
    tau = t - n * P
    i = segment_index(prof, tau)          # the move holding tau (t0 in column PR_T0 = 0)
    dur = prof[i, PR_DUR]
    ta = prof[i, PR_TA]
    tp = prof[i, PR_TP]
    w = prof[i, PR_W]
    A = prof[i, PR_A]
    u = min(max(tau - prof[i, PR_T0], 0.0), dur)
    th = thd = thdd = 0.0
    if prof[i, PR_KIND] == 1.0:
        if u < ta or u > ta + tp:
            up = u < ta
            x = u / ta if up else (dur - u) / ta
            x = min(max(x, 0.0), 1.0)
            S, dS, I = smootherstep(x)
            thd = w * S
            if up:
                th = w * ta * I
                thdd = w * dS / ta
            else:
                th = A - w * ta * I
                thdd = -w * dS / ta
        else:
            th = w * (0.5 * ta + (u - ta))
            thd = w
    a = prof[i, PR_A0] + n * meta[MT_NETA]
    b = prof[i, PR_B0] + n * meta[MT_NETB]
    ad = bd = add = bdd = 0.0
    if prof[i, PR_KIND] == 1.0:
        if prof[i, PR_AXIS] == 0.0:
            a += th
            ad = thd
            add = thdd
        else:
            b += th
            bd = thd
            bdd = thdd
    return a, b, ad, bd, add, bdd


@njit(cache=True, nogil=True, error_model="numpy")
def rotate_about(u0, u1, u2, s, c, v0, v1, v2):
    """R(u, a) v for a unit axis u and (s, c) = (sin a, cos a): the part of v along u is
    kept as it is and only the perpendicular part turned, so that a rotation about a
    coordinate axis leaves that component exactly unchanged."""
    d = u0 * v0 + u1 * v1 + u2 * v2
    p0 = d * u0
    p1 = d * u1
    p2 = d * u2
    q0 = v0 - p0
    q1 = v1 - p1
    q2 = v2 - p2
    x0 = u1 * v2 - u2 * v1
    x1 = u2 * v0 - u0 * v2
    x2 = u0 * v1 - u1 * v0
    return p0 + c * q0 + s * x0, p1 + c * q1 + s * x1, p2 + c * q2 + s * x2


@njit(cache=True, nogil=True, error_model="numpy")
def table_rates(ts, body, prof, meta, axes, out):
    """IMU-frame point rates from body-frame ones, for each time ts[i] [s]:

        out[i, 0:3] = omega_is^s = C_b^s omega_ib^b + omega_bs^s     [rad/s]
        out[i, 3:6] = f^s        = C_b^s f^b (+ a_lever^s)           [m/s^2]
        out[i, 6:9] = a_lever^s  (only when out has 9 columns)       [m/s^2]

    body[i] = (omega_ib^b, f^b); C_s^b = R(u_out, alpha) R(u_in, beta) (axes[0], axes[1]),
    omega_bs^s = alpha' R(u_in, beta)^T u_out + beta' u_in, and the lever-arm
    acceleration a_lever^s = omega_bs' x r + omega_bs x (omega_bs x r), r = axes[2] (s frame).
    With 6 columns the lever-arm term is left out of f^s.
    """
    uo0, uo1, uo2 = axes[0, 0], axes[0, 1], axes[0, 2]
    ui0, ui1, ui2 = axes[1, 0], axes[1, 1], axes[1, 2]
    r0, r1, r2 = axes[2, 0], axes[2, 1], axes[2, 2]
    lever = out.shape[1] > 6 and (r0 != 0.0 or r1 != 0.0 or r2 != 0.0)
    inner = meta[MT_INNER] != 0.0
    for i in range(ts.shape[0]):
        al, be, ad, bd, add, bdd = gimbal_motion(ts[i], prof, meta)
        sa = math.sin(al)
        ca = math.cos(al)
        sb = 0.0
        cb = 1.0
        if inner:
            sb = math.sin(be)
            cb = math.cos(be)
        # C_b^s v = R(u_in, -beta) R(u_out, -alpha) v
        w0, w1, w2 = rotate_about(uo0, uo1, uo2, -sa, ca, body[i, 0], body[i, 1], body[i, 2])
        f0, f1, f2 = rotate_about(uo0, uo1, uo2, -sa, ca, body[i, 3], body[i, 4], body[i, 5])
        if inner:
            w0, w1, w2 = rotate_about(ui0, ui1, ui2, -sb, cb, w0, w1, w2)
            f0, f1, f2 = rotate_about(ui0, ui1, ui2, -sb, cb, f0, f1, f2)
        # omega_bs^s = alpha' v + beta' u_in, v = R(u_in, -beta) u_out
        v0, v1, v2 = uo0, uo1, uo2
        if inner:
            v0, v1, v2 = rotate_about(ui0, ui1, ui2, -sb, cb, uo0, uo1, uo2)
        o0 = ad * v0 + bd * ui0
        o1 = ad * v1 + bd * ui1
        o2 = ad * v2 + bd * ui2
        out[i, 0] = w0 + o0
        out[i, 1] = w1 + o1
        out[i, 2] = w2 + o2
        if lever:
            # omega_bs' = alpha'' v - alpha' beta' u_in x v + beta'' u_in
            c0 = ui1 * v2 - ui2 * v1
            c1 = ui2 * v0 - ui0 * v2
            c2 = ui0 * v1 - ui1 * v0
            e = ad * bd
            d0 = add * v0 - e * c0 + bdd * ui0
            d1 = add * v1 - e * c1 + bdd * ui1
            d2 = add * v2 - e * c2 + bdd * ui2
            x0 = o1 * r2 - o2 * r1
            x1 = o2 * r0 - o0 * r2
            x2 = o0 * r1 - o1 * r0
            l0 = (d1 * r2 - d2 * r1) + (o1 * x2 - o2 * x1)
            l1 = (d2 * r0 - d0 * r2) + (o2 * x0 - o0 * x2)
            l2 = (d0 * r1 - d1 * r0) + (o0 * x1 - o1 * x0)
            out[i, 3] = f0 + l0
            out[i, 4] = f1 + l1
            out[i, 5] = f2 + l2
            out[i, 6] = l0
            out[i, 7] = l1
            out[i, 8] = l2
        else:
            out[i, 3] = f0
            out[i, 4] = f1
            out[i, 5] = f2
            for c in range(6, out.shape[1]):
                out[i, c] = 0.0
