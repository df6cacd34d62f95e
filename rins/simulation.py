"""The pipeline: scenario -> truth -> exact increments -> sensor errors -> mechanization -> errors.

``simulate`` is the one function to read to see how rins works. The full-rate
path (increments, sensor errors, mechanization) runs in numba kernels over
reused chunk buffers. The output-rate rows are turned into truth, navigation and
errors block by block as the run goes; ``simulate(sc)`` gathers them into a
``Result``, ``simulate(sc, sink=...)`` hands each block on (``rins.dataset`` writes
it) and keeps only the rows its summary needs, so that memory depends neither on
the run length nor on the output rate (the full-rate IMU data go to ``imu_sink``).
"""
import time
from dataclasses import dataclass, field

import numpy as np

from . import earth as _earth
from .aiding import streams as aiding_streams
from .exceptions import MAX_MEMORY, check_memory
from .core.strapdown import STATE_SIZE, VERTICAL_MODES, mechanize
from .core.strapdown_nsample import mechanize_nsample
from .nav.coning import FAMILIES
from .nav.error_series import navigation_errors
from .nav.state import initial_state, new_hist
from .rotations import euler_from_quat, quat_conj, quat_multiply
from .sensors import SensorModel
from .sensors.imu_errors import ImuErrorTruth, attributes as imu_error_attributes
from .stages import FullRate
from .truth.closed_form import ClosedFormTruth
from .truth.general import ChebyshevTruth
from .truth.turntable import from_config
from .truth.vehicle import MovingVehicle, StaticVehicle

DEFAULT_CHUNK = 1 << 16
# output rows per block of post-processing (and per block a sink receives: the chunk
# length of the dataset's output-rate groups, rins.dataset.CHUNK_ROWS)
POST_BLOCK = 16384


@dataclass
class OutputBlock:
    """Output rows ``start`` .. ``start + len(t) - 1`` of a run, as ``simulate`` hands them
    to a sink: t [s] and the truth, nav and error dicts of ``Result`` for these rows.
    Every block but the last has POST_BLOCK rows and starts at a multiple of it. The
    arrays are the sink's to keep (simulate does not reuse them); some are views.
    imu_errors: {"gyro_bias" [rad/s], "accel_bias" [m/s^2]} (n, 3) the total biases in the
    IMU frame that corrupted the sample ending at each row's time
    (``rins.sensors.imu_errors``), imu_error_attrs the deterministic terms ({name: (value,
    units)}); both None from a source without sensor truth (a record's navigation)."""
    start: int
    t: np.ndarray
    truth: dict
    nav: dict
    error: dict
    imu_errors: dict = None
    imu_error_attrs: dict = None


@dataclass
class Result:
    """Output-rate time series of one run.

    t [s]; truth, nav: dicts with lat, lon [rad], h [m], v_n (N, 3) [m/s ENU],
    q_s_n (N, 4), turntable_angles (N, 2) [rad] (outer, inner; the nav's are the
    true ones, its encoder readings enter through the body attitude), euler
    (N, 3) [rad] body heading/pitch/roll, turntable_angle [rad]; error: see
    ``rins.nav.error_series.navigation_errors``; timing: seconds per stage.

    rows: None when every output row is here; for a run that streamed its rows to a
    sink, the indices of the few rows kept (``rins.report`` reads them as it reads a
    whole run): the first and the last, the row of each error column's peak |.| and
    the first non-finite row of every column. n_rows: the run's number of output rows.
    aiding: {sensor: {"t": ..., value name: ...}} the aiding streams (``rins.aiding``) of a
    run without an aiding sink, else None.
    imu_errors, imu_error_attrs: as in ``OutputBlock``, for every row of a run held whole
    (None for a streamed run: its rows went to the sink).
    """
    scenario: object
    t: np.ndarray
    truth: dict
    nav: dict
    error: dict
    timing: dict = field(default_factory=dict)
    rows: np.ndarray = None
    n_rows: int = None
    aiding: dict = None
    imu_errors: dict = None
    imu_error_attrs: dict = None

    def __post_init__(self):
        if self.n_rows is None:
            self.n_rows = int(self.t.shape[0])


