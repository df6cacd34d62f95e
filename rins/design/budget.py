"""The linear theory of an error budget under one rotation scheme: each error term's
deterministic navigation error and the covariance of the stochastic terms, at the end of
the mission and at each period boundary (docs/design.md, "The prediction").

Model: the static-base error model of Eq. (1) with dlam (``rins.theory.linear.F_augmented``;
states ``[dVE, dVN, dL, phiE, phiN, phiU, dlam]`` in m/s, m/s, rad, rad, rad, rad, rad; n =
ENU) driven by the sensor errors of Eq. (10) resolved through the scheme's ``C_s^b(t)``:

    eps^n(t)   = C_b^n C_s^b(t) [M_g omega_is^s(t) + eps^s + A_g/2 |omega_is^s(t)| + G f^s]
    nabla^n(t) = C_b^n C_s^b(t) [M_a f^s(t) + nabla^s + A_a/2 |f^s(t)|]

(M = diag(scale factor) + misalignment, A the scale-factor asymmetry taken per axis as the
sensor kernel does, ``y += A/2 |x|``; G the gyro g-sensitivity; omega_is^s = C_b^s C_n^b
omega_ie^n + omega_bs^s, f^s = C_b^s C_n^b [0, 0, g]). One period of the scheme is cut into
steps at its move boundaries (at most ``STEP_ANGLE`` of table turn and ``STEP_MAX`` s
each); the input is averaged over each step (midpoint rule on ``FINE`` points) and held,
which is exact for the integral of the input over the step: what differs from the
time-varying input is second order in the step over the Schuler and Earth periods. A
period's map ``x -> Phi_P x + S_P`` is then applied period after period.

The stochastic terms (bias instability as its Gauss-Markov components, the turn-on
biases as random constants, ARW and VRW) use the covariance model of
``rins.theory.stochastic`` (its state layout ``_layout``, system ``_system``, Van Loan
discretisation ``_van_loan`` and scaling ``_scales``, reused here) with the bias states in
s and ``C_s^n`` frozen at each step's midpoint, so any periodic scheme, not only the
continuous rotation ``covariance_for_scenario`` treats: that module's stepped route, made
periodic. Bias random walk, quantization and the turntable's encoder, axis and lever-arm
errors are not in this theory (``not_modelled``); the Monte Carlo has them.

A moving vehicle is predicted at its initial site and attitude: the theory ranks, the
Monte Carlo confirms.
"""
import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from .. import earth as _earth
from ..earth import OMEGA_IE
from ..sensors.processes import gm_components
from ..theory import stochastic as _st
from ..theory.attitude import C_b_n_from_euler
from ..theory.linear import F_augmented, inputs_from_sensor_errors
from ..truth.turntable import from_config

STEP_ANGLE = math.radians(10.0)    # rad: table turn within one step of the period
STEP_MAX = 2.0                     # s: the longest step
FINE = 8                           # midpoint samples per step for the input's average
REST_PERIOD = 60.0                 # s: the "period" of a table at rest
N_NAV = 7


@dataclass(frozen=True)
class Term:
    """One error term of the budget: ``name`` ("z gyro scale factor"), ``kind`` (bias,
    scale_factor, asymmetry, misalignment, g_sensitivity, initial), ``axis`` (0-2 or None),
    ``sensor`` ('gyro' | 'accel' | None), the term's parameters in SI (``eps``, ``Mg``,
    ``Ag``, ``G``, ``nab``, ``Ma``, ``Aa``, ``x0``: unset ones zero)."""
    name: str
    kind: str
    sensor: str
    axis: object
    eps: np.ndarray
    Mg: np.ndarray
    Ag: np.ndarray
    G: np.ndarray
    nab: np.ndarray
    Ma: np.ndarray
    Aa: np.ndarray
    x0: np.ndarray


