"""Modulation of the sensor errors by the turntable, and their period averages (Eq. 10-12).

Frames: n = ENU, b = body, s = IMU on the turntable.  Static base.  For continuous
rotation about the IMU z axis the turntable matrix is ``C_s^b = Rz(alpha)``,
``alpha = alpha0 + omega_c t`` [rad] (:func:`C_s_b_z`; omega_c [rad/s] > 0 turns
counter-clockwise seen from above, omega_c = 0: fixed table at alpha0).

* Eq. (10), :func:`gyro_error_n` / :func:`accel_error_n`: the sensor errors resolved in n,

      eps^n(t)   = C_b^n C_s^b(t) [(diag dK_g + dG_g) omega_is^s(t) + eps^s]     [rad/s]
      nabla^n(t) = C_b^n C_s^b(t) [(diag dK_a + dG_a) f^s(t) + nabla^s]         [m/s^2]

  with the static-base sensor rate ``omega_is^s = C_n^s omega_ie^n + [0, 0, omega_c]``
  (:func:`static_omega_is_s`) and specific force ``f^s = C_n^s [0, 0, g]``.  eps, nabla:
  how much the sensor reads too high (the paper's input is d_omega = -eps^n, d_f = +nabla^n:
  ``rins.theory.linear.inputs_from_sensor_errors``).
* Period averages (:func:`period_average`, :func:`accel_period_average`; closed form or
  quadrature), M = diag(dK) + dG:
  ``<eps^n> = C_b^n [Mbar C_n^b omega_ie^n + e_z (M33 omega_c + eps_z^s)]``,
  ``Mbar = <Rz M Rz^T> = [[a,-b,0],[b,a,0],[0,0,M33]]``, a = (M11+M22)/2, b = (M21-M12)/2;
  any periodic scheme of ``rins.truth.turntable``: :func:`mechanism_period_average`.
* Eq. (11) :func:`eq11` and Eq. (12) :func:`eq12` as printed (both exact).
* :func:`accel_calibration_error_s`, :func:`accel_calibration_period_average`: the
  accelerometer quadratic term and inner lever arms, and what a rotation makes of them.
* :func:`modulation_dlam_offset`: the constant longitude error [rad] left by the start-up
  transient of the zero-mean modulated part (not in the paper).
"""
import numpy as np

from .. import earth as _earth
from ..earth import OMEGA_IE
from ..rotations import Rz
from .linear import F_matrix, inputs_from_sensor_errors


def C_s_b_z(alpha):
    """Turntable matrix C_s^b = Rz(alpha) for rotation about the IMU z axis [rad]."""
    return Rz(alpha)


def _omega_ie_n(lat, omega_ie):
    """Earth rate in ENU [rad/s], [0, wie cos L, wie sin L], for an Earth turning at
    omega_ie (the theory takes the rate as an argument, rins.earth a parameter vector)."""
    return _earth.omega_ie_n(_earth.spherical(omega_ie=omega_ie), lat)


def _mat3(dK, dG):
    M = np.zeros((3, 3))
    if dK is not None:
        M += np.diag(np.asarray(dK, dtype=float).ravel())
    if dG is not None:
        M += np.asarray(dG, dtype=float).reshape(3, 3)
    return M


def _vec3(v):
    return np.zeros(3) if v is None else np.asarray(v, dtype=float).reshape(3)


def static_omega_is_s(t, lat, C_b_n, omega_c, alpha0=0.0, omega_ie=OMEGA_IE):
    """Sensor angular rate on a static base, in s [rad/s]:
    ``omega_is^s = C_n^s omega_ie^n + [0, 0, omega_c]``, C_n^s = (C_b^n Rz(alpha))^T,
    alpha = alpha0 + omega_c t.  Returns (N, 3) (or (3,) for scalar t)."""
    ts = np.asarray(t, dtype=float)
    C_s_n = np.asarray(C_b_n, float) @ C_s_b_z(alpha0 + omega_c * np.atleast_1d(ts))
    w = np.einsum("kji,j->ki", C_s_n, _omega_ie_n(lat, omega_ie))
    w[:, 2] += omega_c
    return w if ts.ndim else w[0]


