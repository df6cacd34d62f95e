"""Kinematics kernels of a moving vehicle (numba): the commanded-rate trapezoids (speed,
course, height, and the body's own pitch and roll), flat and coordinated turns, ship
motion, attitude and its rates, and the latitude/longitude integration on the node grid.

The model, its equations and the table layouts (segment table ``SEG_*``, parameter
vector ``PAR_*``) are described in ``rins.truth.vehicle``, which builds the tables from a
description and calls these kernels; docs/motion.md has the derivations."""
import math

import numpy as np
from numba import njit

from .earth import radii, radii_w
from .smootherstep import smootherstep


SEGMENT_KINDS = {"static": 0, "cruise": 1, "accelerate": 2, "turn": 3, "climb": 4,
                 "attitude": 5}

# TURN_CLIMB is a turn with a climb (a "turn" description with a "climb" entry): two
# shaped rates in one segment, psi_dot on (SEG_C, SEG_TAU, SEG_D) and h_dot on
# (SEG_C2, SEG_TAU2, SEG_D2); ATTITUDE shapes the body's pitch rate on the first
# triple and its roll rate on the second
STATIC, CRUISE, ACCEL, TURN, CLIMB, ATTITUDE, TURN_CLIMB = 0, 1, 2, 3, 4, 5, 6

SHIP_CHANNELS = ("roll", "pitch", "yaw", "surge", "sway", "heave")

GL8_X, GL8_W = np.polynomial.legendre.leggauss(8)

# columns of the segment table: start time [s], kind, the first shaped rate's peak c,
# transition tau and D [s]; speed [m/s], course [rad], height [m] at the start; end [s];
# sin, cos of the course; the second shaped rate's c, tau, D; the base pitch and roll
# [rad] at the start (the body's own attitude, without flight-path angle, bank and
# ship motion); the bank flag (1 coordinated, 0 flat)
(SEG_T0, SEG_KIND, SEG_C, SEG_TAU, SEG_D, SEG_S, SEG_PSI, SEG_H, SEG_END, SEG_SPSI, SEG_CPSI,
 SEG_C2, SEG_TAU2, SEG_D2, SEG_THETA, SEG_GAMMA, SEG_BANK) = range(17)

SEG_COLS = 17

# parameter vector (the kinematics read the base pitch and roll from the segment table,
# SEG_THETA and SEG_GAMMA; PAR_PITCH0 and PAR_ROLL0 keep the start values)
PAR_LAT0, PAR_LON0, PAR_H0, PAR_PITCH0, PAR_ROLL0, PAR_G = range(6)

PAR_SIZE = 6


@njit(cache=True, nogil=True, error_model="numpy")
def _trapezoid(x, c, tau, D):
    """Smooth trapezoid rate q = c [S(x/tau) - S((x-D)/tau)]: (q, dq/dt, integral_0^x q).

    Written piecewise so that far beyond the segment the integral is exactly c D
    (no cancellation of two large terms).
    """
    if x <= 0.0:
        return 0.0, 0.0, 0.0
    if x >= D + tau:
        return 0.0, 0.0, c * D
    u1 = x / tau
    if u1 < 1.0:
        S1, dS1, I1 = smootherstep(u1)
        I1 *= tau
    else:
        S1, dS1, I1 = 1.0, 0.0, x - 0.5 * tau
    u2 = (x - D) / tau
    if u2 > 0.0:
        S2, dS2, I2 = smootherstep(u2)
        I2 *= tau
    else:
        S2, dS2, I2 = 0.0, 0.0, 0.0
    return c * (S1 - S2), c * (dS1 - dS2) / tau, c * (I1 - I2)


@njit(cache=True, nogil=True, error_model="numpy")
def segment_index(seg, t):
    """Index of the segment containing t (the first before 0, the last after the end).

    A hand-written bisection: numba's np.searchsorted costs ~80 ns a call here.
    """
    lo = 0
    hi = seg.shape[0]
    while lo < hi:
        mid = (lo + hi) >> 1
        if t < seg[mid, SEG_T0]:
            hi = mid
        else:
            lo = mid + 1
    return lo - 1 if lo > 0 else 0


