"""The truth of a run: vehicle and turntable together, as the IMU and the error
computation need them.

A ``Truth`` gives (1) the exact ideal increments of every IMU sample, in the IMU
frame s, and (2) the true state at the output times, plus the turntable
attitude the navigation computer measures (its encoders). Three classes:

* ``ClosedFormTruth``: static vehicle, no rotation or continuous rotation about
  z with an ideal mechanism: closed-form increments (``rins.imu``), the fast path.
* ``ChebyshevTruth``: any vehicle (static or ``rins.motion.Trajectory``) on any
  turntable scheme (``rins.schemes.Mechanism``), the general path. The point rates

      omega_is^s = C_b^s omega_ib^b + omega_bs^s
      f^s        = C_b^s f^b + a_lever^s      (a_lever: table motion x lever arm)

  (numba kernels: ``rins.motion_imu.body_rates``, ``rins.turntable.table_rates``) are
  integrated over each sample by piecewise Chebyshev interpolation between the
  breakpoints of the trajectory and of the turntable's angle profiles
  (``rins.chebyshev``): 3.5-5.4 evaluations of the rates per second of motion, blocks
  of ~2^18 samples read ahead (in a background thread when ``prefetch`` is set).
* ``QuadratureTruth``: the same point rates integrated by Gauss-Legendre quadrature
  over every sample, cut at the breakpoints: slow, simple, and the independent check
  of ``ChebyshevTruth`` in the tests.
"""
import math

import numpy as np
from numba import njit

from .imu import StaticRotatingIMU
from .rotations import quat_from_dcm, quat_multiply, quat_z

GL_NODES = 6


class ClosedFormTruth:
    """Static vehicle, turntable none/continuous about z, ideal mechanism."""

    def __init__(self, vehicle, alpha0, omega_c, dt):
        self.vehicle = vehicle
        self.alpha0, self.omega_c = alpha0, omega_c
        self.imu = StaticRotatingIMU(vehicle, alpha0, omega_c, dt)
        self.q_b_n = quat_from_dcm(vehicle.C_b_n)

    def increments(self, k_first, dtheta, dv):
        self.imu.increments(k_first, dtheta, dv)

    def lever_arm_increments(self, k_first, n):
        return None

    def states(self, t):
        n = t.shape[0]
        alpha = self.alpha0 + self.omega_c * t
        lat, lon, h = self.vehicle.position(t)
        q_b = np.broadcast_to(self.q_b_n, (n, 4))
        q_sb = quat_z(alpha)
        return {"lat": lat, "lon": lon, "dlat": np.zeros(n), "dlon": np.zeros(n), "h": h,
                "v_n": self.vehicle.velocity_n(t), "q_s_n": quat_multiply(q_b, q_sb),
                "q_b_n": np.array(q_b), "turntable_angles": np.column_stack([alpha, np.zeros(n)]),
                "q_s_b_measured": q_sb}


