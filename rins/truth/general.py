"""The general truth: any vehicle on any turntable scheme, with mechanism errors and lever
arm. The point rates

    omega_is^s = C_b^s omega_ib^b + omega_bs^s
    f^s        = C_b^s f^b + a_lever^s      (a_lever: table motion x lever arm)

(numba kernels: ``rins.core.body_rates.body_rates``, ``rins.core.gimbal.table_rates``)
are integrated over each sample by piecewise Chebyshev interpolation between the
breakpoints of the trajectory and of the turntable's angle profiles
(``rins.numerics.chebyshev``): 3.5-5.4 evaluations of the rates per second of motion,
blocks of ~2^18 samples read ahead (in a background thread when ``prefetch`` is set).
The same rates integrated by Gauss-Legendre quadrature over every sample are the
independent check in the tests (``tests/reference/quadrature.py``)."""
import math
import os

import numpy as np

from ..core.chebyshev import split_columns
from ..core.gimbal import table_rates
from ..numerics.chebyshev import PiecewiseChebyshev
from ..rotations import quat_multiply
from .turntable import kernel_tables


READ_AHEAD_BLOCK = 1 << 18   # samples the general generator computes per request
READ_AHEAD_MIN = 256         # shorter requests are computed as they come
PREFETCH_WORKERS = 1         # the caller's thread navigates meanwhile (two workers were slower)
_PREFETCH = []


class GeneralTruthBase:
    """What every general generator shares: a vehicle (the ``Vehicle`` protocol of
    ``rins.truth``) on a ``rins.truth.turntable.Turntable``, the breakpoints of both, and
    the true states at the output times with the encoder readings.

    vehicle, turntable; dt [s] the IMU sample interval; t_end [s] the end of the run;
    seed: the run's seed (the encoder noise of each IMU sample is drawn from it and the
    sample's index, ``Turntable.encoder_readings``). Subclasses provide ``increments`` and ``lever_arm_increments``."""

    closed_form = None

    def __init__(self, vehicle, turntable, dt, t_end, seed=0):
        self.vehicle, self.turntable, self.dt = vehicle, turntable, float(dt)
        self.bps = np.unique(np.concatenate([turntable.scheme.breakpoints(-2 * dt, t_end + dt),
                                             np.asarray(vehicle.breakpoints, dtype=float)]))
        self.seed = int(seed)

    def configure(self, threads=2, read_ahead=True):
        """Threads and read-ahead of the generator (nothing to set here)."""

    def states(self, t):
        """True states at times t (N,) [s]: the vehicle's ``navigation_states`` plus
        q_s_n (N, 4), turntable_angles (N, 2) [rad] (outer, inner) and the turntable
        attitude the navigation computer measures, q_s_b_measured (N, 4)."""
        st = self.vehicle.navigation_states(t)
        tt = self.turntable
        a, b = tt.angles(t)
        st["q_s_n"] = quat_multiply(st["q_b_n"], tt.q_s_b(t))
        st["turntable_angles"] = np.column_stack([a, b])
        m = self.encoder_readings(t)
        st["q_s_b_measured"] = tt.q_s_b_nominal(m[:, 0], m[:, 1])
        return st

    def encoder_readings(self, t):
        """The encoders' readings (N, 2) [rad] (outer, inner) at times t (N,) [s] on the
        IMU samples (``Turntable.encoder_readings`` of sample round(t / dt))."""
        t = np.asarray(t, dtype=float)
        return self.turntable.encoder_readings(t, np.rint(t / self.dt).astype(np.int64),
                                               self.seed)