@njit(cache=True, nogil=True, error_model="numpy")
def _flight_path(vu, vud, s):
    """Flight-path angle atan(h_dot / s) [rad] and its rate [rad/s] from the vertical rate
    vu [m/s], its derivative vud [m/s^2] and the horizontal speed s [m/s]; (0, 0) at s = 0,
    where a climb leaves the pitch alone."""
    if s == 0.0:
        return 0.0, 0.0
    r = vu / s
    return math.atan(r), vud / s / (1.0 + r * r)


def _kinematics_core(t, e, j, seg, ship, par, sn, cs):
    """Closed-form kinematics at time t + e [s] in segment j (``segment_index``),
    given sn[i], cs[i] = sin, cos(w_i (t + e) + phase_i) of the ship-motion
    channels with non-zero amplitude.

    The offset e (a quadrature node's distance from the sample's mid-time t)
    is added to the time since the segment start, not to t, so that the point
    times are not rounded to the ulp of t (3e-11 s at 60 h).

    Returns (vE, vN, vU, aE, aN, aU, h, psi, theta, gamma, psi_dot, theta_dot,
    gamma_dot, sin psi_b, cos psi_b): ENU velocity [m/s] and its time derivative
    [m/s^2], height [m], Euler angles [rad], their rates [rad/s], and the sine and
    cosine of the course psi_b (heading without ship yaw).
    """
    kind = int(seg[j, SEG_KIND])
    x = (t - seg[j, SEG_T0]) + e
    s = seg[j, SEG_S]
    hb = seg[j, SEG_H]
    # the body's own pitch and roll: constant but in an attitude segment
    thb = seg[j, SEG_THETA]
    gab = seg[j, SEG_GAMMA]
    sd = 0.0
    psid = 0.0
    psidd = 0.0
    vu = 0.0
    vud = 0.0
    thp = 0.0
    thpd = 0.0
    gb = 0.0
    gbd = 0.0
    if kind == TURN or kind == TURN_CLIMB:
        psid, psidd, Q = _trapezoid(x, seg[j, SEG_C], seg[j, SEG_TAU],
                                    seg[j, SEG_D])
        psib = seg[j, SEG_PSI] + Q
        sp = math.sin(psib)
        cp = math.cos(psib)
        if seg[j, SEG_BANK] != 0.0:
            g = par[PAR_G]
            u = s * psid / g
            gb = math.atan(u)
            gbd = s * psidd / g / (1.0 + u * u)
        if kind == TURN_CLIMB:
            vu, vud, Q = _trapezoid(x, seg[j, SEG_C2], seg[j, SEG_TAU2],
                                    seg[j, SEG_D2])
            hb += Q
            thp, thpd = _flight_path(vu, vud, s)
    else:
        psib = seg[j, SEG_PSI]
        sp = seg[j, SEG_SPSI]
        cp = seg[j, SEG_CPSI]
        if kind == ACCEL:
            sd, _, Q = _trapezoid(x, seg[j, SEG_C], seg[j, SEG_TAU],
                                  seg[j, SEG_D])
            s += Q
        elif kind == CLIMB:
            vu, vud, Q = _trapezoid(x, seg[j, SEG_C], seg[j, SEG_TAU],
                                    seg[j, SEG_D])
            hb += Q
            thp, thpd = _flight_path(vu, vud, s)
        elif kind == ATTITUDE:
            # the body turns about its own axes; the velocity keeps its direction
            thpd, _, Q = _trapezoid(x, seg[j, SEG_C], seg[j, SEG_TAU], seg[j, SEG_D])
            thb += Q
            gbd, _, Q = _trapezoid(x, seg[j, SEG_C2], seg[j, SEG_TAU2], seg[j, SEG_D2])
            gab += Q
    # ship motion: A sin, its first and second derivatives per channel
    rl = rld = pt = ptd = yw = ywd = 0.0
    X = Xd = Xdd = Y = Yd = Ydd = Z = Zd = Zdd = 0.0
    if ship[0, 0] != 0.0:
        rl = ship[0, 0] * sn[0]
        rld = ship[0, 0] * ship[0, 1] * cs[0]
    if ship[1, 0] != 0.0:
        pt = ship[1, 0] * sn[1]
        ptd = ship[1, 0] * ship[1, 1] * cs[1]
    if ship[2, 0] != 0.0:
        yw = ship[2, 0] * sn[2]
        ywd = ship[2, 0] * ship[2, 1] * cs[2]
    if ship[3, 0] != 0.0:
        A, w = ship[3, 0], ship[3, 1]
        X, Xd, Xdd = A * sn[3], A * w * cs[3], -A * w * w * sn[3]
    if ship[4, 0] != 0.0:
        A, w = ship[4, 0], ship[4, 1]
        Y, Yd, Ydd = A * sn[4], A * w * cs[4], -A * w * w * sn[4]
    if ship[5, 0] != 0.0:
        A, w = ship[5, 0], ship[5, 1]
        Z, Zd, Zdd = A * sn[5], A * w * cs[5], -A * w * w * sn[5]
    # velocity in the course frame (forward, right, up) and its derivative:
    # d/dt fwd = psi_dot right, d/dt right = -psi_dot fwd
    P = s + Xd - Y * psid
    R = Yd + X * psid
    Pd = sd + Xdd - Yd * psid - Y * psidd
    Rd = Ydd + Xd * psid + X * psidd
    aF = Pd - R * psid
    aR = Rd + P * psid
    return (P * sp + R * cp, P * cp - R * sp, vu + Zd,
            aF * sp + aR * cp, aF * cp - aR * sp, vud + Zdd, hb + Z,
            psib + yw, thb + thp + pt, gab + gb + rl,
            psid + ywd, thpd + ptd, gbd + rld, sp, cp)


