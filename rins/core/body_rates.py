"""Point rates of a moving vehicle (``rins.truth.vehicle.MovingVehicle``) and of an IMU
turning on it about z (numba kernels).

Point rates in the IMU frame s (C_b^s = Rz(-alpha), alpha = alpha0 + omega_c t):

    omega_is^s = C_b^s (omega_nb^b + C_n^b omega_in^n) + [0, 0, alpha_dot]
    omega_in^n = omega_ie^n + omega_en^n
               = [-vN/(R_M+h), Omega cos L + vE/(R_N+h), Omega sin L + vE tan L/(R_N+h)]
    f^s        = C_b^s C_n^b (a_n + (2 omega_ie^n + omega_en^n) x v_n - g^n),  g^n = [0, 0, -g(L, h)]

with a_n = d v_n/dt (ENU components), R_M, R_N the WGS-84 radii and g the normal
gravity of ``rins.earth``. Per sample k over (t_{k-1}, t_k], t_k = k dt,

    dtheta_k = integral omega_is^s dt,   dv_k = integral f^s dt

by n-point Gauss-Legendre quadrature; a sample that contains a breakpoint of
the trajectory (where the commanded rates are only C2) is split there and each
part integrated separately, so the quadrature always sees an analytic
integrand and converges to rounding (docs/motion.md). Sample 0 covers (-dt, 0],
as in ``rins.core.static_imu``.

``body_rates``, the generator's point kernel, calls the kinematics of
``rins.core.vehicle`` (compiled once, for the node integration as well; its thin
wrappers, such as ``dlat_hermite_d``, numba inlines); ``_block``, the
reference quadrature's, inlines them (``kinematics_core_inline``). The points are sparse
(3.5-5.4 a second of motion), so the calls cost nothing that shows (335 against 313 ns a
point at random times, ``make bench`` section 4) and spare ~2.5 s of a cold start's
compiling (``python -m tools.cold_start``).
numba's cache keys a kernel on its own file only (a hash: touching it is not enough), and
a cached kernel carries the code of what it calls, so a change to the kinematics in
``rins/core/vehicle.py`` must also change this file (and ``tests/reference/quadrature.py``,
whose cached kernels carry ``_block``), or the cached kernels keep the old kinematics.
"""


import math

import numpy as np
from numba import njit

from .vehicle import (PAR_LAT0, dcm_rate_trig, dlat_hermite_d, kinematics_core,
                      kinematics_core_inline, node_interval, segment_index, ship_phases)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _rot(sm, cm, rs, rc):
    """sin, cos of (a + b) from sin, cos of a (sm, cm) and of b (rs, rc)."""
    return sm * rc + cm * rs, cm * rc - sm * rs


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _sincos_near(x, x0, s0, c0):
    """sin, cos of x from those of a nearby x0 (|x - x0| < 2e-3: Taylor series
    of the difference, exact to < 1e-22; otherwise evaluated directly)."""
    d = x - x0
    if abs(d) >= 2e-3:
        return math.sin(x), math.cos(x)
    d2 = d * d
    sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0)))
    cd = 1.0 - 0.5 * d2 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)))
    return s0 * cd + c0 * sd, c0 * cd - s0 * sd


@njit(cache=True, nogil=True, error_model="numpy")
def _to_body(C, w, kin, om, sL, cL, wenE, wenN, wenU, g):
    """omega_ib^b and f^b (6-tuple) from C_b^n (9-tuple), omega_nb^b (3-tuple), the
    kinematics tuple kin (v_n = kin[0:3], a_n = kin[3:6]), Omega [rad/s], sin and cos of
    the latitude, the transport rate omega_en^n and gravity g [m/s^2]:

        omega_ib^b = omega_nb^b + C_n^b (omega_ie^n + omega_en^n)
        f^b        = C_n^b (a_n + (2 omega_ie^n + omega_en^n) x v_n + [0, 0, g])."""
    vE, vN, vU = kin[0], kin[1], kin[2]
    i0 = wenE
    i1 = om * cL + wenN
    i2 = om * sL + wenU
    k1 = i1 + om * cL
    k2 = i2 + om * sL
    fn0 = kin[3] + (k1 * vU - k2 * vN)
    fn1 = kin[4] + (k2 * vE - wenE * vU)
    fn2 = kin[5] + (wenE * vN - k1 * vE) + g
    # body axes: C_n^b = C^T
    return (w[0] + C[0] * i0 + C[3] * i1 + C[6] * i2,
            w[1] + C[1] * i0 + C[4] * i1 + C[7] * i2,
            w[2] + C[2] * i0 + C[5] * i1 + C[8] * i2,
            C[0] * fn0 + C[3] * fn1 + C[6] * fn2,
            C[1] * fn0 + C[4] * fn1 + C[7] * fn2,
            C[2] * fn0 + C[5] * fn1 + C[8] * fn2)


