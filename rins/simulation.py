"""The pipeline: scenario -> truth -> exact increments -> sensor errors -> mechanization -> errors.

``simulate`` is the one function to read to see how rins works. The full-rate
path (increments, sensor errors, mechanization) runs in numba kernels over
reused chunk buffers; only output-rate rows are kept, so memory does not grow
with the run length unless the full-rate IMU data are asked for (``imu_sink``).
"""
import os
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from . import earth as _earth
from . import turntable as _turntable
from .errors import navigation_errors
from .exceptions import ScenarioError
from .imu import static_rotating_increments
from .rotations import euler_from_quat, quat_conj, quat_from_rotvec_np, quat_multiply
from .sensors import SensorModel, apply_errors
from .strapdown import STATE_SIZE, VERTICAL_MODES, mechanize
from .strapdown_general import FAMILIES, mechanize_general, new_hist
from .trajectory import StaticVehicle
from .truth import ChebyshevTruth, ClosedFormTruth

DEFAULT_CHUNK = 1 << 16
BLOCK = 1024        # samples per cache-resident block inside the fused kernel
POST_BLOCK = 16384  # output rows per block of error post-processing


@njit(cache=True)
def fused_chunk(k_first, n, dt, alpha0, omega_c, w_b, f_b, ideal, K_g, eps, K_a, nabla,
                noise_g, noise_a, earth, ref, vertical, state, prev, out_every, out,
                th, dv, mth, mdv):
    """Increments -> sensor errors -> mechanization for samples k_first .. k_first+n-1.

    The same kernels as the step-by-step path, applied block by block on
    BLOCK-row work arrays (th, dv, mth, mdv) that stay in cache; noise_g,
    noise_a are (n, 3) scaled white-noise samples or (0, 3) when the IMU is
    noise-free. Returns the number of output rows written.
    """
    rows = 0
    i = 0
    b = th.shape[0]
    while i < n:
        c = min(b, n - i)
        static_rotating_increments(k_first + i, dt, alpha0, omega_c, w_b, f_b, th[:c], dv[:c])
        if ideal:
            rows += mechanize(th[:c], dv[:c], dt, earth, ref, vertical, state, prev,
                              k_first + i, out_every, out[rows:])
        else:
            apply_errors(th[:c], dv[:c], dt, K_g, eps, K_a, nabla, mth[:c], mdv[:c])
            if noise_g.shape[0] > 0:
                for r in range(c):
                    for j in range(3):
                        mth[r, j] += noise_g[i + r, j]
                        mdv[r, j] += noise_a[i + r, j]
            rows += mechanize(mth[:c], mdv[:c], dt, earth, ref, vertical, state, prev,
                              k_first + i, out_every, out[rows:])
        i += c
    return rows


@dataclass
class Result:
    """Output-rate time series of one run.

    t [s]; truth, nav: dicts with lat, lon [rad], dlat, dlon [rad] (offsets from
    the site), h [m], v_n (N, 3) [m/s ENU], q_s_n (N, 4), turntable_angles (N, 2)
    [rad] (outer, inner; the nav's are the true ones, its encoder readings enter
    through the body attitude), euler
    (N, 3) [rad] body heading/pitch/roll, turntable_angle [rad]; error: see
    ``rins.errors.navigation_errors``; timing: seconds per stage.
    """
    scenario: object
    t: np.ndarray
    truth: dict
    nav: dict
    error: dict
    timing: dict = field(default_factory=dict)


def initial_state(earth, truth0, init_err, ref):
    """Computed state at t = 0: the truth perturbed by the scenario's initial errors.

    truth0: the truth's states at t = 0 (one row); init_err.attitude is phi0 [rad ENU]
    (C_n^{n'} = exp(-[phi0 x])), velocity [m/s ENU] and position [m ENU] are added.
    """
    q = quat_multiply(quat_from_rotvec_np(-np.asarray(init_err.attitude)), truth0["q_s_n"][0])
    lat = ref[0] + truth0["dlat"][0]
    north_m, east_m = _earth.metres_per_radian(earth, lat, truth0["h"][0])
    e, n, u = init_err.position
    state = np.zeros(STATE_SIZE)
    state[0:4] = q
    state[4:7] = truth0["v_n"][0] + np.asarray(init_err.velocity)
    state[7] = truth0["dlat"][0] + n / north_m
    state[8] = truth0["dlon"][0] + e / east_m
    state[9] = truth0["h"][0] + u
    return state