kinematics_core = njit(cache=True, nogil=True, error_model="numpy")(_kinematics_core)

# the same, inlined into the IMU kernel's point loop (saves a call per point)
kinematics_core_inline = njit(cache=True, nogil=True, inline="always", error_model="numpy")(_kinematics_core)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _phase(t, ship, i):
    if ship[i, 0] == 0.0:
        return 0.0, 1.0
    arg = ship[i, 1] * t + ship[i, 2]
    return math.sin(arg), math.cos(arg)


@njit(cache=True, nogil=True, error_model="numpy")
def ship_phases(t, ship):
    """(sin, cos) tuples of w_i t + phase_i of the six ship channels ((0, 1) when unused)."""
    s0, c0 = _phase(t, ship, 0)
    s1, c1 = _phase(t, ship, 1)
    s2, c2 = _phase(t, ship, 2)
    s3, c3 = _phase(t, ship, 3)
    s4, c4 = _phase(t, ship, 4)
    s5, c5 = _phase(t, ship, 5)
    return (s0, s1, s2, s3, s4, s5), (c0, c1, c2, c3, c4, c5)


# The thin wrappers (kinematics, dcm_rate, _node_derivs, dlat_hermite, dlat_hermite_d:
# calls with at most an addition or a division of their own) are inlined by numba: typed
# at a call site they cost next to nothing, while each as a kernel of its own took ~0.1 s
# of a cold start (its compile, and LLVM optimising once more the callees linked into
# it; ``python -m tools.cold_start --no-helper``). Inlined at numba's level they keep
# their operations and so their bits.
@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def kinematics(t, seg, ship, par):
    """``kinematics_core`` at t with the ship phases computed here."""
    sn, cs = ship_phases(t, ship)
    return kinematics_core(t, 0.0, segment_index(seg, t), seg, ship, par, sn, cs)


@njit(cache=True, nogil=True, error_model="numpy")
def dcm_rate_trig(sps, cps, sth, cth, sga, cga, psid, thetad, gammad):
    """C_b_n entries (row major, 9-tuple) and omega_nb^b (3-tuple) from the sines and
    cosines of heading, pitch, roll and the Euler-angle rates.

    C_b_n = Rz(-psi) Rx(theta) Ry(gamma); C^T dC/dt = [omega x] gives
    omega = Ry(-gamma) (Rx(-theta) [0, 0, -psi_dot] + [theta_dot, 0, 0]) + [0, gamma_dot, 0].
    """
    C = (cps * cga + sps * sth * sga, sps * cth, cps * sga - sps * sth * cga,
         -sps * cga + cps * sth * sga, cps * cth, -sps * sga - cps * sth * cga,
         -cth * sga, sth, cth * cga)
    w = (thetad * cga + psid * cth * sga,
         gammad - psid * sth,
         thetad * sga - psid * cth * cga)
    return C, w


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def dcm_rate(psi, theta, gamma, psid, thetad, gammad):
    """C_b_n (9-tuple, row major) and omega_nb^b (3-tuple) from Euler angles and rates [rad, rad/s]."""
    return dcm_rate_trig(math.sin(psi), math.cos(psi), math.sin(theta), math.cos(theta),
                         math.sin(gamma), math.cos(gamma), psid, thetad, gammad)


