"""Integrals over the samples of a uniform time grid of a smooth vector function known
by its point values: piecewise Chebyshev interpolation, integrated exactly.

This is how ``rins.truth.general.ChebyshevTruth`` turns the IMU point rates (omega_is^s, f^s) of
any vehicle on any turntable into the increments of every sample,

    y_k = integral over (t_{k-1}, t_k] of g(t) dt,   t_k = k dt,

at a cost per sample below that of the mechanization (``tools/bench.py``, section 4).
g is analytic between its *breakpoints* (segment joins of the trajectory, ramp ends of
the turntable moves, where it is only C2), so on each interval between breakpoints its
Chebyshev interpolant converges geometrically (Trefethen, Approximation Theory and
Approximation Practice, ch. 8). Per interval:

1. pieces: the interval's whole samples (t_{K_a}, t_{K_b}] are cut into *pieces* of at
   most ``piece_max`` seconds, each a whole number of samples, and the pieces into
   *cells* of at most ``M`` samples, as equal as whole samples allow. The pieces of the
   whole span are planned once (``_plan``); a request only selects those it needs;
2. fit: g at the N first-kind Chebyshev points of each piece (the only evaluations of
   g: about 4-6 per second on the ship case), coefficients by the discrete cosine
   transform. N grows with the piece's length times the fastest frequency of g; the
   last two coefficients must fall below ``TOL`` times the size of g on the piece, or
   the piece is fitted again with more points (a posteriori, per piece);
3. re-expand: the piece's series is re-expanded on each of its cells with ``M_CELL``
   coefficients (one matrix per piece shape, one matrix product for all pieces of a
   shape), and the tail test is made again per cell;
4. integrate: a cell is Mc samples on [-1, 1] with boundaries x_i = -1 + 2 i / Mc in
   every cell alike, so one matrix Q (Mc, M_CELL) takes any cell's coefficients to its
   Mc sample integrals exactly: Q_ik = dt/2 * integral over sample i of T_k, by
   Gauss-Legendre (exact for these degrees), Q_i0 = dt exactly. One numba kernel per
   shape (``integrate_cells``) applies it, channel by channel into contiguous rows of
   a channel-major output, with the last four coefficients left out where their sum
   is within the tolerance (91-98 % of the cell channels on the ship voyage: 12 instead
   of 16 multiply-adds per sample and channel).

A sample that contains a breakpoint, and every sample of an interval too short for a
piece, is integrated part by part (each part in its own interval, the widths adding up
to dt exactly) by Gauss-Legendre quadrature of the neighbouring piece's polynomial,
which is analytic a sample's width beyond its fit. So are the samples of a cell whose
tail test fails (none in the tests and scenarios shipped).

Sample boundaries are integers: which boundaries fall inside an interval is decided on
the exact k dt - t0 (``two_prod``), never on the rounded k dt, and cells and pieces are
whole numbers of samples, so adjacent pieces share their boundary exactly. The pieces
depend only on the breakpoints and dt, never on which samples are asked for, so the
results do not depend on the chunking (to the rounding of the re-expansion product,
whose BLAS sums follow the matrices' shapes). A request is shared by two threads.
Units: t in s; g in any unit; y in that unit times s.
"""


import os
import time
from contextlib import nullcontext
from functools import lru_cache

import numpy as np

from ..core.chebyshev import (N_STEP, fit_pieces, grid_span, integrate_cells, node_times,
                              slow_samples)


TOL = 1e-14          # last two coefficients of a converged series, relative to the size of g

# point values carry rounding that grows with |t|: the ulp of the node time and of phases
# omega t (~ eps omega |t| relative); a tail at that level is noise, not truncation
NOISE = 2.0 * np.finfo(float).eps

M_CELL = 16          # coefficients per cell (degree 15 interpolant)

CELL_OMEGA_L = 1.0   # cell length times omega (converges below TOL with M_CELL, docs/motion.md)