def build_truth(sc):
    """The ``rins.truth`` object of scenario ``sc`` and the Earth parameter vector."""
    earth = _earth.from_scenario(sc.earth)
    if sc.trajectory.moving:
        from .motion import Trajectory
        vehicle = Trajectory(sc.trajectory.description(sc.site, sc.attitude), earth=earth,
                             t_begin=-1.0, t_end=sc.duration)
    else:
        vehicle = StaticVehicle.from_scenario(sc)
    if sc.turntable.closed_form and not sc.trajectory.moving:
        alpha0, omega_c = _turntable.parameters(sc.turntable)
        return ClosedFormTruth(vehicle, alpha0, omega_c, sc.dt), earth
    from .schemes import from_config
    if sc.trajectory.moving and np.any(sc.turntable.lever_arm):
        raise ScenarioError("turntable.lever_arm", list(sc.turntable.lever_arm),
                            "0 m for a moving vehicle (the lever-arm model assumes a "
                            "non-rotating body)")
    mech = from_config(sc.turntable.config())
    # any other case: the point rates integrated by piecewise Chebyshev antiderivatives
    # (QuadratureTruth, the same model by Gauss-Legendre quadrature, is its check)
    return ChebyshevTruth(vehicle, mech, sc.dt, sc.duration, seed=sc.seed), earth