def gyro_error_n(t, C_b_n, omega_c, alpha0=0.0, eps_s=None, dK=None, dG=None,
                 omega_is_s=None, lat=None, omega_ie=OMEGA_IE):
    """Gyro error resolved in n, Eq. (10) [rad/s]:

        eps^n(t) = C_b^n C_s^b(t) [ (diag(dK) + dG) omega_is^s(t) + eps^s ]

    with C_s^b(t) = Rz(alpha0 + omega_c t) (continuous rotation about z; omega_c = 0: no
    rotation).  This is the error of the gyro output (measured minus true, "reads too
    high"); the paper's input is ``d_omega = -eps^n`` (:func:`inputs_from_sensor_errors`).

    Parameters
    ----------
    t : scalar or (N,) [s];  C_b_n : (3,3);  omega_c [rad/s];  alpha0 [rad].
    eps_s : (3,) gyro bias in s [rad/s];  dK : (3,) scale-factor errors [-];
    dG : (3,3) misalignment / cross-coupling matrix [-] (added to diag(dK)).
    omega_is_s : None -> static base (needs ``lat``), see :func:`static_omega_is_s`;
        callable ``t -> (3,)`` or ``(N,3)``; or an array (3,) / (N,3) of the true
        sensor rate in s [rad/s].
    Returns (N,3) (or (3,) for scalar t).
    """
    ts = np.asarray(t, dtype=float)
    t1 = np.atleast_1d(ts)
    C_b_n = np.asarray(C_b_n, dtype=float)
    M = _mat3(dK, dG)
    e = _vec3(eps_s)
    if omega_is_s is None:
        if lat is None:
            if np.any(M):
                raise ValueError("static base needs lat when dK/dG are non-zero")
            w = np.zeros((t1.size, 3))
        else:
            w = static_omega_is_s(t1, lat, C_b_n, omega_c, alpha0, omega_ie)
    elif callable(omega_is_s):
        try:
            w = np.asarray(omega_is_s(t1), dtype=float)
            if w.shape != (t1.size, 3):
                raise ValueError
        except Exception:
            w = np.array([np.asarray(omega_is_s(ti), float).reshape(3) for ti in t1])
    else:
        w = np.broadcast_to(np.asarray(omega_is_s, dtype=float), (t1.size, 3))
    err_s = w @ M.T + e
    C_s_n = C_b_n @ C_s_b_z(alpha0 + omega_c * t1)
    out = np.einsum("kij,kj->ki", C_s_n, err_s)
    return out if ts.ndim else out[0]


def accel_error_n(t, C_b_n, omega_c, alpha0=0.0, nabla_s=None, dK=None, dG=None,
                  f_s=None, g=None):
    """Accelerometer error resolved in n [m/s^2]:
    ``nabla^n(t) = C_b^n Rz(alpha) [(diag(dK) + dG) f^s + nabla^s]``; on a static base
    (``f_s=None``) f^s = C_n^s [0, 0, g] (needs g).  Shapes as :func:`gyro_error_n`."""
    ts = np.asarray(t, dtype=float)
    t1 = np.atleast_1d(ts)
    C_b_n = np.asarray(C_b_n, dtype=float)
    M = _mat3(dK, dG)
    C_s_n = C_b_n @ C_s_b_z(alpha0 + omega_c * t1)
    if f_s is None:
        if g is None:
            if np.any(M):
                raise ValueError("static base needs g when dK/dG are non-zero")
            g = 0.0
        f = np.einsum("kji,j->ki", C_s_n, np.array([0.0, 0.0, g]))
    else:
        f = np.broadcast_to(np.asarray(f_s, dtype=float), (t1.size, 3))
    err_s = f @ M.T + _vec3(nabla_s)
    out = np.einsum("kij,kj->ki", C_s_n, err_s)
    return out if ts.ndim else out[0]


def _rot_avg(M):
    """Average of Rz(a) M Rz(a)^T over a in [0, 2 pi):
    [[a, -b, 0], [b, a, 0], [0, 0, M33]], a = (M11+M22)/2, b = (M21-M12)/2."""
    a = 0.5 * (M[0, 0] + M[1, 1])
    b = 0.5 * (M[1, 0] - M[0, 1])
    return np.array([[a, -b, 0.0], [b, a, 0.0], [0.0, 0.0, M[2, 2]]])


