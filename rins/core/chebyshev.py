"""Kernels of the piecewise Chebyshev sample integrator (numba): node times, the exact
sample offsets, the fits, the per-cell integrals and the slow path of cut samples.
The method and its tables: ``rins.numerics.chebyshev``."""
import math

import numpy as np
from numba import njit

N_STEP = 4           # fits take a multiple of 4 points (one DCT matrix each, packed)


@njit(cache=True, nogil=True, error_model="numpy")
def node_times(lo, hi, npts, idx, offs, xs, ts):
    """ts[offs[r] + j] = the j-th first-kind Chebyshev point [s] of piece idx[r] on
    (lo, hi) (xs = ``_node_table()``)."""
    for r in range(idx.shape[0]):
        p = idx[r]
        n = npts[p]
        half = 0.5 * (hi[p] - lo[p])
        for j in range(n):
            ts[offs[r] + j] = lo[p] + half * (1.0 + xs[n // N_STEP, j])


@njit(cache=True, nogil=True, error_model="numpy")
def two_prod(a, b):
    """(p, e) with p = fl(a b) and p + e = a b exactly (Dekker's product, Veltkamp split)."""
    p = a * b
    s = 134217729.0 * a
    ah = s - (s - a)
    al = a - ah
    s = 134217729.0 * b
    bh = s - (s - b)
    bl = b - bh
    e = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return p, e


@njit(cache=True, nogil=True, error_model="numpy")
def offset(k, dt, t0):
    """k dt - t0 [s] without the rounding of k dt (k an integer, t0 a double)."""
    p, e = two_prod(float(k), dt)
    return (p - t0) + e


@njit(cache=True, nogil=True, error_model="numpy")
def grid_span(edges, dt, K):
    """K[i, 0] = first boundary index k with k dt >= edges[i], K[i, 1] = last with
    k dt <= edges[i + 1], decided on the exact k dt."""
    for i in range(edges.shape[0] - 1):
        a = math.ceil(edges[i] / dt)
        while offset(a - 1, dt, edges[i]) >= 0.0:
            a -= 1
        while offset(a, dt, edges[i]) < 0.0:
            a += 1
        b = math.floor(edges[i + 1] / dt)
        while offset(b + 1, dt, edges[i + 1]) <= 0.0:
            b += 1
        while offset(b, dt, edges[i + 1]) > 0.0:
            b -= 1
        K[i, 0] = a
        K[i, 1] = b


@njit(cache=True, nogil=True, error_model="numpy")
def _series(c, n, x, out):
    """out[:] = sum_{k<n} c[k, :] T_k(x) (the T_k by their recurrence, the channels'
    sums independent)."""
    C = c.shape[1]
    for ch in range(C):
        out[ch] = c[0, ch]
    if n == 1:
        return
    t0 = 1.0
    t1 = x
    for ch in range(C):
        out[ch] += c[1, ch] * t1
    for k in range(2, n):
        t2 = 2.0 * x * t1 - t0
        t0 = t1
        t1 = t2
        for ch in range(C):
            out[ch] += c[k, ch] * t1


@njit(cache=True, nogil=True, error_model="numpy")
def slow_samples(ks, dt, edges, first, last, p0, p_lo, p_hi, coef, npts, glx, glw, k_base,
                 out):
    """Samples ks (absolute indices) integrated part by part, into out[:, k - k_base].

    The part of sample k in interval i (edges[i], edges[i+1]) is integrated by
    Gauss-Legendre quadrature of the polynomial of the piece of interval i nearest to
    it: of pieces first[i] .. last[i] (global indices), those fitted here are p0 ..
    p0 + len(p_lo) - 1 (local arrays p_lo, p_hi, coef, npts, sorted by their start
    p_lo). The parts are offsets from t_{k-1}, the last one's width is dt minus the
    others."""
    P = p_lo.shape[0]
    C = out.shape[0]
    v = np.empty(C)
    nI = edges.shape[0] - 1
    for r in range(ks.shape[0]):
        k = ks[r]
        row = k - k_base
        for ch in range(C):
            out[ch, row] = 0.0
        ta = (k - 1) * dt
        lo = 0
        hi = nI
        while lo < hi:                    # the interval holding t_{k-1}
            mid = (lo + hi) >> 1
            if edges[mid + 1] <= ta:
                lo = mid + 1
            else:
                hi = mid
        i = lo
        used = 0.0
        while i < nI:
            a = max(0.0, -offset(k - 1, dt, edges[i]))
            if a >= dt:
                break
            last_part = i == nI - 1 or offset(k, dt, edges[i + 1]) <= 0.0
            b = dt if last_part else -offset(k - 1, dt, edges[i + 1])
            w = (dt - used) if last_part else (b - a)
            if w > 0.0:
                tm = ta + 0.5 * (a + b)
                p = max(first[i] - p0, 0)
                pl = min(last[i] - p0, P - 1)
                if p > pl:                    # the selection always holds them
                    raise ValueError("a breakpoint sample's piece was not fitted")
                while p < pl and p_lo[p + 1] <= tm:
                    p += 1
                L = p_hi[p] - p_lo[p]
                base = offset(k - 1, dt, p_lo[p]) + a
                for q in range(glx.shape[0]):
                    x = 2.0 * (base + 0.5 * w * (1.0 + glx[q])) / L - 1.0
                    _series(coef[p], npts[p], x, v)
                    for ch in range(C):
                        out[ch, row] += 0.5 * w * glw[q] * v[ch]
                used += w
            if last_part:
                break
            i += 1


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def integrate_cells(Y, m, ks, starts, QT, tol, size, k_lo, k_hi, k_base, out, bad):
    """Sample integrals of the cells of pieces r = 0 .. p-1 of one shape: sample k
    into out[:, k - k_base] (channel-major), for k_lo <= k <= k_hi only.

    Y (J m, p C): the product of the cell map and the pieces' coefficients, i.e. cell
    j's coefficient k of channel ch of piece r at Y[j m + k, r C + ch]; ks[r]: the
    sample before the piece; starts (J,): first sample of each cell in its piece (the
    last cell may overlap its neighbour and then overwrites it); QT (m, Mc): the cell
    integral matrix, transposed. A piece one of whose cells has its last two
    coefficients above tol[r] size[r, ch] is marked bad[r] and not written. Returns
    the number of bad pieces and of the cell channels evaluated with 12 coefficients.

    For m = 16 the coefficients are held in registers and each sum is a fixed tree
    over a whole cell, written to a contiguous row: a loop that vectorises (with the
    sample-major layout of before, or a loop starting inside a cell, it did not: 1.5
    to 2 times the time, ``tools/bench.py`` section 4)."""
    C = out.shape[0]
    J = starts.shape[0]
    Mc = QT.shape[1]
    tmp = np.empty(Mc)
    nbad = 0
    n12 = 0
    for r in range(ks.shape[0]):
        for j in range(J):
            for ch in range(C):
                col = r * C + ch
                t = max(abs(Y[j * m + m - 2, col]), abs(Y[j * m + m - 1, col]))
                if t > tol[r] * size[r, ch]:
                    bad[r] = True
        if bad[r]:
            nbad += 1
            continue
        for j in range(J):
            k0 = ks[r] + 1 + starts[j]               # the cell's first sample
            i0 = max(0, k_lo - k0)
            i1 = min(Mc, k_hi + 1 - k0)
            if i1 <= i0:
                continue
            whole = i0 == 0 and i1 == Mc
            r0 = j * m
            for ch in range(C):
                col = r * C + ch
                t = out[ch, k0 - k_base:k0 - k_base + Mc] if whole else tmp
                if m == 16:
                    # the last four coefficients are left out where their sum (a bound
                    # on what they add to any sample's integral, in units of dt) is
                    # within the tolerance: most cells on the ship case
                    b = Y[r0:r0 + 16, col]
                    if abs(b[12]) + abs(b[13]) + abs(b[14]) + abs(b[15]) <= tol[r] * size[r, ch]:
                        _cell12(QT, b, t)
                        n12 += 1
                    else:
                        _cell16(QT, b, t)
                else:
                    for i in range(Mc):
                        acc = 0.0
                        for k in range(m):
                            acc += QT[k, i] * Y[r0 + k, col]
                        t[i] = acc
                if not whole:
                    for i in range(i0, i1):
                        out[ch, k0 - k_base + i] = tmp[i]
    return nbad, n12


@njit(cache=True, nogil=True, inline="always", error_model="numpy", fastmath={"contract"})
def _cell12(QT, b, t):
    """t[i] = sum_k QT[k, i] b[k] over all i, for the first 12 coefficients b."""
    b0, b1, b2, b3, b4, b5, b6, b7 = b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]
    b8, b9, b10, b11 = b[8], b[9], b[10], b[11]
    q0, q1, q2, q3, q4, q5, q6, q7 = QT[0], QT[1], QT[2], QT[3], QT[4], QT[5], QT[6], QT[7]
    q8, q9, q10, q11 = QT[8], QT[9], QT[10], QT[11]
    for i in range(QT.shape[1]):
        t[i] = ((((q0[i] * b0 + q1[i] * b1) + (q2[i] * b2 + q3[i] * b3))
                 + ((q4[i] * b4 + q5[i] * b5) + (q6[i] * b6 + q7[i] * b7)))
                + ((q8[i] * b8 + q9[i] * b9) + (q10[i] * b10 + q11[i] * b11)))


@njit(cache=True, nogil=True, inline="always", error_model="numpy", fastmath={"contract"})
def _cell16(QT, b, t):
    """t[i] = sum_k QT[k, i] b[k] over all i, for 16 coefficients b."""
    b0, b1, b2, b3, b4, b5, b6, b7 = b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]
    b8, b9, b10, b11, b12, b13, b14, b15 = b[8], b[9], b[10], b[11], b[12], b[13], b[14], b[15]
    q0, q1, q2, q3, q4, q5, q6, q7 = QT[0], QT[1], QT[2], QT[3], QT[4], QT[5], QT[6], QT[7]
    q8, q9, q10, q11 = QT[8], QT[9], QT[10], QT[11]
    q12, q13, q14, q15 = QT[12], QT[13], QT[14], QT[15]
    for i in range(QT.shape[1]):
        t[i] = ((((q0[i] * b0 + q1[i] * b1) + (q2[i] * b2 + q3[i] * b3))
                 + ((q4[i] * b4 + q5[i] * b5) + (q6[i] * b6 + q7[i] * b7)))
                + (((q8[i] * b8 + q9[i] * b9) + (q10[i] * b10 + q11[i] * b11))
                   + ((q12[i] * b12 + q13[i] * b13) + (q14[i] * b14 + q15[i] * b15))))


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"reassoc", "contract"})
def fit_pieces(vals, offs, idx, npts, tol, groups, dcts, coef, size, ok):
    """Chebyshev coefficients of pieces idx[r] from their values vals[offs[r]:offs[r+1]]
    at the first-kind points (dcts[n // N_STEP] = dct_matrix(n)), their group sizes and the
    tail test:
    ok[p] = max(|c_{n-2}|, |c_{n-1}|) <= tol[p] size[p] in every channel (or n = N_MAX).

    The DCT sums are reassociated (vectorised); their order is fixed by the compiled
    code, so the results repeat exactly on one machine."""
    C = vals.shape[1]
    vt = np.empty((C, dcts.shape[1]))
    for r in range(idx.shape[0]):
        p = idx[r]
        n = npts[p]
        o = offs[r]
        for j in range(n):
            for ch in range(C):
                vt[ch, j] = vals[o + j, ch]
        for ch in range(C):
            mx = 0.0
            for j in range(n):
                mx = max(mx, abs(vt[ch, j]))
            size[p, ch] = mx
        for g in range(groups.shape[0]):
            mx = 0.0
            for ch in range(groups[g, 0], groups[g, 1]):
                mx = max(mx, size[p, ch])
            for ch in range(groups[g, 0], groups[g, 1]):
                size[p, ch] = mx
        D = dcts[n // N_STEP]
        for k in range(n):
            for ch in range(C):
                acc = 0.0
                for j in range(n):
                    acc += D[k, j] * vt[ch, j]
                coef[p, k, ch] = acc
        good = True
        for ch in range(C):
            t = max(abs(coef[p, n - 2, ch]), abs(coef[p, n - 1, ch]))
            if t > tol[p] * size[p, ch]:
                good = False
        ok[p] = good or n >= 96


@njit(cache=True, nogil=True)
def split_columns(y, a, b):
    """a[:] = y[0:3].T, b[:] = y[3:6].T (y channel-major; numpy's strided copy of
    3-wide rows is slow)."""
    for i in range(a.shape[0]):
        for c in range(3):
            a[i, c] = y[c, i]
            b[i, c] = y[3 + c, i]
