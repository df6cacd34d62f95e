"""The nonlinear simulation judged against the linear theory, term by term.

For a scenario, ``validate`` runs ``rins.simulate`` and the linear model of
Eq. (1) (``rins.theory``) on the same inputs and reports, per state
[dVE, dVN, dL, phiE, phiN, phiU, dlam]:

(a) the constant and the slope fitted to the simulated error by least squares
    over the model's own frequencies: 1, t, and cos/sin at omega_ie and at the
    two Schuler/Foucault frequencies (the exact roots of F), plus the turntable
    frequency and its second harmonic when the IMU turns (the ripple of the
    modulated errors), next to the theory's constant (``predict_for_scenario``)
    and their relative difference;
(b) the time-series agreement max|nonlinear - linear| / max|nonlinear|, where
    the linear model is driven by the exact modulated input of Eq. (10)
    (``linear_response``).

Nonlinear states from the dataset: dVE, dVN = /error/dv E, N; dL = /error/dlat;
phi = /error/phi; dlam = /error/dlon.

Each term gets a verdict: ``pass`` within ``TOLERANCE`` (relative) of the theory, or
below the zero floor ``FLOOR`` when the theory's term is zero; ``fail`` otherwise; ``n/a``
with the reason where the term cannot be judged. The report's ``verdict`` is ``fail`` if
any term fails (``rins validate`` then exits 1). What the comparison cannot judge is
refused with a ValueError (one line): schemes other than none/continuous about z, runs
shorter than ``MIN_DURATION`` (two sidereal days: the fit must separate the constant
from the 24 h term), stochastic inputs, a free vertical channel, a moving vehicle, and the
inputs the linear model does not contain (encoder errors, axis misalignment, lever arm).
"""
import numpy as np
from scipy.linalg import expm

from . import theory
from .constants import ARCSEC_RAD as ARCSEC
from .earth import OMEGA_IE
from .simulation import simulate

STATES = theory.AUG_STATE_NAMES
TOLERANCE = 0.01          # relative: constants, slopes and series within 1 % of the theory
# s, two sidereal days: the fit separates the constants from the omega_ie (24 h) term; with
# one day the rotating paper case's 0.05 arcsec longitude constant comes out at 0.079
MIN_DURATION = 2 * 2.0 * np.pi / OMEGA_IE
# below these a constant term is called zero (the issue's thresholds)
FLOOR = {"dVE": 1e-4, "dVN": 1e-4, "dL": 0.01 * ARCSEC, "phiE": 0.01 * ARCSEC,
         "phiN": 0.01 * ARCSEC, "phiU": 0.01 * ARCSEC, "dlam": 0.01 * ARCSEC}


def simulated_states(result):
    """(N, 7) nonlinear errors of a ``Result`` in the theory's state order."""
    e = result.error
    return np.column_stack([e["dv"][:, 0], e["dv"][:, 1], e["dlat"], e["phi"][:, 0],
                            e["phi"][:, 1], e["phi"][:, 2], e["dlon"]])


def fit_frequencies(lat, R, g, omega_c=0.0):
    """Angular frequencies [rad/s] of the fit basis: the model's, plus the turntable's."""
    w = np.unique(np.round(np.abs(theory.roots_exact(lat, R, g).imag), 15))
    w = [x for x in w if x > 0]
    if omega_c:
        w += [abs(omega_c), 2 * abs(omega_c)]
    return np.array(w)


def fit_terms(t, y, freqs):
    """Least-squares constant and slope [per s] of y(t) (N,) or (N, k) over 1, t, cos/sin(w t)."""
    T = t[-1] if t[-1] > 0 else 1.0
    cols = [np.ones_like(t), t / T]
    for w in freqs:
        cols += [np.cos(w * t), np.sin(w * t)]
    A = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    return coef[0], coef[1] / T