N_MIN, N_MAX = 12, 96       # points of a piece's fit


CELL_MIN = 8         # samples: shorter cells are left to the slow path

MAX_REFITS = 8

GL_SLOW = 6          # Gauss-Legendre points per part of a sample on the slow path

GLX, GLW = np.polynomial.legendre.leggauss(GL_SLOW)

PARALLEL_MIN = 4096  # samples: shorter requests run in one thread


def _new_stats():
    return {"evaluations": 0, "pieces": 0, "cells": 0, "cells12": 0, "refits": 0, "slow": 0,
            "seconds": {"rates": 0.0, "fit": 0.0, "cells": 0.0, "slow": 0.0}}


def _merge_stats(into, part):
    for k, v in part.items():
        if k == "seconds":
            for s, x in v.items():
                into[k][s] += x
        else:
            into[k] += v


_POOL = []

_BLAS = []


def _pool():
    """The one worker thread shared by all integrators, made on first use."""
    if not _POOL:
        from concurrent.futures import ThreadPoolExecutor
        _POOL.append(ThreadPoolExecutor(1, thread_name_prefix="rins-chebyshev"))
    return _POOL[0]


def _blas_one_thread():
    """Context holding BLAS to one thread (threadpoolctl); a no-op without it."""
    if not _BLAS:
        try:
            from threadpoolctl import ThreadpoolController
            _BLAS.append(ThreadpoolController())
        except ImportError:          # pragma: no cover - a declared dependency
            _BLAS.append(None)
    c = _BLAS[0]
    return c.limit(limits=1, user_api="blas") if c is not None else nullcontext()


def nodes(n):
    """First-kind Chebyshev points x_j = cos(pi (j + 1/2) / n), j = 0 .. n-1 (descending)."""
    return np.cos(np.pi * (np.arange(n) + 0.5) / n)


@lru_cache(maxsize=None)
def dct_matrix(n):
    """(n, n) matrix taking values at ``nodes(n)`` to Chebyshev coefficients c_0 .. c_{n-1}
    of the interpolant sum c_k T_k(x)."""
    # the angle pi k (2j + 1) / 2n reduced exactly (integers mod 4n) before the cosine:
    # the rounding of large arguments would otherwise make the coefficients' errors
    # systematic, ~1e-14 at x = +-1 for n ~ 60 instead of ~1e-16
    r = (np.arange(n)[:, None] * (2 * np.arange(n)[None, :] + 1)) % (4 * n)
    M = (2.0 / n) * np.cos(np.pi * r / (2 * n))
    M[0] *= 0.5
    M.setflags(write=False)         # memoised: shared by every caller
    return M