def _quad_average(fun, omega_c, alpha0):
    from scipy.integrate import quad_vec
    T = 2 * np.pi / abs(omega_c)
    val, _ = quad_vec(lambda tt: fun(tt), 0.0, T, epsabs=0.0, epsrel=1e-13)
    return val / T


def period_average(C_b_n, omega_c, eps_s=None, dK=None, dG=None, lat=None,
                   alpha0=0.0, omega_ie=OMEGA_IE, method="closed"):
    """Average of :func:`gyro_error_n` (static base) over one rotation period
    T = 2 pi / |omega_c| [rad/s] (the equivalent constant gyro error in n).

    Closed form (``method="closed"``), M = diag(dK) + dG:

        <eps^n> = C_b^n [ Mbar C_n^b omega_ie^n + e_z (M33 omega_c + eps_z^s) ]

    with Mbar = <Rz M Rz^T> = [[a,-b,0],[b,a,0],[0,0,M33]], a = (M11+M22)/2,
    b = (M21-M12)/2: the x/y biases and all cross-axis terms average out; the z
    scale-factor error gives a constant z drift dK_z (omega_c + omega_ie,z^s), projected
    by the third column of C_b^n (Eq. 12).  ``method="quad"`` integrates Eq. (10)
    numerically.  For omega_c = 0 there is no averaging: the value at alpha0."""
    C_b_n = np.asarray(C_b_n, dtype=float)
    if omega_c == 0:
        return gyro_error_n(0.0, C_b_n, 0.0, alpha0, eps_s, dK, dG, lat=lat,
                            omega_ie=omega_ie)
    if method == "quad":
        return _quad_average(lambda tt: gyro_error_n(tt, C_b_n, omega_c, alpha0, eps_s,
                                                     dK, dG, lat=lat, omega_ie=omega_ie),
                             omega_c, alpha0)
    M = _mat3(dK, dG)
    e = _vec3(eps_s)
    wie = np.zeros(3) if lat is None else _omega_ie_n(lat, omega_ie)
    if lat is None and np.any(M):
        raise ValueError("static base needs lat when dK/dG are non-zero")
    inner = _rot_avg(M) @ (C_b_n.T @ wie)
    inner[2] += M[2, 2] * omega_c + e[2]
    return C_b_n @ inner


def accel_period_average(C_b_n, omega_c, nabla_s=None, dK=None, dG=None, g=None,
                         alpha0=0.0, method="closed"):
    """Average of :func:`accel_error_n` (static base) over one rotation period:
    ``<nabla^n> = C_b^n [ Mbar C_n^b [0,0,g] + e_z nabla_z^s ]`` (see
    :func:`period_average`).  omega_c = 0: no averaging."""
    C_b_n = np.asarray(C_b_n, dtype=float)
    if omega_c == 0:
        return accel_error_n(0.0, C_b_n, 0.0, alpha0, nabla_s, dK, dG, g=g)
    if method == "quad":
        return _quad_average(lambda tt: accel_error_n(tt, C_b_n, omega_c, alpha0,
                                                      nabla_s, dK, dG, g=g),
                             omega_c, alpha0)
    M = _mat3(dK, dG)
    if g is None:
        if np.any(M):
            raise ValueError("static base needs g when dK/dG are non-zero")
        g = 0.0
    inner = _rot_avg(M) @ (C_b_n.T @ np.array([0.0, 0.0, g]))
    inner[2] += _vec3(nabla_s)[2]
    return C_b_n @ inner


def eq11(eps_s, omega_c, T=None):
    """Eq. (11): integral over [0, T] of the printed integrand (C_b^n = I, alpha = omega_c t)

        [eps_x cos(wc t) - eps_y sin(wc t), eps_x sin(wc t) + eps_y cos(wc t), eps_z]

    in closed form [rad].  Default T = 2 pi/|omega_c| (one period), giving
    [0, 0, eps_z T] as printed."""
    ex, ey, ez = _vec3(eps_s)
    w = omega_c
    if T is None:
        T = 2 * np.pi / abs(w)
    if w == 0:
        return np.array([ex * T, ey * T, ez * T])
    sn, cs = np.sin(w * T), np.cos(w * T)
    return np.array([ex * sn / w - ey * (1 - cs) / w,
                     ex * (1 - cs) / w + ey * sn / w,
                     ez * T])


