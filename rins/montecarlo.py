"""Monte Carlo of the static base in one batched kernel: ``simulate_batch(sc, seeds)``.

K trajectories of one scenario, one per seed, through ``rins.core.batch`` (structure of
arrays: the exact increments and Eq. (10)'s deterministic part computed once for all, the
noise, bias states and mechanization of every trajectory in vectorised loops), split
over ``threads`` Python threads (two by default, one per core: the kernel releases the
GIL), each on its own contiguous group of trajectories.

Scope (anything else is refused with a ``ScenarioError`` naming the key):

* the static-base fast path of ``rins.simulation.simulate``: a static vehicle, turntable
  ``none`` or ``continuous`` about z with an ideal mechanism, the previous-sample
  algorithm without mid-update Earth terms, ``output.imu`` false;
* sensor terms: Eq. (10) (bias, scale factor, misalignment), white noise (ARW, VRW),
  bias instability (``gauss_markov`` or ``flicker``), bias random walk, turn-on bias.
  Scale-factor asymmetry, g-sensitivity and quantization are refused;
* the vertical channel ``fixed`` or ``free``; no ``aiding`` block;
* at most |phi| = 1e-2 rad of rotation per sample (the mechanization's Taylor branch):
  the turntable rate times dt well inside it, checked again on every trajectory; and
  latitude errors below 0.2 rad (1270 km, the range of its latitude polynomials),
  checked on every trajectory after the run.

Noise: counter-based (``rins.core.batch``), keyed by each trajectory's seed through
``numpy.random.SeedSequence(seed, spawn_key=(BATCH_KEY,))``: trajectory j's result
depends on its seed only, not on K, the thread split or the chunk size. These streams
are not those of ``rins.sensors.SensorModel`` (xoshiro256++), so a batch trajectory is a
different draw of the same statistics as ``simulate`` with the same seed; with no
stochastic term the batch gives ``simulate``'s result (to round-off, tests/core).
"""
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .core import batch as B
from .core.strapdown import STATE_SIZE, VERTICAL_MODES
from .exceptions import ScenarioError, check_memory
from .nav.error_series import navigation_errors
from .nav.state import initial_state
from .rotations import quat_conj, quat_multiply
from .sensors import SensorModel
from .sensors.processes import gm_components
from .simulation import MAX_MEMORY, build_truth

BATCH_KEY = 100          # spawn key of the batch streams (beside SensorModel's STREAMS)
DEFAULT_CHUNK = 1 << 14  # samples per kernel call (results do not depend on it)


@dataclass
class BatchResult:
    """The errors of K trajectories at output rate (``rins.nav.error_series`` names, SI).

    seeds (K,); t (n_out,) [s]; error: name -> (K, n_out, ...) series (None unless
    ``series``); final: name -> (K, ...) errors at the last output row; peak_horizontal
    (K,) [m] the largest horizontal error of each trajectory over the output rows;
    max_rotation (K,) [rad] the largest rotation of one update; final_state (K,
    STATE_SIZE) the computed state after the last sample (``rins.nav.state`` layout);
    timing: seconds (setup, full_rate: the full-rate loop's wall time, full_rate_cpu: its
    CPU time over all threads, errors: the output-rate post-processing)."""
    seeds: np.ndarray
    t: np.ndarray
    error: dict
    final: dict
    peak_horizontal: np.ndarray
    max_rotation: np.ndarray
    final_state: np.ndarray
    timing: dict = field(default_factory=dict)


def streams_of(seeds):
    """(K,) uint64 stream starts of the trajectories' seeds (SeedSequence, BATCH_KEY)."""
    return np.array([np.random.SeedSequence(int(s), spawn_key=(BATCH_KEY,))
                     .generate_state(1, np.uint64)[0] for s in seeds], dtype=np.uint64)