@njit(cache=True, nogil=True, error_model="numpy")
def _pos_rates(earth, lat, vE, vN, vU, aE, aN, h):
    """(lat', lon', lat'', lon'') of the position ODE on the ellipsoid."""
    sL = math.sin(lat)
    cL = math.cos(lat)
    e2 = earth[1]
    r_m, r_n, w = radii_w(earth, sL)
    drn = r_n * e2 * sL * cL / w
    drm = 3.0 * r_m * e2 * sL * cL / w
    im = 1.0 / (r_m + h)
    ine = 1.0 / ((r_n + h) * cL)
    latd = vN * im
    lond = vE * ine
    latdd = aN * im - latd * (drm * latd + vU) * im
    londd = aE * ine - lond * ((drn * latd + vU) / (r_n + h) - sL / cL * latd)
    return latd, lond, latdd, londd


@njit(cache=True, nogil=True, error_model="numpy")
def _lat_rates(earth, lat, vE, vN, h):
    sL = math.sin(lat)
    cL = math.cos(lat)
    r_m, r_n = radii(earth, sL)
    return vN / (r_m + h), vE / ((r_n + h) * cL)


@njit(cache=True, nogil=True, error_model="numpy")
def hermite5(u, H, y0, y1, d0, d1, s0, s1):
    """Quintic Hermite interpolant at u in [0, 1] of an interval of length H."""
    u2 = u * u
    u3 = u2 * u
    h0 = 1.0 + u3 * (-10.0 + u * (15.0 - 6.0 * u))
    h5 = 1.0 - h0
    h1 = u + u3 * (-6.0 + u * (8.0 - 3.0 * u))
    h4 = u3 * (-4.0 + u * (7.0 - 3.0 * u))
    h2 = 0.5 * u2 * (1.0 + u * (-3.0 + u * (3.0 - u)))
    h3 = 0.5 * u3 * (1.0 + u * (-2.0 + u))
    return h0 * y0 + h5 * y1 + H * (h1 * d0 + h4 * d1) + H * H * (h2 * s0 + h3 * s1)


@njit(cache=True, nogil=True, error_model="numpy")
def hermite5_d(u, H, y0, y1, d0, d1, s0, s1):
    """(value, d/dt, d2/dt2) of the quintic Hermite interpolant at u in [0, 1]."""
    u2 = u * u
    # derivatives of the basis functions with respect to u
    p0 = u2 * (-30.0 + u * (60.0 - 30.0 * u))
    p1 = 1.0 + u2 * (-18.0 + u * (32.0 - 15.0 * u))
    p4 = u2 * (-12.0 + u * (28.0 - 15.0 * u))
    p2 = 0.5 * u * (2.0 + u * (-9.0 + u * (12.0 - 5.0 * u)))
    p3 = 0.5 * u2 * (3.0 + u * (-8.0 + 5.0 * u))
    q0 = u * (-60.0 + u * (180.0 - 120.0 * u))
    q1 = u * (-36.0 + u * (96.0 - 60.0 * u))
    q4 = u * (-24.0 + u * (84.0 - 60.0 * u))
    q2 = 0.5 * (2.0 + u * (-18.0 + u * (36.0 - 20.0 * u)))
    q3 = 0.5 * u * (6.0 + u * (-24.0 + 20.0 * u))
    y = hermite5(u, H, y0, y1, d0, d1, s0, s1)
    dy = (p0 * (y0 - y1)) / H + (p1 * d0 + p4 * d1) + H * (p2 * s0 + p3 * s1)
    ddy = (q0 * (y0 - y1)) / (H * H) + (q1 * d0 + q4 * d1) / H + (q2 * s0 + q3 * s1)
    return y, dy, ddy


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _node_derivs(t, y0, y1, seg, ship, par, earth):
    kin = kinematics(t, seg, ship, par)
    return _pos_rates(earth, par[PAR_LAT0] + y0, kin[0], kin[1], kin[2], kin[3], kin[4], kin[6])


