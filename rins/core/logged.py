"""A logged trajectory smoothed into a piecewise polynomial: its navigation states and the
body's omega_ib^b and f^b at points (numba kernels; the Python side is
``rins.truth.logged.LoggedVehicle``).

The path is six channels of one piecewise polynomial (a quintic spline, PPoly form):
dlat, dlon [rad] (offsets from lat0, lon0), h [m], heading psi, pitch theta, roll gamma
[rad] (docs/conventions.md: C_b^n = Rz(-psi) Rx(theta) Ry(gamma)). Interval j covers
[x_j, x_{j+1}]; coef[j, c, p] multiplies (t - x_j)^(DEG - p) (highest power first);
before x_0 and after the last break the end pieces extend. From the values and first
two derivatives of the channels, at each point:

    vN = lat' (R_M + h),  vE = lon' (R_N + h) cos L,  vU = h'
    a_n = d v_n / dt (ENU components, chain rule with dR_M/dL, dR_N/dL)
    C_b^n, omega_nb^b from the Euler angles and their rates (``dcm_rate_trig``)

and omega_ib^b, f^b by the formulas of ``rins.core.body_rates._to_body`` (Earth rate,
transport rate, Coriolis, normal gravity of ``rins.earth``), so that the states and the
rates come from the same polynomial and agree to rounding.
"""
import math

from numba import njit

from .body_rates import _to_body
from .vehicle import dcm_rate_trig

N_CHANNELS = 6          # dlat, dlon, h, heading, pitch, roll
DEG = 5                 # polynomial degree of the pieces (quintic)


@njit(cache=True, nogil=True, inline="always")
def _interval(x, t, j):
    """Index of the piece holding t, starting the search at j (points mostly in order)."""
    n = x.shape[0] - 1
    if 0 <= j < n and x[j] <= t and (j == n - 1 or t < x[j + 1]):
        return j
    if 0 <= j < n - 1 and x[j + 1] <= t and (j + 1 == n - 1 or t < x[j + 2]):
        return j + 1
    lo, hi = 0, n               # x[lo] <= t < x[hi], the end pieces extended
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if x[mid] <= t:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True, nogil=True, inline="always")
def _channel(coef, j, c, s):
    """Value, first and second derivative of channel c of piece j at s = t - x_j."""
    p = coef[j, c, 0]
    d1 = 0.0
    d2 = 0.0
    for k in range(1, DEG + 1):
        d2 = d2 * s + 2.0 * d1
        d1 = d1 * s + p
        p = p * s + coef[j, c, k]
    return p, d1, d2


@njit(cache=True, nogil=True, inline="always")
def _point(t, j, x, coef, lat0, earth):
    """Everything at time t in piece j: (lat, h, sin L, cos L, R_M, R_N, psi, theta, gamma,
    v_n + a_n 6-tuple, Euler rates 3-tuple, dlat, dlon)."""
    s = t - x[j]
    dl, dl1, dl2 = _channel(coef, j, 0, s)
    dn, dn1, dn2 = _channel(coef, j, 1, s)
    h, h1, h2 = _channel(coef, j, 2, s)
    ps, ps1, _ = _channel(coef, j, 3, s)
    th, th1, _ = _channel(coef, j, 4, s)
    ga, ga1, _ = _channel(coef, j, 5, s)
    lat = lat0 + dl
    sL = math.sin(lat)
    cL = math.cos(lat)
    e2 = earth[1]
    w = 1.0 - e2 * sL * sL
    isq = 1.0 / math.sqrt(w)
    r_n = earth[0] * isq
    r_m = earth[0] * (1.0 - e2) * isq * isq * isq
    drn = r_n * e2 * sL * cL / w
    drm = 3.0 * r_m * e2 * sL * cL / w
    vN = dl1 * (r_m + h)
    vE = dn1 * (r_n + h) * cL
    aN = dl2 * (r_m + h) + dl1 * (drm * dl1 + h1)
    aE = (dn2 * (r_n + h) * cL
          + dn1 * ((drn * dl1 + h1) * cL - (r_n + h) * sL * dl1))
    kin = (vE, vN, h1, aE, aN, h2)
    return lat, h, sL, cL, r_m, r_n, ps, th, ga, kin, (ps1, th1, ga1), dl, dn


@njit(cache=True, nogil=True, error_model="numpy")
def logged_body_rates(ts, x, coef, lat0, earth, out):
    """omega_ib^b [rad/s] into out[:, 0:3] and f^b [m/s^2] into out[:, 3:6] at the times
    ts [s] of the path (x, coef) starting at latitude lat0 [rad] (module docstring)."""
    j = 0
    om = earth[2]
    for i in range(ts.shape[0]):
        j = _interval(x, ts[i], j)
        lat, h, sL, cL, r_m, r_n, ps, th, ga, kin, rates, _, _ = _point(ts[i], j, x, coef,
                                                                        lat0, earth)
        C, wnb = dcm_rate_trig(math.sin(ps), math.cos(ps), math.sin(th), math.cos(th),
                               math.sin(ga), math.cos(ga), rates[0], rates[1], rates[2])
        s2 = sL * sL
        g0 = earth[3] * (1.0 + earth[4] * s2) / math.sqrt(1.0 - earth[1] * s2)
        g = g0 * (1.0 - (earth[5] + earth[6] * s2) * h + earth[7] * h * h)
        wenE = -kin[1] / (r_m + h)
        wenN = kin[0] / (r_n + h)
        wenU = wenN * (sL / cL)
        (out[i, 0], out[i, 1], out[i, 2],
         out[i, 3], out[i, 4], out[i, 5]) = _to_body(C, wnb, kin, om, sL, cL, wenE, wenN,
                                                     wenU, g)


@njit(cache=True, nogil=True, error_model="numpy")
def logged_states(ts, x, coef, lat0, earth, pos, v_n, a_n, euler, euler_rates):
    """The path's state at the times ts [s]: pos (n, 3) dlat, dlon [rad], h [m]; v_n, a_n
    (n, 3) [m/s, m/s^2 ENU]; euler, euler_rates (n, 3) heading, pitch, roll [rad, rad/s]."""
    j = 0
    for i in range(ts.shape[0]):
        j = _interval(x, ts[i], j)
        lat, h, sL, cL, r_m, r_n, ps, th, ga, kin, rates, dl, dn = _point(ts[i], j, x, coef,
                                                                          lat0, earth)
        pos[i, 0] = dl
        pos[i, 1] = dn
        pos[i, 2] = h
        for c in range(3):
            v_n[i, c] = kin[c]
            a_n[i, c] = kin[3 + c]
            euler_rates[i, c] = rates[c]
        euler[i, 0] = ps
        euler[i, 1] = th
        euler[i, 2] = ga