def _term(name, kind, sensor, axis, **kw):
    z3, z33 = np.zeros(3), np.zeros((3, 3))
    d = dict(eps=z3, Mg=z33, Ag=z3, G=z33, nab=z3, Ma=z33, Aa=z3, x0=np.zeros(N_NAV))
    d.update({k: np.asarray(v, dtype=float) for k, v in kw.items()})
    return Term(name, kind, sensor, axis, **d)


AXES = "xyz"
SENSOR_WORD = {"gyro": "gyro", "accel": "accelerometer"}


def error_terms(sc):
    """The deterministic error terms of scenario ``sc`` with a nonzero value, one per axis
    for biases, scale factors and asymmetries, one per triad for misalignment and
    g-sensitivity, and the initial navigation errors."""
    out = []
    for s, (bkey, mkey, akey) in (("gyro", ("eps", "Mg", "Ag")), ("accel", ("nab", "Ma", "Aa"))):
        e = getattr(sc.imu, s)
        word = SENSOR_WORD[s]
        for j in range(3):
            if e.bias[j] != 0:
                v = np.zeros(3)
                v[j] = e.bias[j]
                out.append(_term(f"{AXES[j]} {word} bias", "bias", s, j, **{bkey: v}))
            if e.scale_factor[j] != 0:
                M = np.zeros((3, 3))
                M[j, j] = e.scale_factor[j]
                out.append(_term(f"{AXES[j]} {word} scale factor", "scale_factor", s, j,
                                 **{mkey: M}))
            asym = getattr(e, "scale_factor_asymmetry", np.zeros(3))
            if asym[j] != 0:
                v = np.zeros(3)
                v[j] = asym[j]
                out.append(_term(f"{AXES[j]} {word} scale-factor asymmetry", "asymmetry", s, j,
                                 **{akey: v}))
        mis = np.asarray(e.misalignment, dtype=float)
        if np.any(mis != 0):
            out.append(_term(f"{word} misalignment", "misalignment", s, None, **{mkey: mis}))
        gs = np.asarray(getattr(e, "g_sensitivity", np.zeros((3, 3))), dtype=float)
        if s == "gyro" and np.any(gs != 0):
            out.append(_term("gyro g-sensitivity", "g_sensitivity", s, None, G=gs))
    ie = sc.navigation.initial_errors
    x0 = initial_state(sc, ie)
    if np.any(x0 != 0):
        out.append(_term("initial navigation errors", "initial", None, None, x0=x0))
    return out


def initial_state(sc, ie):
    """x0 (7,) of the initial errors: phi [rad], dV [m/s], dL, dlam [rad]."""
    site = site_of(sc)
    x0 = np.zeros(N_NAV)
    x0[3:6] = np.asarray(ie.attitude, dtype=float).reshape(3)
    x0[0:2] = np.asarray(ie.velocity, dtype=float).reshape(3)[:2]
    pos = np.asarray(ie.position, dtype=float).reshape(3)
    x0[2] = pos[1] / site["RM"]
    x0[6] = pos[0] / (site["RN"] * math.cos(site["lat"]))
    return x0


#: the stochastic sources: (name, sensor, what)
SOURCES = (("gyro bias instability", "gyro", "instability"),
           ("gyro turn-on bias", "gyro", "turn_on"),
           ("gyro angle random walk", "gyro", "white"),
           ("accelerometer bias instability", "accel", "instability"),
           ("accelerometer turn-on bias", "accel", "turn_on"),
           ("accelerometer velocity random walk", "accel", "white"))


def stochastic_sources(sc):
    """The names of SOURCES with a nonzero value in ``sc``."""
    out = []
    for name, s, what in SOURCES:
        e = getattr(sc.imu, s)
        v = {"instability": e.bias_instability, "turn_on": e.turn_on_bias,
             "white": e.noise}[what]
        if np.any(np.asarray(v) != 0):
            out.append(name)
    return out


