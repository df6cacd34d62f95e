"""Alignment from the measurements: the filter's start without the truth (``rins filter
--align``, ``FilterOptions.alignment``; docs/filter.md, "Alignment").

Two coarse alignments, each giving the body attitude C_b^n at the filter's start and the
linear map of its error phi (C_n^{n'} = I - [phi x], rad ENU) onto the sensor errors
and the noise, from which the filter's prior is built (``correlated_prior``):

* ``static_coarse``: analytic levelling and gyrocompassing (TRIAD) from the mean specific
  force and the mean inertial rate in the body frame over the first seconds of a
  standstill. The table turns the IMU, so each sample's increments are taken to the body
  frame with the turntable's commanded attitude at the sample's middle and the table's
  own turn over the sample removed (``body_increments``); the IMU-frame biases then enter
  the body-frame means through M = mean C_s^b over the window.
* ``gnss_coarse``: at a moving start, the heading from the GNSS course over ground (the
  body's forward axis y along the horizontal velocity) and the level from the mean
  specific force against the GNSS acceleration over one epoch interval (TRIAD with f
  first, v second).

``closed_form_sigma`` is the textbook bound of the static alignment (levelling: the
horizontal accelerometer bias / g; heading: the east gyro bias / (omega_ie cos L) plus
the angle random walk over the averaging time, and the east accelerometer bias through
tan L), the independent route the TRIAD's Jacobian is checked against.

Units: SI, rad, rad/s, m/s^2; frames as docs/conventions.md (n = ENU, b = x right, y
forward, z up; s the IMU frame on the table).
"""
from dataclasses import dataclass, field

import numpy as np

from .. import earth as _earth
from ..rotations import dcm_from_quat, quat_conj, quat_multiply, rotvec_from_quat

#: alignment modes of ``FilterOptions.alignment`` / ``rins filter --align``
MODES = ("none", "static", "gnss", "auto")
#: a standstill: every 1 s mean of the body specific force within this of the window's
#: mean [m/s^2] and every 1 s mean body rate within RATE_STILL of the window's [rad/s]
FORCE_STILL = 0.05
RATE_STILL = np.radians(0.2)
#: the largest gyrocompass heading bound [rad] ``auto`` accepts before it turns to GNSS:
#: beyond a few degrees the error-state filter's small-angle model no longer holds
AUTO_HEADING_LIMIT = np.radians(2.0)
#: the body's sideslip at a moving start, 1-sigma [rad]: the course is taken as heading
SIDESLIP = np.radians(1.0)


class AlignmentError(ValueError):
    """An alignment the record cannot give (one line: the file, what is missing)."""


@dataclass
class Coarse:
    """A coarse alignment: mode ('static' or 'gnss'), t [s] the start of the filter
    (the end of the window), window [s] its length, C_b_n (3, 3), J_gyro and J_accel
    (3, 3): d phi / d(body-frame mean rate [rad/s], specific force [m/s^2]); M (3, 3) mean
    C_s^b over the window (IMU-frame bias -> body-frame mean); W (3, 3) covariance of phi
    from the white noise (and, for GNSS, the fix's noise and the sideslip) [rad^2];
    position (lat, lon, h) [rad, rad, m] and v_n (3,) [m/s] at t, with their 1-sigma
    position_sigma (3,) E, N, U [m] and velocity_sigma [m/s]; still: the standstill test's
    (largest force, rate deviation) [m/s^2, rad/s] of the window."""
    mode: str
    t: float
    window: float
    C_b_n: np.ndarray
    J_gyro: np.ndarray
    J_accel: np.ndarray
    M: np.ndarray
    W: np.ndarray
    position: tuple
    v_n: np.ndarray
    position_sigma: np.ndarray
    velocity_sigma: float
    still: tuple = (0.0, 0.0)
    sigma: np.ndarray = field(default_factory=lambda: np.zeros(3))
    closed_form: np.ndarray = field(default_factory=lambda: np.zeros(3))


def body_increments(dtheta_s, dv_s, t_end, dt, turntable):
    """The increments of samples ending at t_end (K,) [s] (each dt long), (K, 3) in s,
    taken to the body frame: dv_b = C_s^b(mid) dv_s, dtheta_b = C_s^b(mid) (dtheta_s -
    the table's turn over the sample in s); returns (dtheta_b, dv_b, C_s_b_mid (K, 3, 3)).
    The error of the mid-sample attitude is of second order in the table's turn per
    sample (1e-7 relative at 5 deg/s and 100 Hz)."""
    q_hi = turntable.q_s_b(t_end)
    q_lo = turntable.q_s_b(t_end - dt)
    C_mid = dcm_from_quat(turntable.q_s_b(t_end - 0.5 * dt))
    turn_s = rotvec_from_quat(quat_multiply(quat_conj(q_lo), q_hi))
    dtheta_b = np.einsum("kij,kj->ki", C_mid, dtheta_s - turn_s)
    dv_b = np.einsum("kij,kj->ki", C_mid, dv_s)
    return dtheta_b, dv_b, C_mid


