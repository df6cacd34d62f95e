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

``start`` chooses and runs the alignment ``FilterOptions.alignment`` asks for and gives
the filter's first state; ``report`` is what the summary and ESTIMATE.h5 say of it.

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
from ..core.strapdown import STATE_SIZE
from ..rotations import (dcm_from_quat, euler_from_dcm, quat_conj, quat_from_dcm,
                         quat_multiply, rotvec_from_quat)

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


def start(sc, imu, streams, opts, earth, ref, turntable, nsub, free):
    """The coarse alignment the options ask for (``alignment``): (``Coarse``, the sample
    k0 the filter starts after, the kernels' state at k0). AlignmentError (one line) when
    the record cannot give it."""
    dt, mode = sc.dt, opts.alignment
    where = f"--align {mode}"
    K = int(np.ceil(round(opts.alignment_time / dt) / nsub)) * nsub
    if K < 2 or K > sc.n_steps:
        raise AlignmentError(
            f"--align-time: got {opts.alignment_time:g} s, expected at least two samples "
            f"and at most the run's {sc.duration:g} s")
    g, a = sc.imu.gyro, sc.imu.accel
    bg = np.maximum(opts.gyro_bias, np.hypot(g.bias, g.turn_on_bias))
    ba = np.maximum(opts.accel_bias, np.hypot(a.bias, a.turn_on_bias))
    if not opts.alignment_speed > 0.0:
        raise AlignmentError(f"--align-speed: got {opts.alignment_speed:g} m/s, expected a "
                             "speed above 0")
    coarse = None
    if mode in ("static", "auto"):
        th, dv = imu.rows(1, K + 1)
        _finite(th, dv, 1)
        pos, pos_sigma, lever = _start_position(streams, K * dt, sc, opts)
        coarse = static_coarse(th, dv, np.arange(1, K + 1) * dt, dt, turntable,
                                         earth, pos, g.noise, a.noise)
        f_dev, w_dev = coarse.still
        if f_dev > FORCE_STILL or w_dev > RATE_STILL:
            if mode == "static" or "gnss" not in streams:
                raise AlignmentError(
                    f"{where}: the record does not stand still in its first "
                    f"{K * dt:g} s (a 1 s mean specific force {f_dev:.3g} m/s^2 and rate "
                    f"{np.degrees(w_dev):.3g} deg/s from the window's mean, expected below "
                    f"{FORCE_STILL:g} m/s^2 and "
                    f"{np.degrees(RATE_STILL):g} deg/s)" +
                    ("; a moving start needs GNSS (--align gnss)" if "gnss" not in streams
                     else "; use --align gnss for its moving start"))
            coarse = None
        else:
            coarse.closed_form = _closed_form(coarse, bg, ba, g.noise, a.noise, earth)
            if (mode == "auto" and "gnss" in streams
                    and coarse.closed_form[2] > AUTO_HEADING_LIMIT):
                coarse = None           # gyrocompassing too coarse for this IMU: the course
            else:
                if lever is not None:   # a GNSS antenna's fix: the navigation point below it
                    coarse.position = _offset(earth, pos, -coarse.C_b_n @ lever)
                coarse.position_sigma = pos_sigma
                coarse.velocity_sigma = opts.velocity
                k0 = K
    if coarse is None:
        if "gnss" not in streams:
            raise AlignmentError(f"{where}: no GNSS stream fused to align a moving "
                                           "start from (--aiding with gnss)")
        coarse, k0 = _gnss_start(sc, imu, streams["gnss"], opts, earth, turntable, nsub, ba)
    lat, lon, h = coarse.position
    v = coarse.v_n.copy()
    if not free:
        v[2] = 0.0
        coarse.v_n = v
    q_b_n = quat_from_dcm(coarse.C_b_n)
    state = np.zeros(STATE_SIZE)
    state[0:4] = quat_multiply(q_b_n, turntable.q_s_b(np.array([k0 * dt]))[0])
    state[4:7] = v
    state[7], state[8], state[9] = lat - ref[0], lon - ref[1], h
    return coarse, k0, state


def _finite(th, dv, k_first):
    """AlignmentError naming the first IMU sample of the window that is not finite."""
    bad = ~(np.isfinite(th).all(axis=1) & np.isfinite(dv).all(axis=1))
    if bad.any():
        k = k_first + int(np.flatnonzero(bad)[0])
        raise AlignmentError(f"/imu sample {k} (in the alignment's window): got a non-finite "
                             "increment, expected finite dtheta and dv")


def _start_position(streams, t_a, sc, opts):
    """(lat, lon, h) [rad, rad, m] of a standstill start, its 1-sigma E, N, U [m] and the
    GNSS lever arm (body, m) when it comes from GNSS fixes (None otherwise): the mean of
    the known-position fixes up to t_a [s] (else the first), else of the GNSS fixes, else
    the scenario's site (the start the record declares)."""
    for s in ("position", "gnss"):
        if s in streams:
            block, cfg = streams[s]
            m = max(1, int(np.searchsorted(block["t"], t_a, side="right")))
            noise = cfg["noise"] if s == "position" else cfg["position_noise"]
            sig = np.broadcast_to(np.asarray(noise, float), 3) / np.sqrt(m)
            pos = tuple(float(np.mean(block[k][:m])) for k in ("lat", "lon", "h"))
            lever = np.asarray(cfg["lever_arm"], float) if s == "gnss" else None
            return pos, sig, lever
    site = sc.site
    return ((site.latitude, site.longitude, site.height), np.full(3, opts.position), None)


