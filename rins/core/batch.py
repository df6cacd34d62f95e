"""Batched Monte Carlo kernel of the static base (numba): K trajectories of one scenario in
one call, structure of arrays, noise from a counter-based generator.

What is shared and what is not. On a static base the exact increments (closed form,
``rins.core.static_imu``) and Eq. (10)'s deterministic part are the same for every
trajectory; only the stochastic sensor terms differ. So per block of samples the shared
part is computed once, and the loops over trajectories (the innermost loops) hold the
per-trajectory work: white noise, Markov bias states, the mechanization. Every
per-trajectory quantity is a row of one array ``X`` (NX, K), trajectory k in column k,
so that the inner loops read and write unit-stride rows and LLVM vectorises them (AVX2:
four trajectories per instruction).

Counter-based noise. Word ``slot`` of sample k of trajectory j is

    mix64(stream_j + (k * SLOTS + slot) * GAMMA)

(``mix64`` the SplitMix64 finaliser, Steele, Lea and Flood 2014, "Fast splittable
pseudorandom number generators", OOPSLA; GAMMA the golden-ratio increment): a random
access into the SplitMix64 sequence that starts at ``stream_j``, itself derived from the
trajectory's seed by ``numpy.random.SeedSequence`` (``rins.montecarlo``). A draw depends on
(seed, sample, slot) only: not on K, on the trajectory's column, on the chunking or on
the thread that computes it.

Gaussian: Box-Muller on one word, branch-free, in plain arithmetic LLVM vectorises (no
libm call): 40 bits give u in (0, 1), its log from the exponent and mantissa bits (an
``intrinsic`` bit cast, below) and the atanh series on [1/sqrt 2, sqrt 2); 22 bits give an
angle in (-pi/4, pi/4), whose sine and cosine are Taylor polynomials; two bits pick the
octant pair (a sign and a swap of the two outputs), which makes the angle uniform on the
circle. |z| <= sqrt(2 * 41 ln 2) = 7.5 (a normal exceeds it with probability 6e-14).
The Markov bias states take uniform innovations of unit variance, 16 bits each, three
to a word (as ``rins.core.sensors._flicker``: the states are sums of hundreds of them and
only their second moments reach the output).

Slots per sample: 0-2 the white-noise pairs (gyro x y, gyro z accel x, accel y z), 3-5 the
Gauss-Markov component m of the gyros (3 + m) and 6-8 of the accelerometers, 9 and 10 the
random-walk innovations of gyros and accelerometers; sample indices from 2^62 on are the
one-time draws (turn-on biases, the Gauss-Markov steady-state starts).

Mechanization: that of ``rins.core.strapdown.mechanize`` (previous-sample coning and
sculling, its velocity update spelled out), branch-free and without libm: sin and cos of the
latitude from those of the reference and Taylor polynomials of the offset dlat (exact for
|dlat| <= DLAT_MAX = 0.2 rad), 1/sqrt(1 - e2 sin^2 L) by its binomial series, one division
for the five reciprocals, and the rotation-vector quaternions by their Taylor branch
alone (mechanize takes it below |phi| = 1e-2 rad). The largest |phi|^2 and |dlat| of each
trajectory are kept (rows X_N2, X_DL) so the Python layer refuses a run that left those
ranges. The update is six loops over the tile (Earth terms in two, the sculling, the
velocity and position, the coning with the rotation quaternions, their products), handing
their results on in work rows (X_W, X_E): as one loop of 330 instructions it took a fifth
longer (``nav_stage``).
Multiply-adds are fused (fastmath "contract" alone, as mechanize); every loop over a tile
has the constant trip count TILE, a multiple of the vector width, so every trajectory
runs through the same vector code and its bits do not depend on K, on its column or on
the thread split.

One module of some 610 lines: the generator, the polynomials and the two stages share
the tile layout (the X_* rows and their unsigned offsets) and inline one another; split,
one layout would be spread over files.
"""
import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from .rotations import quat_mul, quat_rotate
from .sensors import (GM_A, GM_C, GM_PHI, GM_SW, P_RW_A, P_RW_C, P_RW_SW, P_SIZE, P_WHITE,
                      apply_errors)
from .static_imu import static_rotating_increments
from .strapdown import PREV_SIZE, STATE_SIZE

