"""The reference filter: a closed-loop error-state Kalman filter on a rins dataset.

``run_filter(path)`` re-mechanizes the dataset's measured increments (``/imu/dtheta``,
``/imu/dv``) with rins's own kernels and the scenario's algorithm, from the run's own
initial state (the truth at t = 0 plus ``navigation.initial_errors``, the sample-0
convention of ``rins.nav.state``; or, with ``FilterOptions.alignment``, from the coarse
alignment of ``rins.filter.alignment`` at the end of its window, never reading the truth,
which a record need not have), and fuses the aiding streams of ``/aiding`` with the
error-state model of ``rins.theory.error_state`` (``ErrorStateModel.from_scenario``: the
15 states, and the Gauss-Markov states of the scenario's bias instability).

The filter is filterpy's ``KalmanFilter`` (dim_z = 1): the model's discrete (Phi, Q_d)
go in as ``F`` and ``Q`` for ``predict``, and every measurement is a scalar ``update``
(H and R per call; filterpy's ``update`` takes a fixed dim_z, and the rows of one epoch
are independent, so sequential scalar updates are the same estimate as the batch one, in
Joseph form). After each epoch's updates the estimate is fed back and the state reset to
zero (closed loop): phi into the attitude (q_s_n <- q(phi) q_s_n, the inverse of
``initial_state``'s perturbation), dv, dL, dlam, dh into the state, the bias states into
the compensation of the increments (b_hat accumulates; the Gauss-Markov estimates decay
with their exp(-dt/tau) between epochs, as the process does). So the linearisation point
is always the current solution and the state to estimate stays small.

Covariance steps: between stops (aiding epochs, output epochs and at most ``max_step``
apart) the exact (Phi, Q_d) of ``error_state.discretize`` (Van Loan: one matrix
exponential, 0.6 ms for the 33 states of a flicker-bias IMU; a third-order series was
measured 10 % wrong on the 1 s Gauss-Markov component of a flicker bias); F at the stop's
solution, with f^n from the change of the computed velocity over the step and C_s^n at
the middle of the step.

Left out (docs/dataset.md lists them): encoder errors (the turntable attitude is the
commanded one), the GNSS lever arm's sensitivity to phi, scale-factor asymmetry.

One module of some 690 lines on purpose: the reading of the dataset, the loop of stops
(mechanize, predict, update, feed back) and the assembly of the result share the state
of one run, which the loop holds in local arrays for speed.
"""
from dataclasses import dataclass, field, replace

import numpy as np

from .. import earth as _earth
from ..aiding.checks import check_streams
from ..constants import ARCSEC_RAD, DEG_H_RAD_S, DEG_RAD
from ..core.strapdown import STATE_SIZE, VERTICAL_MODES, mechanize
from ..core.strapdown_nsample import mechanize_nsample
from ..dataset import DatasetFormatError
from ..nav.coning import FAMILIES
from ..nav.error_series import navigation_errors
from ..nav.state import initial_state, new_hist
from ..rotations import (dcm_from_euler, dcm_from_quat, euler_from_quat, quat_conj,
                         quat_from_dcm, quat_from_rotvec_np, quat_multiply, rotvec_from_quat)
from ..theory.error_state import AXES, BA, BG, PAIRS, ErrorStateModel, discretize
from ..truth.turntable import from_config
from . import alignment
from . import measurements as meas

SENSORS = ("gnss", "baro", "odometer", "zupt", "position")
READ_BLOCK = 65536      # IMU rows read from the file at a time


@dataclass
class FilterOptions:
    """Priors and steps of the filter. The 1-sigma priors are the larger of the floor here
    and the scenario's value: attitude (E, N, U) [rad] vs |navigation.initial_errors|;
    velocity [m/s], position [m] likewise; gyro and accelerometer bias vs sqrt(bias^2 +
    turn_on_bias^2) of the IMU block; the baro bias [m] and odometer scale factor [-] vs
    the stream's attributes. max_step [s]: the longest covariance step. states: further
    error states switched on (``STATES``: the gyro and accelerometer scale factors and
    misalignments, the gyros' g-sensitivity), their 1-sigma prior the larger of the floor
    here and the scenario's |value| per term: ``scale_factor`` [-], ``misalignment``
    [rad], ``g_sensitivity`` [rad/s per m/s^2].
    alignment: how the filter starts (``rins.filter.alignment.MODES``): 'none' from the
    truth at t = 0 plus ``navigation.initial_errors``; 'static' from the analytic coarse
    alignment of the first ``alignment_time`` [s] of a standstill; 'gnss' from the GNSS
    course at the first two epochs faster than ``alignment_speed`` [m/s]; 'auto' static
    at a standstill (GNSS instead when the gyrocompass bound passes 2 deg), else gnss."""
    attitude: tuple = (20 * ARCSEC_RAD, 20 * ARCSEC_RAD, 0.5 * DEG_RAD)
    velocity: float = 0.01
    position: float = 0.1
    gyro_bias: float = 0.001 * DEG_H_RAD_S
    accel_bias: float = 1e-6 * 9.80665
    baro_bias: float = 1.0
    odometer_scale_factor: float = 1e-3
    max_step: float = 1.0
    markov: bool = True
    states: tuple = ()
    scale_factor: float = 1e-5
    misalignment: float = 10.0 * ARCSEC_RAD
    g_sensitivity: float = 0.01 * DEG_H_RAD_S / 9.80665
    alignment: str = "none"
    alignment_time: float = 60.0
    alignment_speed: float = 2.0


