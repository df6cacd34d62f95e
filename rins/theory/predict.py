"""Predictions of the linear theory: the constant navigation errors of a static base.

Model: the static-base error model of Eq. (1) (``rins.theory.linear``: state
``[dVE, dVN, dL, phiE, phiN, phiU]`` [m/s, m/s, rad, rad, rad, rad] + ``dlam`` [rad],
n = ENU, spherical Earth of radius R [m] and gravity g [m/s^2], no vertical channel)
driven by the period-averaged sensor errors of Eq. (10) (``rins.theory.modulation``),
its constant terms (Eq. (9) derived exactly, :func:`~rins.theory.linear.constant_terms`)
and the heading error of the body (``rins.theory.attitude``).

* :func:`predict_static`: from plain numbers (latitude, R, g, attitude, turntable rate,
  sensor errors in s) to the dict of constants.
* :func:`predict_for_scenario`: the same for a scenario object (a
  ``rins.scenario.Scenario``); a WGS-84 scenario uses R = sqrt(R_M R_N) and the normal
  gravity at the site (the model of Eq. (1) has a single radius).
* :func:`format_prediction`: the dict as a table in arcsec, m/s, m, nmi and nmi/h.
"""
import numpy as np

from .. import earth as _earth
from ..constants import ARCSEC_RAD, NMI_M
from ..earth import OMEGA_IE
from .attitude import C_b_n_from_euler, attitude_errors_from_phi
from .linear import constant_terms, inputs_from_sensor_errors
from .modulation import accel_period_average, mechanism_period_average, modulation_dlam_offset, \
    period_average


def predict_static(lat, R, g, heading, pitch, roll, omega_c, eps_s=None, nabla_s=None,
                   dK_g=None, dG_g=None, dK_a=None, dG_a=None, alpha0=0.0,
                   omega_ie=OMEGA_IE, x0=None, mechanism=None):
    """Constant (oscillation-free) navigation errors on a static base.

    The sensor errors (gyro bias eps_s [rad/s], scale factor dK_g [-], misalignment
    dG_g (3,3) [-]; accelerometer bias nabla_s [m/s^2], dK_a, dG_a) are turned into the
    equivalent constant errors in n by averaging over one turntable period
    (``rins.theory.modulation.period_average``, ``accel_period_average``; for omega_c = 0
    no averaging, turntable at alpha0), mapped to the paper's inputs with
    ``inputs_from_sensor_errors`` and fed to ``constant_terms`` (``rins.theory.linear``).
    ``x0`` (7,) optional initial error ``[dVE, dVN, dL, phiE, phiN, phiU, dlam]``; it only
    changes ``dlam_const`` (by dlam0 - cos L phiN0 - sin L phiU0).

    Returns a dict with ``phiE, phiN, phiU`` [rad], ``dVE, dVN`` [m/s], ``dL`` [rad],
    ``dlam_const`` [rad], ``dlam_slope`` [rad/s], ``heading_error`` [rad] (body heading
    error for this attitude, see :func:`attitude_errors_from_phi`), ``pitch_error``,
    ``roll_error`` [rad], ``dlam_const_modulation`` [rad] (additional constant longitude
    error from the start-up of the zero-mean modulated part, see
    :func:`modulation_dlam_offset`; the exact linear-model constant is
    ``dlam_const + dlam_const_modulation``), and for reference ``eps_n`` [rad/s],
    ``nabla_n`` [m/s^2], ``u``, ``lat``, ``R``, ``g``, ``omega_c``, ``heading``, ``pitch``,
    ``roll``.  The zero-mean ripple at the turntable frequency (amplitude ~ eps/omega_c)
    is not included in the six states. ``mechanism``: a ``rins.truth.turntable.Mechanism``
    of any periodic scheme, averaged by :func:`mechanism_period_average` instead (omega_c
    and alpha0 are then unused and ``dlam_const_modulation`` is not computed: 0)."""
    C = C_b_n_from_euler(heading, pitch, roll)
    if mechanism is not None:
        eps_n, nabla_n = mechanism_period_average(mechanism, C, lat, g, eps_s, dK_g, dG_g,
                                                  nabla_s, dK_a, dG_a, omega_ie)
    else:
        eps_n = period_average(C, omega_c, eps_s, dK_g, dG_g, lat=lat, alpha0=alpha0,
                               omega_ie=omega_ie)
        nabla_n = accel_period_average(C, omega_c, nabla_s, dK_a, dG_a, g=g, alpha0=alpha0)
    u = inputs_from_sensor_errors(eps_n, nabla_n)
    d = constant_terms(lat, R, g, u, x0=x0, omega_ie=omega_ie)
    phi = np.array([d["phiE"], d["phiN"], d["phiU"]])
    dpsi, dth, dga = attitude_errors_from_phi(phi, heading, pitch, roll)
    d["dlam_const_modulation"] = 0.0 if mechanism is not None else modulation_dlam_offset(
        lat, R, g, C, omega_c, alpha0, eps_s, dK_g, dG_g, nabla_s, dK_a, dG_a, omega_ie)
    d.update(heading_error=float(dpsi), pitch_error=float(dth), roll_error=float(dga),
             eps_n=eps_n, nabla_n=nabla_n, u=u, lat=float(lat), R=float(R), g=float(g),
             omega_c=float(omega_c), heading=float(heading), pitch=float(pitch),
             roll=float(roll))
    return d


