"""Error theory of the coning and sculling algorithms (the coefficients: ``rins.nav.coning``).

Algorithms (``rins.nav.coning``).  One update spans T = N h (h the IMU sample interval
[s]) and uses the N gyro increments theta_1 .. theta_N [rad] and velocity increments
v_1 .. v_N [m/s] of that interval (theta, v their sums)::

    phi = theta + sum_{i<j} k_ij theta_i x theta_j
    u   = v + theta x v / 2 + theta x (theta x v) / 6
          + sum_{i<j} k_ij (theta_i x v_j + v_i x theta_j)

with the SAME k_ij (Ignagni 1998 duality).  Families: ``previous`` (N = 1 plus the
previous sample, k = 1/12, T = h) and ``ignagni`` (N = 1 .. 4, Ignagni's optimal sets).

Classic coning (half-cone angle a [rad], rate Omega [rad/s], cone axis = reference x)::

    C_s_n(t) = Rx(Omega t) Ry(a) Rx(-Omega t)
    omega(t) = Omega [cos a - 1, -sin a sin(Omega t), sin a cos(Omega t)]

gives theta_i x theta_j a constant x component 4 sin^2 a sin^2(x/2) sin((j-i) x),
x = Omega h, so only the sums over pairs of equal separation, K_m = sum_{j-i=m} k_ij,
matter; the drift per update is sin^2 a B_N(x) with
B_N(x) = sum_m K_m 4 sin^2(x/2) sin(m x) - (N x - sin N x) / 2.  Cancelling the
x^3 .. x^(2N-1) terms gives (:func:`derive_optimal`, sympy)::

    N=2: K1 = 2/3
    N=3: K1 = 27/20, K2 = 9/20           (Ignagni; Miller's 57/40, 33/80 differ)
    N=4: K1 = 214/105, K2 = 92/105, K3 = 54/105

and the residual drift [rad/s] along the cone axis -a^2 Omega (Omega T)^(2N) / C_N,
C_1 = 12, C_2 = 960, C_3 = 204120, C_4 = 82575360 (previous-sample family: T = h,
C = 60): :func:`coning_drift_asymptotic`; all orders: :func:`coning_drift_exact` (mpmath).

Sculling (angle A sin(Omega t) about x [rad], in-phase specific force B sin(Omega t)
along y [m/s^2]): rectified velocity error [m/s^2] along z, the dual of coning,
-A B (Omega T)^(2N) / C_N (:func:`sculling_error_asymptotic`, exact:
:func:`sculling_error_exact`).  Plain numpy/mpmath (the kernel only inside ``measured_coning_drift`` and
``measured_sculling_error``, what the N-sample kernel does); derivations in
``docs/coning.md``.
"""
import numpy as np

from ..nav.coning import ASYMPTOTIC_C, CONING_COEFFS, PREVIOUS_COEFF, separation_sums

#: the algorithms whose errors the tests and tools/coning_table.py measure:
#: (family name, nsub), in the order of ``ALGORITHM_IDS``
ALGORITHMS = (("previous", 1), ("ignagni", 1), ("ignagni", 2), ("ignagni", 3), ("ignagni", 4))
ALGORITHM_IDS = ("previous", "N1", "N2", "N3", "N4")


def derive_optimal(nsub):
    """Sympy derivation of the optimal K_m and C_N for classic coning.

    Returns (K list of sympy Rationals, C_N). Slow (~1 s): tests and docs only.
    """
    import sympy as sp
    x = sp.symbols("x", positive=True)
    K = sp.symbols("K1:%d" % nsub) if nsub > 1 else ()
    E = (sum(K[m - 1] * 4 * sp.sin(x / 2) ** 2 * sp.sin(m * x) for m in range(1, nsub))
         - sp.Rational(1, 2) * (nsub * x - sp.sin(nsub * x)))
    ser = sp.expand(sp.series(E, x, 0, 2 * nsub + 3).removeO())
    sol = sp.solve([ser.coeff(x, p) for p in range(3, 2 * nsub, 2)], K, dict=True)[0] if K else {}
    lead = sp.expand(ser.subs(sol)).coeff(x, 2 * nsub + 1)
    return [sol[k] for k in K], -sp.Integer(nsub) ** (2 * nsub + 1) / lead