# rows of the per-trajectory array, tile by tile: X (n_tiles, NX, TILE), flattened
X_STATE = 0                     # the mechanization state (STATE_SIZE rows, rins.nav.state)
X_PREV = X_STATE + STATE_SIZE   # the previous measured increments (6)
X_GM = X_PREV + PREV_SIZE       # Gauss-Markov states: row X_GM + 6 m + channel, m < GM_MAX
GM_MAX = 3
X_RW = X_GM + 6 * GM_MAX        # random-walk states, one per channel
X_BIAS = X_RW + 6               # constant bias per channel [rad/s, m/s^2] (with the turn-on draw)
X_N2 = X_BIAS + 6               # largest |phi|^2 [rad^2] of an update so far
X_DL = X_N2 + 1                 # largest |dlat| [rad] so far (the polynomials' range)
X_M = X_DL + 1                  # the measured increments of the sample (work rows, 6)
X_W = X_M + 6                   # the white-noise words of the sample, as float64 bits (3);
                                # then nav_stage's work rows
X_S = X_W + 3                   # the trajectory's stream start (uint64 bits in a float64)
X_E = X_S + 1                   # the Earth terms of the update (work rows of nav_stage, 8)
NX = X_E + 8
# the counter layout
SLOTS = 12
SLOT_WHITE, SLOT_GM, SLOT_RW = 0, 3, 9
ONCE = 1 << 62                  # first sample index of the one-time draws
TAYLOR_N2 = 1e-4                # |phi|^2 below which mechanize takes the Taylor branch
DLAT_MAX = 0.2                  # |dlat| [rad] within which sin_cos_small is exact (1270 km)
BLOCK = 512                     # samples of shared increments computed at once
# trajectories of a tile: a compile-time constant, so that every row of a tile is a fixed
# distance from the others and LLVM needs no run-time alias check to vectorise (with the
# rows as separate arrays or a run-time stride it needed hundreds and did not); the tile's
# NX x TILE floats (34 KB, about L1's 32 KB) stay in L1 and L2 through a block of samples
# (TILE = 128 measured no faster and pads a small K to twice as many lanes)
TILE = 64
# unsigned offsets of the rows in a tile (an unsigned index has no wrap-around select,
# which hid the constant distances between the rows from LLVM)
_T1, _T2, _T3, _T4, _T5 = (np.uint64(r * TILE) for r in range(1, 6))
_OV, _OP = np.uint64(4 * TILE), np.uint64(7 * TILE)
_OR, _OM, _ON2 = np.uint64(X_PREV * TILE), np.uint64(X_M * TILE), np.uint64(X_N2 * TILE)
_OW, _OS = np.uint64(X_W * TILE), np.uint64(X_S * TILE)
_ODL = np.uint64(X_DL * TILE)
_OE = np.uint64(X_E * TILE)
_T6, _T7 = np.uint64(6 * TILE), np.uint64(7 * TILE)

# multiply-adds fused (as mechanize): a third fewer floating-point instructions. A tile's
# loops have a constant trip count that is a multiple of the vector width, so every
# trajectory goes through the same vector code (no scalar remainder that could fuse
# otherwise) and its bits still do not depend on K or on its column; draw_normals, whose
# loop has a remainder, does not fuse.
_CONTRACT = {"contract"}

_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_ONE = np.uint64(0x3FF0000000000000)          # the bits of 1.0
_MANT = np.uint64(0x000FFFFFFFFFFFFF)
_MAGIC = np.uint64(0x4330000000000000)        # the bits of 2^52
_S30, _S27, _S31 = np.uint64(30), np.uint64(27), np.uint64(31)
_LN2 = math.log(2.0)
_SQRT2 = math.sqrt(2.0)
_SQRT12 = math.sqrt(12.0)
_PI4 = 0.25 * math.pi


