"""Kernels of the sensor errors on increments (numba): Eq. (10) and the stochastic terms.
The model, its parameters and its streams: ``rins.sensors``; the equations: docs/sensors.md.

Channels c = 0, 1, 2 are the gyros x, y, z (``out_dtheta``), 3, 4, 5 the accelerometers
(``out_dv``). ``P`` (6, P_SIZE + 4 M) holds the per-channel coefficients of the discrete
processes (built by ``rins.sensors.model``), ``S`` (6, S_SIZE + M) their state, ``rng``
(6, 4) uint64 the xoshiro256++ streams (``rins.core.random``), one per error source:
``RNG_WHITE + sensor``, ``RNG_GM + sensor``, ``RNG_RW + sensor`` (sensor 0 gyro, 1 accel).
Every stream advances by a fixed number of draws per sample (3 per axis triad, 3 M for
the Gauss-Markov sum) whatever the other sources do, so adding a source leaves the draws
of the others unchanged; the state lives in S and rng, so chunks of any size give the same
output.
"""
import math

from numba import njit

from .random import next_u64, normal, quarter

# columns of P
P_ASYM = 0        # half the scale-factor asymmetry: y += P_ASYM |x|
P_WHITE = 1       # per-sample sigma of the white part (ARW/VRW and the processes' residuals)
P_RW_SW = 2       # random-walk innovation sigma per sample
P_RW_A = 3        # weight of the previous random-walk state in the sample integral
P_RW_C = 4        # weight of the new random-walk state
P_QUANT = 5       # LSB of the output increments (0: not quantized)
P_SIZE = 6        # Gauss-Markov component m: P_SIZE + 4 m + (GM_PHI, GM_SW, GM_A, GM_C)
GM_PHI, GM_SW, GM_A, GM_C = 0, 1, 2, 3
# columns of S
S_RW = 0          # random-walk bias state
S_QRES = 1        # quantization residual carried to the next sample
S_SIZE = 2        # Gauss-Markov component m: S_SIZE + m
# rows of rng: one stream per channel and source (and Gauss-Markov component)
GM_MAX = 3                            # components of the flicker-like sum
RNG_WHITE, RNG_RW, RNG_GM = 0, 6, 12
RNG_ROWS = RNG_GM + 6 * GM_MAX


# fastmath given, not left out: see the fastmath rule in rins/core/__init__.py
@njit(cache=True, nogil=True, fastmath=False)
def apply_errors(dtheta, dv, dt, K_g, eps, K_a, nabla, out_dtheta, out_dv):
    """out = K @ in + bias * dt, per sample, for gyros (K_g, eps) and accelerometers (K_a, nabla).

    K_g, K_a (3, 3) = I + dK + dG; eps [rad/s], nabla [m/s^2] (3,).
    """
    n = dtheta.shape[0]
    for i in range(n):
        x0, x1, x2 = dtheta[i, 0], dtheta[i, 1], dtheta[i, 2]
        y0, y1, y2 = dv[i, 0], dv[i, 1], dv[i, 2]
        for j in range(3):
            out_dtheta[i, j] = K_g[j, 0] * x0 + K_g[j, 1] * x1 + K_g[j, 2] * x2 + eps[j] * dt
            out_dv[i, j] = K_a[j, 0] * y0 + K_a[j, 1] * y1 + K_a[j, 2] * y2 + nabla[j] * dt


@njit(cache=True, nogil=True)
def _rate_terms(dtheta, dv, P, G, out_dtheta, out_dv, asym, gsens):
    """Scale-factor asymmetry (both triads) and the gyros' g-sensitivity G @ dv."""
    n = dtheta.shape[0]
    for i in range(n):
        if gsens:
            v0, v1, v2 = dv[i, 0], dv[i, 1], dv[i, 2]
            for j in range(3):
                out_dtheta[i, j] += G[j, 0] * v0 + G[j, 1] * v1 + G[j, 2] * v2
        if asym:
            for j in range(3):
                out_dtheta[i, j] += P[j, P_ASYM] * abs(dtheta[i, j])
                out_dv[i, j] += P[3 + j, P_ASYM] * abs(dv[i, j])