def not_modelled(sc):
    """Scenario keys with nonzero values the designer's theory leaves to the Monte Carlo."""
    tt = sc.turntable
    keys = [("turntable.encoder.bias", tt.encoder_bias), ("turntable.encoder.noise",
                                                          tt.encoder_noise),
            ("turntable.axis_misalignment", tt.axis_misalignment),
            ("turntable.lever_arm", tt.lever_arm)]
    for s in ("gyro", "accel"):
        e = getattr(sc.imu, s)
        keys += [(f"imu.{s}.bias_random_walk", e.bias_random_walk),
                 (f"imu.{s}.quantization", e.quantization)]
    out = [k for k, v in keys if np.any(np.asarray(v, dtype=float) != 0)]
    if sc.trajectory.moving:
        out.append("the vehicle's motion (trajectory)")
    return out


def site_of(sc):
    """lat [rad], R, RM, RN [m], g [m/s^2], C_b_n, heading row of the scenario's start."""
    lat = float(sc.site.latitude)
    h = float(sc.site.height)
    if sc.earth.model == "spherical":
        RM = RN = float(sc.earth.radius) + h
        g = float(sc.earth.gravity)
    else:
        r_m, r_n = _earth.radii_array(_earth.wgs84(), np.sin(lat))
        RM, RN = float(r_m) + h, float(r_n) + h
        g = float(_earth.gravity(_earth.wgs84(), float(np.sin(lat)), h))
    att = sc.attitude
    return {"lat": lat, "R": math.sqrt(RM * RN), "RM": RM, "RN": RN, "g": g,
            "C_b_n": C_b_n_from_euler(att.heading, att.pitch, att.roll),
            "heading_row": _st.heading_row(att.heading, att.pitch, att.roll)}


def mechanism(sc, config):
    """The Turntable of candidate ``config`` (SI) on the base scenario's gimbal axes."""
    d = dict(config)
    d.update(outer_axis=sc.turntable.axis, inner_axis=sc.turntable.inner_axis)
    return from_config(d)


def steps(mech):
    """(period P [s], step start times (N,), step lengths (N,)) of one period of ``mech``:
    the moves and dwells cut at their boundaries, each in steps of at most STEP_MAX s and
    STEP_ANGLE of turn."""
    sch = mech.scheme
    if not sch.segments and not sch.is_continuous:
        n = max(1, math.ceil(REST_PERIOD / STEP_MAX))
        h = REST_PERIOD / n
        return REST_PERIOD, np.arange(n) * h, np.full(n, h)
    if sch.is_continuous:
        P = sch.modulation_period
        w = abs(sch.continuous_parameters()[1])
        n = max(16, math.ceil(P / STEP_MAX), math.ceil(w * P / STEP_ANGLE))
        h = P / n
        return P, np.arange(n) * h, np.full(n, h)
    t0s, hs = [], []
    for t0, dur, move in sch.segments:
        if dur <= 0:
            continue
        angle = abs(float(move.get("angle", 0.0))) if isinstance(move, dict) else 0.0
        n = max(1, math.ceil(dur / STEP_MAX), math.ceil(angle / STEP_ANGLE))
        h = dur / n
        t0s.extend(t0 + h * np.arange(n))
        hs.extend([h] * n)
    return float(sch.period), np.asarray(t0s), np.asarray(hs)