def _harmonic_input(sc, pred, n_harm=2, n_samp=64):
    """u(t) = sum_k a_k cos(k wc t) + b_k sin(k wc t), k = 0..n_harm: Eq. (10) exactly.

    On a static base with continuous rotation every sensor-error term of Eq. (10) is a
    trigonometric polynomial in alpha of degree <= 2 (bias: degree 1; scale factor and
    misalignment times omega_is^s: degree 2), so sampling one period recovers it exactly.
    """
    lat, g = pred["lat"], pred["g"]
    C = theory.C_b_n_from_euler(pred["heading"], pred["pitch"], pred["roll"])
    wc = pred["omega_c"]
    gy, ac = sc.imu.gyro, sc.imu.accel
    alpha0 = sc.turntable.start_angle
    if wc == 0.0:
        ts = np.zeros(1)
    else:
        ts = np.arange(n_samp) * (2 * np.pi / abs(wc) / n_samp)
    eps = theory.gyro_error_n(ts, C, wc, alpha0, gy.bias, gy.scale_factor, gy.misalignment,
                              lat=lat)
    nab = theory.accel_error_n(ts, C, wc, alpha0, ac.bias, ac.scale_factor, ac.misalignment,
                               g=g)
    u = theory.inputs_from_sensor_errors(eps, nab).reshape(len(ts), 6)
    if wc == 0.0:
        return wc, u[:1].T, np.zeros((6, 0)), np.zeros((6, 0))
    F = np.fft.rfft(u, axis=0) / n_samp
    a = [F[0].real]
    a += [2 * F[k].real for k in range(1, n_harm + 1)]
    b = [-2 * F[k].imag for k in range(1, n_harm + 1)]
    return wc, np.array(a).T, np.array(a[1:]).T, np.array(b).T


def linear_response(sc, t, pred=None):
    """(N, 7) linear-model errors at times t [s] for the scenario's sensor errors.

    The modulated input is represented exactly by harmonic-oscillator states appended to
    the augmented model, so a single matrix exponential of the step propagates the
    whole system with no input sampling error.
    """
    pred = pred or theory.predict_for_scenario(sc)
    lat, R, g = pred["lat"], pred["R"], pred["g"]
    Fa = theory.F_augmented(lat, R, g)
    wc, a_all, a_h, b_h = _harmonic_input(sc, pred)
    a0 = a_all[:, 0]
    n_h = a_h.shape[1]
    # states: x (7), 1, then (c_k, s_k) = (cos k wc t, sin k wc t) for k = 1..n_h
    m = 7 + 1 + 2 * n_h
    A = np.zeros((m, m))
    A[:7, :7] = Fa
    A[:6, 7] = a0
    for k in range(n_h):
        ic, is_ = 8 + 2 * k, 9 + 2 * k
        A[:6, ic] = a_h[:, k]
        A[:6, is_] = b_h[:, k]
        w = (k + 1) * wc
        A[ic, is_] = -w          # d/dt cos = -w sin
        A[is_, ic] = w           # d/dt sin =  w cos
    z = np.zeros(m)
    z[:7] = pred.get("x0", np.zeros(7))
    z[7] = 1.0
    for k in range(n_h):
        z[8 + 2 * k] = 1.0
    t = np.asarray(t, dtype=float)
    dt = np.diff(t)
    out = np.empty((t.shape[0], 7))
    out[0] = z[:7]
    if t.shape[0] > 1 and np.allclose(dt, dt[0], rtol=1e-12, atol=0):
        Phi = expm(A * dt[0])
        for i in range(1, t.shape[0]):
            z = Phi @ z
            out[i] = z[:7]
    else:
        for i in range(1, t.shape[0]):
            z = expm(A * dt[i - 1]) @ z
            out[i] = z[:7]
    return out


def check_judgeable(sc):
    """Raise ValueError (one line) for what the comparison cannot judge: every reason at
    once, each naming its key, joined by '; '."""
    reasons = judgeable_reasons(sc)
    if reasons:
        raise ValueError(f"rins validate cannot judge this scenario: {'; '.join(reasons)}")


