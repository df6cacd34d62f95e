"""The slow, simple reference for the truth generators: the same point rates as
``rins.truth.general.ChebyshevTruth`` integrated by Gauss-Legendre quadrature over every
sample, cut at the breakpoints (``QuadratureTruth``), and the moving-vehicle increments
by per-sample quadrature in one numba kernel (``MotionIMU``). Tests only: the production
generator is ``ChebyshevTruth``; these are its independent check.

Per sample k over (t_{k-1}, t_k], t_k = k dt, dtheta_k = integral omega_is^s dt and
dv_k = integral f^s dt by n-point Gauss-Legendre quadrature; a sample that contains a
breakpoint of the trajectory (where the commanded rates are only C2) is split there and
each part integrated separately, so the quadrature always sees an analytic integrand and
converges to rounding (docs/motion.md). Sample 0 covers (-dt, 0].

``motion_increments`` carries ``rins.core.body_rates._block`` and with it the vehicle
kinematics in its cached machine code; numba keys that cache on this file's content, so
a change to the kinematics must change this text too (the segment kinds of issue 14:
flat turns, attitude segments, turns with a climb)."""
import math

import numpy as np
from numba import njit

from rins.core.body_rates import _block, _tables, motion_rates
from rins.truth.general import GeneralTruthBase


GL_NODES = 6


MAX_POINTS = 12

TARGET_REL_ERROR = 1e-17


def gauss_legendre_error_factor(n):
    """c_n of the n-point Gauss-Legendre error bound on an interval of length L:
    |E| <= c_n L^(2n+1) max|f^(2n)|, c_n = (n!)^4 / ((2n+1) ((2n)!)^3)."""
    return math.factorial(n) ** 4 / ((2 * n + 1) * math.factorial(2 * n) ** 3)


def choose_points(omega_max, dt, target=TARGET_REL_ERROR):
    """Fewest Gauss-Legendre points (>= 3) whose bound for a sinusoid at omega_max
    [rad/s], relative to its amplitude times dt, is below ``target``:
    c_n (omega_max dt)^(2n) <= target."""
    x = abs(omega_max) * dt
    for n in range(3, MAX_POINTS + 1):
        if gauss_legendre_error_factor(n) * x ** (2 * n) <= target:
            return n
    return MAX_POINTS


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _accumulate(out, glw, half, a0, a1, a2, b0, b1, b2):
    """Add the Gauss-Legendre weighted sum of one block's rates (out: omega, f per node)
    over a piece of half-width ``half`` [s] to the running increments (tuple out)."""
    for q in range(glw.shape[0]):
        wq = half * glw[q]
        a0 += wq * out[q, 0]
        a1 += wq * out[q, 1]
        a2 += wq * out[q, 2]
        b0 += wq * out[q, 3]
        b1 += wq * out[q, 4]
        b2 += wq * out[q, 5]
    return a0, a1, a2, b0, b1, b2


@njit(cache=True, nogil=True, error_model="numpy")
def motion_increments(k_first, dt, alpha0, omega_c, seg, ship, par, earth, tn, Y, F, Fd,
                      bps, glx, glw, dtheta, dv):
    """Fill dtheta, dv (n, 3) with the increments of samples k_first .. k_first+n-1.

    Each sample (t_{k-1}, t_k] is cut at the breakpoints bps (sorted) inside it
    and every part integrated with the Gauss-Legendre rule (glx, glw on [-1, 1]).
    """
    n = dtheta.shape[0]
    m = glx.shape[0]
    nb = bps.shape[0]
    out = np.empty((m, 6))
    rs = np.empty((7, m))
    rc = np.empty((7, m))
    rs_full = np.empty((7, m))
    rc_full = np.empty((7, m))
    _tables(0.5 * dt, glx, ship, omega_c, rs_full, rc_full)
    j = 0
    ib = np.searchsorted(bps, (k_first - 1) * dt, side="right")
    for i in range(n):
        k = k_first + i
        ta = (k - 1) * dt
        tb = k * dt
        while ib < nb and bps[ib] <= ta:
            ib += 1
        a0 = a1 = a2 = b0 = b1 = b2 = 0.0
        if not (ib < nb and bps[ib] < tb):
            # the usual case, one block: mid and width from k, not from t_k - t_{k-1},
            # whose rounding (ulp of t) would scale the increments by ~1e-16 t / dt
            j = _block((k - 0.5) * dt, 0.5 * dt, glx, rs_full, rc_full, j, alpha0, omega_c,
                       seg, ship, par, earth, tn, Y, F, Fd, out)
            a0, a1, a2, b0, b1, b2 = _accumulate(out, glw, 0.5 * dt, a0, a1, a2, b0, b1, b2)
        else:
            # cut at the breakpoints inside; parts as offsets from t_{k-1} so that
            # their widths add up to dt
            lo = 0.0
            while True:
                if ib < nb and bps[ib] < tb:
                    hi = bps[ib] - ta
                    ib += 1
                else:
                    hi = dt
                half = 0.5 * (hi - lo)
                _tables(half, glx, ship, omega_c, rs, rc)
                j = _block(ta + 0.5 * (hi + lo), half, glx, rs, rc, j, alpha0, omega_c,
                           seg, ship, par, earth, tn, Y, F, Fd, out)
                a0, a1, a2, b0, b1, b2 = _accumulate(out, glw, half, a0, a1, a2, b0, b1, b2)
                if hi == dt:
                    break
                lo = hi
        # the turntable rate is integrated exactly, not as part of the sum, whose
        # rounding would otherwise be that of omega_c dt rather than of the result
        dtheta[i, 0], dtheta[i, 1], dtheta[i, 2] = a0, a1, a2 + omega_c * dt
        dv[i, 0], dv[i, 1], dv[i, 2] = b0, b1, b2