def triad(u_b, w_b, u_n, w_n):
    """C_b^n from two vectors known in both frames (u first, exactly; w's component
    across u second): TRIAD."""
    def frame(u, w):
        a = u / np.linalg.norm(u)
        b = np.cross(u, w)
        b = b / np.linalg.norm(b)
        return np.stack([a, b, np.cross(a, b)], axis=1)
    return frame(u_n, w_n) @ frame(u_b, w_b).T


def small_angle(C_b_n_computed, C_b_n):
    """phi [rad] of C_n^{n'} = C_b^{n'} C_n^b = I - [phi x] (its antisymmetric part)."""
    A = C_b_n_computed @ C_b_n.T
    return -0.5 * np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]])


def jacobian(fun, args, which, h):
    """d small_angle(fun(args with args[which] perturbed), fun(args)) / d args[which]
    (3, 3), by central differences of step h."""
    C0 = fun(*args)
    J = np.empty((3, 3))
    for j in range(3):
        cols = []
        for s in (1.0, -1.0):
            a = [np.array(x, dtype=float) for x in args]
            a[which][j] += s * h
            cols.append(small_angle(fun(*a), C0))
        J[:, j] = (cols[0] - cols[1]) / (2 * h)
    return J


def standstill(dtheta_b, dv_b, dt):
    """(largest deviation of a 1 s mean body specific force from the window's mean
    [m/s^2], the same of the body rate [rad/s]) over the window's samples (K, 3)."""
    per = max(1, int(round(1.0 / dt)))
    m = dv_b.shape[0] // per
    if m < 2:
        return 0.0, 0.0
    f = dv_b[:m * per].reshape(m, per, 3).sum(axis=1) / (per * dt)
    w = dtheta_b[:m * per].reshape(m, per, 3).sum(axis=1) / (per * dt)
    return (float(np.max(np.linalg.norm(f - f.mean(axis=0), axis=1))),
            float(np.max(np.linalg.norm(w - w.mean(axis=0), axis=1))))


def static_coarse(dtheta_s, dv_s, t_end, dt, turntable, earth, position, arw, vrw):
    """The analytic coarse alignment of a standstill from samples ending at t_end (K,)
    [s]; position (lat, lon, h) [rad, rad, m]; arw (3,) [rad/sqrt(s)] and vrw (3,)
    [m/s/sqrt(s)] the white-noise densities (IMU frame). Returns a ``Coarse`` (position
    and velocity filled by the caller)."""
    dth_b, dv_b, C_mid = body_increments(dtheta_s, dv_s, t_end, dt, turntable)
    T = dt * dtheta_s.shape[0]
    w_b = dth_b.sum(axis=0) / T
    f_b = dv_b.sum(axis=0) / T
    lat, _, h = position
    g = _earth.gravity(earth, np.sin(lat), h)
    f_n = np.array([0.0, 0.0, g])
    w_n = _earth.omega_ie_n(earth, lat)
    C_b_n = triad(f_b, w_b, f_n, w_n)
    J_f = jacobian(triad, (f_b, w_b, f_n, w_n), 0, 1e-4)
    J_w = jacobian(triad, (f_b, w_b, f_n, w_n), 1, 1e-9)
    M = C_mid.mean(axis=0)
    # white noise: the mean of K samples of density N has variance N^2 / T per IMU axis,
    # turned into the body frame sample by sample (mean of C diag(N^2) C^T)
    R_w = np.einsum("kij,j,klj->il", C_mid, np.asarray(arw, float) ** 2, C_mid) / \
        (C_mid.shape[0] * T)
    R_f = np.einsum("kij,j,klj->il", C_mid, np.asarray(vrw, float) ** 2, C_mid) / \
        (C_mid.shape[0] * T)
    W = J_w @ R_w @ J_w.T + J_f @ R_f @ J_f.T
    still = standstill(dth_b, dv_b, dt)
    return Coarse("static", float(t_end[-1]), T, C_b_n, J_w, J_f, M, W, tuple(position),
                  np.zeros(3), np.zeros(3), 0.0, still)