def _step_inputs(mech, site, terms, t0s, hs, omega_ie=OMEGA_IE):
    """u (N, K, 6): each term's input of Eq. (1) averaged over each step; C_s_n at the
    midpoints (N, 3, 3)."""
    x = (np.arange(FINE) + 0.5) / FINE
    t = (t0s[:, None] + hs[:, None] * x[None, :]).ravel()
    C_s_b = mech.C_s_b(t)
    C_b_s = np.swapaxes(C_s_b, -1, -2)
    C_b_n = site["C_b_n"]
    w_b = C_b_n.T @ _earth.omega_ie_n(_earth.spherical(omega_ie=omega_ie), site["lat"])
    f_b = C_b_n.T @ np.array([0.0, 0.0, site["g"]])
    w_s = C_b_s @ w_b + mech.omega_bs_s(t)
    f_s = C_b_s @ f_b
    C_s_n = C_b_n @ C_s_b
    N = t0s.size
    u = np.zeros((N, len(terms), 6))
    for k, tm in enumerate(terms):
        if tm.kind == "initial":
            continue
        e_s = w_s @ tm.Mg.T + tm.eps + 0.5 * tm.Ag * np.abs(w_s) + f_s @ tm.G.T
        a_s = f_s @ tm.Ma.T + tm.nab + 0.5 * tm.Aa * np.abs(f_s)
        eps_n = np.einsum("nij,nj->ni", C_s_n, e_s).reshape(N, FINE, 3).mean(axis=1)
        nab_n = np.einsum("nij,nj->ni", C_s_n, a_s).reshape(N, FINE, 3).mean(axis=1)
        u[:, k] = inputs_from_sensor_errors(eps_n, nab_n)
    mid = mech.C_s_b(t0s + 0.5 * hs)
    return u, C_b_n @ mid


def _discrete(F, h, cache):
    key = round(float(h), 12)
    if key not in cache:
        M = np.zeros((N_NAV + 6, N_NAV + 6))
        M[:N_NAV, :N_NAV] = F
        M[:6, N_NAV:] = np.eye(6)
        E = expm(M * h)
        cache[key] = (E[:N_NAV, :N_NAV], E[:N_NAV, N_NAV:])
    return cache[key]


def _components(sc, what):
    """Per triad the [(T, sigma)] Gauss-Markov components of ``what`` ('instability',
    'turn_on' or both) of the scenario's IMU, in the layout of rins.theory.stochastic."""
    comps = []
    for s in (sc.imu.gyro, sc.imu.accel):
        c = [[] for _ in range(3)]
        for j in range(3):
            if "instability" in what:
                c[j] = list(gm_components(s.bias_model, s.bias_instability[j],
                                          s.bias_correlation_time[j]))
            if "turn_on" in what and s.turn_on_bias[j] > 0:
                c[j] = c[j] + [(_st.RANDOM_CONSTANT_T, float(s.turn_on_bias[j]))]
        comps.append(c)
    return comps


def _source_parts(sc, name):
    """(gyro comps, accel comps, white_g, white_a) of one stochastic source (or 'all')."""
    z = np.zeros(3)
    if name == "all":
        g, a = _components(sc, ("instability", "turn_on"))
        return g, a, np.asarray(sc.imu.gyro.noise, float), np.asarray(sc.imu.accel.noise, float)
    _, s, what = next(x for x in SOURCES if x[0] == name)
    empty = [[] for _ in range(3)]
    if what == "white":
        wg = np.asarray(sc.imu.gyro.noise, float) if s == "gyro" else z
        wa = np.asarray(sc.imu.accel.noise, float) if s == "accel" else z
        return empty, empty, wg, wa
    g, a = _components(sc, (what,))
    return (g, empty, z, z) if s == "gyro" else (empty, a, z, z)


def van_loan_series(A, Q, h, scale, tol=0.25):
    """(Phi, Qd) of x' = A x + w, E[w w] = Q, over h, in scaled states x = scale * x~: the
    Van Loan discretisation of ``rins.theory.stochastic._van_loan`` with the matrix
    exponential as a Taylor series after scaling and squaring (12 terms of a matrix of
    norm <= ``tol``: a truncation below 1e-16). In the scaled states a step of seconds
    has a small norm, so the series is exact to rounding and about 20 times faster than
    scipy's Pade expm at these sizes (tests/design/test_budget.py compares the two)."""
    n = A.shape[0]
    M = _st.van_loan_block(A, Q, h, scale)
    norm = float(np.abs(M).sum(axis=1).max())
    sq = max(0, math.ceil(math.log2(norm / tol))) if norm > tol else 0
    M /= 2.0 ** sq
    E = np.eye(2 * n)
    term = np.eye(2 * n)
    for i in range(1, 13):
        term = term @ M / i
        E += term
    for _ in range(sq):
        E = E @ E
    return _st.van_loan_result(E)