#: the further error states ``FilterOptions.states`` (``rins filter --states``) switches
#: on, each a constant block of ``ErrorStateModel``
STATES = ("gyro_scale_factor", "accel_scale_factor", "gyro_misalignment",
          "accel_misalignment", "g_sensitivity")
#: the words that name two of them
GROUPS = {"scale_factor": ("gyro_scale_factor", "accel_scale_factor"),
          "misalignment": ("gyro_misalignment", "accel_misalignment")}
#: error terms rins simulates that the filter's error-state model does not hold
NOT_MODELLED = ("scale_factor_asymmetry", "gyro_scale_factor_asymmetry",
                "accel_scale_factor_asymmetry", "turn_on_bias")


def parse_states(names):
    """The tuple of ``STATES`` that ``names`` (an iterable of words) asks for; ValueError
    (one line) for a word that is not one of them."""
    out = []
    known = ", ".join(tuple(GROUPS) + STATES)
    for w in names:
        if w in GROUPS:
            out += list(GROUPS[w])
        elif w in STATES:
            out.append(w)
        elif w in NOT_MODELLED:
            raise ValueError(f"--states: '{w}' is simulated but not a state of the filter's "
                             f"error-state model (rins.theory.error_state); it has {known}")
        else:
            raise ValueError(f"--states: got '{w}', expected names from {known}")
    # the model's order, so that a state's index does not depend on how it was asked
    return tuple(k for k in STATES if k in out)


@dataclass
class FilterResult:
    """Output-rate series of a filter run (t [s]); nav, error: the dicts of a
    ``rins.simulation.Result``; sigma: 1-sigma of phi (N, 3), dv (N, 3), dlat, dlon [rad],
    dh [m], gyro_bias, accel_bias (N, 3) [rad/s, m/s^2]; estimate: gyro_bias, accel_bias
    (N, 3) total bias estimates, IMU frame; sigma and estimate also hold baro_bias [m] and
    odometer_scale_factor [-] (N,) when those streams are fused; nees (N,) of the navigation states (``dof``
    of them); aiding: the streams used; updates: scalar updates per stream.
    sigma also holds north, east, up [m]: the position sigmas on the axes of /error.
    innovation: per stream fused, {t [s], nu, S, component} of every scalar update (the
    innovation, its predicted variance, the measurement row of its epoch: e.g. GNSS
    position E, N, U then velocity E, N, U; units of the row, m or m/s) and {epoch_t [s],
    nis, dof} of every epoch (the normalised innovation squared of the epoch's rows, which
    the sequential scalar updates give as the sum of nu^2 / S); aiding_streams: every
    stream of the input file ({sensor: block}), copied into ESTIMATE.h5. A file without
    /truth gives truth and error {} and nees None. alignment: ``alignment.report`` of an
    aligned start ({} for a start from the truth). imu_errors: the input's
    /truth/imu_errors ({gyro_bias [rad/s], accel_bias [m/s^2]: (N, 3)}, IMU frame, the
    rows of /estimate), None without it."""
    scenario: object
    t: np.ndarray
    truth: dict
    nav: dict
    error: dict
    sigma: dict
    estimate: dict
    nees: np.ndarray
    dof: int
    aiding: tuple
    updates: dict = field(default_factory=dict)
    state_names: tuple = ()
    innovation: dict = field(default_factory=dict)
    aiding_streams: dict = field(default_factory=dict)
    prior: dict = field(default_factory=dict)
    imu_errors: dict = None

    def bias_errors(self):
        """{gyro_bias, accel_bias: (N, 3)} the bias estimates minus the dataset's true
        biases (/truth/imu_errors, the same units and frame) over the filter's 1-sigma;
        None when the input has no /truth/imu_errors."""
        if self.imu_errors is None:
            return None
        return {k: (self.estimate[k] - self.imu_errors[k]) / self.sigma[k]
                for k in ("gyro_bias", "accel_bias")}
    alignment: dict = field(default_factory=dict)

    def learned(self):
        """[(state, axis)] of the sensor error states whose 1-sigma fell below half their
        prior by the end: the states the run made observable (axis: x, y, z, or the term
        of a matrix, e.g. xy)."""
        return [(k, AXES[len(s0)][i]) for k, s0 in self.prior.items()
                for i in range(len(s0)) if self.sigma[k][-1, i] < 0.5 * s0[i]]


def _stored_filter_block(path):
    """The ``filter:`` block of the dataset's stored scenario (``FilterConfig``), or None
    (no block, or a file the reader will refuse with its own line)."""
    from ..dataset import open_dataset, stored_scenario
    try:
        h = open_dataset(path)
    except DatasetFormatError:
        return None
    try:
        return getattr(stored_scenario(h), "filter", None)
    except DatasetFormatError:
        return None
    finally:
        h.close()