def judgeable_reasons(sc):
    """[reason] for each thing in ``sc`` the comparison cannot judge (empty: judgeable)."""
    tt = sc.turntable
    reasons = []
    if tt.scheme not in ("none", "continuous") or tt.axis != "z":
        reasons.append(f"it compares time series for turntable.scheme none and continuous "
                       f"about turntable.axis z (got {tt.scheme} about {tt.axis}; use rins "
                       "theory for period-averaged constants, and python -m tools.modulation)")
    if sc.trajectory.moving:
        reasons.append("it judges a static base (Eq. (1)) and this scenario's trajectory "
                       "moves")
    if sc.navigation.vertical != "fixed":
        reasons.append("it needs navigation.vertical: fixed (Eq. (1) has no vertical "
                       "channel; a free one diverges and drags the others)")
    if sc.duration < MIN_DURATION:
        reasons.append(f"it needs a duration of at least {MIN_DURATION / 3600:.2f} h (two "
                       f"sidereal days, to separate the constant terms from the 24 h term); "
                       f"got {sc.duration / 3600:.4g} h")
    stochastic = [k for k, v in (("imu.gyro.arw", sc.imu.gyro.noise),
                                 ("imu.accel.vrw", sc.imu.accel.noise),
                                 ("turntable.encoder.noise", tt.encoder_noise)) if np.any(v)]
    stochastic += [f"imu.{s}.{k}" for s in ("gyro", "accel") for k in STOCHASTIC_KEYS
                   if np.any(getattr(getattr(sc.imu, s), k, 0.0))]
    if stochastic:
        reasons.append(f"it compares deterministic constant terms and the scenario has "
                       f"stochastic inputs ({', '.join(stochastic)}): set them to 0, or "
                       "compare spreads with a Monte Carlo")
    unmodelled = [k for k, v in (("turntable.encoder.bias", tt.encoder_bias),
                                 ("turntable.axis_misalignment", tt.axis_misalignment),
                                 ("turntable.lever_arm", tt.lever_arm)) if np.any(v)]
    unmodelled += [f"imu.{s}.{k}" for s in ("gyro", "accel")
                   for k in ("g_sensitivity", "scale_factor_asymmetry", "quadratic",
                             "inner_lever_arm")
                   if np.any(getattr(getattr(sc.imu, s), k, 0.0))]
    if unmodelled:
        reasons.append(f"the linear theory does not model {', '.join(unmodelled)} (set "
                       "them to 0 to validate)")
    return reasons


# names of stochastic terms a sensor block may carry (rins.sensors); zero means absent
STOCHASTIC_KEYS = ("bias_instability", "bias_random_walk", "turn_on_bias", "quantization")


def _verdict(sim, th, zero, resolved):
    """('pass' | 'fail', absolute tolerance) of a fitted term against the theory's: within
    TOLERANCE of the theory's value (and never tighter than the zero floor ``zero``); a
    term the theory calls zero (below ``zero``) must be zero to what the fit ``resolved``."""
    th = float(th)
    tol = max(TOLERANCE * abs(th), zero) if abs(th) >= zero else max(zero, resolved)
    return ("pass" if abs(float(sim) - th) <= tol else "fail"), tol