def eq12(heading, pitch, roll, eps_z, T=None):
    """Eq. (12) as printed: the period average of the z-gyro drift in n [rad/s]

        eps_z [sin g cos p - cos g sin p sin t, -sin g sin p - cos g cos p sin t, cos g cos t]

    (p = heading, t = pitch, g = roll).  With T given, the integral over T [rad]
    (the printed form).  Equals eps_z times the third column of C_b^n."""
    p, th, ga = heading, pitch, roll
    v = eps_z * np.array([np.sin(ga) * np.cos(p) - np.cos(ga) * np.sin(p) * np.sin(th),
                          -np.sin(ga) * np.sin(p) - np.cos(ga) * np.cos(p) * np.sin(th),
                          np.cos(ga) * np.cos(th)])
    return v if T is None else v * T


def mechanism_period_average(mech, C_b_n, lat, g, eps_s=None, dK_g=None, dG_g=None,
                             nabla_s=None, dK_a=None, dG_a=None, omega_ie=OMEGA_IE, nodes=8):
    """Equivalent constant gyro and accelerometer errors in n [rad/s, m/s^2] of a static
    base on any periodic turntable scheme (a ``rins.truth.turntable.Mechanism``): the
    averages over one period P of Eq. (10),

        eps^n(t)   = C_b^n C_s^b(t) [(diag dK_g + dG_g) omega_is^s(t) + eps^s],
        nabla^n(t) = C_b^n C_s^b(t) [(diag dK_a + dG_a) f^s(t) + nabla^s],

    with omega_is^s = C_b^s C_n^b omega_ie^n + omega_bs^s and f^s = C_b^s C_n^b [0, 0, g],
    by Gauss-Legendre quadrature on every smooth piece between the profile breakpoints.
    """
    P = mech.scheme.period
    if not np.isfinite(P):
        raise ValueError("mechanism_period_average needs a periodic scheme")
    Mg, Ma = _mat3(dK_g, dG_g), _mat3(dK_a, dG_a)
    e, nb = _vec3(eps_s), _vec3(nabla_s)
    C_b_n = np.asarray(C_b_n, dtype=float)
    w_b = C_b_n.T @ _omega_ie_n(lat, omega_ie)
    f_b = C_b_n.T @ np.array([0.0, 0.0, g])
    edges = np.unique(np.concatenate([[0.0, P], mech.scheme.breakpoints(0.0, P)]))
    x, w = np.polynomial.legendre.leggauss(nodes)
    lo, hi = edges[:-1], edges[1:]
    t = ((lo + hi)[:, None] / 2 + (hi - lo)[:, None] / 2 * x[None, :]).ravel()
    wt = ((hi - lo)[:, None] / 2 * w[None, :]).ravel()
    C_s_b = mech.C_s_b(t)
    C_b_s = np.swapaxes(C_s_b, -1, -2)
    w_s = C_b_s @ w_b + mech.omega_bs_s(t)
    f_s = C_b_s @ f_b
    eg = np.einsum("nij,nj->ni", C_s_b, w_s @ Mg.T + e)
    ea = np.einsum("nij,nj->ni", C_s_b, f_s @ Ma.T + nb)
    return C_b_n @ (wt @ eg) / P, C_b_n @ (wt @ ea) / P