def check_averageable(sc):
    """Raise ValueError (one line, naming the key) for the turntables the period average
    cannot treat: continuous rotation about an axis other than z."""
    tt = sc.turntable
    if tt.scheme == "continuous" and tt.axis != "z":
        raise ValueError(f"rins theory averages continuous rotation about turntable.axis z "
                         f"and the indexing schemes over their period; got turntable.scheme "
                         f"continuous about turntable.axis {tt.axis}")


def unmodelled_inputs(sc):
    """The scenario keys with nonzero values that the linear theory leaves out (it models
    the constant biases, scale factors and misalignments on a static base, vertical
    channel fixed, ideal turntable)."""
    import numpy as np
    tt, nav = sc.turntable, sc.navigation
    keys = [("imu.gyro.arw", sc.imu.gyro.noise), ("imu.accel.vrw", sc.imu.accel.noise),
            ("turntable.encoder.bias", tt.encoder_bias),
            ("turntable.encoder.noise", tt.encoder_noise),
            ("turntable.axis_misalignment", tt.axis_misalignment),
            ("turntable.lever_arm", tt.lever_arm)]
    for s in ("gyro", "accel"):
        block = getattr(sc.imu, s)
        for k in ("bias_instability", "bias_random_walk", "turn_on_bias", "quantization",
                  "g_sensitivity", "scale_factor_asymmetry", "quadratic", "inner_lever_arm"):
            keys.append((f"imu.{s}.{k}", getattr(block, k, 0.0)))
    out = [k for k, v in keys if np.any(np.asarray(v, dtype=float) != 0.0)]
    if nav.vertical != "fixed":
        out.append(f"navigation.vertical: {nav.vertical}")
    return out


def _mechanism(sc):
    """The turntable mechanism model (any periodic scheme) of scenario ``sc``."""
    from ..truth.turntable import from_config     # lazy: only for schemes other than z-rotation
    return from_config(sc.turntable.config())


