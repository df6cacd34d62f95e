"""N-sample strapdown mechanization (numba kernel): a selectable coning/sculling family and
Earth terms at the start or the middle of the update.

``mechanize_nsample`` generalises ``rins.core.strapdown.mechanize`` (same state,
ref, out layout and chunked-streaming semantics; read its docstring): one
navigation update consumes ``nsub`` consecutive IMU samples, T = nsub * dt.

Families (``rins.nav.coning``):

* ``family = 0`` previous-sample (``nsub`` must be 1): phi = a + pa x a / 12,
  dv_scul = (pa x b + pb x a) / 12 with pa, pb the previous sample. With
  ``midpoint = 0`` this is ``mechanize`` operation for operation (q, v_U, h bitwise;
  v_E, v_N within a few ulp, ~3e-18 m/s, from a differently contracted multiply-add).
* ``family = 1`` Ignagni N-sample, N = ``nsub`` = 1 .. 4:
  phi = sum theta_i + sum_{i<j} k_ij theta_i x theta_j and
  dv_scul = sum_{i<j} k_ij (theta_i x v_j + v_i x theta_j) (k = ``KTAB``);
  nsub = 1 is the uncorrected single-sample algorithm.

Velocity, with theta, v the sums over the update::

    u = v + theta x v / 2 + theta x (theta x v) / 6 + dv_scul
    dv_n = (I - [zeta x]/2) C_s_n u + (g_n - (2 w_ie + w_en) x v) T

Earth terms (omega_ie, omega_en, radii, gravity, Coriolis velocity):

* ``midpoint = 0``: at the state of the start of the update (as ``mechanize``);
* ``midpoint = 1``: at the middle of the update, using the velocity and
  position extrapolated from the previous update, v_mid = v + (v - v_prev)/2,
  (dlat, dlon, h)_mid likewise. The first update after ``new_hist`` has no
  previous update and uses v_prev = v (no extrapolation). The trapezoid
  position update uses the mid-interval radii.

Caller contract (checked, ValueError otherwise): 1 <= nsub <= 4, family 0 only
with nsub = 1, and dtheta.shape[0], k_first - 1 and out_every multiples of
nsub, so that every update lies inside one chunk and output rows fall on
update ends (a row after every update whose last sample k is a multiple of
out_every, exactly as ``mechanize``). The one exception to ``k_first - 1``:
``mechanize`` is driven from k_first = 1, which satisfies it for every nsub.

``hist`` (float64[HIST_SIZE], updated in place; make it with ``rins.nav.state.new_hist``)::

    [0:3]   dtheta of the last sample consumed (the previous sample)
    [3:6]   dv of the last sample consumed
    [6:9]   vE, vN, vU at the start of the previous update (v_prev)
    [9:12]  dlat, dlon, h at the start of the previous update

so results do not depend on how a run is cut into chunks.
"""
import math
from fractions import Fraction as F

import numpy as np
from numba import njit

from .earth import gravity, radii
from .strapdown import attitude_update, position_update, velocity_update, write_row


HIST_SIZE = 12
MAX_NSUB = 4

# k_ij with 0-based sample indices inside the update, i < j
CONING_COEFFS = {
    1: {},
    2: {(0, 1): F(2, 3)},
    # (9/20) th1 x th3 + (27/40) th2 x (th3 - th1)
    3: {(0, 1): F(27, 40), (1, 2): F(27, 40), (0, 2): F(9, 20)},
    # equal split of K1 = 214/105, K2 = 92/105, K3 = 54/105 over the pairs of
    # each separation (classic coning fixes only the sums; see docs/coning.md)
    4: {(0, 1): F(214, 315), (1, 2): F(214, 315), (2, 3): F(214, 315),
        (0, 2): F(46, 105), (1, 3): F(46, 105), (0, 3): F(54, 105)},
}


def _ktab():
    t = np.zeros((MAX_NSUB + 1, MAX_NSUB, MAX_NSUB))
    for n in range(1, MAX_NSUB + 1):
        for (i, j), v in CONING_COEFFS[n].items():
            t[n, i, j] = float(v)
    return t