def _read_dataset(path, aiding):
    """The scenario, the /truth group (None when the file has none), the aiding streams
    asked for (all in the file when ``aiding`` is None) and the open /imu group's file (a
    ``rins.io.hdf5.HDF5File``: links, storage and declared sizes checked before anything
    is read), every dataset checked against the stored scenario (float64, its rows and
    widths); DatasetFormatError on a file this filter cannot read (one line naming the
    file and the path in it). A logged trajectory comes from the dataset's stored copy."""
    from ..aiding import NOISE_ATTRS, STREAM_META
    from ..dataset import STATE_NAMES, _WIDTH, open_dataset, stored_scenario
    h = open_dataset(path)
    try:
        if not h.has("/imu"):
            raise DatasetFormatError(f"'{path}': no /imu group (the measured increments); "
                                     "write the run with `rins run --imu` or output.imu: true")
        sc = stored_scenario(h)
        n_imu = sc.n_steps + 1
        for k in ("dtheta", "dv"):
            h.dataset(f"/imu/{k}", "f8", (n_imu, 3))
        have = tuple(s for s in SENSORS if h.has(f"/aiding/{s}"))
        if aiding is None:
            aiding = have
            if not aiding:
                raise DatasetFormatError(f"'{path}': no /aiding streams to fuse; add an "
                                         "aiding block to the scenario (docs/scenario.md)")
        for s in aiding:
            if s not in SENSORS:
                raise DatasetFormatError(f"--aiding: got '{s}', expected names from "
                                         f"{', '.join(SENSORS)}")
            if s not in have:
                raise DatasetFormatError(f"'{path}': no /aiding/{s} stream (the file has: "
                                         f"{', '.join(have) or 'none'})")
        streams = {}
        for s in have:                  # every stream: those not fused are copied only
            g = f"/aiding/{s}"
            n = h.dataset(g + "/t", "f8", (None,)).shape[0]
            if n > n_imu:
                h.fail(g + "/t", f"at most one epoch per IMU sample ({n_imu}), got {n}")
            block = {"t": h.read(g + "/t", "f8", (n,))}
            for k in STREAM_META[s]:
                block[k] = h.read(f"{g}/{k}", "f8", (n, 3) if k == "v_n" else (n,))
            attrs = h.attrs(g)
            for k in NOISE_ATTRS[s]:       # the errors the stream was made with
                h.attr(g, k, "float")
            streams[s] = (block, attrs)
        n_out = sc.n_out
        truth = None                    # a record: no truth, the filter aligns itself
        if h.has("/truth"):
            truth = {"t": h.read("/truth/t", "f8", (n_out,))}
            for k in STATE_NAMES:
                truth[k] = h.read(f"/truth/{k}", "f8", (n_out,) + ((_WIDTH[k],) if k in
                                                                    _WIDTH else ()))
            if h.has("/truth/imu_errors"):      # the sensor biases that corrupted /imu
                truth["imu_errors"] = {k: h.read(f"/truth/imu_errors/{k}", "f8", (n_out, 3))
                                       for k in ("gyro_bias", "accel_bias")}
    except BaseException:
        h.close()
        raise
    return h, sc, truth, tuple(aiding), streams


# the aiding sensors' own error states, appended to the model when the sensor is fused:
# name -> (sensor, the attribute of its prior, the attribute of its random walk)
SENSOR_STATES = {"baro_bias": ("baro", "bias", "bias_drift"),
                 "odometer_scale_factor": ("odometer", "scale_factor", None)}


def _model(sc, aiding, opts):
    """The error-state model with the aiding sensors' error states appended (the baro
    bias, a random walk; the odometer scale factor, a constant): (model, n, {state name:
    index})."""
    model = ErrorStateModel.from_scenario(sc, markov=opts.markov, states=opts.states)
    extra = {}
    for name, (sensor, _, _) in SENSOR_STATES.items():
        if sensor in aiding:
            extra[name] = model.n + len(extra)
    return model, model.n + len(extra), extra


def _prior(sc, model, n, extra, streams, opts, fix_p, coarse=None):
    """The filter's initial covariance (n, n); with ``coarse`` (an aligned start) the
    velocity and position sigmas are the alignment's (at least the floors of ``opts``),
    never the truth-start's ``navigation.initial_errors``; its attitude block is then
    replaced by ``alignment.correlated_prior``."""
    if coarse is None:
        ie = sc.navigation.initial_errors
        att = np.maximum(np.asarray(opts.attitude, float), np.abs(ie.attitude))
        vel = np.maximum(opts.velocity, np.abs(ie.velocity))
        pos = np.maximum(opts.position, np.abs(ie.position))
    else:
        att = np.asarray(opts.attitude, float)
        vel = np.maximum(opts.velocity, coarse.velocity_sigma)
        pos = np.maximum(opts.position, coarse.position_sigma)
    g, a = sc.imu.gyro, sc.imu.accel
    bg = np.maximum(opts.gyro_bias, np.hypot(g.bias, g.turn_on_bias))
    ba = np.maximum(opts.accel_bias, np.hypot(a.bias, a.turn_on_bias))
    P = np.zeros((n, n))
    P[:model.n, :model.n] = model.P0(att, vel, pos, bg, ba, p=fix_p)
    if sc.navigation.vertical == "fixed":
        P[5, 5] = P[8, 8] = 0.0
    for name, sl in model.blocks:
        if name in STATES:
            P[sl, sl] = np.diag(np.maximum(_floor(opts, name), np.abs(_scenario_terms(sc, name)))
                                ** 2)
    for name, i in extra.items():
        sensor, prior, _ = SENSOR_STATES[name]
        floor = opts.baro_bias if sensor == "baro" else opts.odometer_scale_factor
        P[i, i] = max(floor, abs(float(streams[sensor][1][prior]))) ** 2
    return P