def predict_for_scenario(sc):
    """:func:`predict_static` for a scenario object (``rins.scenario.Scenario``, or any
    object with the same attributes; a dict is not accepted).

    Reads ``sc.site.latitude`` [rad] (and ``sc.site.height`` [m] if present),
    ``sc.earth.model`` ('wgs84' | 'spherical'), ``sc.earth.radius`` [m],
    ``sc.earth.gravity`` [m/s^2] (spherical only), ``sc.attitude.heading/pitch/roll``
    [rad], ``sc.turntable.scheme`` ('none' | 'continuous' | any scheme of the mechanism
    model, see :func:`_mechanism`), ``sc.turntable.rate`` [rad/s] (continuous),
    ``sc.turntable.axis`` (optional, default 'z'), ``sc.turntable.start_angle`` [rad]
    (optional, default 0: alpha0, the fixed table angle for 'none'),
    ``sc.imu.gyro.bias`` (3,) [rad/s], ``.scale_factor`` (3,) [-], ``.misalignment``
    (3,3) [-], ``sc.imu.accel.bias`` (3,) [m/s^2], ``.scale_factor``, ``.misalignment``;
    optional ``sc.trajectory`` (a moving vehicle raises ValueError: static base only) and
    ``sc.navigation.initial_errors.attitude`` (phi0, rad ENU), ``.velocity`` [m/s ENU],
    ``.position`` [m, East North Up].
    For 'wgs84': R = sqrt(R_M R_N) and WGS-84 normal gravity at that latitude
    (the model of Eq. (1) has a single radius); initial position errors are converted with
    R_N (east) and R_M (north).  The vertical channel is not modelled."""
    site, earth = sc.site, sc.earth
    lat = float(site.latitude)
    h = float(getattr(site, "height", 0.0) or 0.0)
    model = str(earth.model).lower()
    if model == "wgs84":
        r_m, r_n = _earth.radii_array(_earth.wgs84(), np.sin(lat))
        RM, RN = r_m + h, r_n + h
        R = float(np.sqrt(RM * RN))
        g = float(_earth.gravity(_earth.wgs84(), float(np.sin(lat)), float(h)))
    elif model == "spherical":
        R = float(earth.radius) + h
        g = float(earth.gravity)
        RM = RN = R
    else:
        raise ValueError(f"unknown earth model {model!r}")
    att = sc.attitude
    heading = float(att.heading)
    pitch = float(att.pitch)
    roll = float(att.roll)
    tt = sc.turntable
    scheme = str(tt.scheme).lower()
    mechanism = None
    traj = getattr(sc, "trajectory", None)
    if traj is not None and getattr(traj, "moving", False):
        raise ValueError("the linear theory of Eq. (1) is for a static base; this scenario's "
                         "vehicle moves (trajectory)")
    if scheme == "none":
        omega_c = 0.0
    elif scheme == "continuous" and str(getattr(tt, "axis", "z")) == "z":
        omega_c = float(tt.rate)
    else:
        omega_c = 0.0
        mechanism = _mechanism(sc)
    alpha0 = float(getattr(tt, "start_angle", 0.0) or 0.0)
    gy, ac = sc.imu.gyro, sc.imu.accel
    ie = getattr(getattr(sc, "navigation", None), "initial_errors", None)
    x0 = np.zeros(7)
    if ie is not None:
        att = getattr(ie, "attitude", None)
        vel = getattr(ie, "velocity", None)
        pos = getattr(ie, "position", None)
        if att is not None:
            x0[3:6] = np.asarray(att, dtype=float).reshape(3)
        if vel is not None:
            x0[0:2] = np.asarray(vel, dtype=float).reshape(3)[:2]
        if pos is not None:
            pos = np.asarray(pos, dtype=float).reshape(3)
            x0[2] = pos[1] / RM
            x0[6] = pos[0] / (RN * np.cos(lat))
    d = predict_static(lat, R, g, heading, pitch, roll, omega_c,
                       eps_s=gy.bias, nabla_s=ac.bias,
                       dK_g=gy.scale_factor, dG_g=gy.misalignment,
                       dK_a=ac.scale_factor, dG_a=ac.misalignment,
                       alpha0=alpha0, x0=x0, mechanism=mechanism)
    d["x0"] = x0
    d["scheme"] = scheme
    d["earth_model"] = model
    return d


def format_prediction(d):
    """Table of a :func:`predict_static` dict in engineering units
    (arcsec, m/s, m, nmi, nmi/h)."""
    lat = d.get("lat", np.nan)
    R = d.get("R", _earth.A_WGS84)
    cL = np.cos(lat)
    rows = [
        ("phiE", d["phiE"] / ARCSEC_RAD, "arcsec", ""),
        ("phiN", d["phiN"] / ARCSEC_RAD, "arcsec", ""),
        ("phiU", d["phiU"] / ARCSEC_RAD, "arcsec", ""),
    ]
    if "heading_error" in d:
        rows.append(("heading_error", d["heading_error"] / ARCSEC_RAD, "arcsec",
                     "body heading, computed - true"))
    rows += [
        ("dVE", d["dVE"], "m/s", ""),
        ("dVN", d["dVN"], "m/s", ""),
        ("dL", d["dL"] / ARCSEC_RAD, "arcsec", f"{d['dL'] * R + 0.0:.4g} m = "
                                               f"{d['dL'] * R / NMI_M + 0.0:.4g} nmi north"),
        ("dlam_const", d["dlam_const"] / ARCSEC_RAD, "arcsec",
         f"{d['dlam_const'] * R * cL:.4g} m = "
         f"{d['dlam_const'] * R * cL / NMI_M:.4g} nmi east"),
    ]
    if d.get("dlam_const_modulation"):
        m = d["dlam_const_modulation"]
        rows.append(("dlam_mod", m / ARCSEC_RAD, "arcsec",
                     f"{m * R * cL:.4g} m; extra constant from the modulated part"))
    rows += [
        ("dlam_slope", d["dlam_slope"] / ARCSEC_RAD * 3600.0, "arcsec/h",
         f"{d['dlam_slope'] * R * cL * 3600.0 / NMI_M:.4g} nmi/h east"),
    ]
    lines = [f"{'quantity':<14} {'value':>14}  {'unit':<9} note",
             "-" * 64]
    for name, val, unit, note in rows:
        lines.append(f"{name:<14} {val + 0.0:>14.6g}  {unit:<9} {note}")
    return "\n".join(lines)
