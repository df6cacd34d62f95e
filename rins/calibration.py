"""Systematic calibration on the turntable: the IMU's deterministic errors estimated from a
calibration run's navigation errors (``rins calibrate``, docs/calibration.md).

The method (PSINS ``sysclbt``'s, Kalman filter on the navigation errors): the run's
measured increments (``/imu``) are navigated open loop at the known position from the
attitude the table's encoders give at t = 0; the IMU stands still (the table only turns
it), so the computed velocity is the velocity error, measured at every block of samples.
The error state, computed minus true (docs/conventions.md):

    phi (3) [rad], dv (3) [m/s] ENU;  b_g, b_a: the bias instability, each Gauss-Markov
    component of the simulated process a state (when the scenario has one);  theta (p):
    the parameters, constant (``GROUPS``: gyro bias, scale factor, the 6 gyro misalignments, accel bias,
    scale factor, the 3 accel misalignments of the lower triangle; on request the
    scale-factor asymmetries, the gyro g-sensitivity, the accel quadratic term and the
    accelerometers' inner lever arms, 3 x 3)

    phi' = -omega_ie^n x phi - C_s^n d_omega^s,    dv' = f^n x phi + C_s^n d_f^s

with d_omega^s, d_f^s linear in theta (``_jacobians``, the sensor model of
``rins.sensors.model``), summed over each block sample by sample with the attitude of
the sample (``BLOCK_SECONDS``). Why these parameters: a common small rotation of both
triads is the IMU frame's own orientation, which a standstill calibration cannot see (it
moves the initial attitude the same way), so the accelerometer frame is tied to the
gyros' by zero upper-triangle misalignments (xy, xz, yz) and the truth is told in the
same frame (``truth_values``). Of the inner lever arms, each accelerometer's offset along
its own axis leaves a velocity step at every turn (the centripetal term), those across it
only a transient while the table turns (omega' x r integrates to zero over a turn): all
nine are estimated, the latter from the velocity measured during the turns.

The position is held at the site and the velocity integrated without the Coriolis term
of the velocity error, so the error model above is the mechanization's linearisation
exactly (no Schuler loop to model: the position is known). SI units throughout; the
datasheet units only in ``GROUPS`` for the tables.

One module of about 560 lines: the record, the filter and the table, CAL.yaml and JSON
outputs share the parameter list (``GROUPS``) and are read together.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from .constants import ARCSEC_RAD, DEG_H_RAD_S, G0_M_S2
from .rotations import quat_multiply, dcm_from_quat, quat_from_dcm, skew

BLOCK_SECONDS = 0.1     # s: one velocity measurement and one covariance step a block
CHUNK_SAMPLES = 1 << 14  # samples whose Jacobians are held at a time (p = 45: 18 MB each)
VELOCITY_NOISE = 1e-3   # m/s: 1-sigma of a velocity measurement (the mechanization's
#                         own roundings and sculling, far below the VRW's random walk)
PHI_PRIOR = 60.0 * ARCSEC_RAD   # rad: the encoders' attitude at t = 0, the frame's tie
DV_PRIOR = 1e-3                  # m/s
# rad: the largest table turn in a sample; the velocity's rotation compensation (dv +
# dtheta x dv / 2) leaves (dtheta^2 / 6) g during turns, 5 ug at 0.1 deg (10 deg/s, 100 Hz)
MAX_SAMPLE_TURN = math.radians(0.2)
OBSERVABLE_RATIO = 0.5   # sigma / prior below which --observability says observable
UNOBSERVABLE_RATIO = 0.9  # at or above: the sequence leaves the parameter at its prior

AXES = ("x", "y", "z")
PAIRS = ("xy", "xz", "yx", "yz", "zx", "zy")       # docs/scenario.md's misalignment order
LOWER = ("yx", "zx", "zy")
NINE = tuple(a + b for a in AXES for b in AXES)
_PPM = 1e-6
_UG = 1e-6 * G0_M_S2
_UG_G2 = 1e-6 / G0_M_S2         # one ug/g^2 in s^2/m
_DEG_H_G = DEG_H_RAD_S / G0_M_S2  # one deg/h/g in rad/s per m/s^2

#: group -> (triad, suffixes, unit, SI per unit, prior 1-sigma in the unit); the names of
#: the parameters are the group (a scenario key) with a suffix appended
GROUPS = {
    "gyro.bias": ("gyro", AXES, "deg/h", DEG_H_RAD_S, 0.1),
    "gyro.scale_factor": ("gyro", AXES, "ppm", _PPM, 300.0),
    "gyro.misalignment": ("gyro", PAIRS, "arcsec", ARCSEC_RAD, 300.0),
    "accel.bias": ("accel", AXES, "ug", _UG, 1000.0),
    "accel.scale_factor": ("accel", AXES, "ppm", _PPM, 300.0),
    "accel.misalignment": ("accel", LOWER, "arcsec", ARCSEC_RAD, 300.0),
    "gyro.scale_factor_asymmetry": ("gyro", AXES, "ppm", _PPM, 100.0),
    "gyro.g_sensitivity": ("gyro", NINE, "deg/h/g", _DEG_H_G, 0.01),
    "accel.scale_factor_asymmetry": ("accel", AXES, "ppm", _PPM, 100.0),
    "accel.quadratic": ("accel", AXES, "ug/g^2", _UG_G2, 100.0),
    "accel.inner_lever_arm": ("accel", NINE, "cm", 0.01, 5.0),
}
BASE_STATES = ("gyro.bias", "gyro.scale_factor", "gyro.misalignment", "accel.bias",
               "accel.scale_factor", "accel.misalignment")
OPTIONAL_STATES = tuple(g for g in GROUPS if g not in BASE_STATES)


class CalibrationError(ValueError):
    """Bad input to the calibration: its message is the whole one-line error."""


def parse_states(words):
    """The groups to estimate: ``BASE_STATES`` and the ``OPTIONAL_STATES`` named in
    ``words`` ('all': every one); CalibrationError naming an unknown word."""
    chosen = list(BASE_STATES)
    for w in words:
        names = OPTIONAL_STATES if w == "all" else (w,)
        for n in names:
            if n not in GROUPS:
                raise CalibrationError(f"--states: got '{w}', expected names from: "
                                       f"{', '.join(OPTIONAL_STATES)}, all")
            if n not in chosen:
                chosen.append(n)
    return tuple(g for g in GROUPS if g in chosen)


def parameter_names(groups):
    """[(name, group, suffix)] of the parameters of ``groups``, in state order."""
    return [(f"{g}.{s}", g, s) for g in groups for s in GROUPS[g][1]]


# ------------------------------------------------------------------ the sensor model
def _jacobians(names, dth, dv, dt, dth_before):
    """(Jg, Ja) (N, 3, p): d_theta^s and d_v^s of each sample [rad, m/s] per unit (SI) of
    each parameter of ``names`` (``parameter_names``), from the increments (N, 3) and the
    increment of the sample before them (3,)."""
    n = dth.shape[0]
    Jg, Ja = np.zeros((n, 3, len(names))), np.zeros((n, 3, len(names)))
    w = dth / dt
    dw = np.diff(np.vstack([dth_before[None, :], dth]), axis=0) / dt
    for c, (_, g, s) in enumerate(names):
        triad, kind = g.split(".", 1)
        J, x = (Jg, dth) if triad == "gyro" else (Ja, dv)
        if kind == "bias":
            J[:, AXES.index(s), c] = dt
        elif kind == "scale_factor":
            i = AXES.index(s)
            J[:, i, c] = x[:, i]
        elif kind == "misalignment":
            J[:, AXES.index(s[0]), c] = x[:, AXES.index(s[1])]
        elif kind == "scale_factor_asymmetry":
            i = AXES.index(s)
            J[:, i, c] = 0.5 * np.abs(x[:, i])
        elif kind == "g_sensitivity":
            J[:, AXES.index(s[0]), c] = dv[:, AXES.index(s[1])]
        elif kind == "quadratic":
            i = AXES.index(s)
            J[:, i, c] = x[:, i] ** 2 / dt
        elif kind == "inner_lever_arm":
            # accelerometer i at r_i: d/dr_ik of [omega x (omega x r_i) + omega' x r_i]_i
            # = omega_i omega_k - |omega|^2 delta_ik + e_ijk omega'_j, the integral of
            # omega' over the sample the change of the sample-mean rate (as the kernel)
            i, k = AXES.index(s[0]), AXES.index(s[1])
            J[:, i, c] = (w[:, i] * w[:, k] - (i == k) * np.sum(w * w, axis=1)) * dt
            if i != k:
                j = 3 - i - k
                sign = 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
                J[:, i, c] += sign * dw[:, j]
    return Jg, Ja


def truth_values(imu, dt, seed, groups):
    """{name: true value (SI)} of the parameters of ``groups`` for a scenario's ``imu``
    block, the turn-on biases drawn as the run drew them (``SensorModel(imu, dt, seed)``),
    the misalignments told in the estimator's frame: the IMU frame turned by the small
    rotation rho that zeroes the accelerometers' upper triangle (M' = M + [rho x] for both
    triads)."""
    from .sensors.model import SensorModel
    m = SensorModel(imu, dt, seed)
    Mg = np.asarray(imu.gyro.misalignment, dtype=float)
    Ma = np.asarray(imu.accel.misalignment, dtype=float)
    rho = np.array([Ma[1, 2], -Ma[0, 2], Ma[0, 1]])
    Mg, Ma = Mg + skew(rho), Ma + skew(rho)
    values = {
        "gyro.bias": m.eps, "gyro.scale_factor": np.asarray(imu.gyro.scale_factor),
        "accel.bias": m.nabla, "accel.scale_factor": np.asarray(imu.accel.scale_factor),
        "gyro.scale_factor_asymmetry": np.asarray(imu.gyro.scale_factor_asymmetry),
        "accel.scale_factor_asymmetry": np.asarray(imu.accel.scale_factor_asymmetry),
        "accel.quadratic": np.asarray(getattr(imu.accel, "quadratic", np.zeros(3))),
    }
    R = np.asarray(getattr(imu.accel, "inner_lever_arm", np.zeros((3, 3))))
    G = np.asarray(imu.gyro.g_sensitivity)
    out = {}
    for name, g, s in parameter_names(groups):
        kind = g.split(".", 1)[1]
        if kind == "misalignment":
            M = Mg if g.startswith("gyro") else Ma
            out[name] = float(M[AXES.index(s[0]), AXES.index(s[1])])
        elif kind == "g_sensitivity":
            out[name] = float(G[AXES.index(s[0]), AXES.index(s[1])])
        elif kind == "inner_lever_arm":
            out[name] = float(R[AXES.index(s[0]), AXES.index(s[1])])
        else:
            out[name] = float(values[g][AXES.index(s)])
    return out


# ------------------------------------------------------------------ the run's attitude
def _quat_rotvec(phi):
    """Quaternions (N, 4) of rotation vectors (N, 3) [rad] (series below 1e-8 rad)."""
    a = np.linalg.norm(phi, axis=1)
    small = a < 1e-8
    s = np.where(small, 0.5 - a * a / 48.0, np.sin(0.5 * a) / np.where(small, 1.0, a))
    return np.column_stack([np.cos(0.5 * a), phi * s[:, None]])


def attitude_prefix(q0, dth):
    """q_s_i (N + 1, 4) after each of the increments dth (N, 3) [rad] from q0 (the start,
    i the inertial frame at t = 0): q_k = q0 q(dth_1) ... q(dth_k), by a parallel prefix
    product (log2 N passes of array products; the product is associative)."""
    q = np.vstack([q0[None, :], _quat_rotvec(dth)])
    d = 1
    while d < q.shape[0]:
        q[d:] = quat_multiply(q[:-d], q[d:])
        d *= 2
    return q / np.linalg.norm(q, axis=1)[:, None]


def _earth_turn(omega_n, t):
    """C_i^n (N, 3, 3) at times t [s]: n turns with the Earth, exp(-[omega_ie^n x] t)."""
    w = np.linalg.norm(omega_n)
    u = omega_n / w
    a = -w * np.asarray(t, dtype=float)
    K = skew(u)
    s, c = np.sin(a)[:, None, None], np.cos(a)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


# ------------------------------------------------------------------ the estimator
@dataclass
class Calibration:
    """What ``calibrate`` returns: per parameter (``names``, ``units``, ``scale``: SI per
    unit) the estimate and 1-sigma (SI), the prior, the truth (SI, or None when the run is
    not simulated); ``observability`` (sigma / prior); samples, duration [s], scheme."""
    names: list
    groups: tuple
    units: list
    scale: np.ndarray
    estimate: np.ndarray
    sigma: np.ndarray
    prior: np.ndarray
    truth: object = None
    samples: int = 0
    duration: float = 0.0
    scheme: str = ""
    velocity_rms: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def ratio(self):
        """sigma / prior of each parameter: how little the sequence told about it."""
        return self.sigma / self.prior

    def rows(self):
        """[{name, unit, estimate, sigma, prior, truth, z}] in the datasheet units."""
        out = []
        for i, name in enumerate(self.names):
            s = self.scale[i]
            tr = None if self.truth is None else self.truth[name] / s
            est, sig = self.estimate[i] / s, self.sigma[i] / s
            out.append({"name": name, "unit": self.units[i], "estimate": est, "sigma": sig,
                        "prior": self.prior[i] / s, "truth": tr,
                        "z": None if tr is None else (est - tr) / sig})
        return out


def _bias_processes(imu):
    """(axis (k,), sigma (k,) [rad/s, m/s^2], tau (k,) [s]) of the Gauss-Markov states of
    the triads' bias instability: each component of ``rins.sensors.processes.gm_components``
    (the simulated process's own), axis 0-2 the gyros, 3-5 the accelerometers."""
    from .sensors.processes import gm_components
    axis, sig, tau = [], [], []
    for t, s in enumerate((imu.gyro, imu.accel)):
        for j in range(3):
            for T, sigma in gm_components(s.bias_model, float(s.bias_instability[j]),
                                          float(s.bias_correlation_time[j])):
                axis.append(3 * t + j)
                sig.append(sigma)
                tau.append(T)
    return np.array(axis, dtype=int), np.array(sig, dtype=float), np.array(tau, dtype=float)


def calibrate(record, groups=BASE_STATES, observability_only=False, truth=None,
              progress=None):
    """Estimate the parameters of ``groups`` from a calibration record (``read_record``):
    a ``Calibration``. ``observability_only``: the covariance alone (no estimate)."""
    dt = record.dt
    dth, dv = record.dtheta, record.dv
    n = dth.shape[0]
    m = max(1, int(round(BLOCK_SECONDS / dt)))
    nb = n // m
    names = parameter_names(groups)
    p = len(names)
    g_n = np.array([0.0, 0.0, -record.gravity])
    f_n = -g_n
    w_n = record.omega_ie_n
    gm, sig_bi, tau_bi = _bias_processes(record.imu)
    ngm = len(gm)
    N = 6 + ngm + p
    PH, DV, GM, TH = slice(0, 3), slice(3, 6), slice(6, 6 + ngm), slice(6 + ngm, N)
    prior = np.array([GROUPS[g][4] * GROUPS[g][3] for _, g, _ in names])
    P = np.zeros((N, N))
    P[PH, PH] = np.eye(3) * PHI_PRIOR ** 2
    P[DV, DV] = np.eye(3) * DV_PRIOR ** 2
    P[GM, GM] = np.diag(sig_bi ** 2)
    P[TH, TH] = np.diag(prior ** 2)
    x = np.zeros(N)
    T = m * dt
    arw, vrw = record.imu.gyro.noise, record.imu.accel.noise
    Qb = np.zeros(N)
    Qb[PH] = arw ** 2 * T
    Qb[DV] = vrw ** 2 * T + (record.gravity * arw) ** 2 * T ** 3 / 3.0
    phi_gm = np.exp(-T / tau_bi)
    Qb[GM] = sig_bi ** 2 * (1.0 - phi_gm ** 2)
    Rm = np.eye(3) * VELOCITY_NOISE ** 2
    Fphi = np.eye(3) - skew(w_n) * T
    Ff = skew(f_n) * T
    A = np.eye(N)
    A[PH, PH] = Fphi
    A[DV, PH] = Ff
    A[GM, GM] = np.diag(phi_gm) if ngm else A[GM, GM]
    q = attitude_prefix(record.q_s_n0, dth)          # q_s_i, i = n at t = 0
    ss2 = 0.0
    step = CHUNK_SAMPLES - CHUNK_SAMPLES % m
    vel_last = np.array(record.v0, dtype=float)
    for c0 in range(0, nb * m, step):
        c1 = min(nb * m, c0 + step)
        k = np.arange(c0, c1)
        nbk = (c1 - c0) // m
        # mid-sample attitude: the Earth's turn at mid-sample, the IMU's half the increment
        C = _earth_turn(w_n, (k + 0.5) * dt) @ dcm_from_quat(q[c0:c1])
        a, b = dth[c0:c1], dv[c0:c1]
        dvn = np.einsum("nij,nj->ni", C, b + 0.5 * np.cross(a, b)) + g_n * dt
        vel = vel_last + np.cumsum(dvn, axis=0)[m - 1::m]
        vel_last = vel[-1]
        Jg, Ja = _jacobians(names, a, b, dt, dth[c0 - 1] if c0 else dth[0])
        # per block: the gyro's effect on phi, and on dv over the rest of the block
        left = ((m - 1 - (k - c0) % m) + 0.5) * dt
        ug = -np.einsum("nij,njp->nip", C, Jg)
        blk = lambda u: u.reshape(nbk, m, 3, -1).sum(axis=1)
        Gphi = blk(ug)
        Gv = blk(np.einsum("nij,njp->nip", C, Ja)) + \
            np.einsum("ij,bjp->bip", Ff / T, blk(ug * left[:, None, None]))
        # the bias-instability states enter as the biases do
        Hg = blk(-C * dt)
        Hgv = np.einsum("ij,bjk->bik", Ff / T, blk(-C * dt * left[:, None, None]))
        Ha = blk(C * dt)
        for bk in range(nbk):
            A[PH, TH] = Gphi[bk]
            A[DV, TH] = Gv[bk]
            for gi, axis in enumerate(gm):
                if axis < 3:
                    A[PH, 6 + gi] = Hg[bk, :, axis]
                    A[DV, 6 + gi] = Hgv[bk, :, axis]
                else:
                    A[DV, 6 + gi] = Ha[bk, :, axis - 3]
            x = A @ x
            P = A @ P @ A.T
            P[np.diag_indices(N)] += Qb
            # the velocity measurement: the computed velocity, the truth being zero
            S = P[DV, DV] + Rm
            K = np.linalg.solve(S, P[DV, :]).T
            if not observability_only:
                innov = vel[bk] - x[DV]
                ss2 += float(innov @ innov)
                x = x + K @ innov
            P = P - K @ P[DV, :]
            P = 0.5 * (P + P.T)
        if progress is not None:
            progress(c1, nb * m)
    sigma = np.sqrt(np.maximum(np.diag(P)[TH], 0.0))
    # the bias at the run's end: the constant part and the bias instability's states,
    # what the navigation that follows removes (``now``: SI estimate and 1-sigma)
    now = {}
    for t, triad in enumerate(("gyro", "accel")):
        for j, ax in enumerate(AXES):
            name = f"{triad}.bias.{ax}"
            if name in [nm for nm, _, _ in names]:
                e = np.zeros(N)
                e[6 + ngm + [nm for nm, _, _ in names].index(name)] = 1.0
                e[6:6 + ngm][gm == 3 * t + j] = 1.0
                now[name] = (float(e @ x), float(np.sqrt(max(e @ P @ e, 0.0))))
    cal = Calibration([nm for nm, _, _ in names], tuple(groups),
                       [GROUPS[g][2] for _, g, _ in names],
                       np.array([GROUPS[g][3] for _, g, _ in names]),
                       np.full(p, np.nan) if observability_only else x[TH], sigma, prior,
                       truth, nb * m, nb * m * dt, record.scheme,
                       math.sqrt(ss2 / max(nb, 1) / 3.0))
    cal.extra["bias_now"] = now
    return cal


# ------------------------------------------------------------------ the record
@dataclass
class CalibrationRecord:
    """A calibration run as the estimator reads it: increments dtheta, dv (N, 3) [rad, m/s]
    of samples 1..N (sample 0 covers (-dt, 0]), dt [s], the site (latitude [rad], normal
    gravity [m/s^2], omega_ie^n [rad/s]), q_s_n0 the IMU's attitude at t = 0 from the body
    attitude and the encoders' first reading, v0 [m/s] (zero: standstill), the scenario's
    ``imu`` block (its noise is the estimator's noise model), the scenario and the scheme's
    name."""
    dtheta: np.ndarray
    dv: np.ndarray
    dt: float
    latitude: float
    gravity: float
    omega_ie_n: np.ndarray
    q_s_n0: np.ndarray
    v0: np.ndarray
    imu: object
    scenario: object
    scheme: str


def check_sequence(sc, path, groups):
    """CalibrationError unless the dataset's run is a calibration run the estimator reads:
    a static vehicle, a turning table without a lever arm, at least one period of the
    sequence (``groups``: the states asked, for the message)."""
    from .truth.turntable import from_config
    tt = sc.turntable
    if sc.trajectory.moving:
        raise CalibrationError(f"dataset '{path}': its vehicle moves; expected a calibration "
                               "run (a static vehicle on the turntable)")
    if tt.scheme in ("none", "continuous"):
        raise CalibrationError(f"dataset '{path}': turntable.scheme is {tt.scheme}; expected "
                               "a sequence of positions (calibration_19, moves, ...)")
    if np.any(tt.lever_arm):
        raise CalibrationError(f"dataset '{path}': turntable.lever_arm is set; expected 0 (the "
                               "IMU centre on the table's axes)")
    if tt.rate * sc.dt > MAX_SAMPLE_TURN:
        raise CalibrationError(
            f"dataset '{path}': the table turns {math.degrees(tt.rate * sc.dt):.3g} deg a "
            f"sample (turntable.rate / imu_rate); expected at most "
            f"{math.degrees(MAX_SAMPLE_TURN):.3g} deg, which the estimator's first-order "
            "rotation compensation of dv keeps below a few ug (a higher imu_rate or a "
            "lower rate)")
    period = from_config(tt.config()).scheme.period
    if sc.duration < period:
        raise CalibrationError(
            f"dataset '{path}': {sc.duration:g} s of /imu, shorter than one period of its "
            f"sequence {tt.scheme} ({period:g} s) that the {len(parameter_names(groups))} "
            "states need; expected a run of at least one period")


def read_record(path, groups=BASE_STATES):
    """The ``CalibrationRecord`` of the rins dataset at ``path`` (``rins run`` with
    ``output.imu: true``); CalibrationError (one line naming the file and what is missing)
    for anything else."""
    from . import earth as E
    from .dataset import DatasetFormatError, open_dataset, stored_scenario
    from .rotations import dcm_from_euler
    from .truth.turntable import from_config
    try:
        with open_dataset(path) as h:
            sc = stored_scenario(h)
            if not h.has("/imu"):
                raise CalibrationError(f"dataset '{path}': no /imu; expected a calibration "
                                       "run written with output.imu: true")
            if not h.has("/imu/turntable_angles"):
                raise CalibrationError(f"dataset '{path}': no /imu/turntable_angles; "
                                       "expected the table's angles of a calibration run")
            n_rows = sc.n_steps + 1
            dth = h.read(h.dataset("/imu/dtheta", "f8", (n_rows, 3)))
            dv = h.read(h.dataset("/imu/dv", "f8", (n_rows, 3)))
            ang = h.read(h.dataset("/imu/turntable_angles", "f8", (n_rows, 2)), sel=(0,))
    except DatasetFormatError as e:
        raise CalibrationError(str(e)) from None
    check_sequence(sc, path, groups)
    earth = E.from_scenario(sc.earth)
    lat, hgt = sc.site.latitude, sc.site.height
    at = sc.attitude
    q_b_n = quat_from_dcm(dcm_from_euler(at.heading, at.pitch, at.roll))
    tt = from_config(sc.turntable.config())
    ang = np.asarray(ang, dtype=float).reshape(-1)
    q0 = quat_multiply(q_b_n, tt.q_s_b_nominal(np.array(ang[0]), np.array(ang[1])))
    return CalibrationRecord(np.ascontiguousarray(dth[1:]), np.ascontiguousarray(dv[1:]),
                             sc.dt, lat, float(E.gravity(earth, math.sin(lat), hgt)),
                             np.asarray(E.omega_ie_n(earth, lat), dtype=float),
                             np.asarray(q0, dtype=float).reshape(4), np.zeros(3), sc.imu,
                             sc, sc.turntable.scheme)


# ------------------------------------------------------------------ outputs
def format_table(cal):
    """The printed table: parameter, unit, estimate, 1-sigma, truth, (estimate - truth) /
    sigma (the last two blank without a truth)."""
    lines = [f"{'parameter':34s} {'unit':>8s} {'estimate':>12s} {'1-sigma':>11s} "
             f"{'truth':>12s} {'(e-t)/s':>8s}"]
    for r in cal.rows():
        tr = "" if r["truth"] is None else f"{r['truth']:12.5g}"
        z = "" if r["z"] is None else f"{r['z']:8.2f}"
        lines.append(f"{r['name']:34s} {r['unit']:>8s} {r['estimate']:12.5g} "
                     f"{r['sigma']:11.3g} {tr:>12s} {z:>8s}")
    now = cal.extra.get("bias_now", {})
    if now:
        lines.append("biases at the run's end (constant part and bias instability, as "
                     "CAL.yaml holds them):")
        for n, (e, sg) in now.items():
            s = cal.scale[cal.names.index(n)]
            lines.append(f"  {n:32s} {cal.units[cal.names.index(n)]:>8s} {e / s:12.5g} "
                         f"{sg / s:11.3g}")
    return "\n".join(lines)


def format_observability(cal):
    """The parameters ranked by sigma / prior (smallest first), each with what the ratio
    says: observable (< OBSERVABLE_RATIO), weak, or unobservable (>= UNOBSERVABLE_RATIO:
    the sequence leaves it at its prior)."""
    order = np.argsort(cal.ratio, kind="stable")
    lines = [f"{'parameter':34s} {'unit':>8s} {'prior':>10s} {'1-sigma':>11s} "
             f"{'sigma/prior':>11s}  verdict"]
    for i in order:
        r = cal.ratio[i]
        verdict = ("observable" if r < OBSERVABLE_RATIO else
                   "unobservable (sigma stays at the prior)" if r >= UNOBSERVABLE_RATIO
                   else "weak")
        lines.append(f"{cal.names[i]:34s} {cal.units[i]:>8s} "
                     f"{cal.prior[i] / cal.scale[i]:10.4g} {cal.sigma[i] / cal.scale[i]:11.3g} "
                     f"{r:11.3g}  {verdict}")
    return "\n".join(lines)


def as_json(cal):
    """``{"parameters": [{name, unit, estimate, sigma, truth}]}`` (docs/calibration.md)."""
    def num(v):
        return None if v is None or not math.isfinite(v) else float(v)
    return {"parameters": [{"name": r["name"], "unit": r["unit"], "estimate": num(r["estimate"]),
                            "sigma": num(r["sigma"]), "truth": num(r["truth"])}
                           for r in cal.rows()]}


def cal_yaml(cal, source=""):
    """CAL.yaml: an ``imu:`` block of scenario keys in their datasheet units holding the
    estimates (the biases as they stand at the run's end: the constant part with the bias
    instability's states; the misalignments of the triads as 6-lists [xy, xz, yx, yz, zx, zy]; the
    upper accelerometer ones zero by the frame's definition; the inner lever arms as the
    diagonal)."""
    est = {n: e / s for n, e, s in zip(cal.names, cal.estimate, cal.scale)}
    for n, (e, _) in cal.extra.get("bias_now", {}).items():
        est[n] = e / cal.scale[cal.names.index(n)]
    blocks = {"gyro": [], "accel": []}
    for g in cal.groups:
        triad, key = g.split(".", 1)
        unit = GROUPS[g][2]
        if key == "misalignment":
            vals = [est.get(f"{g}.{pr}", 0.0) for pr in PAIRS]
        elif key == "g_sensitivity":
            vals = [[est[f"{g}.{a}{b}"] for b in AXES] for a in AXES]
        elif key == "inner_lever_arm":
            vals = [[est[f"{g}.{a}{b}"] for b in AXES] for a in AXES]
        else:
            vals = [est[f"{g}.{a}"] for a in AXES]
        blocks[triad].append((key, vals, unit))

    def q(v, unit):
        if isinstance(v, list):
            return "[" + ", ".join(q(x, unit) for x in v) + "]"
        return f"{v:.9g} {unit}"
    out = [f"# rins calibrate {source}: the estimated deterministic errors of the IMU "
           "(docs/calibration.md)", "imu:"]
    for triad in ("gyro", "accel"):
        if blocks[triad]:
            out.append(f"  {triad}:")
            out += [f"    {key}: {q(vals, unit)}" for key, vals, unit in blocks[triad]]
    return "\n".join(out) + "\n"


def state_count(imu, groups):
    """The filter's states for ``groups`` and a scenario's ``imu`` block: phi, dv, the
    bias-instability components, the parameters."""
    return 6 + len(_bias_processes(imu)[0]) + len(parameter_names(groups))