# ----------------------------------------------------------- classic coning
def coning_quat(a, Omega, t):
    """Exact q_s_n(t) (..., 4) of C(t) = Rx(Omega t) Ry(a) Rx(-Omega t).

    A rotation by a about the axis (0, cos Omega t, sin Omega t).
    """
    t = np.asarray(t, float)
    s = np.sin(0.5 * a)
    return np.stack([np.full_like(t, np.cos(0.5 * a)), np.zeros_like(t),
                     s * np.cos(Omega * t), s * np.sin(Omega * t)], -1)


def coning_increments(a, Omega, h, k_first, n, lib=np):
    """Exact gyro increments (n, 3) over (t_{k-1}, t_k], k = k_first .. k_first+n-1, t_k = k h.

    Integrals of omega(t) = Omega [cos a - 1, -sin a sin Omega t, sin a cos Omega t].
    With lib=mpmath returns a list of mpf triples.
    """
    if lib is np:
        k = np.arange(k_first, k_first + n, dtype=float)
        t1, t0 = k * h, (k - 1.0) * h
        sa = np.sin(a)
        # cos(W t1) - cos(W t0) = -2 sin(W h/2) sin(W tm), sin(..)-sin(..) = 2 sin(W h/2) cos(W tm)
        tm, sh = 0.5 * (t0 + t1), np.sin(0.5 * Omega * h)
        x = np.full(n, -2.0 * np.sin(0.5 * a) ** 2 * Omega * h)
        return np.stack([x, -2.0 * sa * sh * np.sin(Omega * tm), 2.0 * sa * sh * np.cos(Omega * tm)], -1)
    m = lib
    out = []
    for k in range(k_first, k_first + n):
        tm = (m.mpf(k) - m.mpf(1) / 2) * h
        sh, sa = m.sin(Omega * h / 2), m.sin(a)
        out.append([-2 * m.sin(a / 2) ** 2 * Omega * h, -2 * sa * sh * m.sin(Omega * tm),
                    2 * sa * sh * m.cos(Omega * tm)])
    return out


def _cross(u, v):
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _algorithm_phi(th, prev, nsub, family, coeffs):
    """Rotation vector of one update from the mp increments th (list), prev (previous sample)."""
    phi = [sum(t[c] for t in th) for c in range(3)]
    if family == "previous":
        pairs = [(PREVIOUS_COEFF, prev, th[0])]
    else:
        c = CONING_COEFFS[nsub] if coeffs is None else coeffs
        pairs = [(v, th[i], th[j]) for (i, j), v in c.items()]
    for v, p, q in pairs:
        cr = _cross(p, q)
        for c in range(3):
            phi[c] += (v.numerator * cr[c]) / v.denominator
    return phi


def coning_drift_exact(a, Omega, h, nsub, family="ignagni", coeffs=None, dps=40):
    """Exact secular attitude drift rate [rad/s] along the cone axis.

    Every update's algorithm rotation is E_k = Rx(k Omega T) E Rx(-k Omega T)
    (the increments turn with Rx), so after m updates the computed attitude is
    C0 (E Rx(Omega T))^m Rx(-m Omega T), the true one the same with E_true, and
    E_true Rx(Omega T) is the rotation by Omega T about (cos a, 0, sin a) (which
    C0 = Ry(a) maps onto the cone axis). With beta the rotation angle of
    E Rx(Omega T), the error grows as (beta - Omega T) per update about the
    cone axis: drift = (beta - Omega T) / T. Computed with mpmath at ``dps``
    digits. Negative: the computed frame lags the true one about +x.
    """
    import mpmath as mp
    with mp.workdps(dps):
        a, Om, h = mp.mpf(a), mp.mpf(Omega), mp.mpf(h)
        n = 1 if family == "previous" else nsub
        T = n * h
        inc = coning_increments(a, Om, h, 0, n + 1, lib=mp)     # sample 0 is the previous one
        phi = _algorithm_phi(inc[1:], inc[0], n, family, coeffs)
        ang = mp.sqrt(sum(p * p for p in phi))
        s = mp.sin(ang / 2) / ang if ang != 0 else mp.mpf(1) / 2
        e = [mp.cos(ang / 2), s * phi[0], s * phi[1], s * phi[2]]
        cx, sx = mp.cos(Om * T / 2), mp.sin(Om * T / 2)          # q of Rx(Omega T)
        m0 = e[0] * cx - e[1] * sx
        m1 = e[0] * sx + e[1] * cx
        m2 = e[2] * cx + e[3] * sx
        m3 = -e[2] * sx + e[3] * cx
        axis_t = [mp.cos(a), 0, mp.sin(a)]
        vn = mp.sqrt(m1 * m1 + m2 * m2 + m3 * m3)
        sign = 1 if (m1 * axis_t[0] + m3 * axis_t[2]) >= 0 else -1
        beta = 2 * mp.atan2(sign * vn, m0)
        return float((beta - Om * T) / T)