def modulation_dlam_offset(lat, R, g, C_b_n, omega_c, alpha0=0.0, eps_s=None,
                           dK_g=None, dG_g=None, nabla_s=None, dK_a=None, dG_a=None,
                           omega_ie=OMEGA_IE, n_samples=16):
    """Extra constant longitude error [rad] caused by the zero-mean (modulated) part of
    the sensor errors under continuous rotation, for x(0) = 0 and alpha(0) = alpha0.

    The periodic input u(t) - <u> = sum_{k != 0} U_k exp(j k omega_c t) (harmonics 1 and
    2 only, obtained exactly by an n_samples-point DFT) leaves no constant in the six
    states of Eq. (1) (F is invertible), but the integral dlam = int dVE/(R cos L) of
    its start-up transient has a non-zero mean:

        sum_k [F^{-1} P_k - P_k / (j k omega_c)]_VE / (R cos L),
        P_k = (j k omega_c I - F)^{-1} U_k.

    Of order eps / omega_c (0.05-0.1 arcsec for 0.005 deg/h at 5 deg/s); 0 for
    omega_c = 0.  Not included in ``dlam_const`` of ``rins.theory.predict.predict_static``
    (which uses the period-averaged errors, as the paper), but reported there as
    ``dlam_const_modulation``."""
    if omega_c == 0:
        return 0.0
    C_b_n = np.asarray(C_b_n, dtype=float)
    Tp = 2 * np.pi / abs(omega_c)
    tn = np.arange(n_samples) * Tp / n_samples
    eps_n = gyro_error_n(tn, C_b_n, omega_c, alpha0, eps_s, dK_g, dG_g, lat=lat,
                         omega_ie=omega_ie)
    nab_n = accel_error_n(tn, C_b_n, omega_c, alpha0, nabla_s, dK_a, dG_a, g=g)
    U = inputs_from_sensor_errors(eps_n, nab_n)                # (n, 6)
    Uk = np.fft.fft(U, axis=0) / n_samples                     # U_k for exp(+j k wabs t)
    wabs = abs(omega_c)
    F = F_matrix(lat, R, g, omega_ie)
    tot = 0.0
    for k in range(1, n_samples // 2):
        for kk, Ukk in ((k, Uk[k]), (-k, Uk[-k])):
            jw = 1j * kk * wabs
            P = np.linalg.solve(jw * np.eye(6) - F, Ukk)
            tot += np.linalg.solve(F, P)[0] - P[0] / jw
    return float(np.real(tot) / (R * np.cos(lat)))


def accel_calibration_error_s(f_s, omega_s, omegadot_s, K2=None, R=None):
    """The accelerometer terms a systematic calibration estimates, at a point, in s
    [m/s^2]: ``K2_i f_i^2 + [omega x (omega x r_i) + omega' x r_i]_i`` for accelerometer
    i at r_i = R[i] [m] from the IMU centre; f_s [m/s^2], omega_s = omega_is^s [rad/s],
    omegadot_s [rad/s^2] (3,) or (N, 3); K2 (3,) [s^2/m]."""
    f = np.asarray(f_s, dtype=float)
    w = np.broadcast_to(np.asarray(omega_s, dtype=float), f.shape)
    wd = np.broadcast_to(np.asarray(omegadot_s, dtype=float), f.shape)
    out = _vec3(K2) * f * f
    R = np.zeros((3, 3)) if R is None else np.asarray(R, dtype=float)
    for i in range(3):
        a = np.cross(w, np.cross(w, R[i])) + np.cross(wd, R[i])
        out[..., i] = out[..., i] + a[..., i]
    return out


def accel_calibration_period_average(C_b_n, omega_c, K2=None, R=None, g=9.80665, alpha0=0.0,
                                     method="closed"):
    """What a continuous rotation about the IMU z axis (static base, Earth rate left out of
    the lever-arm term) makes of the quadratic term and the inner lever arms: the period
    average of their error in n [m/s^2].

    Closed form: f^s = Rz(-alpha) f^b, so K2_x f_x^2 and K2_y f_y^2, turned back by
    Rz(alpha), hold only odd harmonics of alpha and average out; the centripetal terms
    -omega_c^2 r_xx, -omega_c^2 r_yy are constant in s and average out the same way; what
    stays is the z term along the rotation axis, ``<d f^n> = C_b^n e_z K2_z f_z^2`` with
    f_z = (C_n^b [0, 0, g])_z. ``method="quad"``: the average of
    :func:`accel_calibration_error_s` turned into n, over 64 points of a period."""
    C_b_n = np.asarray(C_b_n, dtype=float)
    f_b = C_b_n.T @ np.array([0.0, 0.0, g])
    if method == "quad":
        alpha = alpha0 + 2.0 * np.pi * np.arange(64) / 64.0
        C = Rz(alpha)                                        # C_s^b (N, 3, 3)
        f_s = np.einsum("nji,j->ni", C, f_b)
        e = accel_calibration_error_s(f_s, [0.0, 0.0, omega_c], [0.0, 0.0, 0.0], K2, R)
        return C_b_n @ np.einsum("nij,nj->i", C, e) / len(alpha)
    return C_b_n @ np.array([0.0, 0.0, _vec3(K2)[2] * f_b[2] ** 2])