def _covariance_map(site, C_mid, hs, parts, omega_ie=OMEGA_IE):
    """(Phi_P, Qd_P, P0, scale) of one period for the stochastic model ``parts`` with the
    bias states in s and C_s^n held at each step's midpoint, in the scaled states of
    ``rins.theory.stochastic`` (x = scale * x~); None when the parts are empty."""
    gyro, accel, wg, wa = parts
    blocks = _st._layout(gyro, accel)
    if not blocks and not (np.any(wg) or np.any(wa)):
        return None
    lat, R, g = site["lat"], site["R"], site["g"]
    n = N_NAV + 3 * len(blocks)
    scale = _st._scales(lat, R, g, blocks, n)
    t_min = min([math.inf] + [float(np.min(b[2])) for b in blocks])
    cache = {}
    Phi_P = np.eye(n)
    Qd_P = np.zeros((n, n))
    for C, h in zip(C_mid, hs):
        # a step over 2 T would put e^(h/T) of the Van Loan matrix near overflow
        k = max(1, math.ceil(h / (2.0 * t_min))) if math.isfinite(t_min) else 1
        key = (np.round(C, 12).tobytes(), round(float(h), 12))
        if key not in cache:
            A, Q, _ = _st._system(lat, R, g, C, 0.0, blocks, wg, wa, omega_ie)
            Phi_s, Qd_s = van_loan_series(A, Q, h / k, scale)
            Phi, Qd = Phi_s, Qd_s
            for _ in range(k - 1):
                Phi = Phi_s @ Phi
                Qd = Phi_s @ Qd @ Phi_s.T + Qd_s
            cache[key] = (Phi, Qd)
        Phi, Qd = cache[key]
        Phi_P = Phi @ Phi_P
        Qd_P = Phi @ Qd_P @ Phi.T + Qd
    _, _, P0 = _st._system(lat, R, g, np.eye(3), 0.0, blocks, wg, wa, omega_ie)
    return Phi_P, Qd_P, P0 / np.outer(scale, scale), scale


@dataclass
class Prediction:
    """The theory of one candidate: ``terms`` (Term list), ``final`` (K, 7) each term's
    state at the end, ``boundary_mean`` (m+1, 7) the total state at each period boundary
    and the end, ``boundary_P`` (m+1, 7, 7) the stochastic covariance there, ``P`` (7, 7)
    at the end, ``sources`` {name: (7, 7) at the end} (with ``per_source``), ``drift``
    (K, 3) each term's period-averaged eps^n [rad/s] (gyro) or nabla^n [m/s^2] (accel),
    ``per_period`` (K,) each gyro term's angle per period about the table's outer axis
    [rad], ``period`` [s]."""
    terms: list
    final: np.ndarray
    boundary_mean: np.ndarray
    boundary_P: np.ndarray
    P: np.ndarray
    sources: dict
    drift: np.ndarray
    per_period: np.ndarray
    period: float