def coning_drift_first_order(a, Omega, h, nsub, family="ignagni", coeffs=None):
    """Drift [rad/s] from the x components only (the classic analysis, exact in x = Omega h).

    (sin^2 a / T) [sum_m K_m 4 sin^2(x/2) sin(m x) - (N x - sin N x) / 2].
    """
    n = 1 if family == "previous" else nsub
    return np.sin(a) ** 2 * _bracket(Omega * h, nsub, family, coeffs) / (n * h)


def _bracket(x, nsub, family, coeffs):
    if family == "previous":
        return float(PREVIOUS_COEFF) * 4 * np.sin(x / 2) ** 2 * np.sin(x) - 0.5 * (x - np.sin(x))
    c = CONING_COEFFS[nsub] if coeffs is None else coeffs
    K = separation_sums(c, nsub)
    return (sum(float(K[m - 1]) * 4 * np.sin(x / 2) ** 2 * np.sin(m * x) for m in range(1, nsub))
            - 0.5 * (nsub * x - np.sin(nsub * x)))


def coning_drift_asymptotic(a, Omega, h, nsub, family="ignagni"):
    """Published leading term -a^2 Omega (Omega T)^(2N) / C_N [rad/s] (previous family: T = h, 60)."""
    n = 1 if family == "previous" else nsub
    p = 4 if family == "previous" else 2 * nsub
    return -a * a * Omega * (Omega * n * h) ** p / ASYMPTOTIC_C[(family, n)]


# --------------------------------------------------------------- sculling
def sculling_increments(A, B, Omega, h, k_first, n):
    """Exact increments of the sculling motion over (t_{k-1}, t_k], t_k = k h.

    Angular oscillation about x, alpha(t) = A sin(Omega t) (omega_x = A Omega
    cos Omega t), and in-phase specific force along y, f_y = B sin(Omega t)
    [m/s^2]. Returns dtheta, dv (n, 3).
    """
    k = np.arange(k_first, k_first + n, dtype=float)
    tm = (k - 0.5) * h
    sh = np.sin(0.5 * Omega * h)
    z = np.zeros(n)
    dth = np.stack([2.0 * A * sh * np.cos(Omega * tm), z, z], -1)
    dv = np.stack([z, 2.0 * B / Omega * sh * np.sin(Omega * tm), z], -1)
    return dth, dv


def sculling_rectified_truth(A, B):
    """Mean true acceleration [m/s^2] along z of the reference frame: B J1(A)."""
    from scipy.special import j1
    return B * j1(A)


def _u_alg(th, dv, pth, pdv, nsub, family, coeffs):
    """u of the velocity algorithm for arrays of updates: th, dv (m, n, 3); pth, pdv (m, 3)."""
    a, b = th.sum(1), dv.sum(1)
    c = np.cross(a, b)
    u = b + 0.5 * c + np.cross(a, c) / 6.0
    if family == "previous":
        u += float(PREVIOUS_COEFF) * (np.cross(pth, dv[:, 0]) + np.cross(pdv, th[:, 0]))
    else:
        cf = CONING_COEFFS[nsub] if coeffs is None else coeffs
        for (i, j), v in cf.items():
            u += float(v) * (np.cross(th[:, i], dv[:, j]) + np.cross(dv[:, i], th[:, j]))
    return u


def sculling_error_exact(A, B, Omega, h, nsub, family="ignagni", coeffs=None, n_phase=256):
    """Exact rectified velocity error rate [m/s^2] (computed minus true, reference z).

    The attitude algorithms are exact for a single-axis rotation (all cross
    products vanish), so update k adds exactly Rx(alpha(t0)) u_alg(t0) - int
    Rx(alpha) f dt to the velocity error. Its mean over the phase Omega t0 (the
    long-run mean when Omega T / 2 pi is irrational, and the mean over whole
    periods when it is 1/P) is taken by the trapezoid rule on ``n_phase``
    phases (spectrally exact); the true part averages to B J1(A) T. All
    orders in A are kept.
    """
    n = 1 if family == "previous" else nsub
    T = n * h
    ph = np.arange(n_phase) * (2.0 * np.pi / n_phase)
    t0 = ph / Omega
    # sample j of the update starting at t0 covers (t0 + (j-1) h, t0 + j h], j = 0..n (0: previous)
    tm = t0[:, None] + (np.arange(n + 1) - 0.5) * h
    sh = np.sin(0.5 * Omega * h)
    th = np.zeros(tm.shape + (3,))
    dv = np.zeros(tm.shape + (3,))
    th[..., 0] = 2.0 * A * sh * np.cos(Omega * tm)
    dv[..., 1] = 2.0 * B / Omega * sh * np.sin(Omega * tm)
    u = _u_alg(th[:, 1:], dv[:, 1:], th[:, 0], dv[:, 0], n, family, coeffs)
    al = A * np.sin(Omega * t0)
    z = np.sin(al) * u[:, 1] + np.cos(al) * u[:, 2]
    return z.mean() / T - sculling_rectified_truth(A, B)