def check_scope(sc):
    """ScenarioError unless scenario ``sc`` is in the batched kernel's scope (module doc)."""
    def refuse(key, value, expected):
        raise ScenarioError(key, value, f"{expected} (the batched Monte Carlo kernel's scope)")
    if sc.trajectory.moving:
        refuse("trajectory", "moving", "a static vehicle")
    if not sc.turntable.closed_form:
        refuse("turntable.scheme", sc.turntable.scheme,
               "none or continuous about z with an ideal mechanism")
    nav = sc.navigation
    if nav.algorithm != "previous_sample" or nav.midpoint or nav.samples != 1:
        refuse("navigation.algorithm", nav.algorithm, "previous_sample without midpoint")
    if nav.vertical not in VERTICAL_MODES:
        refuse("navigation.vertical", nav.vertical, " or ".join(VERTICAL_MODES))
    if sc.output.imu:
        refuse("output.imu", True, "false")
    if getattr(sc, "aiding", None) is not None:
        refuse("aiding", "set", "no aiding block")
    for name in ("gyro", "accel"):
        s = getattr(sc.imu, name)
        for key in ("scale_factor_asymmetry", "g_sensitivity", "quantization", "quadratic",
                    "inner_lever_arm"):
            if np.asarray(getattr(s, key)).any():
                refuse(f"imu.{name}.{key}", "set", "0")
    # the largest rotation of a sample: the table and the Earth rate, with room for the
    # sensor errors (the kernel checks every trajectory again)
    rot = (abs(sc.turntable.rate) + 7.3e-5) * sc.dt
    if rot > 0.5 * np.sqrt(B.TAYLOR_N2):
        refuse("turntable.rate", sc.turntable.rate,
               f"at most {0.5 * np.sqrt(B.TAYLOR_N2) / sc.dt:.3g} rad/s at this imu_rate")