class QuadratureTruth:
    """Any vehicle on any turntable scheme; increments by split Gauss-Legendre quadrature.

    vehicle: a ``StaticVehicle`` or a ``rins.motion.Trajectory``; mech: a
    ``rins.schemes.Mechanism``; dt [s]; nodes: Gauss-Legendre points per piece.
    """

    def __init__(self, vehicle, mech, dt, t_end, nodes=GL_NODES, seed=0):
        self.vehicle, self.mech, self.dt = vehicle, mech, float(dt)
        self.x, self.w = np.polynomial.legendre.leggauss(nodes)
        self.moving = not hasattr(vehicle, "C_b_n")
        if self.moving:
            from .motion_imu import MotionIMU
            self._body = MotionIMU(vehicle, 0.0, 0.0, dt)
            vbps = np.asarray(vehicle.breakpoints, dtype=float)
            self.q_b_n = None
        else:
            C_n_b = vehicle.C_b_n.T
            self.w_b = C_n_b @ vehicle.omega_ie_n
            self.f_b = C_n_b @ vehicle.f_n
            vbps = np.zeros(0)
            self.q_b_n = quat_from_dcm(vehicle.C_b_n)
        self.bps = np.unique(np.concatenate([mech.scheme.breakpoints(-2 * dt, t_end + dt), vbps]))
        # encoder noise: its own stream, drawn at the output times in order
        self._rng = np.random.default_rng(np.random.SeedSequence([int(seed), 3]))

    def body_rates(self, t):
        """omega_ib^b [rad/s] and f^b [m/s^2] (N, 3) at times t (N,)."""
        if self.moving:
            return self._body.rates(t)
        n = t.shape[0]
        return np.broadcast_to(self.w_b, (n, 3)), np.broadcast_to(self.f_b, (n, 3))

    def rates(self, t, lever=True):
        """omega_is^s, f^s (N, 3) at times t: the point values the IMU integrates."""
        w_b, f_b = self.body_rates(t)
        C_b_s = np.swapaxes(self.mech.C_s_b(t), -1, -2)
        w = np.einsum("nij,nj->ni", C_b_s, w_b) + self.mech.omega_bs_s(t)
        f = np.einsum("nij,nj->ni", C_b_s, f_b)
        if lever:
            f = f + self.mech.lever_arm_accel_s(t)
        return w, f

    def _integrate(self, fn, k_first, n):
        """Integrals of fn(t) -> tuple of (N, 3) over samples k_first .. k_first+n-1."""
        dt = self.dt
        a = (k_first - 1 + np.arange(n)) * dt
        b = a + dt
        # sample pieces: [a, bp1, bp2, ..., b] wherever breakpoints fall inside a sample
        i0 = np.searchsorted(self.bps, a, side="right")
        i1 = np.searchsorted(self.bps, b, side="left")
        cut = np.nonzero(i1 > i0)[0]
        mid, half = 0.5 * (a + b), 0.5 * dt
        t = (mid[:, None] + half * self.x[None, :]).ravel()
        vals = fn(t)
        out = [half * np.einsum("g,ngk->nk", self.w, v.reshape(n, -1, 3)) for v in vals]
        for j in cut:
            # parts as offsets from the sample start, so that their widths add up to dt
            edges = np.concatenate([[0.0], self.bps[i0[j]:i1[j]] - a[j], [dt]])
            lo, hi = edges[:-1], edges[1:]
            m, h = a[j] + 0.5 * (lo + hi), 0.5 * (hi - lo)
            tt = (m[:, None] + h[:, None] * self.x[None, :]).ravel()
            vv = fn(tt)
            for o, v in zip(out, vv):
                o[j] = np.einsum("p,pg,pgk->k", h, np.broadcast_to(self.w, (len(h), len(self.w))),
                                 v.reshape(len(h), -1, 3))
        return out

    def increments(self, k_first, dtheta, dv):
        th, v = self._integrate(self.rates, k_first, dtheta.shape[0])
        dtheta[:] = th
        dv[:] = v

    def lever_arm_increments(self, k_first, n):
        """Integral of the lever-arm specific force over each sample (n, 3) [m/s], or None."""
        if not np.any(self.mech.lever_arm):
            return None
        f = lambda t: (self.mech.lever_arm_accel_s(t),)
        return self._integrate(f, k_first, n)[0]

    def states(self, t):
        n = t.shape[0]
        if self.moving:
            st = self.vehicle.state(t)
            lat, lon, h, v_n = st["lat"], st["lon"], st["h"], st["v_n"]
            dlat, dlon = st["dlat"], st["dlon"]
            q_b = quat_from_dcm(st["C_b_n"])
        else:
            lat, lon, h = self.vehicle.position(t)
            dlat, dlon = np.zeros(n), np.zeros(n)
            v_n = self.vehicle.velocity_n(t)
            q_b = np.array(np.broadcast_to(self.q_b_n, (n, 4)))
        a, b = self.mech.angles(t)
        return {"lat": lat, "lon": lon, "dlat": dlat, "dlon": dlon, "h": h,
                "v_n": v_n, "q_s_n": quat_multiply(q_b, self.mech.q_s_b(t)), "q_b_n": q_b,
                "turntable_angles": np.column_stack([a, b]),
                "q_s_b_measured": self.mech.q_s_b_measured(t, rng=self._rng)}