def build_truth(sc):
    """The truth generator (``rins.truth.Truth``) of scenario ``sc`` and the Earth parameter
    vector: the closed form where it applies (static vehicle, none/continuous about z,
    ideal mechanism), else the point rates integrated by piecewise Chebyshev
    antiderivatives (the Gauss-Legendre reference of the tests is its check)."""
    earth = _earth.from_scenario(sc.earth)
    if sc.trajectory.file:
        # imported here: the spline's scipy.interpolate costs ~0.5 s of start-up elsewhere
        from .truth.logged import LoggedVehicle
        # the log read when the scenario was parsed (a dataset's: its stored copy), not
        # the file again: what was checked is what is followed
        log = sc.trajectory.log
        if log is None:                  # a TrajectoryConfig made by hand
            from .io.trajectory_file import read_trajectory
            log = read_trajectory(sc.trajectory.file, sc.trajectory.frame,
                                  jumps=not sc.trajectory.smoothing)
        vehicle = LoggedVehicle(log, earth, margin=2.0 * sc.dt,
                                smoothing=sc.trajectory.smoothing)
    elif sc.trajectory.moving:
        vehicle = MovingVehicle(sc.trajectory.description(sc.site, sc.attitude), earth=earth,
                                t_begin=-1.0, t_end=sc.duration)
    else:
        vehicle = StaticVehicle.from_scenario(sc)
    turntable = from_config(sc.turntable.config())
    if sc.turntable.closed_form and not sc.trajectory.moving:
        alpha0, omega_c = turntable.scheme.continuous_parameters()
        return ClosedFormTruth(vehicle, alpha0, omega_c, sc.dt), earth
    return ChebyshevTruth(vehicle, turntable, sc.dt, sc.duration, seed=sc.seed), earth


#: B per output row a ``Result`` held whole costs: the mechanization's rows (10), truth,
#: nav and error series (15 + 15 + 14), the true sensor biases (6) and the
#: post-processing's temporaries
RESULT_ROW_BYTES = (10 + 44 + 6 + 20) * 8