@njit(cache=True, nogil=True, error_model="numpy")
def integrate_nodes(tn, seg, ship, par, earth, glx, glw, Y, F, Fd):
    """Fill Y, F, Fd (N, 2) [dlat, dlon] and first, second derivatives at the nodes tn.

    tn is monotonic (increasing or decreasing) and Y[0] holds the initial value.
    Each interval: kinematics at the Gauss-Legendre points once, then three
    fixed-point corrections of the end value with the latitude inside the
    interval from the quintic Hermite interpolant (the latitude enters only
    through the radii: the iteration contracts by ~1e-8 per step). Node values
    are summed with Neumaier compensation.
    """
    m = glx.shape[0]
    vE = np.empty(m)
    vN = np.empty(m)
    hh = np.empty(m)
    d = _node_derivs(tn[0], Y[0, 0], Y[0, 1], seg, ship, par, earth)
    F[0, 0], F[0, 1], Fd[0, 0], Fd[0, 1] = d[0], d[1], d[2], d[3]
    S0, S1 = Y[0, 0], Y[0, 1]
    comp0 = 0.0
    comp1 = 0.0
    lat0 = par[PAR_LAT0]
    for n in range(tn.shape[0] - 1):
        ta = tn[n]
        H = tn[n + 1] - ta
        for i in range(m):
            kin = kinematics(ta + 0.5 * H * (1.0 + glx[i]), seg, ship, par)
            vE[i], vN[i], hh[i] = kin[0], kin[1], kin[6]
        y0 = Y[n, 0]
        # predictor: Taylor (only the latitude is iterated: the rates do not depend on
        # the longitude)
        e0 = y0 + H * (F[n, 0] + 0.5 * H * Fd[n, 0])
        inc0 = inc1 = 0.0
        kb = kinematics(tn[n + 1], seg, ship, par)
        for it in range(3):
            d = _pos_rates(earth, lat0 + e0, kb[0], kb[1], kb[2], kb[3], kb[4], kb[6])
            inc0 = 0.0
            inc1 = 0.0
            for i in range(m):
                u = 0.5 * (1.0 + glx[i])
                lat = lat0 + hermite5(u, H, y0, e0, F[n, 0], d[0], Fd[n, 0], d[2])
                a, b = _lat_rates(earth, lat, vE[i], vN[i], hh[i])
                inc0 += glw[i] * a
                inc1 += glw[i] * b
            inc0 *= 0.5 * H
            inc1 *= 0.5 * H
            e0 = y0 + inc0
        # Neumaier-compensated running sums (S, comp); the node stores S + comp
        t0 = S0 + inc0
        comp0 += (S0 - t0) + inc0 if abs(S0) >= abs(inc0) else (inc0 - t0) + S0
        S0 = t0
        t1 = S1 + inc1
        comp1 += (S1 - t1) + inc1 if abs(S1) >= abs(inc1) else (inc1 - t1) + S1
        S1 = t1
        Y[n + 1, 0] = S0 + comp0
        Y[n + 1, 1] = S1 + comp1
        d = _pos_rates(earth, lat0 + Y[n + 1, 0], kb[0], kb[1], kb[2], kb[3], kb[4], kb[6])
        F[n + 1, 0], F[n + 1, 1], Fd[n + 1, 0], Fd[n + 1, 1] = d[0], d[1], d[2], d[3]