def predict(sc, config, duration=None, per_source=False, terms=None, omega_ie=OMEGA_IE):
    """The ``Prediction`` of scenario ``sc`` (its IMU, site, attitude) on the turntable
    ``config`` (SI, ``rins.design.families.Candidate.config``) at ``duration`` [s]
    (default the scenario's). ``per_source``: also each stochastic source alone."""
    T = float(sc.duration if duration is None else duration)
    site = site_of(sc)
    terms = error_terms(sc) if terms is None else terms
    mech = mechanism(sc, config)
    P_period, t0s, hs = steps(mech)
    u, C_mid = _step_inputs(mech, site, terms, t0s, hs, omega_ie)
    F = F_augmented(site["lat"], site["R"], site["g"], omega_ie)
    cache = {}
    K = len(terms)
    X0 = np.zeros((N_NAV, K))
    for k, tm in enumerate(terms):
        X0[:, k] = tm.x0
    # one period from zero: S_P; Phi_P
    S = np.zeros((N_NAV, K))
    Phi_P = np.eye(N_NAV)
    for j in range(hs.size):
        Phi, Gam = _discrete(F, hs[j], cache)
        S = Phi @ S + Gam @ u[j].T
        Phi_P = Phi @ Phi_P
    m = int(math.floor(T / P_period + 1e-9))
    rest = T - m * P_period
    X = X0.copy()
    means = [X.sum(axis=1)]
    for _ in range(m):
        X = Phi_P @ X + S
        means.append(X.sum(axis=1))
    # the part period up to T (the last step cut at T)
    tc = 0.0
    for j in range(hs.size):
        if tc >= rest - 1e-9:
            break
        h = min(hs[j], rest - tc)
        Phi, Gam = _discrete(F, h, cache)
        X = Phi @ X + Gam @ u[j].T
        tc += h
    if rest > 1e-9:
        means.append(X.sum(axis=1))
    final = X.T.copy()

    def propagate(parts):
        cmap = _covariance_map(site, C_mid, hs, parts, omega_ie)
        if cmap is None:
            return None, None
        Phi_c, Qd_c, Ps, scale = cmap
        out = [Ps[:N_NAV, :N_NAV] * np.outer(scale, scale)[:N_NAV, :N_NAV]]
        for _ in range(m):
            Ps = Phi_c @ Ps @ Phi_c.T + Qd_c
            out.append((Ps * np.outer(scale, scale))[:N_NAV, :N_NAV])
        if rest > 1e-9:
            sub = _covariance_map(site, *_cut(C_mid, hs, rest), parts, omega_ie)
            Ps = sub[0] @ Ps @ sub[0].T + sub[1]
            out.append((Ps * np.outer(scale, scale))[:N_NAV, :N_NAV])
        return np.asarray(out), out[-1]

    bP, P = propagate(_source_parts(sc, "all"))
    if bP is None:
        bP = np.zeros((len(means), N_NAV, N_NAV))
        P = np.zeros((N_NAV, N_NAV))
    sources = {}
    if per_source:
        for name in stochastic_sources(sc):
            sources[name] = propagate(_source_parts(sc, name))[1]
    drift, per_period = _fates(mech, site, terms, u, hs, P_period, C_mid)
    return Prediction(terms, final, np.asarray(means), bP, P, sources, drift, per_period,
                      P_period)


def _cut(C_mid, hs, rest):
    """The steps of the first ``rest`` s of the period (the last one cut)."""
    c, h, tc = [], [], 0.0
    for C, hj in zip(C_mid, hs):
        if tc >= rest - 1e-9:
            break
        hh = min(hj, rest - tc)
        c.append(C)
        h.append(hh)
        tc += hh
    return np.asarray(c), np.asarray(h)


def _fates(mech, site, terms, u, hs, P, C_mid):
    """Each term's period-averaged error in n (gyro [rad/s] or accel [m/s^2], (K, 3)) and,
    for the gyro terms, the angle its error turns through per period about the outer
    axis, resolved in b [rad]."""
    from ..theory.linear import sensor_errors_from_inputs
    K = len(terms)
    drift = np.zeros((K, 3))
    per_period = np.zeros(K)
    ubar = np.einsum("n,nkc->kc", hs, u) / P
    eps_n, nab_n = sensor_errors_from_inputs(ubar)
    axis_b = np.asarray(mech.outer_axis, dtype=float)
    axis_n = site["C_b_n"] @ axis_b
    for k, tm in enumerate(terms):
        if tm.sensor == "gyro":
            drift[k] = eps_n[k]
            per_period[k] = float(eps_n[k] @ axis_n) * P
        elif tm.sensor == "accel":
            drift[k] = nab_n[k]
    return drift, per_period