def simulate(sc, *, chunk_size=DEFAULT_CHUNK, progress=False, imu_sink=None, read_ahead=True,
             threads=2, sink=None, aiding_sink=None, max_memory=MAX_MEMORY):
    """Run scenario ``sc`` (a ``rins.config.Scenario``) and return a ``Result``.

    chunk_size: samples per kernel call (results do not depend on it);
    progress: show a tqdm bar; imu_sink: optional callable
    ``(k_first, dtheta_true, dv_true, dtheta, dv)`` receiving every chunk of
    full-rate increments (rad, m/s, IMU frame), sample 0 covering (-dt, 0];
    read_ahead: let the general truth generator compute its next block of increments
    in a background thread while this one is navigated (same results to ~1e-17);
    threads: 1 or 2, the threads the general generator shares a block over. A run
    takes up to three threads (two, plus the read-ahead's); with one run per core
    (Monte Carlo, sweeps) pass threads=1, read_ahead=False.
    sink: optional callable receiving each ``OutputBlock`` of output rows, in order, as
    the run makes them (``rins.dataset.DatasetWriter.sink``); the ``Result`` then holds
    only the rows its summary needs (``Result.rows``), so that memory does not depend
    on the number of output rows. The rows are the same bits either way.
    max_memory: [B] a run without a sink whose ``Result`` would hold more (its output
    rows, ``RESULT_ROW_BYTES`` each) is refused before it starts (``ResourceLimit``).
    aiding_sink: optional callable ``(sensor, block)`` receiving the aiding streams of
    ``sc.aiding`` (``rins.aiding.streams``) after the run; without it they are gathered
    into ``Result.aiding``.
    """
    if sink is None:
        check_memory("simulate", sc.n_out * RESULT_ROW_BYTES, max_memory,
                     f"pass a sink (rins.dataset.DatasetWriter.sink) to stream the "
                     f"{sc.n_out} output rows to a file, lower output.rate or duration, or "
                     "raise max_memory")
    timing = {}
    t_start = time.perf_counter()
    dt = sc.dt
    n_steps, every = sc.n_steps, sc.output_every
    truth, earth = build_truth(sc)
    truth.configure(threads=threads, read_ahead=read_ahead)
    sensors = SensorModel(sc.imu, dt, sc.seed)
    # the true biases at the output rows, read from the model's own states and draws
    imu_errors = ImuErrorTruth(sensors, every)
    baro = BaroFeed(sc, truth, earth) if sc.navigation.vertical == "baro" else None
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    nav_cfg = sc.navigation
    nsub = nav_cfg.samples
    compensate = nav_cfg.lever_arm_compensation
    # navigation.compensation: the calibrated errors the navigation computer removes
    calibrated = None
    if nav_cfg.compensation is not None:
        from .calibration_compensation import Compensation
        calibrated = Compensation(nav_cfg.compensation, dt)

    truth0 = truth.states(np.zeros(1))
    state = initial_state(earth, truth0, sc.navigation.initial_errors, ref)
    n_out = n_steps // every + 1
    post = _OutputRows(sc, truth, earth, ref, n_out, sink,
                       imu_error_attrs=imu_error_attributes(sc.imu, sensors))

    m = max(nsub, min(int(chunk_size), n_steps))
    m -= m % nsub                     # updates never straddle a chunk
    loop = FullRate(m, m // every + 1, threaded=threads > 1, row_width=6)
    th, dv, mth, mdv = (a[:1] for a in loop.slots[0].arrays)
    # sample 0, (-dt, 0], only primes the two-sample algorithms
    truth.increments(0, th, dv)
    bias0 = imu_errors.corrupt(0, th, dv, mth, mdv)
    lever0 = truth.lever_arm_increments(0, 1) if compensate else None
    if lever0 is not None:
        mdv -= lever0
    if calibrated is not None:
        calibrated.apply(mth, mdv)
    if imu_sink is not None:        # as every later sample: after the compensation
        imu_sink(0, th, dv, mth, mdv)
    nav = Navigator(sc, earth, ref, state, mth[0].copy(), mdv[0].copy(), baro)
    post.reserve(loop.slots[0].out.shape[0])
    post.add(state[None], bias0)
    timing["setup"] = time.perf_counter() - t_start

    def measure(k, c, th, dv, mth, mdv, bias_rows=None):
        """The measured increments of samples k .. k + c - 1 into mth, mdv; returns the
        true biases of the chunk's output rows (``ImuErrorTruth.corrupt``)."""
        truth.increments(k, th, dv)
        bias = imu_errors.corrupt(k, th, dv, mth, mdv, bias_rows)
        if compensate:
            lever = truth.lever_arm_increments(k, c)
            if lever is not None:
                # the navigation computer removes the table-motion acceleration it
                # knows from the lever arm and the commanded table motion
                mdv -= lever
        if calibrated is not None:
            calibrated.apply(mth, mdv)
        return bias

    def output(slot):
        """A navigated chunk: its increments to the IMU sink, its rows to the post."""
        if imu_sink is not None:
            imu_sink(slot.k, *(a[:slot.c] for a in slot.arrays))
        post.add(slot.out[:slot.rows], slot.measured)
        bar.update(slot.c)

    from tqdm import tqdm
    bar = tqdm(total=n_steps, unit="sample", unit_scale=True, disable=not progress,
               desc=sc.name, leave=False)
    t_run = time.perf_counter()
    loop.run(n_steps, measure, nav.run, output)
    bar.close()

    post.finish()
    # the full-rate loop's own time, without the output blocks done within it (with
    # threads: the time the caller waited for the full-rate stages); the stages' own
    # seconds of work beside it
    timing["full_rate"] = time.perf_counter() - t_run - post.seconds - post.sink_seconds
    timing["measurement"], timing["navigation"] = loop.seconds
    timing["errors"] = post.seconds
    if sink is not None:
        timing["output"] = post.sink_seconds
    t_aid = time.perf_counter()
    # after the run: the aiding streams read only the vehicle, never the random streams
    # of the run, so the run's rows are the same bits with or without them
    gathered = {}
    for sensor, block in aiding_streams(sc, truth.vehicle, earth):
        if aiding_sink is not None:
            aiding_sink(sensor, block)
        else:
            gathered.setdefault(sensor, []).append(block)
    timing["aiding"] = time.perf_counter() - t_aid
    result = post.result(timing)
    if sc.aiding is not None and aiding_sink is None:
        result.aiding = {s: {k: np.concatenate([b[k] for b in blocks]) for k in blocks[0]}
                         for s, blocks in gathered.items()}
    return result



class Navigator:
    """The mechanization of a run over chunks of measured increments, as ``simulate``
    (and ``rins mechanize``) call it: the scenario's algorithm (previous-sample or
    N-sample kernel), its carried state (``state``, updated in place; ``prev``/``hist``
    primed by sample 0's increments dtheta0, dv0) and, with ``navigation.vertical:
    baro``, the baro loop (a ``BaroFeed``) applied at each baro epoch."""

    def __init__(self, sc, earth, ref, state, dtheta0, dv0, baro=None):
        nav = sc.navigation
        self.dt, self.earth, self.ref, self.state = sc.dt, earth, ref, state
        self.every, self.nsub = sc.output_every, nav.samples
        self.general = nav.algorithm != "previous_sample" or nav.midpoint
        self.family = FAMILIES["ignagni" if nav.algorithm == "ignagni" else "previous"]
        self.midpoint = int(nav.midpoint)
        self.baro = baro
        # the baro loop works on the free channel between its epochs
        self.vertical = VERTICAL_MODES[nav.vertical if baro is None else "free"]
        self.prev = np.concatenate([dtheta0, dv0])
        self.hist = new_hist(state, dtheta0, dv0)

    def run(self, dtheta, dv, k, out):
        """Navigate samples k .. k + n - 1 (dtheta, dv (n, 3)); the output rows go into
        ``out`` (as the kernels write them); returns their number."""
        n, r = dtheta.shape[0], 0
        baro, state = self.baro, self.state
        for a, b in (baro.pieces(k, n) if baro is not None else ((0, n),)):
            if self.general:
                r += mechanize_nsample(dtheta[a:b], dv[a:b], self.dt, self.earth, self.ref,
                                       self.vertical, state, self.hist, k + a, self.every,
                                       out[r:], self.nsub, self.family, self.midpoint)
            else:
                r += mechanize(dtheta[a:b], dv[a:b], self.dt, self.earth, self.ref,
                               self.vertical, state, self.prev, k + a, self.every, out[r:])
            if baro is not None and baro.after(k + b - 1, state, self.hist) and \
                    (k + b - 1) % self.every == 0:
                out[r - 1] = state      # the row at a baro epoch: after its feedback
        return r


class BaroFeed:
    """The baro stream of ``sc.aiding.baro`` (the same draws as its /aiding/baro) fed into
    the vertical channel's loop (``rins.nav.baro.BaroLoop``) at each baro epoch."""

    def __init__(self, sc, truth, earth):
        from .nav.baro import BaroLoop
        cfg = sc.aiding.baro
        blocks = [b for s, b in aiding_streams(sc, truth.vehicle, earth) if s == "baro"]
        self.h = np.concatenate([b["h"] for b in blocks])
        self.every = round(sc.imu_rate / cfg.rate)      # IMU samples per baro epoch
        self.loop = BaroLoop(earth, sc.site.latitude, sc.site.height,
                             sc.navigation.baro_time_constant, 1.0 / cfg.rate)

    def pieces(self, k, c):
        """(a, b) slices of the chunk of samples k .. k + c - 1 that end at baro epochs."""
        e = self.every
        cuts = list(range(e - (k % e) if k % e else 0, c, e))
        bounds = [0] + [j + 1 for j in cuts if j + 1 < c] + [c]
        return list(zip(bounds[:-1], bounds[1:]))

    def after(self, k_last, state, hist):
        """After the mechanization reached sample k_last: the loop's feedback if it is a
        baro epoch (epoch j at sample j * every, j >= 1); True if it was."""
        if k_last % self.every == 0 and k_last > 0:
            j = k_last // self.every - 1
            if j < self.h.shape[0]:
                self.loop.correct(state, self.h[j], hist)
                return True
        return False


class _OutputRows:
    """The output rows of the mechanization turned into truth, nav and errors in blocks of
    POST_BLOCK rows (the same blocks whatever the chunk size, so the same bits), each
    block gathered into the ``Result`` or handed to the sink as it is complete."""

    def __init__(self, sc, truth, earth, ref, n_out, sink, imu_error_attrs=None):
        self.truth, self.earth, self.ref = truth, earth, ref
        # the true sensor biases of each row (gyro, accel: (., 6)) when the rows' source
        # has them (``add``'s bias): a run's, not a record's
        self.imu_error_attrs = imu_error_attrs
        self.bias = None
        self.whole_bias = None
        self.sc, self.n_out, self.sink = sc, n_out, sink
        self.step = sc.output_every * sc.dt
        self.pending = None
        self.n_pending = 0
        self.done = 0                       # rows post-processed
        self.seconds = self.sink_seconds = 0.0
        self.whole = ({}, {}, {})           # truth, nav, error of a gathered Result
        self.kept = _SummaryRows() if sink is not None else None

    def reserve(self, rows_per_chunk):
        """Room for a block plus the rows one kernel call adds."""
        self.pending = np.empty((POST_BLOCK + rows_per_chunk, STATE_SIZE))
        if self.imu_error_attrs is not None:
            self.bias = np.empty((POST_BLOCK + rows_per_chunk, 6))

    def add(self, rows, bias=None):
        """The next output rows (state rows of the mechanization) and, for a run with
        sensor truth, their true biases ((r, 6): gyro [rad/s], accel [m/s^2])."""
        p = self.n_pending
        self.pending[p:p + rows.shape[0]] = rows
        if self.bias is not None:
            if bias is None or bias.shape[0] != rows.shape[0]:
                raise RuntimeError(f"{rows.shape[0]} output rows, "
                                   f"{None if bias is None else bias.shape[0]} rows of biases")
            self.bias[p:p + rows.shape[0]] = bias
        self.n_pending = p + rows.shape[0]
        while self.n_pending >= POST_BLOCK:
            self._block(POST_BLOCK)

    def finish(self):
        while self.n_pending:
            self._block(min(self.n_pending, POST_BLOCK))
        if self.done != self.n_out:
            raise RuntimeError(f"the run made {self.done} output rows, not {self.n_out}")

    def _block(self, n):
        t0 = time.perf_counter()
        a = self.done
        # a copy: the block's arrays (views of it among them) outlive the pending buffer
        rows = self.pending[:n].copy() if self.sink is not None else self.pending[:n]
        t = np.arange(a, a + n) * self.step
        ref, truth = self.ref, self.truth
        tr = truth.states(t)
        tr["euler"] = np.stack(euler_from_quat(tr["q_b_n"]), -1)
        nv = _nav_from_rows(rows, ref, tr)
        er = navigation_errors(tr, nv, self.earth, ref[0], ref[1],
                               euler=(tr["euler"], nv["euler"]))
        for d in (tr, nv):
            # served the errors and Euler angles; not stored (memory at 60 h)
            for key in ("q_b_n", "q_s_b_measured", "dlat", "dlon"):
                del d[key]
        imu = None
        if self.bias is not None:
            imu = {"gyro_bias": self.bias[:n, :3].copy(), "accel_bias": self.bias[:n, 3:].copy()}
        if self.sink is None:
            s = slice(a, a + n)
            for whole, part in zip(self.whole, (tr, nv, er)):
                for key, val in part.items():
                    if key not in whole:
                        whole[key] = np.empty((self.n_out,) + val.shape[1:])
                    whole[key][s] = val
            if imu is not None:
                if self.whole_bias is None:
                    self.whole_bias = {k: np.empty((self.n_out, 3)) for k in imu}
                for key, val in imu.items():
                    self.whole_bias[key][s] = val
        rest = self.n_pending - n
        self.pending[:rest] = self.pending[n:n + rest]
        if self.bias is not None:
            self.bias[:rest] = self.bias[n:n + rest]
        self.n_pending = rest
        self.done = a + n
        if self.sink is not None:
            for d in (tr, nv):
                d["turntable_angle"] = d["turntable_angles"][:, 0]
            block = OutputBlock(a, t, tr, nv, er, imu,
                                None if imu is None else self.imu_error_attrs)
            self.kept.add(block)
            t1 = time.perf_counter()
            self.seconds += t1 - t0
            self.sink(block)
            self.sink_seconds += time.perf_counter() - t1
        else:
            self.seconds += time.perf_counter() - t0

    def result(self, timing):
        if self.sink is not None:
            k = self.kept
            return Result(self.sc, k.t, k.groups["truth"], k.groups["nav"], k.groups["error"],
                          timing, rows=k.rows, n_rows=self.n_out)
        truth_d, nav, error = self.whole
        for d in (truth_d, nav):
            d["turntable_angle"] = d["turntable_angles"][:, 0]
        t = np.arange(self.n_out) * self.step
        return Result(self.sc, t, truth_d, nav, error, timing, imu_errors=self.whole_bias,
                      imu_error_attrs=None if self.whole_bias is None else
                      self.imu_error_attrs)


class _SummaryRows:
    """The rows of a streamed run that ``rins.report`` reads: the first and the last, the
    row of each error column's peak |.| and the first non-finite row of each column of
    every series. Reduced block by block in row order (ties keep the earlier row, as
    argmax on the whole run), so the summary and the checks on them give what they give
    on the whole run."""

    GROUPS = ("truth", "nav", "error")

    def __init__(self):
        self.rows = self.t = self.groups = None

    def add(self, block):
        groups = {"truth": block.truth, "nav": block.nav, "error": block.error}
        pick = _rows_of_interest(groups, block.t.shape[0])
        rows, t = block.start + pick, block.t[pick]
        cand = {g: {k: v[pick] for k, v in d.items()} for g, d in groups.items()}
        if self.rows is not None:
            rows, t = np.concatenate([self.rows, rows]), np.concatenate([self.t, t])
            cand = {g: {k: np.concatenate([self.groups[g][k], v]) for k, v in d.items()}
                    for g, d in cand.items()}
            pick = _rows_of_interest(cand, rows.shape[0])
            rows, t = rows[pick], t[pick]
            cand = {g: {k: v[pick] for k, v in d.items()} for g, d in cand.items()}
        self.rows, self.t, self.groups = rows, t, cand


def _rows_of_interest(groups, n):
    """Sorted row indices (of n) a summary needs, see ``_SummaryRows``."""
    rows = [np.array([0, n - 1])]
    for gname, d in groups.items():
        for val in d.values():
            v = val.reshape(n, -1)
            if gname == "error":
                rows.append(np.argmax(np.abs(v), axis=0))
            bad = ~np.isfinite(v)
            if bad.any():
                rows.append(np.argmax(bad, axis=0)[bad.any(axis=0)])
    return np.unique(np.concatenate(rows))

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