def gnss_coarse(dtheta_s, dv_s, t_end, dt, turntable, earth, fix0, fix1, vrw,
                accel_sigma):
    """The coarse alignment of a moving start from the GNSS epochs fix0, fix1 (dicts t
    [s], lat, lon [rad], h [m], v_n (3,) [m/s], velocity_noise (3,) [m/s]) and the samples
    between them (ending at t_end (K,) [s]): f^n = (v1 - v0) / T + (2 omega_ie + omega_en)
    x v - g^n against the body's mean specific force first, the velocity against the
    forward axis y second. accel_sigma (3,) [m/s^2]: the accelerometer bias's 1-sigma,
    only for W's fix-noise part (the bias part goes through J_accel). Returns a ``Coarse``
    (position and velocity filled by the caller)."""
    dth_b, dv_b, C_mid = body_increments(dtheta_s, dv_s, t_end, dt, turntable)
    T = fix1["t"] - fix0["t"]
    f_b = dv_b.sum(axis=0) / T
    v0, v1 = np.asarray(fix0["v_n"], float), np.asarray(fix1["v_n"], float)
    v = 0.5 * (v0 + v1)
    lat, h = fix1["lat"], fix1["h"]
    r_m, r_n = _earth.radii_array(earth, np.sin(lat))
    w_ie = _earth.omega_ie_n(earth, lat)
    w_en = np.array([-v[1] / (r_m + h), v[0] / (r_n + h), v[0] * np.tan(lat) / (r_n + h)])
    g = _earth.gravity(earth, np.sin(lat), h)
    f_n = (v1 - v0) / T + np.cross(2 * w_ie + w_en, v) + np.array([0.0, 0.0, g])
    speed = float(np.linalg.norm(v))
    v_b = np.array([0.0, speed, 0.0])
    args = (f_b, v_b, f_n, v)
    C_b_n = triad(*args)
    J_f = jacobian(triad, args, 0, 1e-4)
    J_fn = jacobian(triad, args, 2, 1e-4)
    J_v = jacobian(triad, args, 3, 1e-4)
    J_vb = jacobian(triad, args, 1, 1e-4)
    sv = np.asarray(fix1["velocity_noise"], float)
    R_fn = np.diag(2 * sv ** 2) / T ** 2            # two fixes' velocity noise over T
    R_v = np.diag(sv ** 2) / 2
    R_vb = np.diag([(SIDESLIP * speed) ** 2, 0.0, (SIDESLIP * speed) ** 2])
    R_f = np.diag(np.asarray(vrw, float) ** 2) / T
    W = J_fn @ R_fn @ J_fn.T + J_v @ R_v @ J_v.T + J_vb @ R_vb @ J_vb.T + J_f @ R_f @ J_f.T
    M = C_mid.mean(axis=0)
    return Coarse("gnss", float(fix1["t"]), T, C_b_n, np.zeros((3, 3)), J_f, M, W,
                  (fix1["lat"], fix1["lon"], h), v1.copy(), sv.copy(), float(np.max(sv)))


def phi_map(coarse, S_g, S_a):
    """K (3, n): phi of the coarse alignment = K x + noise, x the filter's state at its
    start (bias states: true minus estimated, the estimate zero), through the body-frame
    means M S x of the IMU-frame total biases."""
    return coarse.J_gyro @ coarse.M @ S_g + coarse.J_accel @ coarse.M @ S_a


def correlated_prior(P, K, W):
    """The prior of the state with phi = K x + w (w ~ N(0, W), independent of x): A P A^T
    + W on the phi block, with A the identity whose phi rows are K (K has no phi
    columns: phi depends only on the sensor errors)."""
    A = np.eye(P.shape[0])
    A[0:3, :] = K
    out = A @ P @ A.T
    out[0:3, 0:3] += W
    return 0.5 * (out + out.T)


def closed_form_sigma(sigma_gyro_E, sigma_accel_E, sigma_accel_N, arw_E, vrw, T, lat, g,
                      omega_ie=_earth.OMEGA_IE):
    """1-sigma (phi_E, phi_N, phi_U) [rad] of the analytic static alignment from the
    gyrocompass error equation at rest, level frame: phi_E = -nabla_N / g, phi_N =
    nabla_E / g, phi_U = -eps_E / (omega_ie cos L) + nabla_E tan L / g (east gyro bias
    eps_E [rad/s], horizontal accelerometer biases [m/s^2]), plus the white noise over
    the averaging time T [s]: arw_E [rad/sqrt(s)] and vrw [m/s/sqrt(s)] as biases of
    1-sigma N / sqrt(T)."""
    wc = omega_ie * np.cos(lat)
    aE = np.hypot(sigma_accel_E, vrw / np.sqrt(T))
    aN = np.hypot(sigma_accel_N, vrw / np.sqrt(T))
    gE = np.hypot(sigma_gyro_E, arw_E / np.sqrt(T))
    return np.array([aN / g, aE / g, np.hypot(gE / wc, aE * np.tan(lat) / g)])