@njit(cache=True, nogil=True, error_model="numpy")
def _block(mid, half, xs, rs, rc, j, alpha0, omega_c, seg, ship, par, earth, tn, Y, F, Fd, out):
    """Point rates omega_is^s - [0, 0, omega_c] and f^s at the times mid + half xs[q]
    into out[q, 0:6]; returns the node interval index of mid.

    Work that needs no point of its own is done once per block:

    * rs[i, q], rc[i, q] = sin, cos(w_i half xs[q]) for the six ship channels and
      (i = 6) the turntable: every sinusoid is evaluated once at mid and
      rotated to the points (angle addition);
    * the latitude moves by < 1e-9 rad within a sample: its sine and cosine,
      tan(lat), the radii and the latitude factor of gravity are Taylor series
      about mid (neglected terms < 1e-18 relative); the height enters exactly;
    * heading, pitch and roll change by < 2e-3 rad between the points: their
      sines and cosines at the points after the first by ``_sincos_near``.

    The point times enter as mid and the offset e = half xs[q] separately (see
    ``kinematics_core``).
    """
    (s0, s1, s2, s3, s4, s5), (c0, c1, c2, c3, c4, c5) = ship_phases(mid, ship)
    am = alpha0 + omega_c * mid
    sam = math.sin(am)
    cam = math.cos(am)
    j = node_interval(tn, mid, j)
    dlm, dl1, dl2 = dlat_hermite_d(mid, j, tn, Y, F, Fd)
    sLm = math.sin(par[PAR_LAT0] + dlm)
    cLm = math.cos(par[PAR_LAT0] + dlm)
    # Earth model at mid and its latitude derivatives: the formulas of rins.core.earth,
    # written out because they share s2m and isq with the gravity expansion below (and
    # regrouping them would move the increments by an ulp from those of earlier versions)
    e2 = earth[1]
    s2m = sLm * sLm
    wm = 1.0 - e2 * s2m
    isq = 1.0 / math.sqrt(wm)
    r_nm = earth[0] * isq
    r_mm = earth[0] * (1.0 - e2) * isq * isq * isq
    drn = r_nm * e2 * sLm * cLm / wm
    drm = 3.0 * r_mm * e2 * sLm * cLm / wm
    g0m = earth[3] * (1.0 + earth[4] * s2m) * isq
    dg0 = earth[3] * (earth[4] + 0.5 * (1.0 + earth[4] * s2m) * e2 / wm) * isq   # d g0 / d sin^2
    tm = sLm / cLm
    dtm = 1.0 + tm * tm
    js = segment_index(seg, mid)     # a block never straddles a breakpoint
    yaw = ship[2, 0] != 0.0
    om = earth[2]
    ps0 = th0 = ga0 = 0.0
    sps0 = cps0 = sth0 = cth0 = sga0 = cga0 = 0.0
    sps = cps = sth = cth = sga = cga = 0.0
    for q in range(xs.shape[0]):
        e = half * xs[q]
        sn0, cn0 = _rot(s0, c0, rs[0, q], rc[0, q])
        sn1, cn1 = _rot(s1, c1, rs[1, q], rc[1, q])
        sn2, cn2 = _rot(s2, c2, rs[2, q], rc[2, q])
        sn3, cn3 = _rot(s3, c3, rs[3, q], rc[3, q])
        sn4, cn4 = _rot(s4, c4, rs[4, q], rc[4, q])
        sn5, cn5 = _rot(s5, c5, rs[5, q], rc[5, q])
        kin = kinematics_core_inline(mid, e, js, seg, ship, par, (sn0, sn1, sn2, sn3, sn4, sn5),
                              (cn0, cn1, cn2, cn3, cn4, cn5))
        vE, vN, vU, h = kin[0], kin[1], kin[2], kin[6]
        if q == 0:
            ps0, th0, ga0 = kin[7], kin[8], kin[9]
            if yaw:
                sps0, cps0 = math.sin(ps0), math.cos(ps0)
            sth0, cth0 = math.sin(th0), math.cos(th0)
            sga0, cga0 = math.sin(ga0), math.cos(ga0)
            sps, cps, sth, cth, sga, cga = sps0, cps0, sth0, cth0, sga0, cga0
        else:
            if yaw:
                sps, cps = _sincos_near(kin[7], ps0, sps0, cps0)
            sth, cth = _sincos_near(kin[8], th0, sth0, cth0)
            sga, cga = _sincos_near(kin[9], ga0, sga0, cga0)
        if not yaw:
            sps, cps = kin[13], kin[14]
        C, w = dcm_rate_trig(sps, cps, sth, cth, sga, cga, kin[10], kin[11], kin[12])
        # latitude by its Taylor series about mid (third term < 1e-20 rad in a sample)
        d = e * (dl1 + 0.5 * e * dl2)
        sL = sLm + d * (cLm - 0.5 * d * sLm)
        cL = cLm - d * (sLm + 0.5 * d * cLm)
        g = ((g0m + dg0 * (sL - sLm) * (sL + sLm))
             * (1.0 - (earth[5] + earth[6] * sL * sL) * h + earth[7] * h * h))
        wenE = -vN / (r_mm + drm * d + h)
        wenN = vE / (r_nm + drn * d + h)
        wenU = wenN * (tm + dtm * d * (1.0 + tm * d))
        wb0, wb1, wb2, fb0, fb1, fb2 = _to_body(C, w, kin, om, sL, cL, wenE, wenN, wenU, g)
        sa, ca = _rot(sam, cam, rs[6, q], rc[6, q])
        out[q, 0] = ca * wb0 + sa * wb1
        out[q, 1] = -sa * wb0 + ca * wb1
        out[q, 2] = wb2          # + omega_c: added exactly by the callers
        out[q, 3] = ca * fb0 + sa * fb1
        out[q, 4] = -sa * fb0 + ca * fb1
        out[q, 5] = fb2
    return j