def _floor(opts, name):
    """The prior's floor of a constant block ``name`` of ``STATES``."""
    return getattr(opts, name.split("_", 1)[1] if name != "g_sensitivity" else name)


def _scenario_terms(sc, name):
    """The scenario's values of the terms of block ``name`` (the truth's, SI), in the
    block's order: scale factors (3,), misalignment pairs (6,), G_g row-major (9,)."""
    if name == "g_sensitivity":
        return np.asarray(sc.imu.gyro.g_sensitivity, float).reshape(3, 3).ravel()
    block = sc.imu.gyro if name.startswith("gyro") else sc.imu.accel
    if name.endswith("_scale_factor"):
        return np.asarray(block.scale_factor, float)
    M = np.asarray(block.misalignment, float)
    return np.array([M[r, c] for r, c in PAIRS])


def _matrices(hat):
    """(D_g, D_a, G_g): the estimated I + scale factor + misalignment of each triad and
    the g-sensitivity from the constant blocks' estimates ``hat``; None where no block
    is estimated, the scale factors alone as a (3,) vector (compensated by division)."""
    out = []
    for triad in ("gyro", "accel"):
        sf, mis = hat.get(f"{triad}_scale_factor"), hat.get(f"{triad}_misalignment")
        if mis is None:
            out.append(None if sf is None else 1.0 + sf)
            continue
        D = np.eye(3) + (np.diag(sf) if sf is not None else 0.0)
        for k, (r, c) in enumerate(PAIRS):
            D[r, c] += mis[k]
        out.append(D)
    gs = hat.get("g_sensitivity")
    out.append(None if gs is None else gs.reshape(3, 3))
    return out


def _compensate(x, D):
    """Rows ``x`` (n, 3) of measured increments through (I + D)^-1 (D from ``_matrices``)."""
    if D is None:
        return x
    if D.ndim == 1:
        x /= D
        return x
    return np.linalg.solve(D, x.T).T


class _ImuReader:
    """Rows of /imu/dtheta and /imu/dv read in blocks (the file is read once, in order)."""

    def __init__(self, h, protect):
        self.protect, self.h = protect, h
        self.th, self.dv = h.file["imu/dtheta"], h.file["imu/dv"]
        self.n = self.th.shape[0]
        self.a = self.b = 0
        self.buf_th = self.buf_dv = None

    def rows(self, k0, k1):
        """Increments of samples k0 .. k1 - 1 (copies)."""
        out_th, out_dv = np.empty((k1 - k0, 3)), np.empty((k1 - k0, 3))
        i = k0
        while i < k1:
            if not self.a <= i < self.b:
                self.a, self.b = i, min(self.n, i + READ_BLOCK)
                with self.protect():
                    sel = np.s_[self.a:self.b]
                    self.buf_th = self.h.read(self.th, sel=sel)
                    self.buf_dv = self.h.read(self.dv, sel=sel)
            j = min(k1, self.b)
            out_th[i - k0:j - k0] = self.buf_th[i - self.a:j - self.a]
            out_dv[i - k0:j - k0] = self.buf_dv[i - self.a:j - self.a]
            i = j
        return out_th, out_dv


def run_filter(path, aiding=None, options=None, progress=False, protect=None, overrides=None):
    """Filter the rins dataset at ``path`` (format 2 with /imu and /aiding); aiding: the
    stream names to fuse (default: all in the file). Returns a ``FilterResult`` at the
    dataset's output rate. Raises DatasetFormatError (one line) for a file it cannot read,
    ValueError (one line) for ``options.states`` it does not have (``parse_states``) or an
    alignment the record cannot give (``alignment.AlignmentError``: no standstill and no
    GNSS, a window longer than the run). A file without /truth needs
    ``options.alignment`` (DatasetFormatError otherwise); its result has no error, NEES.
    protect: a context-manager factory wrapped around every HDF5 call (``rins filter``
    passes its signal guard's ``protected``, so that a signal ends the run between reads).
    Without ``options`` the options and streams of the stored scenario's ``filter:`` block
    are used (``rins.config.filter``; FilterOptions() without one), with the fields of
    ``overrides`` ({name: value}, e.g. the command line's) replaced.
    """
    from contextlib import nullcontext
    from filterpy.kalman import KalmanFilter
    from threadpoolctl import threadpool_limits
    protect = protect or nullcontext
    if options is None and aiding is None:
        with protect():
            block = _stored_filter_block(path)
        if block is not None and block.aiding is not None:
            aiding = list(block.aiding)
    else:
        block = None
    opts = options or (block.filter_options() if block is not None else FilterOptions())
    opts = replace(opts, **(overrides or {}))
    opts = replace(opts, states=parse_states(opts.states))
    if opts.alignment not in alignment.MODES:
        raise ValueError(f"--align: got '{opts.alignment}', expected one of "
                         f"{', '.join(alignment.MODES)}")
    with protect():
        f, sc, truth_d, aiding, every = _read_dataset(path, aiding)
    streams = {s: every[s] for s in aiding}
    try:
        if truth_d is None and opts.alignment == "none":
            raise DatasetFormatError(
                f"'{path}': no /truth group to start the filter from; add --align (static: "
                "a standstill start with ZUPT and known position; gnss: a moving start with "
                "GNSS; auto: either) to align it from its own measurements")
        check_streams(streams, sc.dt, sc.duration, path)
    except BaseException:
        f.close()
        raise
    try:
        with threadpool_limits(1, user_api="blas"):   # small matrices: threads cost 100x
            result = _run(f, sc, truth_d, aiding, streams, opts, progress, KalmanFilter,
                          protect)
        result.aiding_streams = {s: block for s, (block, _) in every.items()}
        return result
    finally:
        with protect():
            f.close()