class ChebyshevTruth(QuadratureTruth):
    """Any vehicle on any turntable scheme; increments by piecewise Chebyshev
    antiderivatives of the point rates (``rins.chebyshev``), the fast general path.

    The point rates are those of ``QuadratureTruth`` (same model, here evaluated by the
    numba kernels of ``rins.motion_imu`` and ``rins.turntable``); only the way they are
    integrated differs, and ``QuadratureTruth`` serves as its independent check.
    """

    def __init__(self, vehicle, mech, dt, t_end, nodes=GL_NODES, seed=0):
        super().__init__(vehicle, mech, dt, t_end, nodes=nodes, seed=seed)
        from . import turntable as _tt
        from .chebyshev import PiecewiseChebyshev
        self._prof, self._meta, self._axes = _tt.kernel_tables(mech)
        self._lever = bool(np.any(mech.lever_arm))
        C = 9 if self._lever else 6
        if self.moving:
            t_lo, t_hi = vehicle.t_begin, vehicle.t_end
            omega = vehicle.max_frequency
        else:
            t_lo, t_hi = -1.0 - 2.0 * self.dt, float(t_end) + 2.0 * self.dt
            omega = 0.0
        omega = max(omega, _table_frequency(mech))
        self.integrator = PiecewiseChebyshev(self._point_rates, self.bps, t_lo, t_hi, self.dt,
                                             omega, C, ((0, 3), (3, 6), (6, 9))[:C // 3])
        self._block = None
        self._y = self._spare = None
        self._next = None
        # compute the next block in a background thread while the caller works on this
        # one (``rins.simulation.simulate`` sets it: the mechanization then hides most
        # of the generation); off by default, so that a lone generator uses both cores
        self.prefetch = False

    def _point_rates(self, ts, out):
        """omega_is^s, f^s (and the lever-arm term) at the times ts into out (the
        integrator may call it from two threads at once: it keeps no state)."""
        from .motion_imu import body_rates
        from .turntable import table_rates
        body = np.empty((ts.shape[0], 6))
        if self.moving:
            body_rates(ts, *self._body._args, body)
        else:
            body[:, :3] = self.w_b
            body[:, 3:] = self.f_b
        table_rates(ts, body, self._prof, self._meta, self._axes, out)

    def _samples(self, k_first, n):
        """Integrals (C, n) of samples k_first .. k_first + n - 1, from the block read
        ahead: the integrator's cost per request is partly fixed (the pieces cut by the
        request's ends are fitted twice, its Python glue), so it is asked for a block of
        about BLOCK samples, a whole number of the caller's chunks, whatever that chunk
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
            m = min(n * max(1, BLOCK // n), k_end - k_first + 1)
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


BLOCK = 1 << 18         # samples the general generator computes per request
READ_AHEAD_MIN = 256    # shorter requests are computed as they come
PREFETCH_WORKERS = 1    # the caller's thread navigates meanwhile (two workers were slower)
_PREFETCH = []


def _prefetch_pool():
    """The one background thread that reads blocks ahead, made on first use."""
    if not _PREFETCH:
        from concurrent.futures import ThreadPoolExecutor
        _PREFETCH.append(ThreadPoolExecutor(1, thread_name_prefix="rins-prefetch"))
    return _PREFETCH[0]


@njit(cache=True, nogil=True)
def split_columns(y, a, b):
    """a[:] = y[0:3].T, b[:] = y[3:6].T (y channel-major; numpy's strided copy of
    3-wide rows is slow)."""
    for i in range(a.shape[0]):
        for c in range(3):
            a[i, c] = y[c, i]
            b[i, c] = y[3 + c, i]


def _table_frequency(mech):
    """Fastest gimbal rate [rad/s] of a mechanism's scheme (0 for none)."""
    sch = mech.scheme
    if sch.is_continuous:
        return abs(sch.moves[0]["rate"])
    return max((abs(m.get("rate", 0.0)) for m in sch.moves), default=0.0)