@njit(cache=True, nogil=True, error_model="numpy")
def _tables(half, xs, ship, omega_c, rs, rc):
    for q in range(xs.shape[0]):
        for i in range(7):
            w = omega_c if i == 6 else ship[i, 1]
            rs[i, q] = math.sin(w * half * xs[q])
            rc[i, q] = math.cos(w * half * xs[q])


@njit(cache=True, nogil=True, error_model="numpy")
def motion_rates(ts, alpha0, omega_c, seg, ship, par, earth, tn, Y, F, Fd, out):
    """Point rates omega_is^s, f^s at the times ts into out[:, 0:3], out[:, 3:6]; with
    alpha0 = omega_c = 0 these are the body's omega_ib^b and f^b."""
    xs = np.zeros(1)
    rs = np.zeros((7, 1))
    rc = np.ones((7, 1))
    pt = np.empty((1, 6))
    j = 0
    for i in range(ts.shape[0]):
        j = _block(ts[i], 0.0, xs, rs, rc, j, alpha0, omega_c, seg, ship, par, earth,
                   tn, Y, F, Fd, pt)
        for c in range(6):
            out[i, c] = pt[0, c]
        out[i, 2] += omega_c


@njit(cache=True, nogil=True, error_model="numpy")
def body_rates(ts, seg, ship, par, earth, tn, Y, F, Fd, out):
    """The body's omega_ib^b [rad/s] and f^b [m/s^2] at the times ts [s] into out[:, 0:3],
    out[:, 3:6]: ``motion_rates`` with no turntable (the same formulas, the same
    results to the last bit), at a third of its cost per point.

    The point kernel of the general generator (``rins.truth.general.ChebyshevTruth``), whose
    points are sparse: nothing is shared between points, so nothing is computed for
    sharing (``_block``'s expansions about a mid-time, its per-block tables)."""
    # an int64, not the literal 0: with a literal the loop's first typing pass compiles
    # node_interval a second time, for Literal[int](0)
    j = np.int64(0)
    om = earth[2]
    e2 = earth[1]
    yaw = ship[2, 0] != 0.0
    for i in range(ts.shape[0]):
        t = ts[i]
        sn, cs = ship_phases(t, ship)
        j = node_interval(tn, t, j)
        lat = par[PAR_LAT0] + dlat_hermite_d(t, j, tn, Y, F, Fd)[0]
        sL = math.sin(lat)
        cL = math.cos(lat)
        # the radii and gravity of rins.core.earth sharing s2 and isq (see _block)
        s2 = sL * sL
        w = 1.0 - e2 * s2
        isq = 1.0 / math.sqrt(w)
        r_n = earth[0] * isq
        r_m = earth[0] * (1.0 - e2) * isq * isq * isq
        g0 = earth[3] * (1.0 + earth[4] * s2) * isq
        kin = kinematics_core(t, 0.0, segment_index(seg, t), seg, ship, par, sn, cs)
        vE, vN, vU, h = kin[0], kin[1], kin[2], kin[6]
        if yaw:
            sps, cps = math.sin(kin[7]), math.cos(kin[7])
        else:
            sps, cps = kin[13], kin[14]
        C, wnb = dcm_rate_trig(sps, cps, math.sin(kin[8]), math.cos(kin[8]),
                               math.sin(kin[9]), math.cos(kin[9]), kin[10], kin[11], kin[12])
        g = g0 * (1.0 - (earth[5] + earth[6] * sL * sL) * h + earth[7] * h * h)
        wenE = -vN / (r_m + h)
        wenN = vE / (r_n + h)
        wenU = wenN * (sL / cL)
        (out[i, 0], out[i, 1], out[i, 2],
         out[i, 3], out[i, 4], out[i, 5]) = _to_body(C, wnb, kin, om, sL, cL, wenE, wenN, wenU, g)