@lru_cache(maxsize=None)
def _dcts():
    """dct_matrix(n) for every n = N_STEP i <= N_MAX, packed (i, N_MAX, N_MAX) for the
    kernels."""
    D = np.zeros((N_MAX // N_STEP + 1, N_MAX, N_MAX))
    for i in range(1, N_MAX // N_STEP + 1):
        D[i, :N_STEP * i, :N_STEP * i] = dct_matrix(N_STEP * i)
    D.setflags(write=False)
    return D


@lru_cache(maxsize=None)
def _node_table():
    """nodes(n) for every n = N_STEP i <= N_MAX, packed (i, N_MAX) for the kernels."""
    X = np.zeros((N_MAX // N_STEP + 1, N_MAX))
    for i in range(1, N_MAX // N_STEP + 1):
        X[i, :N_STEP * i] = nodes(N_STEP * i)
    X.setflags(write=False)
    return X


@lru_cache(maxsize=None)
def cell_matrix(M, m, dt):
    """(M, m) matrix Q: coefficients b_0 .. b_{m-1} of g on a cell of M samples of dt
    seconds (x in [-1, 1]) -> the M sample integrals. Column 0 is exactly dt."""
    x, w = np.polynomial.legendre.leggauss(m // 2 + 2)        # exact for degree < m + 3
    mid = -1.0 + (2.0 * np.arange(M) + 1.0) / M
    pts = mid[:, None] + x[None, :] / M
    T = np.polynomial.chebyshev.chebvander(pts, m - 1)        # (M, q, m)
    Q = (0.5 * dt) * np.einsum("q,iqk->ik", w, T)
    Q[:, 0] = dt
    Q.setflags(write=False)
    return Q


@lru_cache(maxsize=None)
def cell_matrix_t(M, m, dt):
    """``cell_matrix`` transposed, (m, M) contiguous (the layout of ``integrate_cells``)."""
    QT = np.ascontiguousarray(cell_matrix(M, m, dt).T)
    QT.setflags(write=False)
    return QT


@lru_cache(maxsize=None)
def cell_starts(S, M):
    """First samples (0-based) of the cells of a piece of S samples: M apart, the last
    one moved back to end at S (it overlaps its neighbour, whose samples it then
    overwrites), or a single cell of S samples when S < M."""
    if S <= M:
        st = np.zeros(1, dtype=np.int64)
    else:
        J = -(-S // M)
        st = np.arange(J, dtype=np.int64) * M
        st[-1] = S - M
    st.setflags(write=False)
    return st


@lru_cache(maxsize=None)
def cell_maps(n, S, M, m):
    """(J m, n) map from the n coefficients of a piece of S samples to the m
    coefficients on each of its J cells (``cell_starts``; min(M, S) samples each)."""
    Mc = min(M, S)
    start = cell_starts(S, M)
    xs = nodes(m)
    t = start[:, None] + 0.5 * Mc * (1.0 + xs[None, :])       # cell nodes, in samples
    x = 2.0 * t / S - 1.0
    T = np.cos(np.arccos(np.clip(x, -1.0, 1.0))[..., None] * np.arange(n))   # T_k(x)
    E = (dct_matrix(m)[None] @ T).reshape(-1, n)
    E.setflags(write=False)
    return E


class PiecewiseChebyshev:
    """Sample integrals of g(t), a C-vector function given by ``rates(ts, out)``.

    rates: fills out (M, C) with g at the times ts (M,) [s]; breakpoints: sorted times
    [s] where g is not analytic; t_lo, t_hi [s]: the span covered (samples beyond it
    are refused); dt [s]: the sample interval; omega: the fastest angular frequency
    [rad/s] in g (it sizes pieces, cells and fits; the tail tests decide); groups:
    channel index ranges whose common size scales their tail test (e.g. ((0, 3),
    (3, 6)) for a rate and a specific force); piece_max [s]: longest piece; workers:
    threads (1 or 2, capped at the cores) over which a request is shared, so rates
    must be safe to call from two threads at once (the numba kernels are: pure,
    nogil). Results do not depend on workers or on the chunking beyond rounding
    (~1e-17 relative: BLAS sums in an order set by the matrix shapes).
    ``stats`` counts evaluations of g, pieces, cells (and ``cells12``, the cell channels
    evaluated with 12 coefficients), refits and slow-path samples, and
    the time of each stage summed over the threads (``stats["seconds"]``: rates =
    evaluating g, fit = the rest of the fits and planning, cells, slow), which
    ``tools/bench.py`` prints.
    """

    def __init__(self, rates, breakpoints, t_lo, t_hi, dt, omega, channels, groups,
                 piece_max=None, tol=TOL, m_cell=M_CELL, cell=None, workers=2):
        self.rates = rates
        self.dt = float(dt)
        self.C = int(channels)
        self.groups = tuple(groups)
        self.tol = float(tol)
        self.omega = max(float(omega), 1e-3)
        bp = np.asarray(breakpoints, dtype=float)
        bp = bp[(bp > t_lo) & (bp < t_hi)]
        self.edges = np.unique(np.concatenate([[t_lo], bp, [t_hi]]))
        self.m = int(m_cell)
        cell_s = float(cell) if cell else CELL_OMEGA_L / self.omega
        self.M = int(min(1 << 16, max(self.m, round(cell_s / self.dt))))
        # fits of ~40-60 points: omega L ~ 7-12 (measured on the ship case, docs/motion.md)
        pm = float(piece_max) if piece_max else min(64.0, max(0.5, 12.0 / self.omega))
        self.cells_max = max(1, int(pm / (self.M * self.dt)))
        K = np.empty((self.edges.shape[0] - 1, 2), dtype=np.int64)
        grid_span(self.edges, self.dt, K)
        self.K = K
        self.S_min = max(2 * self.m, 8)           # fewer whole samples: a short interval
        self.workers = max(1, min(int(workers), 2, os.cpu_count() or 1))
        self.stats = _new_stats()
        self._plan()

    # ---------------------------------------------------------------- planning
    def _tol(self, lo, hi):
        """Tail tolerance of pieces (lo, hi): TOL, or the rounding level of g there."""
        return self.tol + NOISE * self.omega * np.maximum(np.abs(lo), np.abs(hi))

    def _npts(self, L):
        """Points of the first fit of pieces of lengths L [s]: the measured convergence on
        the ship case (docs/motion.md), rounded up to a multiple of N_STEP. (Rounding to
        2 saved 11 % of the evaluations on the dual-axis voyage but took the 1 h voyage
        out of the 5e-14 + eps omega t bound against the quadrature late in the hour:
        the extra points are margin the tail test alone does not give.)"""
        n = np.ceil((12.0 + 3.2 * self.omega * np.asarray(L)) / N_STEP) * N_STEP
        return np.clip(n, N_MIN, N_MAX).astype(np.int64)

    def _plan(self):
        """The pieces of the whole span, in time order (made once: a request only
        selects a slice of them, so they cannot depend on the requests).

        Per piece: iv (its interval), ks, S (it holds samples ks+1 .. ks+S; S = 0 for the
        one piece of a short interval), lo, hi (fit domain [s]), n0 (points of its first
        fit), tol, Mc (cell length, samples) and reach (first and last sample whose
        integral may use it: its own and the breakpoint samples beside them). Per
        interval: first, last (its pieces). And the slow samples: every sample that
        holds a breakpoint or lies in a short interval."""
        e, dt, M = self.edges, self.dt, self.M
        nI = e.shape[0] - 1
        Ka, Kb = self.K[:, 0], self.K[:, 1]
        short = (Kb - Ka) < self.S_min
        nc = np.maximum(1, -(-(Kb - Ka) // M))
        q = -(-nc // self.cells_max)
        q[short] = 1
        span = -(-nc // q) * M                              # samples per piece
        iv = np.repeat(np.arange(nI), q)
        first = np.cumsum(q) - q
        j = np.arange(iv.shape[0]) - first[iv]
        ks = Ka[iv] + j * span[iv]
        S = np.minimum(Kb[iv], ks + span[iv]) - ks
        # a remnant of a few samples at an interval's end carries the breakpoint sample
        # beside it, integrated on its polynomial continued by one sample: that amplifies
        # the coefficients' rounding as T_n(1 + 2 / S) (4e8 at S = 2, n = 16: 2e-9 of the
        # increment, where a table breakpoint fell 6 ms before a trajectory one); the
        # piece before it takes the remnant over (no shipped scenario has one)
        tail = (j == q[iv] - 1) & (j > 0) & (S < self.S_min) & ~short[iv]
        if tail.any():
            S[np.flatnonzero(tail) - 1] += S[tail]
            q = q - np.bincount(iv[tail], minlength=nI)
            iv, ks, S = iv[~tail], ks[~tail], S[~tail]
            first = np.cumsum(q) - q
        lo, hi = ks * dt, (ks + S) * dt
        sh = short[iv]
        S[sh] = 0
        lo[sh], hi[sh] = e[iv[sh]], e[iv[sh] + 1]
        # cells of at most M samples, as equal as whole samples allow (a piece's last
        # cell overlaps its neighbour by less than one sample per cell: little work redone)
        S1 = np.maximum(S, 1)
        self.pieces = {"iv": iv, "ks": ks, "S": S, "lo": lo, "hi": hi,
                       "n0": self._npts(hi - lo), "tol": self._tol(lo, hi),
                       "Mc": -(-S1 // -(-S1 // M)),
                       "reach_lo": np.where(sh, Ka[iv], ks),
                       "reach_hi": np.where(sh, Kb[iv] + 1, ks + S + 1)}
        self.first, self.last = first, first + q - 1
        ns = np.where(short, Kb - Ka + 2, 0)
        sr = np.repeat(Ka, ns) + (np.arange(ns.sum()) - np.repeat(np.cumsum(ns) - ns, ns))
        self.slow_all = np.unique(np.concatenate([Ka, Kb + 1, sr]))

    def select(self, k0, k1):
        """(p0, p1): the pieces p0 .. p1 - 1 that samples k0 .. k1 need."""
        pc = self.pieces
        return (int(np.searchsorted(pc["reach_hi"], k0, side="left")),
                int(np.searchsorted(pc["reach_lo"], k1, side="right")))

    # --------------------------------------------------------------------- fits
    def _fit(self, lo, hi, npts, tol, stats):
        """Chebyshev fits on (lo, hi), starting with npts points (updated in place on
        refits): coef (P, N_MAX, C) (rows < npts[p] set), size (P, C)."""
        P, C = lo.shape[0], self.C
        coef = np.empty((P, N_MAX, C))
        size = np.zeros((P, C))
        ok = np.zeros(P, dtype=np.bool_)
        grp = np.array(self.groups, dtype=np.int64).reshape(-1, 2)
        todo = np.arange(P)
        for _ in range(MAX_REFITS):
            n = npts[todo]
            offs = np.zeros(todo.shape[0] + 1, dtype=np.int64)
            np.cumsum(n, out=offs[1:])
            # every node of every piece to fit, in one call of g
            ts = np.empty(offs[-1])
            node_times(lo, hi, npts, todo, offs, _node_table(), ts)
            vals = np.empty((ts.shape[0], C))
            t0 = time.perf_counter()
            self.rates(ts, vals)
            stats["seconds"]["rates"] += time.perf_counter() - t0
            stats["evaluations"] += ts.shape[0]
            fit_pieces(vals, offs, todo, npts, tol, grp, _dcts(), coef, size, ok)
            todo = todo[~ok[todo]]
            if todo.shape[0] == 0:
                break
            npts[todo] = np.minimum(N_MAX, N_STEP * np.ceil(1.25 * npts[todo] / N_STEP)).astype(np.int64)
            stats["refits"] += todo.shape[0]
        stats["pieces"] += P
        return coef, size

    # ---------------------------------------------------------------- integrals
    def integrals(self, k_first, out, workers=None):
        """Fill out (C, n), channel-major, with the integrals over samples k_first ..
        k_first + n - 1 (out[ch, i]: channel ch of sample k_first + i).

        With ``workers`` = 2 a long request is cut in two halves computed at once in
        two threads (every kernel releases the GIL; BLAS is held to one thread
        meanwhile, since its own threads would compete for the same cores); workers
        overrides ``self.workers`` for this request."""
        if out.shape[0] != self.C:
            raise ValueError(f"out must be ({self.C}, n), channel-major; got {out.shape}")
        n = out.shape[1]
        if n == 0:
            return
        k0, k1 = int(k_first), int(k_first) + n - 1
        if (k0 - 1) * self.dt < self.edges[0] - 1e-9 or k1 * self.dt > self.edges[-1] + 1e-9:
            raise ValueError(f"samples {k0}..{k1} leave the span "
                             f"[{self.edges[0]}, {self.edges[-1]}] s")
        if not out.flags.c_contiguous:           # the kernels write whole rows
            y = np.empty(out.shape)
            self.integrals(k_first, y, workers=workers)
            out[...] = y
            return
        w = self.workers if workers is None else workers
        pool = _pool() if w > 1 and n >= PARALLEL_MIN else None
        with _blas_one_thread():
            if pool is None:
                self._integrals(k0, k1, out, k0, self.stats)
                return
            h = k0 + n // 2
            part = _new_stats()
            f = pool.submit(self._integrals, h, k1, out, k0, part)
            self._integrals(k0, h - 1, out, k0, self.stats)
            f.result()
        _merge_stats(self.stats, part)

    def _integrals(self, k0, k1, out, k_base, stats):
        """Samples k0 .. k1 into out[:, k - k_base]."""
        dt, m = self.dt, self.m
        sec = stats["seconds"]
        t0 = time.perf_counter()
        r0 = sec["rates"]
        p0, p1 = self.select(k0, k1)
        pc = {k: v[p0:p1] for k, v in self.pieces.items()}
        npts = pc["n0"].copy()
        coef, size = self._fit(pc["lo"], pc["hi"], npts, pc["tol"], stats)
        t1 = time.perf_counter()
        sec["fit"] += (t1 - t0) - (sec["rates"] - r0)
        slow = []
        # whole-sample pieces, by shape (N, S, cell length): one product takes their
        # coefficients to those of their cells; a piece with a cell that fails the tail
        # test is redone with cells half as long
        ks, Sp, tol = pc["ks"], pc["S"], pc["tol"]
        todo = np.nonzero(Sp > 0)[0]
        Mc = pc["Mc"].copy()
        while todo.shape[0]:
            keys = (npts[todo] << 42) + (Sp[todo] << 21) + Mc[todo]
            order = np.argsort(keys, kind="stable")
            cuts = np.flatnonzero(np.diff(keys[order])) + 1
            redo = []
            for sel in np.split(todo[order], cuts):
                nn, S, mc = int(npts[sel[0]]), int(Sp[sel[0]]), int(Mc[sel[0]])
                E = cell_maps(nn, S, mc, m)                                   # (J m, n)
                X = np.ascontiguousarray(coef[sel, :nn, :].transpose(1, 0, 2)).reshape(nn, -1)
                Y = E @ X                                                      # (J m, p C)
                bad = np.zeros(sel.shape[0], dtype=np.bool_)
                st = cell_starts(S, mc)
                nbad, n12 = integrate_cells(Y, m, ks[sel], st, cell_matrix_t(mc, m, dt),
                                            tol[sel], size[sel], k0, k1, k_base, out, bad)
                stats["cells"] += st.shape[0] * (sel.shape[0] - nbad)
                stats["cells12"] += n12
                if nbad:
                    if mc // 2 >= CELL_MIN:
                        redo.append(sel[bad])
                    else:                            # no cells: the slow path
                        for p in sel[bad]:
                            slow.append(np.arange(ks[p] + 1, ks[p] + 1 + S))
            todo = np.concatenate(redo) if redo else np.zeros(0, dtype=np.int64)
            Mc[todo] //= 2
            stats["refits"] += todo.shape[0]
        t2 = time.perf_counter()
        sec["cells"] += t2 - t1
        # the samples that hold a breakpoint (or lie in a short interval)
        sa = self.slow_all
        ksl = sa[np.searchsorted(sa, k0, side="left"):np.searchsorted(sa, k1, side="right")]
        if slow:
            slow.append(ksl)
            ksl = np.unique(np.concatenate(slow))
            ksl = ksl[(ksl >= k0) & (ksl <= k1)]
        if ksl.shape[0]:
            slow_samples(ksl, dt, self.edges, self.first, self.last, p0, pc["lo"], pc["hi"],
                         coef, npts, GLX, GLW, k_base, out)
            stats["slow"] += ksl.shape[0]
        sec["slow"] += time.perf_counter() - t2