def validate(sc, result=None):
    """Report (dict, JSON-ready) of nonlinear simulation vs linear theory for scenario ``sc``.

    Raises ValueError for scenarios the comparison cannot judge (``check_judgeable``)."""
    check_judgeable(sc)
    res = result if result is not None else simulate(sc)
    t = res.t
    y = simulated_states(res)
    pred = theory.predict_for_scenario(sc)
    lin = linear_response(sc, t, pred)
    freqs = fit_frequencies(pred["lat"], pred["R"], pred["g"], pred["omega_c"])
    c_sim, s_sim = fit_terms(t, y, freqs)
    c_lin, s_lin = fit_terms(t, lin, freqs)
    report = {"scenario": sc.name, "duration_s": float(t[-1]),
              "fit_frequencies_rad_s": freqs.tolist(), "states": {}}
    for i, name in enumerate(STATES):
        th_c = pred["dlam_const"] + pred.get("dlam_const_modulation", 0.0) if name == "dlam" \
            else pred[name]
        th_s = pred["dlam_slope"] if name == "dlam" else 0.0
        peak = float(np.max(np.abs(y[:, i])))
        entry = {
            "const_sim": float(c_sim[i]), "const_theory": float(th_c),
            "const_linear_fit": float(c_lin[i]),
            "slope_sim": float(s_sim[i]), "slope_theory": float(th_s),
            "const_rel_diff": _rel(c_sim[i], th_c, FLOOR[name]),
            "slope_rel_diff": _rel(s_sim[i], th_s, FLOOR[name] / max(t[-1], 1.0)),
            "series_rel_diff": float(np.max(np.abs(y[:, i] - lin[:, i])) / peak) if peak else 0.0,
            "peak_sim": peak,
        }
        # what the fit resolves: the zero floor, or 1 % of the oscillations the constant and
        # the slope are separated from (the series less its fitted line)
        swing = float(np.max(np.abs(y[:, i] - c_sim[i] - s_sim[i] * t)))
        resolved = max(FLOOR[name], TOLERANCE * swing)
        T = max(t[-1], 1.0)
        entry["const_verdict"], entry["const_tolerance"] = _verdict(
            c_sim[i], th_c, FLOOR[name], resolved)
        entry["slope_verdict"], entry["slope_tolerance"] = _verdict(
            s_sim[i], th_s, FLOOR[name] / T, resolved / T)
        if peak < FLOOR[name]:
            entry["series_verdict"] = "n/a"
            entry["series_tolerance"] = None     # below the floor: nothing to compare
        else:
            entry["series_verdict"] = "pass" if entry["series_rel_diff"] <= TOLERANCE else "fail"
            entry["series_tolerance"] = TOLERANCE
        report["states"][name] = entry
    verdicts = [e[k] for e in report["states"].values()
                for k in ("const_verdict", "slope_verdict", "series_verdict")]
    report["verdict"] = "fail" if "fail" in verdicts else "pass"
    return report


def _rel(sim, th, floor):
    """|sim - th| / |th|; None where the theory's term is below ``floor`` (called zero)."""
    sim, th = float(sim), float(th)
    if abs(th) < floor:
        return None
    return abs(sim - th) / abs(th)


def format_report(rep):
    """Table of a ``validate`` report in engineering units, a verdict per term."""
    unit = {"dVE": (1.0, "m/s"), "dVN": (1.0, "m/s"), "dL": (ARCSEC, "arcsec"),
            "phiE": (ARCSEC, "arcsec"), "phiN": (ARCSEC, "arcsec"), "phiU": (ARCSEC, "arcsec"),
            "dlam": (ARCSEC, "arcsec")}
    lines = [f"{rep['scenario']}: nonlinear simulation vs linear theory over "
             f"{rep['duration_s'] / 3600:g} h",
             f"{'state':<6} {'unit':<7} {'const sim':>11} {'theory':>11} {'tol':>9} {'':<5} "
             f"{'slope sim/h':>11} {'theory/h':>11} {'tol/h':>9} {'':<5} {'series':>7} {'':<4}"]
    for name, e in rep["states"].items():
        k, u = unit[name]
        lines.append(f"{name:<6} {u:<7} {e['const_sim'] / k:>11.4g} {e['const_theory'] / k:>11.4g} "
                     f"{e['const_tolerance'] / k:>9.2g} {e['const_verdict']:<5} "
                     f"{e['slope_sim'] * 3600 / k:>11.4g} {e['slope_theory'] * 3600 / k:>11.4g} "
                     f"{e['slope_tolerance'] * 3600 / k:>9.2g} {e['slope_verdict']:<5} "
                     f"{e['series_rel_diff']:>7.2%} {e['series_verdict']:<4}")
    lines.append(f"tol: |sim - theory| allowed: {TOLERANCE:.0%} of the theory's term (at least "
                 f"0.01 arcsec, 1e-4 m/s); a term the theory calls zero, zero to what the fit "
                 f"resolves ({TOLERANCE:.0%} of the series' swing about its line); series: "
                 f"max|nonlinear - linear| / max|nonlinear| within {TOLERANCE:.0%}")
    lines.append(f"verdict: {rep['verdict'].upper()}")
    return "\n".join(lines)