class _Group:
    """One thread's trajectories, padded to whole tiles of ``rins.core.batch.TILE``: X
    (n_tiles, NX, TILE) as the kernel's flat rows, the output rows, work arrays."""

    def __init__(self, streams, X, rows):
        k = streams.shape[0]
        n_tiles = -(-k // B.TILE)
        kp = n_tiles * B.TILE
        self.k = k
        # the padding lanes repeat the last trajectory (and are dropped)
        pad = np.concatenate([np.arange(k), np.full(kp - k, k - 1)])
        self.kp = kp
        X = X[:, pad]
        X[B.X_S] = np.ascontiguousarray(streams[pad]).view(np.float64)
        Xt = X.reshape(B.NX, n_tiles, B.TILE).transpose(1, 0, 2)
        self.X3 = np.ascontiguousarray(Xt)
        self.X = self.X3.reshape(-1)
        self.out = np.empty((rows, STATE_SIZE, kp))
        self.th, self.dv = np.empty((B.BLOCK, 3)), np.empty((B.BLOCK, 3))
        self.mth, self.mdv = np.empty((B.BLOCK, 3)), np.empty((B.BLOCK, 3))

    def rows(self, row):
        """Row ``row`` of X for the group's trajectories (K_g,)."""
        return self.X3[:, row, :].reshape(-1)[:self.k]

    def set_rows(self, row, values):
        """Rows row .. row + len(values) - 1 of X from (r, K_g) values (the padding lanes
        repeat the last trajectory)."""
        v = np.concatenate([values, np.repeat(values[:, -1:], self.kp - self.k, axis=1)], axis=1)
        self.X3[:, row:row + v.shape[0], :] = v.reshape(v.shape[0], -1, B.TILE).transpose(1, 0, 2)


class BatchPlan:
    """The kernel's inputs for the trajectories of ``seeds`` in scenario ``sc``, split into
    ``threads`` groups, each with room for ``rows`` output rows per call; built at the
    state after sample 0 (the increments of sample 0, (-dt, 0], are the first ``prev``).

    Attributes: truth, earth, ref, vertical, state0 (the computed state at t = 0), shared
    (the kernel arguments common to all trajectories), groups."""

    def __init__(self, sc, seeds, threads=2, rows=2):
        check_scope(sc)
        self.sc, self.seeds = sc, seeds
        K = seeds.size
        self.truth, self.earth = build_truth(sc)
        imu = self.truth.closed_form
        model = SensorModel(sc.imu, sc.dt, 0)
        eps = np.array(sc.imu.gyro.bias, dtype=float)
        nabla = np.array(sc.imu.accel.bias, dtype=float)
        fl = model.flags
        self.vertical = VERTICAL_MODES[sc.navigation.vertical]
        self.ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
        self.state0 = initial_state(self.earth, self.truth.states(np.zeros(1)),
                                    sc.navigation.initial_errors, self.ref)
        streams = streams_of(seeds)
        # the one-time draws: turn-on biases and the Gauss-Markov steady-state starts
        z_on = np.empty((6, K))
        B.draw_normals(streams, np.uint64(B.ONCE), 3, z_on)
        z_gm = np.empty((6 * B.GM_MAX, K))
        B.draw_normals(streams, np.uint64(B.ONCE + 1), 3 * B.GM_MAX, z_gm)
        X = np.zeros((B.NX, K))             # rows x trajectories, split into the groups' tiles
        X[B.X_STATE:B.X_STATE + STATE_SIZE] = self.state0[:, None]
        for t, s in enumerate((sc.imu.gyro, sc.imu.accel)):
            for q in range(3):
                c = 3 * t + q
                X[B.X_BIAS + c] = s.turn_on_bias[q] * z_on[c]
                comps = gm_components(s.bias_model, s.bias_instability[q],
                                      s.bias_correlation_time[q])
                for m, (_, sigma) in enumerate(comps):
                    X[B.X_GM + 6 * m + c] = sigma * z_gm[6 * m + c]
        bounds = np.linspace(0, K, max(1, min(int(threads), K)) + 1).astype(int)
        self.groups = [_Group(streams[a:b], X[:, a:b], rows)
                       for a, b in zip(bounds[:-1], bounds[1:])]
        self.shared = (sc.dt, imu.alpha0, imu.omega_c, imu.w_b, imu.f_b, model.K_g, eps,
                       model.K_a, nabla, np.ascontiguousarray(model.P),
                       np.ascontiguousarray(fl[4:6]), np.ascontiguousarray(fl[6:8]),
                       np.ascontiguousarray(fl[2:4]))
        m0 = self.increments(0, 1)[0]
        for g, (a, b) in zip(self.groups, zip(bounds[:-1], bounds[1:])):
            g.set_rows(B.X_PREV, m0[:, a:b])

    def increments(self, k_first, n):
        """(n, 6, K) measured increments [rad, m/s, s frame] of samples k_first ..
        k_first+n-1 of every trajectory, advancing the bias states as a run does (the
        independent route of the tests: fed to ``rins.core.strapdown.mechanize``)."""
        parts = []
        for g in self.groups:
            out = np.empty((n, 6, g.kp))
            B.batch_increments(k_first, n, *self.shared, g.X, out, g.th, g.dv, g.mth, g.mdv)
            parts.append(out[:, :, :g.k])
        return np.concatenate(parts, axis=2)

    def rows(self, row):
        """Row ``row`` of the per-trajectory array (``rins.core.batch.X_*``), (K,)."""
        return np.concatenate([g.rows(row) for g in self.groups])


def simulate_batch(sc, seeds, *, threads=2, chunk_size=DEFAULT_CHUNK, series=True,
                   max_memory=MAX_MEMORY):
    """Run scenario ``sc`` once per seed in the batched kernel; a ``BatchResult``.

    seeds: a sequence of ints (one trajectory each) or an int K (seeds sc.seed ..
    sc.seed + K - 1); threads: how many threads share the trajectories (1 or 2 on this
    machine's two cores); chunk_size: samples per kernel call; series: keep every output
    row's errors (K x n_out x 15 floats) or only the final and peak ones; max_memory
    [B]: a batch whose series and chunk buffers would hold more is refused before it
    starts (``rins.exceptions.ResourceLimit``). Raises ScenarioError for a scenario
    outside the scope (module docstring).
    """
    t_start = time.perf_counter()
    check_scope(sc)
    if np.ndim(seeds) == 0:
        seeds = np.arange(int(sc.seed), int(sc.seed) + int(seeds))
    seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
    if seeds.size == 0:
        raise ValueError("simulate_batch needs at least one seed")
    K = seeds.size
    n_steps, every = sc.n_steps, sc.output_every
    m = max(1, min(int(chunk_size), n_steps))
    # the series (K x n_out x 15) and, per trajectory, four (m, 3) increment buffers
    check_memory("simulate_batch", K * ((sc.n_out if series else 2) * 15 * 8 + m * 12 * 8),
                 max_memory, "fewer seeds, series=False, a shorter chunk_size or duration, "
                 "or raise max_memory")
    plan = BatchPlan(sc, seeds, threads, m // every + 2)
    earth, ref, vertical, shared = plan.earth, plan.ref, plan.vertical, plan.shared
    post = _Errors(sc, plan.truth, earth, ref, seeds, n_steps // every + 1, series)
    post.add(np.broadcast_to(plan.state0[None, :, None], (1, STATE_SIZE, K)))
    timing = {"setup": time.perf_counter() - t_start}
    t_run = time.perf_counter()
    c_run = time.process_time()

    def run(g, k, c):
        return B.batch_chunk(k, c, *shared, earth, ref, vertical, g.X, every, g.out,
                             g.th, g.dv, g.mth, g.mdv)

    groups = plan.groups
    with ThreadPoolExecutor(len(groups)) as pool:
        k = 1
        while k <= n_steps:
            c = min(m, n_steps - k + 1)
            counts = [f.result() for f in [pool.submit(run, g, k, c) for g in groups]]
            r = counts[0]
            if r:
                post.add(np.concatenate([g.out[:r, :, :g.k] for g in groups], axis=2))
            k += c
    timing["full_rate"] = time.perf_counter() - t_run - post.seconds
    # the CPU seconds of the process over the loop, less the errors' wall time (one thread)
    timing["full_rate_cpu"] = time.process_time() - c_run - post.seconds
    timing["errors"] = post.seconds
    n2 = plan.rows(B.X_N2)
    if (n2 >= B.TAYLOR_N2).any():
        j = int(np.argmax(n2))
        raise ScenarioError("turntable.rate", sc.turntable.rate,
                            f"a rotation per sample below {np.sqrt(B.TAYLOR_N2):g} rad "
                            f"(trajectory of seed {seeds[j]} reached {np.sqrt(n2[j]):.3g} rad)")
    dl = plan.rows(B.X_DL)
    if (dl > B.DLAT_MAX).any():
        j = int(np.argmax(dl))
        raise ScenarioError("imu", "errors this large",
                            f"latitude errors below {B.DLAT_MAX:g} rad, the batched kernel's "
                            f"range (trajectory of seed {seeds[j]} reached {dl[j]:.3g} rad)")
    final_state = np.stack([plan.rows(B.X_STATE + q) for q in range(STATE_SIZE)], axis=1)
    return post.result(np.sqrt(n2), final_state, timing)


class _Errors:
    """Output rows (r, STATE_SIZE, K) turned into the errors of ``navigation_errors``."""

    def __init__(self, sc, truth, earth, ref, seeds, n_out, series):
        self.truth, self.earth, self.ref, self.seeds = truth, earth, ref, seeds
        self.step = sc.output_every * sc.dt
        self.n_out, self.done, self.seconds = n_out, 0, 0.0
        K = seeds.size
        self.error = None
        self.series = series
        self.peak = np.zeros(K)
        self.last = None

    def add(self, rows):
        t0 = time.perf_counter()
        r, _, K = rows.shape
        a = self.done
        t = np.arange(a, a + r) * self.step
        tr = self.truth.states(t)
        rep = lambda v: np.repeat(v, K, axis=0)            # noqa: E731  rows x trajectories
        tr_k = {key: rep(tr[key]) for key in ("q_s_n", "v_n", "dlat", "dlon", "h", "q_b_n")}
        st = np.ascontiguousarray(rows.transpose(0, 2, 1)).reshape(r * K, STATE_SIZE)
        q = st[:, 0:4]
        nav = {"q_s_n": q, "v_n": st[:, 4:7], "dlat": st[:, 7], "dlon": st[:, 8], "h": st[:, 9],
               "q_b_n": quat_multiply(q, quat_conj(rep(tr["q_s_b_measured"])))}
        er = navigation_errors(tr_k, nav, self.earth, self.ref[0], self.ref[1])
        er = {key: v.reshape((r, K) + v.shape[1:]) for key, v in er.items()}
        if self.series:
            if self.error is None:
                self.error = {key: np.empty((K, self.n_out) + v.shape[2:]) for key, v in er.items()}
            for key, v in er.items():
                self.error[key][:, a:a + r] = np.swapaxes(v, 0, 1)
        self.peak = np.maximum(self.peak, np.abs(er["horizontal"]).max(axis=0))
        self.last = {key: v[-1].copy() for key, v in er.items()}
        self.done = a + r
        self.seconds += time.perf_counter() - t0

    def result(self, max_rotation, final_state, timing):
        if self.done != self.n_out:
            raise RuntimeError(f"the batch made {self.done} output rows, not {self.n_out}")
        t = np.arange(self.n_out) * self.step
        return BatchResult(self.seeds, t, self.error, self.last, self.peak, max_rotation,
                           final_state, timing)