def sculling_error_first_order(A, B, Omega, h, nsub, family="ignagni", coeffs=None):
    """Linear-in-A rectified error (A B / (Omega T)) * bracket(x) [m/s^2], the dual of coning."""
    n = 1 if family == "previous" else nsub
    return A * B / (Omega * n * h) * _bracket(Omega * h, nsub, family, coeffs)


def sculling_error_asymptotic(A, B, Omega, h, nsub, family="ignagni"):
    """Leading term -A B (Omega T)^(2N) / C_N [m/s^2] (previous family: T = h, 60)."""
    n = 1 if family == "previous" else nsub
    p = 4 if family == "previous" else 2 * nsub
    return -A * B * (Omega * n * h) ** p / ASYMPTOTIC_C[(family, n)]


def measured_coning_drift(a, Omega, h, per_period, n_periods, nsub, family):
    """What the N-sample kernel does under classic coning (the functions above): the
    attitude drift rate [rad/s] about the cone axis (reference x), fitted over
    ``n_periods`` updates of ``per_period`` samples of h [s] each (one output per
    period), and the attitude error series (n_periods, 3) [rad]. a [rad] the half-cone
    angle, Omega [rad/s] the coning rate, nsub and family (code of ``FAMILIES``) the
    algorithm. The theory module predicts the same drift from the coefficients alone."""
    from ..core.strapdown_nsample import mechanize_nsample
    from ..earth import spherical
    from ..nav.state import new_hist
    from ..rotations import quat_conj, quat_multiply, rotvec_from_quat
    n = per_period * n_periods
    th = coning_increments(a, Omega, h, 0, n + 1)     # row 0: sample 0, (-h, 0]
    dv = np.zeros_like(th)
    state = np.zeros(10)
    state[0:4] = coning_quat(a, Omega, 0.0)
    hist = new_hist(state, th[0], dv[0])
    out = np.empty((n_periods, 10))
    # Earth rate off; v stays 0, so no transport rate: pure attitude propagation
    r = mechanize_nsample(th[1:], dv[1:], h, spherical(omega_ie=0.0), np.array([0.5, 0.0, 0.0]),
                          1, state, hist, 1, per_period, out, nsub, family, 0)
    t = np.arange(1, r + 1) * (per_period * h)
    err = rotvec_from_quat(quat_multiply(out[:r, :4], quat_conj(coning_quat(a, Omega, t))))
    return np.polyfit(t, err[:, 0], 1)[0], err


def measured_sculling_error(A, B, Omega, h, per_period, n_periods, nsub, family):
    """What the N-sample kernel does under classic sculling (the functions above): the
    rectified velocity error rate [m/s^2] along Up (rotation about East of amplitude A
    [rad], North force of amplitude B [m/s^2], both at Omega [rad/s]), over whole periods."""
    from ..core.strapdown_nsample import mechanize_nsample
    from ..earth import spherical
    from ..nav.state import new_hist
    n = per_period * n_periods
    th, dv = sculling_increments(A, B, Omega, h, 0, n + 1)
    state = np.zeros(10)
    state[0] = 1.0
    hist = new_hist(state, th[0], dv[0])
    out = np.empty((n_periods, 10))
    earth = spherical(radius=1e20, gravity=0.0, omega_ie=0.0)   # no gravity, no transport rate
    r = mechanize_nsample(th[1:], dv[1:], h, earth, np.zeros(3), 0, state, hist, 1, per_period,
                          out, nsub, family, 0)
    t_end = r * per_period * h
    # whole periods: the true Up velocity is exactly B J1(A) t
    return (out[r - 1, 6] - sculling_rectified_truth(A, B) * t_end) / t_end