@intrinsic
def _f64_from_bits(typingctx, x):
    """The float64 whose bits are the uint64 ``x`` (a bit cast: LLVM vectorises it)."""
    sig = types.float64(types.uint64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return sig, codegen


@intrinsic
def _bits_of_f64(typingctx, x):
    """The bits of the float64 ``x`` as a uint64."""
    sig = types.uint64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return sig, codegen


@njit(cache=True, inline="always")
def mix64(z):
    """SplitMix64's finaliser (variant 13 of Stafford's mixers) of the uint64 z."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True, inline="always")
def word(stream, k, slot):
    """The random word ``slot`` of sample ``k`` (uint64 counter) of the stream ``stream``."""
    return mix64(stream + (k * np.uint64(SLOTS) + np.uint64(slot)) * _GAMMA)


@njit(cache=True, error_model="numpy", inline="always")
def log_unit(u):
    """ln(u) for a normal float64 u > 0, branch-free: exponent and mantissa from the bits,
    the mantissa moved into [1/sqrt 2, sqrt 2), then 2 atanh((m - 1) / (m + 1)) to s^15
    (|s| <= 0.1716: the first term left out is below 2e-14 absolute, far below what a
    test of the normal law can resolve; every added term costs a multiply-add per draw)."""
    b = _bits_of_f64(u)
    # the exponent as an exact float: its 11 bits in the mantissa of 2^52
    e = _f64_from_bits(_MAGIC | (b >> np.uint64(52))) - 4503599627371519.0  # 2^52 + 1023
    m = _f64_from_bits((b & _MANT) | _ONE)
    big = 1.0 if m > _SQRT2 else 0.0
    m = m * (1.0 - 0.5 * big)
    e = e + big
    s = (m - 1.0) / (m + 1.0)
    s2 = s * s
    p = 1.0 / 15.0
    p = p * s2 + 1.0 / 13.0
    p = p * s2 + 1.0 / 11.0
    p = p * s2 + 1.0 / 9.0
    p = p * s2 + 1.0 / 7.0
    p = p * s2 + 1.0 / 5.0
    p = p * s2 + 1.0 / 3.0
    p = p * s2 + 1.0
    return e * _LN2 + 2.0 * s * p


@njit(cache=True, inline="always")
def sin_cos_quarter(x):
    """(sin x, cos x) for |x| <= pi/4 by Taylor polynomials to x^13 and x^14 (the first
    term left out is below 4e-13: the angle of a normal pair, not a navigation angle)."""
    x2 = x * x
    s = 1.0 / 6227020800.0
    s = s * x2 - 1.0 / 39916800.0
    s = s * x2 + 1.0 / 362880.0
    s = s * x2 - 1.0 / 5040.0
    s = s * x2 + 1.0 / 120.0
    s = s * x2 - 1.0 / 6.0
    s = x + x * x2 * s
    c = -1.0 / 87178291200.0
    c = c * x2 + 1.0 / 479001600.0
    c = c * x2 - 1.0 / 3628800.0
    c = c * x2 + 1.0 / 40320.0
    c = c * x2 - 1.0 / 720.0
    c = c * x2 + 1.0 / 24.0
    c = c * x2 - 0.5
    c = 1.0 + x2 * c
    return s, c


@njit(cache=True, error_model="numpy", inline="always")
def normal_pair(r):
    """Two independent standard normals from the 64-bit word r (Box-Muller, branch-free).

    Bits 63-24: u = 2 - (1 + (m + 1/2) 2^-40) in (0, 1); bits 23-2: the angle
    x = (f - 3/2) pi/2 with f in (1, 2) of 22 bits; bit 1 the sign of cos x, bit 0 a swap
    of the two outputs."""
    u = 2.0 - _f64_from_bits(_ONE | ((r >> np.uint64(24)) << np.uint64(12)) | np.uint64(1 << 11))
    rho = math.sqrt(-2.0 * log_unit(u))
    f = _f64_from_bits(_ONE | (((r >> np.uint64(2)) & np.uint64(0x3FFFFF)) << np.uint64(30))
                       | np.uint64(1 << 29))
    s, c = sin_cos_quarter((f - 1.5) * (2.0 * _PI4))
    # bits as exact 0.0 / 1.0: in the mantissa of 2^52, less 2^52
    sign = _f64_from_bits(_MAGIC | ((r >> np.uint64(1)) & np.uint64(1))) - 4503599627370496.0
    w = _f64_from_bits(_MAGIC | (r & np.uint64(1))) - 4503599627370496.0
    c = c * (1.0 - 2.0 * sign)
    # exact blends: one of the two products is by 0, the other by 1
    return rho * (s * w + c * (1.0 - w)), rho * (c * w + s * (1.0 - w))


@njit(cache=True, inline="always")
def quarter_draw(r, q):
    """Draw q (0..2) of the word r: its 16-bit field q as a uniform draw on 2^16 levels in
    (-sqrt 3, sqrt 3), mean 0, variance 1 - 2^-32 (``rins.core.random.quarter``'s law)."""
    bits = (r >> np.uint64(48 - 16 * q)) & np.uint64(0xFFFF)
    f = _f64_from_bits(_ONE | (bits << np.uint64(36)) | np.uint64(1 << 35))
    return (f - 1.5) * _SQRT12


@njit(cache=True, inline="always")
def sin_cos_small(d):
    """(sin d, cos d) for |d| <= DLAT_MAX by Taylor polynomials to d^11 and d^12 (the first
    terms left out are below 2e-18 and 3e-20)."""
    d2 = d * d
    s = -1.0 / 39916800.0
    s = s * d2 + 1.0 / 362880.0
    s = s * d2 - 1.0 / 5040.0
    s = s * d2 + 1.0 / 120.0
    s = s * d2 - 1.0 / 6.0
    s = d + d * d2 * s
    c = 1.0 / 479001600.0
    c = c * d2 - 1.0 / 3628800.0
    c = c * d2 + 1.0 / 40320.0
    c = c * d2 - 1.0 / 720.0
    c = c * d2 + 1.0 / 24.0
    c = c * d2 - 0.5
    c = 1.0 + d2 * c
    return s, c


@njit(cache=True, inline="always")
def inv_sqrt_1m(x):
    """1 / sqrt(1 - x) for 0 <= x <= 0.0067 (e2 sin^2 L of WGS-84) by its binomial series
    to x^8 (the first term left out is below 1e-19): multiply-adds instead of a vector
    square root and division."""
    p = 6435.0 / 32768.0
    p = p * x + 429.0 / 2048.0
    p = p * x + 231.0 / 1024.0
    p = p * x + 63.0 / 256.0
    p = p * x + 35.0 / 128.0
    p = p * x + 5.0 / 16.0
    p = p * x + 3.0 / 8.0
    p = p * x + 0.5
    return 1.0 + x * p


@njit(cache=True, inline="always")
def quat_small(x, y, z):
    """Quaternion of the rotation vector (x, y, z) [rad] by the Taylor branch of
    ``rins.core.rotations.quat_from_rotvec`` to |phi|^4 (valid for |phi|^2 < TAYLOR_N2,
    where the |phi|^6 terms it leaves out are below 2.2e-17, a fifth of an ulp of 1)."""
    n2 = x * x + y * y + z * z
    c = 1.0 + n2 * (n2 * (1.0 / 384.0) - 1.0 / 8.0)
    s = 0.5 + n2 * (n2 * (1.0 / 3840.0) - 1.0 / 48.0)
    return c, s * x, s * y, s * z


@njit(cache=True, nogil=True, error_model="numpy")
def draw_normals(streams, k, n_pairs, out):
    """out[2 p + i, j] = output i of ``normal_pair`` of word p of sample k (uint64) of
    stream j, p < n_pairs: the one-time draws (turn-on biases, initial states)."""
    for p in range(n_pairs):
        for j in range(streams.shape[0]):
            z0, z1 = normal_pair(word(streams[j], k, p))
            out[2 * p, j] = z0
            out[2 * p + 1, j] = z1


@njit(cache=True, inline="always")
def _lanes(X):
    """TILE, as a value LLVM cannot fold (X holds whole tiles): a loop of TILE lanes whose
    trip count is known at compile time is unrolled whole, which took most of the
    compile time (28 s for the Markov loops) for no speed."""
    return np.uint64(X.shape[0] // (X.shape[0] // TILE))


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_CONTRACT)
def _markov_triad(X, o, kc, P, t, m, gm):
    """The three Markov states of sensor t (0 gyro, 1 accel) of one kind through sample
    kc / SLOTS of a tile: Gauss-Markov component m (gm = 1) or the random walk (gm = 0;
    phi = 1), b_k = phi b_{k-1} + sw w_k added to the increments as a b_{k-1} + c b_k.
    One word a triad, its three quarters the three channels' innovations."""
    c = 3 * t
    rm = o + np.uint64((X_M + c) * TILE)
    os_ = o + _OS
    if gm:
        col = P_SIZE + 4 * m
        slot = SLOT_GM + 3 * t + m
        rs = o + np.uint64((X_GM + 6 * m + c) * TILE)
        p0, p1, p2 = P[c, col + GM_PHI], P[c + 1, col + GM_PHI], P[c + 2, col + GM_PHI]
        w0, w1, w2 = P[c, col + GM_SW], P[c + 1, col + GM_SW], P[c + 2, col + GM_SW]
        a0, a1, a2 = P[c, col + GM_A], P[c + 1, col + GM_A], P[c + 2, col + GM_A]
        e0, e1, e2 = P[c, col + GM_C], P[c + 1, col + GM_C], P[c + 2, col + GM_C]
    else:
        slot = SLOT_RW + t
        rs = o + np.uint64((X_RW + c) * TILE)
        p0 = p1 = p2 = 1.0
        w0, w1, w2 = P[c, P_RW_SW], P[c + 1, P_RW_SW], P[c + 2, P_RW_SW]
        a0, a1, a2 = P[c, P_RW_A], P[c + 1, P_RW_A], P[c + 2, P_RW_A]
        e0, e1, e2 = P[c, P_RW_C], P[c + 1, P_RW_C], P[c + 2, P_RW_C]
    ctr = (kc + np.uint64(slot)) * _GAMMA
    for j in range(_lanes(X)):
        r = mix64(_bits_of_f64(X[os_ + j]) + ctr)
        s0, s1, s2 = X[rs + j], X[rs + _T1 + j], X[rs + _T2 + j]
        n0 = p0 * s0 + w0 * quarter_draw(r, 0)
        n1 = p1 * s1 + w1 * quarter_draw(r, 1)
        n2 = p2 * s2 + w2 * quarter_draw(r, 2)
        X[rm + j] += a0 * s0 + e0 * n0
        X[rm + _T1 + j] += a1 * s1 + e1 * n1
        X[rm + _T2 + j] += a2 * s2 + e2 * n2
        X[rs + j], X[rs + _T1 + j], X[rs + _T2 + j] = n0, n1, n2


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_CONTRACT)
def sensor_stage(k, s, mth, mdv, dt, P, n_gm, rw, white, X, o):
    """The measured increments of sample k (int) of one tile into its rows X_M .. X_M+5.

    mth[s], mdv[s] (3,): the shared part (Eq. (10) of the exact increments, rad and m/s;
    rows of the (BLOCK, 3) arrays, not slices: a slice per call costs reference counts);
    dt [s]; P the channel coefficients of ``rins.sensors.SensorModel`` (P_WHITE the
    per-sample white sigma, the Gauss-Markov and random-walk columns); n_gm (2,)
    components per sensor (0..3), rw, white (2,) flags; X the flat tiled rows, the tile's
    from offset o (its bias states advance in place; its streams in row X_S: with
    everything in one array, the rows are at fixed distances and LLVM vectorises every
    loop without run-time alias checks). Each term in its own loop over the tile's trajectories, so
    that every loop is branch-free and vectorises; the sum order is fixed: shared, bias,
    Gauss-Markov components, random walk, white noise.
    """
    kc = np.uint64(k) * np.uint64(SLOTS)
    os_ = o + _OS
    for c in range(6):
        d = mth[s, c] if c < 3 else mdv[s, c - 3]
        rb = o + np.uint64((X_BIAS + c) * TILE)
        rm = o + np.uint64((X_M + c) * TILE)
        for j in range(np.uint64(TILE)):
            X[rm + j] = d + X[rb + j] * dt
    # each state kind, sensor and component in a loop of its own (a kernel of its own:
    # inlined, with the component and sensor as constants, its eight copies took 20 s to
    # compile for the same speed)
    for t in range(2):
        for m in range(n_gm[t]):
            _markov_triad(X, o, kc, P, t, m, 1)
        if rw[t]:
            _markov_triad(X, o, kc, P, t, 0, 0)
    if white[0] or white[1]:
        g0, g1, g2 = P[0, P_WHITE], P[1, P_WHITE], P[2, P_WHITE]
        g3, g4, g5 = P[3, P_WHITE], P[4, P_WHITE], P[5, P_WHITE]
        c0 = (kc + np.uint64(SLOT_WHITE)) * _GAMMA
        c1 = (kc + np.uint64(SLOT_WHITE + 1)) * _GAMMA
        c2 = (kc + np.uint64(SLOT_WHITE + 2)) * _GAMMA
        m0 = o + _OM
        w0 = o + _OW
        # the words first, the normals from them in a second loop: as one loop LLVM's
        # cost model left it scalar (36 ns per trajectory-step for the six normals)
        for j in range(np.uint64(TILE)):
            s = _bits_of_f64(X[os_ + j])
            X[w0 + j] = _f64_from_bits(mix64(s + c0))
            X[w0 + _T1 + j] = _f64_from_bits(mix64(s + c1))
            X[w0 + _T2 + j] = _f64_from_bits(mix64(s + c2))
        for j in range(np.uint64(TILE)):
            z0, z1 = normal_pair(_bits_of_f64(X[w0 + j]))
            z2, z3 = normal_pair(_bits_of_f64(X[w0 + _T1 + j]))
            z4, z5 = normal_pair(_bits_of_f64(X[w0 + _T2 + j]))
            X[m0 + j] += g0 * z0
            X[m0 + _T1 + j] += g1 * z1
            X[m0 + _T2 + j] += g2 * z2
            X[m0 + _T3 + j] += g3 * z3
            X[m0 + _T4 + j] += g4 * z4
            X[m0 + _T5 + j] += g5 * z5


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_CONTRACT)
def nav_stage(X, o, dt, earth, lat0, h_ref, vertical):
    """One mechanization update of the tile at offset o of X from its measured increments
    (rows X_M .. X_M+5, rad and m/s): ``rins.core.strapdown.mechanize``'s step on its
    rows (state, previous increments; the largest |phi|^2 into X_N2, the largest |dlat|
    into X_DL). earth the
    parameter vector, lat0 [rad] and h_ref [m] of the reference, vertical 0 free, 1 fixed."""
    omega = earth[2]
    e_a, e_e2 = earth[0], earth[1]
    ge0, ge1, ge2, ge3, ge4 = earth[3], earth[4], earth[5], earth[6], earth[7]
    sL0, cL0 = math.sin(lat0), math.cos(lat0)
    free = 1.0 - vertical
    held = h_ref * vertical
    # the update in six loops over the tile, each short: as one loop of 330 instructions
    # (a dependency chain of some fifty operations: polynomials, the division, the
    # quaternion products) it took 19 ns per trajectory, as these six 15.5 ns, the same
    # bits to an ulp (interleaved A/B, one thread; likely the out-of-order window, which overlaps
    # the iterations of a short loop but not of a long one; not profiled). The two
    # halves of a tile side by side in one loop measured slower: LLVM placed them one
    # after the other. Between the loops the work rows X_W (sin L, cos L,
    # 1/sqrt(1 - e2 sin^2 L); then u; then q(-z)) and X_E .. X_E+7 (z, the N and U
    # components of 2 omega_ie + omega_en, g, 1/(R_M + h), 1/((R_N + h) cos L); then
    # q(phi))
    #
    # 1. Earth terms at t_{k-1}: rins.core.earth's radii and gravity spelled out; sine
    #    and cosine of lat0 + dlat from those of lat0 and polynomials in dlat, 1/sqrt(w)
    #    by its series, the five reciprocals of mechanize from one division (vector
    #    square roots and divisions cost a dozen multiply-adds each)
    for l in range(np.uint64(TILE)):
        j = o + l
        dlat = X[j + _OP]
        sd, cd = sin_cos_small(dlat)
        sL = sL0 * cd + cL0 * sd
        cL = cL0 * cd - sL0 * sd
        X[j + _OW] = sL
        X[j + _OW + _T1] = cL
        X[j + _OW + _T2] = inv_sqrt_1m(e_e2 * (sL * sL))
        ad = abs(dlat)
        dlo = X[j + _ODL]
        X[j + _ODL] = ad if ad > dlo else dlo
    for l in range(np.uint64(TILE)):
        j = o + l
        vE, vN = X[j + _OV], X[j + _OV + _T1]
        h = X[j + _OP + _T2]
        sL, cL, isq = X[j + _OW], X[j + _OW + _T1], X[j + _OW + _T2]
        s2 = sL * sL
        r_n = e_a * isq
        r_m = e_a * (1.0 - e_e2) * isq * isq * isq
        rh_m = r_m + h
        rh_n = r_n + h
        inv = 1.0 / (rh_m * rh_n * cL)
        i_m = rh_n * cL * inv
        i_n = rh_m * cL * inv
        i_c = rh_m * rh_n * inv                 # 1 / cos(lat)
        g0 = ge0 * (1.0 + ge1 * s2) * isq        # rins.core.earth.gravity's 1/sqrt(w)
        g = g0 * (1.0 - (ge2 + ge3 * s2) * h + ge4 * h * h)
        wieN = omega * cL
        wieU = omega * sL
        wenE = -vN * i_m
        wenN = vE * i_n
        wenU = wenN * sL * i_c
        X[j + _OE] = wenE * dt
        X[j + _OE + _T1] = (wieN + wenN) * dt
        X[j + _OE + _T2] = (wieU + wenU) * dt
        X[j + _OE + _T3] = 2.0 * wieN + wenN
        X[j + _OE + _T4] = 2.0 * wieU + wenU
        X[j + _OE + _T5] = g
        X[j + _OE + _T6] = i_m
        X[j + _OE + _T7] = i_n * i_c

    # 3. velocity: rotation compensation to second order, sculling, into the work rows
    #    X_W (free again); then rins.core.strapdown.velocity_update with its
    #    k = 2 omega_ie + omega_en from the work rows; 4. position:
    #    rins.core.strapdown.position_update with 1/cos(lat) as a product
    for l in range(np.uint64(TILE)):
        j = o + l
        a0, a1, a2 = X[j + _OM], X[j + _OM + _T1], X[j + _OM + _T2]
        b0, b1, b2 = X[j + _OM + _T3], X[j + _OM + _T4], X[j + _OM + _T5]
        pa0, pa1, pa2 = X[j + _OR], X[j + _OR + _T1], X[j + _OR + _T2]
        pb0, pb1, pb2 = X[j + _OR + _T3], X[j + _OR + _T4], X[j + _OR + _T5]
        c0 = a1 * b2 - a2 * b1
        c1 = a2 * b0 - a0 * b2
        c2 = a0 * b1 - a1 * b0
        X[j + _OW] = (b0 + 0.5 * c0 + (a1 * c2 - a2 * c1) * (1.0 / 6.0)
                      + ((pa1 * b2 - pa2 * b1) + (pb1 * a2 - pb2 * a1)) * (1.0 / 12.0))
        X[j + _OW + _T1] = (b1 + 0.5 * c1 + (a2 * c0 - a0 * c2) * (1.0 / 6.0)
                            + ((pa2 * b0 - pa0 * b2) + (pb2 * a0 - pb0 * a2)) * (1.0 / 12.0))
        X[j + _OW + _T2] = (b2 + 0.5 * c2 + (a0 * c1 - a1 * c0) * (1.0 / 6.0)
                            + ((pa0 * b1 - pa1 * b0) + (pb0 * a1 - pb1 * a0)) * (1.0 / 12.0))
    for l in range(np.uint64(TILE)):
        j = o + l
        q0, q1, q2, q3 = X[j], X[j + _T1], X[j + _T2], X[j + _T3]
        vE, vN, vU = X[j + _OV], X[j + _OV + _T1], X[j + _OV + _T2]
        z0, z1, z2 = X[j + _OE], X[j + _OE + _T1], X[j + _OE + _T2]
        k1, k2, g = X[j + _OE + _T3], X[j + _OE + _T4], X[j + _OE + _T5]
        i_m, i_nc = X[j + _OE + _T6], X[j + _OE + _T7]
        u0, u1, u2 = X[j + _OW], X[j + _OW + _T1], X[j + _OW + _T2]
        k0 = -vN * i_m                          # omega_en's E
        n0, n1, n2 = quat_rotate(q0, q1, q2, q3, u0, u1, u2)
        dvE = n0 - 0.5 * (z1 * n2 - z2 * n1)
        dvN = n1 - 0.5 * (z2 * n0 - z0 * n2)
        dvU = n2 - 0.5 * (z0 * n1 - z1 * n0)
        vE1 = vE + dvE - (k1 * vU - k2 * vN) * dt
        vN1 = vN + dvN - (k2 * vE - k0 * vU) * dt
        # the vertical channel by exact products with free = 1 - vertical (0 or 1), not
        # a branch, for which LLVM compiled the loop twice (0.6 s); + 0.0 makes a held
        # v_U +0.0 as mechanize's, not -0.0
        vU1 = free * (vU + dvU - ((k0 * vN - k1 * vE) + g) * dt) + 0.0
        X[j + _OV], X[j + _OV + _T1], X[j + _OV + _T2] = vE1, vN1, vU1
        X[j + _OP] += 0.5 * (vN + vN1) * i_m * dt
        X[j + _OP + _T1] += 0.5 * (vE + vE1) * i_nc * dt
        X[j + _OP + _T2] = held + free * (X[j + _OP + _T2] + 0.5 * (vU + vU1) * dt)

    # 2. coning and 5. attitude (rins.core.strapdown.attitude_update on the Taylor
    #    branch): the quaternions of phi and -z into the work rows X_E+3 .. X_E+6 and
    #    X_W, X_E+7 (the previous increments advance), then the products (split so, 4 %
    #    faster than with the quaternions in the products' loop)
    for l in range(np.uint64(TILE)):
        j = o + l
        a0, a1, a2 = X[j + _OM], X[j + _OM + _T1], X[j + _OM + _T2]
        pa0, pa1, pa2 = X[j + _OR], X[j + _OR + _T1], X[j + _OR + _T2]
        ph0 = a0 + (pa1 * a2 - pa2 * a1) * (1.0 / 12.0)
        ph1 = a1 + (pa2 * a0 - pa0 * a2) * (1.0 / 12.0)
        ph2 = a2 + (pa0 * a1 - pa1 * a0) * (1.0 / 12.0)
        e0, e1, e2, e3 = quat_small(ph0, ph1, ph2)
        m0, m1, m2, m3 = quat_small(-X[j + _OE], -X[j + _OE + _T1], -X[j + _OE + _T2])
        X[j + _OE + _T3], X[j + _OE + _T4], X[j + _OE + _T5], X[j + _OE + _T6] = e0, e1, e2, e3
        X[j + _OW], X[j + _OW + _T1], X[j + _OW + _T2], X[j + _OE + _T7] = m0, m1, m2, m3
        n2 = ph0 * ph0 + ph1 * ph1 + ph2 * ph2
        n2o = X[j + _ON2]
        X[j + _ON2] = n2 if n2 > n2o else n2o
        X[j + _OR], X[j + _OR + _T1], X[j + _OR + _T2] = a0, a1, a2
        X[j + _OR + _T3] = X[j + _OM + _T3]
        X[j + _OR + _T4] = X[j + _OM + _T4]
        X[j + _OR + _T5] = X[j + _OM + _T5]
    for l in range(np.uint64(TILE)):
        j = o + l
        q0, q1, q2, q3 = X[j], X[j + _T1], X[j + _T2], X[j + _T3]
        e0, e1, e2, e3 = X[j + _OE + _T3], X[j + _OE + _T4], X[j + _OE + _T5], X[j + _OE + _T6]
        m0, m1, m2, m3 = X[j + _OW], X[j + _OW + _T1], X[j + _OW + _T2], X[j + _OE + _T7]
        r0, r1, r2, r3 = quat_mul(q0, q1, q2, q3, e0, e1, e2, e3)
        r0, r1, r2, r3 = quat_mul(m0, m1, m2, m3, r0, r1, r2, r3)
        f = 1.5 - 0.5 * (r0 * r0 + r1 * r1 + r2 * r2 + r3 * r3)
        X[j], X[j + _T1], X[j + _T2], X[j + _T3] = r0 * f, r1 * f, r2 * f, r3 * f