@njit(cache=True, nogil=True, error_model="numpy")
def node_interval(tn, t, j):
    """Index n with tn[n] <= t < tn[n+1] (clamped to the grid), trying j and j + 1 first."""
    N = tn.shape[0]
    if 0 <= j < N - 1 and tn[j] <= t:
        if t < tn[j + 1]:
            return j
        if j < N - 2 and t < tn[j + 2]:
            return j + 1
    lo = 0
    hi = N
    while lo < hi:
        mid = (lo + hi) >> 1
        if t < tn[mid]:
            hi = mid
        else:
            lo = mid + 1
    j = lo - 1
    if j < 0:
        return 0
    if j > N - 2:
        return N - 2
    return j


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def dlat_hermite(t, j, tn, Y, F, Fd):
    """Latitude offset [rad] at t by quintic Hermite interpolation in interval j."""
    H = tn[j + 1] - tn[j]
    return hermite5((t - tn[j]) / H, H, Y[j, 0], Y[j + 1, 0], F[j, 0], F[j + 1, 0],
                    Fd[j, 0], Fd[j + 1, 0])


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def dlat_hermite_d(t, j, tn, Y, F, Fd):
    """Latitude offset [rad] and its first two time derivatives at t (interval j)."""
    H = tn[j + 1] - tn[j]
    return hermite5_d((t - tn[j]) / H, H, Y[j, 0], Y[j + 1, 0], F[j, 0], F[j + 1, 0],
                      Fd[j, 0], Fd[j + 1, 0])


@njit(cache=True, nogil=True, error_model="numpy")
def _position(t, j, tn, Y, F, Fd, seg, ship, par, earth, glx, glw):
    """(dlat, dlon) [rad] at t: quadrature of the ODE from the nearer node of interval j."""
    H = tn[j + 1] - tn[j]
    k = j if t - tn[j] <= tn[j + 1] - t else j + 1
    span = t - tn[k]
    if span == 0.0:
        return Y[k, 0], Y[k, 1]
    i0 = 0.0
    i1 = 0.0
    for i in range(glx.shape[0]):
        tau = tn[k] + 0.5 * span * (1.0 + glx[i])
        kin = kinematics(tau, seg, ship, par)
        u = (tau - tn[j]) / H
        lat = par[PAR_LAT0] + hermite5(u, H, Y[j, 0], Y[j + 1, 0], F[j, 0], F[j + 1, 0],
                                       Fd[j, 0], Fd[j + 1, 0])
        a, b = _lat_rates(earth, lat, kin[0], kin[1], kin[6])
        i0 += glw[i] * a
        i1 += glw[i] * b
    return Y[k, 0] + 0.5 * span * i0, Y[k, 1] + 0.5 * span * i1


@njit(cache=True, nogil=True, error_model="numpy")
def _state_kernel(ts, tn, Y, F, Fd, seg, ship, par, earth, glx, glw, exact,
                  pos, v, a, h, C, w, euler, eul_d):
    j = np.int64(0)         # not the literal 0 (see body_rates): one node_interval
    for i in range(ts.shape[0]):
        t = ts[i]
        kin = kinematics(t, seg, ship, par)
        j = node_interval(tn, t, j)
        if exact:
            p0, p1 = _position(t, j, tn, Y, F, Fd, seg, ship, par, earth, glx, glw)
        else:
            p0 = dlat_hermite(t, j, tn, Y, F, Fd)
            Hh = tn[j + 1] - tn[j]
            p1 = hermite5((t - tn[j]) / Hh, Hh, Y[j, 1], Y[j + 1, 1], F[j, 1], F[j + 1, 1],
                          Fd[j, 1], Fd[j + 1, 1])
        pos[i, 0] = p0
        pos[i, 1] = p1
        v[i, 0], v[i, 1], v[i, 2] = kin[0], kin[1], kin[2]
        a[i, 0], a[i, 1], a[i, 2] = kin[3], kin[4], kin[5]
        h[i] = kin[6]
        euler[i, 0], euler[i, 1], euler[i, 2] = kin[7], kin[8], kin[9]
        eul_d[i, 0], eul_d[i, 1], eul_d[i, 2] = kin[10], kin[11], kin[12]
        Cm, wb = dcm_rate(kin[7], kin[8], kin[9], kin[10], kin[11], kin[12])
        for r in range(3):
            for c in range(3):
                C[i, r, c] = Cm[3 * r + c]
        w[i, 0], w[i, 1], w[i, 2] = wb[0], wb[1], wb[2]