def _offset(earth, pos, d_n):
    """The point d_n (3,) [m ENU] away from pos (lat, lon, h)."""
    north_m, east_m = _earth.metres_per_radian(earth, pos[0], pos[2])
    return (pos[0] + d_n[1] / north_m, pos[1] + d_n[0] / east_m, pos[2] + d_n[2])


def _gnss_start(sc, imu, stream, opts, earth, turntable, nsub, ba):
    """The moving start: the first two GNSS epochs, one interval apart, both with a
    horizontal speed of at least ``opts.alignment_speed``; (``Coarse``, k0)."""
    dt = sc.dt
    block, cfg = stream
    t, v = block["t"], block["v_n"]
    speed = np.hypot(v[:, 0], v[:, 1])
    step = np.median(np.diff(t)) if t.shape[0] > 1 else np.inf
    ok = np.flatnonzero((speed[:-1] >= opts.alignment_speed)
                        & (speed[1:] >= opts.alignment_speed)
                        & (np.diff(t) <= 1.5 * step))
    if ok.shape[0] == 0:
        raise AlignmentError(
            f"--align gnss: the GNSS horizontal speed never stays at {opts.alignment_speed:g} "
            f"m/s or more over two epochs (its largest {speed.max():.3g} m/s); the course "
            "gives no heading: lower --align-speed or use --align static at a standstill")
    i = int(ok[0])
    ka, kb = (int(np.ceil(round(t[j] / dt) / nsub)) * nsub for j in (i, i + 1))
    th, dv = imu.rows(ka + 1, kb + 1)
    _finite(th, dv, ka + 1)
    fixes = [{"t": kk * dt, "lat": block["lat"][j], "lon": block["lon"][j],
              "h": block["h"][j], "v_n": v[j],
              "velocity_noise": np.asarray(cfg["velocity_noise"], float)}
             for kk, j in ((ka, i), (kb, i + 1))]
    coarse = gnss_coarse(th, dv, np.arange(ka + 1, kb + 1) * dt, dt, turntable,
                                   earth, fixes[0], fixes[1], sc.imu.accel.noise, ba)
    lever = np.asarray(cfg["lever_arm"], float)
    coarse.position = _offset(earth, coarse.position, -coarse.C_b_n @ lever)
    coarse.position_sigma = np.asarray(cfg["position_noise"], float)
    lat = coarse.position[0]
    g = _earth.gravity(earth, np.sin(lat), coarse.position[2])
    # levelling against a GNSS acceleration: the accelerometer bias (taken to the level
    # frame) and two velocity fixes' noise over the interval, over g; heading: the
    # horizontal velocity noise over the speed and the sideslip
    C = coarse.C_b_n @ coarse.M
    sa = np.sqrt(np.diag(C @ np.diag(ba ** 2) @ C.T))
    sv = np.asarray(cfg["velocity_noise"], float)
    acc = np.sqrt(2) * sv / coarse.window
    coarse.closed_form = np.array([np.hypot(sa[1], acc[1]) / g, np.hypot(sa[0], acc[0]) / g,
                                   np.hypot(np.hypot(sv[0], sv[1]) / np.sqrt(2) /
                                            speed[i + 1], SIDESLIP)])
    return coarse, kb


def _closed_form(coarse, bg, ba, arw, vrw, earth):
    """``closed_form_sigma`` of a static coarse alignment: the IMU-frame bias
    sigmas bg, ba (3,) taken to the level frame through C_b^n M (the table's mean
    attitude over the window), the white noise taken as isotropic."""
    C = coarse.C_b_n @ coarse.M
    sg = np.sqrt(np.diag(C @ np.diag(bg ** 2) @ C.T))
    sa = np.sqrt(np.diag(C @ np.diag(ba ** 2) @ C.T))
    lat, _, h = coarse.position
    g = _earth.gravity(earth, np.sin(lat), h)
    return closed_form_sigma(sg[0], sa[0], sa[1],
                                       np.sqrt(np.mean(np.asarray(arw, float) ** 2)),
                                       np.sqrt(np.mean(np.asarray(vrw, float) ** 2)),
                                       coarse.window, lat, g)


def report(coarse, result, sc, opts, j0):
    """What the alignment did, for the summary and ESTIMATE.h5's attributes: mode, start
    t [s], window [s], the coarse body attitude (heading, pitch, roll) [rad], the prior's
    1-sigma of phi E, N, U [rad] (``sigma``), the closed-form bound (``bound``), the
    standstill test's deviations, and with a truth the coarse attitude's error phi [rad]
    (the error at the start row)."""
    rep = {"mode": coarse.mode, "t": coarse.t, "window": coarse.window,
           "euler": np.array(euler_from_dcm(coarse.C_b_n), float),
           "sigma": coarse.sigma, "bound": coarse.closed_form,
           "still": np.array(coarse.still, float)}
    if result.error:
        rep["error"] = result.error["phi"][j0].copy()
    return rep