class MotionIMU:
    """Exact (to quadrature rounding) increments of an IMU on a turntable on a moving vehicle.

    trajectory: a ``rins.motion.Trajectory``; alpha0 [rad], omega_c [rad/s] the
    continuous turntable rotation about z, alpha(t) = alpha0 + omega_c t; dt [s]
    the sample interval; earth: Earth parameter vector, None (default) for the
    trajectory's own (its position was integrated with those radii, so another
    model is refused); n_points: Gauss-Legendre points per sample (or per part
    of a sample cut at a breakpoint), None to choose them from the fastest
    frequency of the motion (``choose_points``; 3 or 4 at 100 Hz).
    """

    def __init__(self, trajectory, alpha0, omega_c, dt, earth=None, n_points=None):
        if earth is not None and not np.array_equal(np.asarray(earth, float), trajectory.earth):
            raise ValueError("earth differs from the trajectory's Earth model")
        self.trajectory = trajectory
        self.alpha0 = float(alpha0)
        self.omega_c = float(omega_c)
        self.dt = float(dt)
        if not self.dt > 0:
            raise ValueError("dt must be > 0")
        if -self.dt < trajectory.t_begin - 1e-12:
            raise ValueError(f"the trajectory must start at or before -dt = {-self.dt} s "
                             f"(t_begin = {trajectory.t_begin})")
        if n_points is None:
            # twice the fastest frequency of the motion or the turntable: margin
            # for products (sum frequencies) and the nonlinear attitude terms
            n_points = choose_points(2.0 * max(trajectory.max_frequency, abs(self.omega_c)),
                                     self.dt)
        self.n_points = int(n_points)
        self._glx, self._glw = np.polynomial.legendre.leggauss(self.n_points)
        self._args = trajectory.kernel_args()
        self._bps = np.ascontiguousarray(trajectory.breakpoints, dtype=float)

    def alpha(self, t):
        """Turntable angle [rad] at times t [s]."""
        return self.alpha0 + self.omega_c * np.asarray(t, dtype=float)

    def increments(self, k_first, dtheta, dv):
        """Fill preallocated (n, 3) arrays with samples k_first, ..., k_first + n - 1."""
        n = dtheta.shape[0]
        t_last = (k_first + n - 1) * self.dt
        tr = self.trajectory
        if n and (t_last > tr.t_end * (1 + 1e-12) + 1e-9 or (k_first - 1) * self.dt < tr.t_begin - 1e-9):
            raise ValueError(f"samples {k_first}..{k_first + n - 1} leave the trajectory span "
                             f"[{tr.t_begin}, {tr.t_end}] s")
        motion_increments(int(k_first), self.dt, self.alpha0, self.omega_c, *self._args,
                          self._bps, self._glx, self._glw, dtheta, dv)

    def rates(self, t):
        """omega_is^s(t) [rad/s] and f^s(t) [m/s^2] at times t (..., ) -> (..., 3) each."""
        t = np.asarray(t, dtype=float)
        ts = np.ascontiguousarray(t.ravel())
        out = np.empty((ts.size, 6))
        motion_rates(ts, self.alpha0, self.omega_c, *self._args, out)
        return out[:, :3].reshape(t.shape + (3,)), out[:, 3:].reshape(t.shape + (3,))


class QuadratureTruth(GeneralTruthBase):
    """Any vehicle on any turntable scheme; increments by split Gauss-Legendre quadrature.

    vehicle: a ``StaticVehicle`` or a ``MovingVehicle``; turntable: a
    ``rins.truth.turntable.Turntable``; dt [s]; nodes: Gauss-Legendre points per piece.
    The body rates of a moving vehicle come from ``MotionIMU.rates`` (the point kernel
    with the quadrature's block structure), those of a static one from its Earth rate
    and gravity; the turntable's from its numpy model (``Turntable.C_s_b`` ...), not from
    the gimbal kernels the production generator uses.
    """

    def __init__(self, vehicle, turntable, dt, t_end, nodes=GL_NODES, seed=0):
        super().__init__(vehicle, turntable, dt, t_end, seed=seed)
        self.mech = turntable
        self.x, self.w = np.polynomial.legendre.leggauss(nodes)
        if vehicle.is_moving:
            self._body = MotionIMU(vehicle, 0.0, 0.0, dt)
        else:
            C_n_b = vehicle.C_b_n.T
            self.w_b = C_n_b @ vehicle.omega_ie_n
            self.f_b = C_n_b @ vehicle.f_n

    def body_rates(self, t):
        """omega_ib^b [rad/s] and f^b [m/s^2] (N, 3) at times t (N,)."""
        if self.vehicle.is_moving:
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