def simulate(sc, *, chunk_size=DEFAULT_CHUNK, progress=False, imu_sink=None, read_ahead=True,
             threads=2):
    """Run scenario ``sc`` (a ``rins.scenario.Scenario``) and return a ``Result``.

    chunk_size: samples per kernel call (results do not depend on it);
    progress: show a tqdm bar; imu_sink: optional callable
    ``(k_first, dtheta_true, dv_true, dtheta, dv)`` receiving every chunk of
    full-rate increments (rad, m/s, IMU frame), sample 0 covering (-dt, 0];
    read_ahead: let the general truth generator compute its next block of increments
    in a background thread while this one is navigated (same results to ~1e-17);
    threads: 1 or 2, the threads the general generator shares a block over. A run
    takes up to three threads (two, plus the read-ahead's); with one run per core
    (Monte Carlo, sweeps) pass threads=1, read_ahead=False.
    """
    timing = {}
    t_start = time.perf_counter()
    dt = sc.dt
    n_steps, every = sc.n_steps, sc.output_every
    truth, earth = build_truth(sc)
    if hasattr(truth, "integrator"):
        truth.integrator.workers = max(1, min(int(threads), 2, os.cpu_count() or 1))
    if hasattr(truth, "prefetch"):
        # the next block of increments is computed while this one is navigated
        # (tools/bench.py section 5)
        truth.prefetch = bool(read_ahead) and (os.cpu_count() or 1) > 1
    sensors = SensorModel(sc.imu, dt, sc.seed)
    vertical = VERTICAL_MODES[sc.navigation.vertical]
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    nav_cfg = sc.navigation
    nsub = nav_cfg.samples
    general = nav_cfg.algorithm != "previous_sample" or nav_cfg.midpoint
    family = FAMILIES["ignagni" if nav_cfg.algorithm == "ignagni" else "previous"]
    fast = isinstance(truth, ClosedFormTruth) and not general and imu_sink is None
    compensate = nav_cfg.lever_arm_compensation

    truth0 = truth.states(np.zeros(1))
    state = initial_state(earth, truth0, sc.navigation.initial_errors, ref)
    n_out = n_steps // every + 1
    rows = np.empty((n_out, STATE_SIZE))
    rows[0] = state

    m = max(nsub, min(int(chunk_size), n_steps))
    m -= m % nsub                     # updates never straddle a chunk
    mb = 1 if fast else m
    th, dv = np.empty((mb, 3)), np.empty((mb, 3))
    mth, mdv = np.empty((mb, 3)), np.empty((mb, 3))
    # sample 0, (-dt, 0], only primes the two-sample algorithms
    truth.increments(0, th[:1], dv[:1])
    sensors.corrupt(th[:1], dv[:1], mth[:1], mdv[:1])
    if imu_sink is not None:
        imu_sink(0, th[:1], dv[:1], mth[:1], mdv[:1])
    lever0 = truth.lever_arm_increments(0, 1) if compensate else None
    if lever0 is not None:
        mdv[:1] -= lever0
    prev = np.concatenate([mth[0], mdv[0]])
    hist = new_hist(state, mth[0], mdv[0])
    out = np.empty((m // every + 1, STATE_SIZE))
    timing["setup"] = time.perf_counter() - t_start

    from tqdm import tqdm
    bar = tqdm(total=n_steps, unit="sample", unit_scale=True, disable=not progress,
               desc=sc.name, leave=False)
    t_run = time.perf_counter()
    k, j = 1, 1
    if fast:
        imu = truth.imu
        wth, wdv = np.empty((BLOCK, 3)), np.empty((BLOCK, 3))
        wmth, wmdv = np.empty((BLOCK, 3)), np.empty((BLOCK, 3))
    while k <= n_steps:
        c = min(m, n_steps - k + 1)
        if fast:
            ng, na = sensors.noise(c)
            r = fused_chunk(k, c, dt, imu.alpha0, imu.omega_c, imu.w_b, imu.f_b, sensors.is_ideal,
                            sensors.K_g, sensors.eps, sensors.K_a, sensors.nabla, ng, na,
                            earth, ref, vertical, state, prev, every, out, wth, wdv, wmth, wmdv)
        else:
            truth.increments(k, th[:c], dv[:c])
            sensors.corrupt(th[:c], dv[:c], mth[:c], mdv[:c])
            if compensate:
                lever = truth.lever_arm_increments(k, c)
                if lever is not None:
                    # the navigation computer removes the table-motion acceleration it
                    # knows from the lever arm and the commanded table motion
                    mdv[:c] -= lever
            if imu_sink is not None:
                imu_sink(k, th[:c], dv[:c], mth[:c], mdv[:c])
            if general:
                r = mechanize_general(mth[:c], mdv[:c], dt, earth, ref, vertical, state, hist,
                                      k, every, out, nsub, family, int(nav_cfg.midpoint))
            else:
                r = mechanize(mth[:c], mdv[:c], dt, earth, ref, vertical, state, prev, k, every,
                              out)
        rows[j:j + r] = out[:r]
        j += r
        k += c
        bar.update(c)
    bar.close()
    timing["full_rate"] = time.perf_counter() - t_run

    t_post = time.perf_counter()
    t = np.arange(n_out) * (every * dt)
    truth_d, nav, error = {}, {}, {}
    # output-rate post-processing in blocks, so that its temporaries stay small
    for a in range(0, n_out, POST_BLOCK):
        s = slice(a, min(a + POST_BLOCK, n_out))
        tr = truth.states(t[s])
        tr["euler"] = np.stack(euler_from_quat(tr["q_b_n"]), -1)
        nv = _nav_from_rows(rows[s], ref, tr)
        er = navigation_errors(tr, nv, earth, ref[0], ref[1])
        for d in (tr, nv):
            # served the errors and Euler angles; not stored (memory at 60 h)
            for key in ("q_b_n", "q_s_b_measured", "dlat", "dlon"):
                del d[key]
        for whole, part in ((truth_d, tr), (nav, nv), (error, er)):
            for key, val in part.items():
                if key not in whole:
                    whole[key] = np.empty((n_out,) + val.shape[1:])
                whole[key][s] = val
    del rows
    for d in (truth_d, nav):
        d["turntable_angle"] = d["turntable_angles"][:, 0]
    timing["errors"] = time.perf_counter() - t_post
    return Result(sc, t, truth_d, nav, error, timing)


def _nav_from_rows(rows, ref, truth):
    q = rows[:, 0:4]            # views of the output rows: no copies at 60 h
    # the body attitude is recovered with the turntable attitude the system measures
    # (its encoders), so encoder errors enter the body attitude here
    q_b_n = quat_multiply(q, quat_conj(truth["q_s_b_measured"]))
    nav = {"lat": ref[0] + rows[:, 7], "lon": ref[1] + rows[:, 8],
           "dlat": rows[:, 7], "dlon": rows[:, 8], "h": rows[:, 9], "v_n": rows[:, 4:7],
           "q_s_n": q, "q_b_n": q_b_n, "turntable_angles": truth["turntable_angles"],
           "q_s_b_measured": truth["q_s_b_measured"]}
    nav["euler"] = np.stack(euler_from_quat(q_b_n), -1)
    return nav