@njit(cache=True, nogil=True)
def _white(out_dtheta, out_dv, P, rng, sensors):
    """out[i, a] += P[c, P_WHITE] w_i, one normal stream per channel c (row RNG_WHITE + c)."""
    for c in range(6):
        if not sensors[c // 3]:
            continue
        out = out_dtheta if c < 3 else out_dv
        a = c % 3
        g = P[c, P_WHITE]
        row = RNG_WHITE + c
        s0, s1, s2, s3 = rng[row, 0], rng[row, 1], rng[row, 2], rng[row, 3]
        for i in range(out.shape[0]):
            w, s0, s1, s2, s3 = normal(s0, s1, s2, s3)
            out[i, a] += g * w
        rng[row, 0], rng[row, 1], rng[row, 2], rng[row, 3] = s0, s1, s2, s3


@njit(cache=True, inline="always")
def _chain(out, a, b, phi, sw, ca, cc, s0, s1, s2, s3, r, k):
    """One Markov state through the chunk: b_k = phi b_{k-1} + sw w_k, out[k, a] +=
    ca b_{k-1} + cc b_k; innovations four per word (``quarter``), the word r and the
    quarters k used of it carried to the next chunk; whole words unrolled by four."""
    n = out.shape[0]
    i = 0
    while k < 4 and i < n:                       # the rest of the carried word
        bn = phi * b + sw * quarter(r, k)
        k += 1
        out[i, a] += ca * b + cc * bn
        b = bn
        i += 1
    while i + 4 <= n:
        r, s0, s1, s2, s3 = next_u64(s0, s1, s2, s3)
        b1 = phi * b + sw * quarter(r, 0)
        b2 = phi * b1 + sw * quarter(r, 1)
        b3 = phi * b2 + sw * quarter(r, 2)
        b4 = phi * b3 + sw * quarter(r, 3)
        out[i, a] += ca * b + cc * b1
        out[i + 1, a] += ca * b1 + cc * b2
        out[i + 2, a] += ca * b2 + cc * b3
        out[i + 3, a] += ca * b3 + cc * b4
        b = b4
        i += 4
    if i < n:                                    # a word begun for the next chunk
        r, s0, s1, s2, s3 = next_u64(s0, s1, s2, s3)
        k = 0
        while i < n:
            bn = phi * b + sw * quarter(r, k)
            k += 1
            out[i, a] += ca * b + cc * bn
            b = bn
            i += 1
    return b, s0, s1, s2, s3, r, k


@njit(cache=True, nogil=True)
def _markov(out_dtheta, out_dv, P, S, rng, n_gm, rw):
    """Integrals of the Markov bias states over each sample (exact discretisation).

    Gauss-Markov component m of channel c (n_gm[sensor] of them; stream row
    RNG_GM + GM_MAX c + m; the flicker sum's three in one loop on row RNG_GM + GM_MAX c)
    and the random walk (rw[sensor]; row RNG_RW + c):
    b_k = phi b_{k-1} + sw w_k, sample integral a b_{k-1} + c b_k (its residual, independent
    of the states, is in P_WHITE). The innovations w_k are ``quarter`` draws of unit
    variance: the states are sums of hundreds of them and only their second moments reach
    the output (docs/sensors.md). Each state's chain in its own stream and loop: 2-3 ns
    per sample and state, against 6 for the states interleaved with one stream per
    sensor. The partly used word and its count are kept in rng[row, 4:6]."""
    for c in range(6):
        t = c // 3
        out = out_dtheta if c < 3 else out_dv
        a = c % 3
        if n_gm[t] == 3:
            _flicker(out, a, P, S, c, rng, RNG_GM + GM_MAX * c)
        else:
            for m in range(n_gm[t]):
                col = P_SIZE + 4 * m
                _state(out, a, S, c, S_SIZE + m, P[c, col + GM_PHI], P[c, col + GM_SW],
                       P[c, col + GM_A], P[c, col + GM_C], rng, RNG_GM + GM_MAX * c + m)
        if rw[t]:
            _state(out, a, S, c, S_RW, 1.0, P[c, P_RW_SW], P[c, P_RW_A], P[c, P_RW_C], rng,
                   RNG_RW + c)


@njit(cache=True, nogil=True)
def _flicker(out, a, P, S, c, rng, row):
    """The three components of the flicker-like sum of channel c in one loop: one word of
    stream ``row`` per sample, its first three quarters the three innovations (3 ns per
    sample against 9 for three chains)."""
    p0, p1, p2 = P[c, P_SIZE + GM_PHI], P[c, P_SIZE + 4 + GM_PHI], P[c, P_SIZE + 8 + GM_PHI]
    w0, w1, w2 = P[c, P_SIZE + GM_SW], P[c, P_SIZE + 4 + GM_SW], P[c, P_SIZE + 8 + GM_SW]
    a0, a1, a2 = P[c, P_SIZE + GM_A], P[c, P_SIZE + 4 + GM_A], P[c, P_SIZE + 8 + GM_A]
    c0, c1, c2 = P[c, P_SIZE + GM_C], P[c, P_SIZE + 4 + GM_C], P[c, P_SIZE + 8 + GM_C]
    b0, b1, b2 = S[c, S_SIZE], S[c, S_SIZE + 1], S[c, S_SIZE + 2]
    s0, s1, s2, s3 = rng[row, 0], rng[row, 1], rng[row, 2], rng[row, 3]
    for i in range(out.shape[0]):
        r, s0, s1, s2, s3 = next_u64(s0, s1, s2, s3)
        n0 = p0 * b0 + w0 * quarter(r, 0)
        n1 = p1 * b1 + w1 * quarter(r, 1)
        n2 = p2 * b2 + w2 * quarter(r, 2)
        out[i, a] += (a0 * b0 + c0 * n0) + (a1 * b1 + c1 * n1) + (a2 * b2 + c2 * n2)
        b0, b1, b2 = n0, n1, n2
    S[c, S_SIZE], S[c, S_SIZE + 1], S[c, S_SIZE + 2] = b0, b1, b2
    rng[row, 0], rng[row, 1], rng[row, 2], rng[row, 3] = s0, s1, s2, s3


@njit(cache=True, inline="always")
def _state(out, a, S, c, col, phi, sw, ca, cc, rng, row):
    """``_chain`` of state S[c, col] with stream row ``row`` (state and stream stored back)."""
    b, s0, s1, s2, s3, r, k = _chain(out, a, S[c, col], phi, sw, ca, cc, rng[row, 0],
                                     rng[row, 1], rng[row, 2], rng[row, 3], rng[row, 4],
                                     int(rng[row, 5]))
    S[c, col] = b
    rng[row, 0], rng[row, 1], rng[row, 2], rng[row, 3], rng[row, 4] = s0, s1, s2, s3, r
    rng[row, 5] = k


@njit(cache=True, inline="always")
def _round_to(v, q, iq):
    """(output, residual) of v on the LSB grid q (iq = 1/q), or (v, 0) when q == 0."""
    if q > 0.0:
        o = q * math.floor(v * iq + 0.5)
        return o, v - o
    return v, 0.0


@njit(cache=True, inline="always")
def _inv(q):
    return 1.0 / q if q > 0.0 else 0.0


@njit(cache=True, nogil=True)
def _quantize(out_dtheta, out_dv, P, S):
    """Round each increment to its LSB, carrying the residual to the next sample.

    The six channels in one loop with a multiply by 1/q: the residual is a chain from
    sample to sample, so the chains are interleaved (one axis at a time with a division
    took 90 ns per sample, this 10-15)."""
    r0, r1, r2 = S[0, S_QRES], S[1, S_QRES], S[2, S_QRES]
    r3, r4, r5 = S[3, S_QRES], S[4, S_QRES], S[5, S_QRES]
    q0, q1, q2 = P[0, P_QUANT], P[1, P_QUANT], P[2, P_QUANT]
    q3, q4, q5 = P[3, P_QUANT], P[4, P_QUANT], P[5, P_QUANT]
    i0, i1, i2, i3, i4, i5 = _inv(q0), _inv(q1), _inv(q2), _inv(q3), _inv(q4), _inv(q5)
    for i in range(out_dtheta.shape[0]):
        out_dtheta[i, 0], r0 = _round_to(out_dtheta[i, 0] + r0, q0, i0)
        out_dtheta[i, 1], r1 = _round_to(out_dtheta[i, 1] + r1, q1, i1)
        out_dtheta[i, 2], r2 = _round_to(out_dtheta[i, 2] + r2, q2, i2)
        out_dv[i, 0], r3 = _round_to(out_dv[i, 0] + r3, q3, i3)
        out_dv[i, 1], r4 = _round_to(out_dv[i, 1] + r4, q4, i4)
        out_dv[i, 2], r5 = _round_to(out_dv[i, 2] + r5, q5, i5)
    S[0, S_QRES], S[1, S_QRES], S[2, S_QRES] = r0, r1, r2
    S[3, S_QRES], S[4, S_QRES], S[5, S_QRES] = r3, r4, r5


@njit(cache=True, nogil=True)
def apply_stochastic(dtheta, dv, P, S, G, rng, flags, out_dtheta, out_dv):
    """Add the rate-dependent and stochastic terms to ``out_*`` (which hold Eq. (10)'s
    deterministic part from ``apply_errors``), then quantize; state in S and rng.

    flags (int64): [asymmetry, g-sensitivity, white gyro, white accel, GM components gyro,
    GM components accel, random walk gyro, random walk accel, quantization].
    """
    if flags[0] or flags[1]:
        _rate_terms(dtheta, dv, P, G, out_dtheta, out_dv, flags[0], flags[1])
    if flags[4] or flags[5] or flags[6] or flags[7]:
        _markov(out_dtheta, out_dv, P, S, rng, flags[4:6], flags[6:8])
    if flags[2] or flags[3]:
        _white(out_dtheta, out_dv, P, rng, flags[2:4])
    if flags[8]:
        _quantize(out_dtheta, out_dv, P, S)


@njit(cache=True, nogil=True)
def accel_calibration_terms(dtheta, dv, dt, K2, R, w_prev, out_dv):
    """The accelerometer terms a systematic calibration estimates, added to ``out_dv``
    [m/s] per sample (between ``apply_errors`` and ``apply_stochastic``, so that they are
    quantized with the rest):

    * the quadratic (g^2) term K2[j] f_j^2, integrated over the sample as
      K2[j] dv_j^2 / dt (exact for a specific force constant within the sample);
    * the inner lever arms: accelerometer j sits at R[j] (m, s frame) from the IMU
      centre and senses [omega x (omega x r_j) + omega' x r_j]_j, omega = omega_is^s.
      Over sample k, omega is the sample's mean rate w_k = dtheta_k/dt [rad/s] and the
      integral of omega' is w_k - w_{k-1}: a sum over any span telescopes to the change
      of the rate, as the integral of omega' does (half a sample late within it).

    K2 (3,) [s^2/m]; R (3, 3) [m], row j accelerometer j; w_prev (4,): the previous
    sample's w (0:3) and 1.0 in 3 once there is one (the state across chunks; the first
    sample takes its own rate as the previous one)."""
    quad = K2[0] != 0.0 or K2[1] != 0.0 or K2[2] != 0.0
    lever = False
    for j in range(3):
        for c in range(3):
            if R[j, c] != 0.0:
                lever = True
    inv = 1.0 / dt
    for i in range(dtheta.shape[0]):
        if quad:
            for j in range(3):
                out_dv[i, j] += K2[j] * dv[i, j] * dv[i, j] * inv
        if lever:
            w0 = dtheta[i, 0] * inv
            w1 = dtheta[i, 1] * inv
            w2 = dtheta[i, 2] * inv
            if w_prev[3] == 0.0:
                w_prev[0], w_prev[1], w_prev[2], w_prev[3] = w0, w1, w2, 1.0
            d0 = w0 - w_prev[0]
            d1 = w1 - w_prev[1]
            d2 = w2 - w_prev[2]
            ww = w0 * w0 + w1 * w1 + w2 * w2
            for j in range(3):
                r0, r1, r2 = R[j, 0], R[j, 1], R[j, 2]
                wr = w0 * r0 + w1 * r1 + w2 * r2
                # omega x (omega x r) = omega (omega . r) - |omega|^2 r; (d omega) x r
                if j == 0:
                    out_dv[i, 0] += (w0 * wr - ww * r0) * dt + (d1 * r2 - d2 * r1)
                elif j == 1:
                    out_dv[i, 1] += (w1 * wr - ww * r1) * dt + (d2 * r0 - d0 * r2)
                else:
                    out_dv[i, 2] += (w2 * wr - ww * r2) * dt + (d0 * r1 - d1 * r0)
            w_prev[0], w_prev[1], w_prev[2] = w0, w1, w2


@njit(cache=True, nogil=True)
def bias_integrals(P, S, rng, flags, out_dtheta, out_dv):
    """The Markov and random-walk terms alone, per sample: ``out_*`` set to zero, then
    what ``apply_stochastic`` adds to its outputs for them (the same ``_markov`` on the
    same states, flags as there), S and rng advanced as it advances them.

    Run on copies of S and rng taken before ``apply_stochastic`` runs on the same
    samples, it gives the integral over each sample of the bias states that corrupted it
    ([rad] gyros, [m/s] accelerometers; IMU frame s), from the same draws: the truth of
    those states read, not drawn again. Samples in chunks of any size give the same."""
    out_dtheta[:] = 0.0
    out_dv[:] = 0.0
    if flags[4] or flags[5] or flags[6] or flags[7]:
        _markov(out_dtheta, out_dv, P, S, rng, flags[4:6], flags[6:8])