KTAB = _ktab()      # KTAB[nsub, i, j] = k_ij: the table the kernel reads (constant at compile)


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def mechanize_nsample(dtheta, dv, dt, earth, ref, vertical, state, hist, k_first, out_every, out,
                      nsub, family, midpoint):
    """Run the mechanization over one chunk of samples (see the module docstring).

    dtheta, dv : (n, 3) increments of samples k_first .. k_first+n-1, n % nsub == 0
    dt         : IMU sample interval [s]; the update interval is nsub * dt
    earth, ref, vertical, state, out_every, out : as ``rins.strapdown.mechanize``
    hist       : (HIST_SIZE,) carried history, updated in place
    nsub       : samples per update (1..4); family: 0 previous-sample, 1 Ignagni
    midpoint   : 0 Earth terms at the update start, 1 at the extrapolated midpoint
    Returns the number of rows written.
    """
    n = dtheta.shape[0]
    if nsub < 1 or nsub > 4:
        raise ValueError("nsub must be 1..4")
    if family == 0 and nsub != 1:
        raise ValueError("family 0 (previous-sample) needs nsub == 1")
    if family != 0 and family != 1:
        raise ValueError("family must be 0 or 1")
    if n % nsub != 0 or (k_first - 1) % nsub != 0 or out_every % nsub != 0:
        raise ValueError("chunk length, k_first - 1 and out_every must be multiples of nsub")
    q0, q1, q2, q3 = state[0], state[1], state[2], state[3]
    vE, vN, vU = state[4], state[5], state[6]
    dlat, dlon, h = state[7], state[8], state[9]
    pa0, pa1, pa2 = hist[0], hist[1], hist[2]
    pb0, pb1, pb2 = hist[3], hist[4], hist[5]
    pvE, pvN, pvU = hist[6], hist[7], hist[8]
    pdlat, pdlon, ph = hist[9], hist[10], hist[11]
    lat0, h_ref = ref[0], ref[2]
    omega = earth[2]
    T = dt * nsub
    rows = 0
    # k of the last sample of the update; the row test is a countdown in updates
    k_end0 = k_first + nsub - 1
    until_out = (out_every - (k_end0 % out_every)) // nsub if k_end0 % out_every else 0
    for i in range(0, n, nsub):
        # ---- sums and corrections over the update
        if family == 0:
            a0, a1, a2 = dtheta[i, 0], dtheta[i, 1], dtheta[i, 2]
            b0, b1, b2 = dv[i, 0], dv[i, 1], dv[i, 2]
            ph0 = a0 + (pa1 * a2 - pa2 * a1) * (1.0 / 12.0)
            ph1 = a1 + (pa2 * a0 - pa0 * a2) * (1.0 / 12.0)
            ph2 = a2 + (pa0 * a1 - pa1 * a0) * (1.0 / 12.0)
            # sculling numerator; scaled by sk = 1/12 in the same expression as mechanize
            s0 = (pa1 * b2 - pa2 * b1) + (pb1 * a2 - pb2 * a1)
            s1 = (pa2 * b0 - pa0 * b2) + (pb2 * a0 - pb0 * a2)
            s2 = (pa0 * b1 - pa1 * b0) + (pb0 * a1 - pb1 * a0)
            sk = 1.0 / 12.0
        else:
            a0 = a1 = a2 = 0.0
            b0 = b1 = b2 = 0.0
            for j in range(nsub):
                a0 += dtheta[i + j, 0]
                a1 += dtheta[i + j, 1]
                a2 += dtheta[i + j, 2]
                b0 += dv[i + j, 0]
                b1 += dv[i + j, 1]
                b2 += dv[i + j, 2]
            c0 = c1 = c2 = 0.0
            s0 = s1 = s2 = 0.0
            for j in range(nsub):
                x0, x1, x2 = dtheta[i + j, 0], dtheta[i + j, 1], dtheta[i + j, 2]
                y0, y1, y2 = dv[i + j, 0], dv[i + j, 1], dv[i + j, 2]
                for m in range(j + 1, nsub):
                    kk = KTAB[nsub, j, m]
                    z0, z1, z2 = dtheta[i + m, 0], dtheta[i + m, 1], dtheta[i + m, 2]
                    w0, w1, w2 = dv[i + m, 0], dv[i + m, 1], dv[i + m, 2]
                    c0 += kk * (x1 * z2 - x2 * z1)
                    c1 += kk * (x2 * z0 - x0 * z2)
                    c2 += kk * (x0 * z1 - x1 * z0)
                    s0 += kk * ((x1 * w2 - x2 * w1) + (y1 * z2 - y2 * z1))
                    s1 += kk * ((x2 * w0 - x0 * w2) + (y2 * z0 - y0 * z2))
                    s2 += kk * ((x0 * w1 - x1 * w0) + (y0 * z1 - y1 * z0))
            ph0 = a0 + c0
            ph1 = a1 + c1
            ph2 = a2 + c2
            sk = 1.0

        # ---- Earth terms: at the update start, or at the extrapolated midpoint
        if midpoint == 1:
            eE = vE + 0.5 * (vE - pvE)
            eN = vN + 0.5 * (vN - pvN)
            eU = vU + 0.5 * (vU - pvU)
            elat = dlat + 0.5 * (dlat - pdlat)
            eh = h + 0.5 * (h - ph)
        else:
            eE, eN, eU = vE, vN, vU
            elat = dlat
            eh = h
        lat = lat0 + elat
        sL = math.sin(lat)
        cL = math.sqrt(1.0 - sL * sL)
        r_m, r_n = radii(earth, sL)
        i_m = 1.0 / (r_m + eh)
        i_n = 1.0 / (r_n + eh)
        g = gravity(earth, sL, eh)
        wieN = omega * cL
        wieU = omega * sL
        wenE = -eN * i_m
        wenN = eE * i_n
        wenU = wenN * sL / cL
        z0 = wenE * T
        z1 = (wieN + wenN) * T
        z2 = (wieU + wenU) * T

        # ---- velocity
        c0 = a1 * b2 - a2 * b1
        c1 = a2 * b0 - a0 * b2
        c2 = a0 * b1 - a1 * b0
        u0 = (b0 + 0.5 * c0 + (a1 * c2 - a2 * c1) * (1.0 / 6.0)
              + s0 * sk)
        u1 = (b1 + 0.5 * c1 + (a2 * c0 - a0 * c2) * (1.0 / 6.0)
              + s1 * sk)
        u2 = (b2 + 0.5 * c2 + (a0 * c1 - a1 * c0) * (1.0 / 6.0)
              + s2 * sk)
        vE1, vN1, vU1 = velocity_update(q0, q1, q2, q3, u0, u1, u2, z0, z1, z2, wenE, wenN,
                                        wenU, wieN, wieU, eE, eN, eU, g, T, vE, vN, vU,
                                        vertical)

        # ---- position (trapezoid)
        pvE, pvN, pvU = vE, vN, vU
        pdlat, pdlon, ph = dlat, dlon, h
        dlat, dlon, h = position_update(dlat, dlon, h, vE, vN, vU, vE1, vN1, vU1, i_m, i_n,
                                        cL, T, vertical, h_ref)
        vE, vN, vU = vE1, vN1, vU1

        # ---- attitude
        q0, q1, q2, q3 = attitude_update(q0, q1, q2, q3, ph0, ph1, ph2, z0, z1, z2)

        last = i + nsub - 1
        pa0, pa1, pa2 = dtheta[last, 0], dtheta[last, 1], dtheta[last, 2]
        pb0, pb1, pb2 = dv[last, 0], dv[last, 1], dv[last, 2]
        if until_out == 0:
            until_out = out_every // nsub
            write_row(out, rows, q0, q1, q2, q3, vE, vN, vU, dlat, dlon, h)
            rows += 1
        until_out -= 1
    state[0], state[1], state[2], state[3] = q0, q1, q2, q3
    state[4], state[5], state[6] = vE, vN, vU
    state[7], state[8], state[9] = dlat, dlon, h
    hist[0], hist[1], hist[2] = pa0, pa1, pa2
    hist[3], hist[4], hist[5] = pb0, pb1, pb2
    hist[6], hist[7], hist[8] = pvE, pvN, pvU
    hist[9], hist[10], hist[11] = pdlat, pdlon, ph
    return rows