def _run(f, sc, truth_d, aiding, streams, opts, progress, KalmanFilter, protect):
    earth = _earth.from_scenario(sc.earth)
    dt = sc.dt
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    every = sc.output_every
    n_steps = sc.n_steps
    nav_cfg = sc.navigation
    nsub = nav_cfg.samples
    general = nav_cfg.algorithm != "previous_sample" or nav_cfg.midpoint
    family = FAMILIES["ignagni" if nav_cfg.algorithm == "ignagni" else "previous"]
    # a baro-damped channel is the free one to the filter (which fuses the baro itself)
    free = nav_cfg.vertical != "fixed"
    vertical = VERTICAL_MODES["free" if free else "fixed"]
    turntable = from_config(sc.turntable.config())

    imu = _ImuReader(f, protect)
    if imu.n != n_steps + 1:
        raise DatasetFormatError(f"/imu has {imu.n} samples, the scenario {n_steps + 1}")
    q_b_n_true = None
    coarse, k0 = None, 0
    if truth_d is not None:
        q_b_n_true = quat_from_dcm(dcm_from_euler(*truth_d["euler"].T))
    if opts.alignment == "none":
        # truth at t = 0 in the kernels' terms, then the run's own initial state
        tr0 = {"q_s_n": truth_d["q_s_n"][:1], "v_n": truth_d["v_n"][:1],
               "dlat": truth_d["lat"][:1] - ref[0], "dlon": truth_d["lon"][:1] - ref[1],
               "h": truth_d["h"][:1]}
        state = initial_state(earth, tr0, nav_cfg.initial_errors, ref)
    else:
        # from the measurements alone: the filter starts at the end of the alignment
        coarse, k0, state = alignment.start(sc, imu, streams, opts, earth, ref, turntable,
                                           nsub, free)
    th0, dv0 = imu.rows(k0, k0 + 1)
    prev = np.concatenate([th0[0], dv0[0]])
    hist = new_hist(state, th0[0], dv0[0])

    model, n, extra = _model(sc, aiding, opts)
    gyro_blocks = [s for name, s in model.blocks if name.startswith("gyro_markov")]
    accel_blocks = [s for name, s in model.blocks if name.startswith("accel_markov")]
    taus = {(s.start): proc.tau for (name, s), proc in
            zip(model.blocks, list(model.gyro_markov) + list(model.accel_markov))}
    fix_p = _point(state, ref, earth, np.zeros(3), np.eye(3))
    kf = KalmanFilter(dim_x=n, dim_z=1)
    kf.x = np.zeros((n, 1))
    S_g, S_a = _selector(n, BG, gyro_blocks), _selector(n, BA, accel_blocks)
    if coarse is None:
        kf.P = _prior(sc, model, n, extra, streams, opts, fix_p)
    else:
        # the coarse attitude's error is a linear function of the sensor errors (and the
        # noise): the prior holds that correlation, phi = K x + w
        P = _prior(sc, model, n, extra, streams, opts, fix_p, coarse)
        kf.P = alignment.correlated_prior(P, alignment.phi_map(coarse, S_g, S_a), coarse.W)
        if not free:
            kf.P[5, :] = kf.P[:, 5] = kf.P[8, :] = kf.P[:, 8] = 0.0
        coarse.sigma = np.sqrt(np.diag(kf.P)[0:3])
    Qc = np.zeros((n, n))
    eye = np.eye(n)
    Q = model.Q()
    b_g, b_a = np.zeros(3), np.zeros(3)
    markov_hat = {s.start: np.zeros(3) for s in gyro_blocks + accel_blocks}
    # the constant states' estimates (scale factors, misalignments, g-sensitivity), fed
    # back as (I + sf + M)^-1 (measured - bias [- G_g dv])
    sf_blocks = {name: sl for name, sl in model.blocks if name in STATES}
    sf_hat = {name: np.zeros(sl.stop - sl.start) for name, sl in sf_blocks.items()}
    est_sf = {name: np.zeros((sc.n_out, sl.stop - sl.start)) for name, sl in sf_blocks.items()}
    var_sf = {name: np.zeros((sc.n_out, sl.stop - sl.start)) for name, sl in sf_blocks.items()}
    # the sensor states' estimates (fed back like the IMU biases) and random walks
    sensor_hat = {name: 0.0 for name in extra}
    sensor_q = {name: float(streams[SENSOR_STATES[name][0]][1][SENSOR_STATES[name][2]]) ** 2
                if SENSOR_STATES[name][2] else 0.0 for name in extra}

    # the stops: aiding epochs, output epochs, and at most max_step apart, on update
    # boundaries of the N-sample algorithm
    def snap(k):
        return ((np.asarray(k) + nsub - 1) // nsub) * nsub
    epoch_k = {s: snap(np.rint(streams[s][0]["t"] / dt).astype(np.int64)) for s in aiding}
    step = max(nsub, int(round(opts.max_step / dt)) // nsub * nsub)
    stops = np.unique(np.concatenate([np.arange(0, n_steps + 1, every),
                                      np.arange(0, n_steps + 1, step),
                                      *epoch_k.values(), [n_steps]]))
    stops = stops[(stops > k0) & (stops <= n_steps)]
    # epochs up to the start belong to the alignment
    cursor = {s: int(np.searchsorted(epoch_k[s], k0, side="right")) for s in aiding}
    n_out = sc.n_out
    rows = np.empty((n_out, STATE_SIZE))
    sig = np.empty((n_out, n))
    est_g, est_a = np.zeros((n_out, 3)), np.zeros((n_out, 3))
    est_sensor = {name: np.zeros(n_out) for name in extra}
    var_g, var_a = np.empty((n_out, 3)), np.empty((n_out, 3))
    # the navigation states' covariance at each output row, for the NEES (648 bytes a row)
    P_nav = np.empty((n_out, 9, 9))
    # the rows up to the start (the alignment's window) hold the start and its prior
    j0 = slice(0, k0 // every + 1)
    P_nav[j0] = kf.P[:9, :9]
    rows[j0] = state
    if k0:
        # the body's start attitude over the window, the IMU turned by the table in it
        t_w = np.arange(j0.stop) * every * dt
        q_b_n0 = quat_multiply(state[0:4], quat_conj(turntable.q_s_b(np.array([k0 * dt]))[0]))
        rows[j0, 0:4] = quat_multiply(np.broadcast_to(q_b_n0, (t_w.shape[0], 4)),
                                      turntable.q_s_b(t_w))
    sig[j0] = np.sqrt(np.diag(kf.P))
    var_g[j0], var_a[j0] = np.diag(S_g @ kf.P @ S_g.T), np.diag(S_a @ kf.P @ S_a.T)
    for name, sl in sf_blocks.items():
        var_sf[name][j0] = np.diag(kf.P)[sl]
    updates = {s: 0 for s in aiding}
    # per stream: the scalar updates (t, nu, S, row of the epoch), the epochs' NIS
    innov = {s: ([], [], [], [], [], [], []) for s in aiding}
    out_buf = np.empty((1, STATE_SIZE))
    big_every = nsub * (1 << 40)          # the kernels write no rows: the state is read
    k_prev = k0
    from tqdm import tqdm
    bar = tqdm(total=n_steps - k0, unit="sample", unit_scale=True, disable=not progress,
               desc="filter", leave=False)
    for k in stops:
        # 1. mechanize samples k_prev + 1 .. k with the bias estimates removed
        th, dv = imu.rows(k_prev + 1, k + 1)
        bg_tot = b_g + sum((markov_hat[s.start] for s in gyro_blocks), np.zeros(3))
        ba_tot = b_a + sum((markov_hat[s.start] for s in accel_blocks), np.zeros(3))
        th -= bg_tot * dt
        dv -= ba_tot * dt
        if sf_hat:
            D_g, D_a, G_g = _matrices(sf_hat)
            dv = _compensate(dv, D_a)
            if G_g is not None:
                th -= dv @ G_g.T
            th = _compensate(th, D_g)
        v_before = state[4:7].copy()
        q_before = state[0:4].copy()
        if general:
            mechanize_nsample(th, dv, dt, earth, ref, vertical, state, hist, k_prev + 1,
                              big_every, out_buf, nsub, family, int(nav_cfg.midpoint))
        else:
            mechanize(th, dv, dt, earth, ref, vertical, state, prev, k_prev + 1, big_every,
                      out_buf)
        T = (k - k_prev) * dt
        # 2. the covariance over the step
        C_mid = _mid_dcm(q_before, state[0:4])
        p = _point(state, ref, earth, (state[4:7] - v_before) / T, C_mid)
        if sf_blocks:
            # the IMU's mean rate and specific force over the step, for the scale factors
            p = replace(p, omega_is_s=th.sum(axis=0) / T, f_s=dv.sum(axis=0) / T)
        F = np.zeros((n, n))
        F[:model.n, :model.n] = model.F(p)
        G = model.G(p)
        Qc[:model.n, :model.n] = G @ Q @ G.T
        for name, i in extra.items():
            Qc[i, i] = sensor_q[name]
        kf.F, kf.Q = discretize(F, eye, Qc, T)
        kf.predict()
        for s in markov_hat:
            markov_hat[s] *= np.exp(-T / taus[s])
        # 3. the measurements of this stop
        t_k = k * dt
        fix = None
        for sname in aiding:
            ks, block_cfg = epoch_k[sname], streams[sname]
            while cursor[sname] < ks.shape[0] and ks[cursor[sname]] <= k:
                i = cursor[sname]
                cursor[sname] += 1
                if fix is None:
                    fix = _fix(state, ref, earth, turntable, t_k, th, dt)
                block, cfg = block_cfg
                if sname == "baro":
                    rws = meas.baro_rows(fix, block, i, cfg, n, extra["baro_bias"],
                                         sensor_hat["baro_bias"])
                elif sname == "odometer":
                    rws = meas.odometer_rows(fix, block, i, cfg, n,
                                             extra["odometer_scale_factor"],
                                             sensor_hat["odometer_scale_factor"])
                else:
                    rws = meas.ROWS[sname](fix, block, i, cfg, n, vertical=free)
                t_i, nis = float(block["t"][i]), 0.0
                rec = innov[sname]
                for c, (z, H, r) in enumerate(rws):
                    kf.update(np.array([[z]]), R=np.array([[r]]), H=H[None, :])
                    nu, S = float(kf.y[0, 0]), float(kf.S[0, 0])
                    rec[0].append(t_i)
                    rec[1].append(nu)
                    rec[2].append(S)
                    rec[3].append(c)
                    nis += nu * nu / S
                if rws:
                    rec[4].append(t_i)
                    rec[5].append(nis)
                    rec[6].append(len(rws))
                updates[sname] += len(rws)
        # 4. feedback and reset
        x = kf.x[:, 0]
        if fix is not None and np.any(x):
            _feedback(state, hist, x, free)
            b_g += x[BG]
            b_a += x[BA]
            for s in markov_hat:
                markov_hat[s] += x[s:s + 3]
            for name, i in extra.items():
                sensor_hat[name] += x[i]
            for name, sl in sf_blocks.items():
                sf_hat[name] += x[sl]
            kf.x = np.zeros((n, 1))
        if k % every == 0:
            j = k // every
            rows[j] = state
            sig[j] = np.sqrt(np.maximum(np.diag(kf.P), 0.0))
            for name in extra:
                est_sensor[name][j] = sensor_hat[name]
            est_g[j] = b_g + sum((markov_hat[s.start] for s in gyro_blocks), np.zeros(3))
            est_a[j] = b_a + sum((markov_hat[s.start] for s in accel_blocks), np.zeros(3))
            var_g[j] = np.diag(S_g @ kf.P @ S_g.T)
            var_a[j] = np.diag(S_a @ kf.P @ S_a.T)
            for name, sl in sf_blocks.items():
                est_sf[name][j] = sf_hat[name]
                var_sf[name][j] = np.diag(kf.P)[sl]
            P_nav[j] = kf.P[:9, :9]
        bar.update(int(k - k_prev))
        k_prev = k
    bar.close()
    result = _result(sc, truth_d, q_b_n_true, rows, sig, P_nav, est_g, est_a, var_g, var_a,
                     earth, ref, aiding, updates, model, extra, est_sensor, free, turntable)
    if coarse is not None:
        result.alignment = alignment.report(coarse, result, sc, opts, k0 // every)
    for name in sf_blocks:
        result.estimate[name] = est_sf[name]
        result.sigma[name] = np.sqrt(np.maximum(var_sf[name], 0.0))
    result.prior = {k: v[0].copy() for k, v in result.sigma.items()
                    if k in ("gyro_bias", "accel_bias", *sf_blocks)}
    result.innovation = {s: {"t": np.array(r[0]), "nu": np.array(r[1]), "S": np.array(r[2]),
                             "component": np.array(r[3], dtype=float),
                             "epoch_t": np.array(r[4]), "nis": np.array(r[5]),
                             "dof": np.array(r[6], dtype=float)}
                         for s, r in innov.items()}
    return result


def _selector(n, base, blocks):
    """S (3, n) with S x = the total bias: the constant state plus each Markov state."""
    S = np.zeros((3, n))
    S[:, base] = np.eye(3)
    for s in blocks:
        S[:, s] = np.eye(3)
    return S


def _mid_dcm(q_a, q_b):
    """C_s^n at the middle of a step from its end quaternions (normalised mean: the
    turn over a step is a few degrees at most)."""
    q_b = q_b if np.dot(q_a, q_b) >= 0 else -q_b
    q = q_a + q_b
    return dcm_from_quat(q / np.linalg.norm(q))


def _point(state, ref, earth, vdot_n, C_s_n):
    """The model's ``NavPoint`` at the solution ``state``: f^n = v^n' + (2 omega_ie^n +
    omega_en^n) x v^n - g^n from the computed velocity's rate vdot_n (3,) [m/s^2]."""
    from ..core.earth import gravity, radii
    from ..theory.error_state import NavPoint
    lat, h, v = ref[0] + state[7], state[9], state[4:7].copy()
    sL = np.sin(lat)
    r_m, r_n = radii(earth, sL)
    w_ie = _earth.omega_ie_n(earth, lat)
    w_en = np.array([-v[1] / (r_m + h), v[0] / (r_n + h), v[0] * np.tan(lat) / (r_n + h)])
    f_n = vdot_n + np.cross(2 * w_ie + w_en, v) + np.array([0.0, 0.0, gravity(earth, sL, h)])
    return NavPoint(lat, h, v, f_n, C_s_n)


def _fix(state, ref, earth, turntable, t, th_last, dt):
    """The ``NavFix`` of the solution at time t: the body attitude from the computed IMU
    attitude and the commanded table attitude, the body rate from the last sample."""
    q_s_n = state[0:4]
    q_s_b = turntable.q_s_b(np.array([t]))[0]
    C_b_n = dcm_from_quat(quat_multiply(q_s_n, quat_conj(q_s_b)))
    C_s_b = dcm_from_quat(q_s_b)
    # omega_ib^b = C_s^b omega_is^s - omega_bs^b (the table's own rate, by difference)
    w_is_s = th_last[-1] / dt
    q_lo = turntable.q_s_b(np.array([t - dt]))[0]
    w_bs_s = rotvec_from_quat(quat_multiply(quat_conj(q_lo), q_s_b)) / dt
    w_ib_b = C_s_b @ (w_is_s - w_bs_s)
    lat, h, v = ref[0] + state[7], state[9], state[4:7].copy()
    w_ie_n = _earth.omega_ie_n(earth, lat)
    w_eb_b = w_ib_b - C_b_n.T @ w_ie_n
    return meas.NavFix(lat, ref[1] + state[8], h, v, C_b_n, w_eb_b, earth)


def _feedback(state, hist, x, free):
    """Correct the solution by the estimated errors x (computed minus true): the attitude
    q_s_n <- q(phi) q_s_n, v -= dv, the position -= (dL, dlam, dh); the N-sample kernel's
    history of the previous velocity and position moves with them."""
    q = quat_multiply(quat_from_rotvec_np(x[0:3]), state[0:4])
    state[0:4] = q / np.linalg.norm(q)
    dv = x[3:6].copy()
    dpos = x[6:9].copy()
    if not free:
        dv[2] = 0.0
        dpos[2] = 0.0
    state[4:7] -= dv
    state[7:10] -= dpos
    hist[6:9] -= dv
    hist[9:12] -= dpos


def _result(sc, truth_d, q_b_n_true, rows, sig, P_nav, est_g, est_a, var_g, var_a, earth,
            ref, aiding, updates, model, extra, est_sensor, free, turntable):
    """The ``FilterResult``: the solution against the dataset's truth (none without a
    /truth: no error, no NEES; the body attitude then through the commanded table
    angles), the sigmas, NEES."""
    keep = np.arange(9) if free else np.array([0, 1, 2, 3, 4, 6, 7])
    if truth_d is None:
        t = np.arange(sc.n_out) * sc.output_every * sc.dt
        alpha, beta = turntable.angles(t)
        q_s_b = turntable.q_s_b(t)
        table = {"turntable_angle": np.asarray(alpha, float) * np.ones_like(t),
                 "turntable_angles": np.stack([alpha * np.ones_like(t),
                                               beta * np.ones_like(t)], -1)}
    else:
        t = truth_d["t"]
        q_s_b = quat_multiply(quat_conj(q_b_n_true), truth_d["q_s_n"])
        table = {k: truth_d[k] for k in ("turntable_angle", "turntable_angles")}
    q_b_n = quat_multiply(rows[:, 0:4], quat_conj(q_s_b))
    nav_out = {"lat": ref[0] + rows[:, 7], "lon": ref[1] + rows[:, 8], "h": rows[:, 9],
               "v_n": rows[:, 4:7], "q_s_n": rows[:, 0:4],
               "euler": np.stack(euler_from_quat(q_b_n), -1), **table}
    error, nees = {}, None
    if truth_d is not None:
        truth = {"q_s_n": truth_d["q_s_n"], "v_n": truth_d["v_n"], "h": truth_d["h"],
                 "dlat": truth_d["lat"] - ref[0], "dlon": truth_d["lon"] - ref[1],
                 "q_b_n": q_b_n_true}
        nav = {"q_s_n": rows[:, 0:4], "v_n": rows[:, 4:7], "h": rows[:, 9],
               "dlat": rows[:, 7], "dlon": rows[:, 8], "q_b_n": q_b_n}
        error = navigation_errors(truth, nav, earth, ref[0], ref[1])
        e = np.concatenate([error["phi"], error["dv"], error["dlat"][:, None],
                            error["dlon"][:, None], error["dh"][:, None]], axis=1)
        Pk = P_nav[:, keep][:, :, keep]
        ek = e[:, keep]
        nees = np.einsum("ni,ni->n", ek, np.linalg.solve(Pk, ek[:, :, None])[:, :, 0])
    sigma = {"phi": sig[:, 0:3], "dv": sig[:, 3:6], "dlat": sig[:, 6], "dlon": sig[:, 7],
             "dh": sig[:, 8], "gyro_bias": np.sqrt(np.maximum(var_g, 0.0)),
             "accel_bias": np.sqrt(np.maximum(var_a, 0.0))}
    # the position sigmas on /error's axes, through the same radii as its north and east
    at = nav_out if truth_d is None else truth_d
    lat, h = at["lat"], at["h"]
    r_m, r_n = _earth.radii_array(earth, np.sin(lat))
    sigma["north"] = sig[:, 6] * (r_m + h)
    sigma["east"] = sig[:, 7] * (r_n + h) * np.cos(lat)
    sigma["up"] = sig[:, 8]
    names = model.names + tuple(extra)
    estimate = {"gyro_bias": est_g, "accel_bias": est_a, **est_sensor}
    for name, i in extra.items():
        sigma[name] = sig[:, i]
    truth_out = {} if truth_d is None else {k: v for k, v in truth_d.items()
                                            if k not in ("t", "imu_errors")}
    return FilterResult(sc, t, truth_out, nav_out, error,
                        sigma, estimate, nees, keep.shape[0],
                        aiding, updates, names,
                        imu_errors=None if truth_d is None else truth_d.get("imu_errors"))