class ChebyshevTruth(GeneralTruthBase):
    """Any vehicle on any turntable scheme; increments by piecewise Chebyshev
    antiderivatives of the point rates (``rins.numerics.chebyshev``), the fast general path.

    The Gauss-Legendre reference of the tests (``tests/reference/quadrature.py``) integrates
    the same model; only the way the rates are integrated differs.
    """

    def __init__(self, vehicle, turntable, dt, t_end, seed=0):
        super().__init__(vehicle, turntable, dt, t_end, seed=seed)
        self._prof, self._meta, self._axes = kernel_tables(turntable)
        self._lever = bool(np.any(turntable.lever_arm))
        C = 9 if self._lever else 6
        # a moving vehicle's span is its position grid's; a static one has none
        t_lo = max(vehicle.t_begin, -1.0 - 2.0 * self.dt)
        t_hi = min(vehicle.t_end, float(t_end) + 2.0 * self.dt)
        omega = max(vehicle.max_frequency, _table_frequency(turntable))
        self.integrator = PiecewiseChebyshev(self._point_rates, self.bps, t_lo, t_hi, self.dt,
                                             omega, C, ((0, 3), (3, 6), (6, 9))[:C // 3])
        self._block = None
        self._y = self._spare = None
        self._next = None
        # compute the next block in a background thread while the caller works on this
        # one (``configure``, which ``rins.simulation.simulate`` calls: the mechanization
        # then hides most of the generation); off by default, so that a lone generator
        # uses both cores
        self.prefetch = False

    def configure(self, threads=2, read_ahead=True):
        """threads: 1 or 2, the threads a block is shared over; read_ahead: compute the
        next block in a background thread (only where there is a second core)."""
        cores = os.cpu_count() or 1
        self.integrator.workers = max(1, min(int(threads), 2, cores))
        # the next block of increments is computed while this one is navigated
        # (tools/bench.py section 5)
        self.prefetch = bool(read_ahead) and cores > 1

    def _point_rates(self, ts, out):
        """omega_is^s, f^s (and the lever-arm term) at the times ts into out (the
        integrator may call it from two threads at once: it keeps no state)."""
        body = np.empty((ts.shape[0], 6))
        self.vehicle.body_rates(ts, body)
        table_rates(ts, body, self._prof, self._meta, self._axes, out)

    def _samples(self, k_first, n):
        """Integrals (C, n) of samples k_first .. k_first + n - 1, from the block read
        ahead: the integrator's cost per request is partly fixed (the pieces cut by the
        request's ends are fitted twice, its Python glue), so it is asked for a block of
        about READ_AHEAD_BLOCK samples, a whole number of the caller's chunks, whatever that chunk
        (``tools/bench.py`` section 4). With ``prefetch`` the next block is computed in
        a background thread (one worker) while the caller uses this one."""
        blk = self._block
        if blk is None or not (blk[0] <= k_first and k_first + n <= blk[0] + blk[1]):
            I = self.integrator
            # the last sample the integrator accepts (its span's end, to 1e-9 s)
            k_end = max(int(math.floor((I.edges[-1] + 1e-9) / I.dt)), k_first + n - 1)
            if n < READ_AHEAD_MIN:            # a lone sample or so: no block
                y = np.empty((I.C, n))
                if self._next is not None:    # one request at a time; the block stays
                    self._next[3].result()
                I.integrals(k_first, y)
                return y
            m = min(n * max(1, READ_AHEAD_BLOCK // n), k_end - k_first + 1)
            nxt = self._wait_prefetch()
            if nxt is not None and nxt[0] == k_first and nxt[1] == m:
                self._y, self._spare = nxt[2], self._y
            else:
                if self._y is None or self._y.shape[1] != m:
                    # reused (its page faults are paid once; a shorter last block is new)
                    self._y = np.empty((I.C, m))
                I.integrals(k_first, self._y)
            blk = self._block = (k_first, m)
            start = k_first + m
            if self.prefetch and start <= k_end:
                m2 = min(m, k_end - start + 1)
                y2 = self._spare
                if y2 is None or y2.shape[1] != m2:
                    y2 = np.empty((I.C, m2))
                self._spare = None
                f = _prefetch_pool().submit(I.integrals, start, y2, workers=PREFETCH_WORKERS)
                self._next = (start, m2, y2, f)
        i = k_first - blk[0]
        return self._y[:, i:i + n]

    def _wait_prefetch(self):
        """The block read ahead, once finished (start, length, array), or None."""
        nxt, self._next = self._next, None
        if nxt is None:
            return None
        nxt[3].result()                       # its errors surface here
        return nxt[:3]

    def increments(self, k_first, dtheta, dv):
        split_columns(self._samples(k_first, dtheta.shape[0]), dtheta, dv)

    def lever_arm_increments(self, k_first, n):
        if not self._lever:
            return None
        return np.ascontiguousarray(self._samples(k_first, n)[6:9].T)


def _prefetch_pool():
    """The one background thread that reads blocks ahead, made on first use."""
    if not _PREFETCH:
        from concurrent.futures import ThreadPoolExecutor
        _PREFETCH.append(ThreadPoolExecutor(1, thread_name_prefix="rins-prefetch"))
    return _PREFETCH[0]


def _table_frequency(mech):
    """Fastest gimbal rate [rad/s] of a mechanism's scheme (0 for none)."""
    sch = mech.scheme
    if sch.is_continuous:
        return abs(sch.moves[0]["rate"])
    return max((abs(m.get("rate", 0.0)) for m in sch.moves), default=0.0)