# nogil: rins.montecarlo runs one call per thread, each on its own trajectories
@njit(cache=True, nogil=True, error_model="numpy", fastmath=_CONTRACT)
def batch_chunk(k_first, n, dt, alpha0, omega_c, w_b, f_b, K_g, eps, K_a, nabla, P, n_gm, rw,
                white, earth, ref, vertical, X, out_every, out, th, dv, mth, mdv):
    """Samples k_first .. k_first+n-1 of the trajectories whose rows are X (flat
    n_tiles x NX x TILE).

    dt [s]; alpha0 [rad], omega_c [rad/s], w_b [rad/s], f_b [m/s^2]: the closed form of
    ``rins.core.static_imu``; K_g, eps, K_a, nabla: Eq. (10) shared by all
    (``rins.core.sensors.apply_errors``); P, n_gm, rw, white: the stochastic terms of
    ``sensor_stage``; earth, ref [lat0, lon0, h_ref], vertical as
    ``mechanize``. out (rows, STATE_SIZE, n_tiles TILE): the states after every sample
    whose index is a multiple of out_every; th, dv, mth, mdv (BLOCK, 3) work arrays.
    Tile by tile through a whole block of samples, while the tile's rows stay in L1.
    Returns the number of output rows written.
    """
    n_tiles = X.shape[0] // (NX * TILE)
    lat0, h_ref = ref[0], ref[2]
    rows = 0
    i = 0
    while i < n:
        c = min(th.shape[0], n - i)
        k0 = k_first + i
        static_rotating_increments(k0, dt, alpha0, omega_c, w_b, f_b, th[:c], dv[:c])
        apply_errors(th[:c], dv[:c], dt, K_g, eps, K_a, nabla, mth[:c], mdv[:c])
        for t in range(n_tiles):
            o = np.uint64(t * NX * TILE)      # unsigned: no wrap-around select per index
            r = rows
            for s in range(c):
                sensor_stage(k0 + s, s, mth, mdv, dt, P, n_gm, rw, white, X, o)
                nav_stage(X, o, dt, earth, lat0, h_ref, vertical)
                if (k0 + s) % out_every == 0:
                    for q in range(STATE_SIZE):
                        for l in range(TILE):
                            out[r, q, t * TILE + l] = X[o + np.uint64(q * TILE + l)]
                    r += 1
        for s in range(c):
            if (k0 + s) % out_every == 0:
                rows += 1
        i += c
    return rows


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_CONTRACT)
def batch_increments(k_first, n, dt, alpha0, omega_c, w_b, f_b, K_g, eps, K_a, nabla, P, n_gm,
                     rw, white, X, out, th, dv, mth, mdv):
    """The measured increments ``batch_chunk`` navigates, without navigating: out
    (n, 6, n_tiles TILE) [rad, m/s] for samples k_first .. k_first+n-1 (the bias states
    in X advance as there). The independent route of the tests: these increments fed to
    ``rins.core.strapdown.mechanize`` must give the batch's trajectory."""
    n_tiles = X.shape[0] // (NX * TILE)
    i = 0
    while i < n:
        c = min(th.shape[0], n - i)
        k0 = k_first + i
        static_rotating_increments(k0, dt, alpha0, omega_c, w_b, f_b, th[:c], dv[:c])
        apply_errors(th[:c], dv[:c], dt, K_g, eps, K_a, nabla, mth[:c], mdv[:c])
        for t in range(n_tiles):
            o = np.uint64(t * NX * TILE)
            for s in range(c):
                sensor_stage(k0 + s, s, mth, mdv, dt, P, n_gm, rw, white, X, o)
                for q in range(6):
                    for l in range(TILE):
                        out[i + s, q, t * TILE + l] = X[o + np.uint64((X_M + q) * TILE + l)]
        i += c
