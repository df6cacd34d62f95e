"""``SensorModel``: the IMU's errors set up for the kernels, and its random streams.

Per triad (docs/sensors.md has every equation, its discrete form and its Allan line)::

    dtheta_meas = Q[ (I + dK + dG) dtheta + (A/2) |dtheta| + G_g dv + (eps + b_on) dt
                     + int (b_GM + b_RW) dt + white ]

(accelerometers alike with dv, nabla, no G_g, and with the quadratic term K2 dv^2/dt and
the inner lever arms' terms of ``accel_calibration_terms``), Q the quantizer with carried
residual.
The deterministic part is ``rins.core.sensors.apply_errors`` (unchanged from Eq. (10)),
the rest ``apply_stochastic``.

Random streams: one per error source and axis (and Gauss-Markov component), seeded by
``numpy.random.SeedSequence(seed, spawn_key=(STREAMS[name], axis, ...))`` -- a child as
``SeedSequence(seed).spawn`` makes them, but keyed by the source's fixed number rather
than by its position, so adding a source never changes the draws of another. The
turn-on biases are drawn once at set-up; the Gauss-Markov states start from their steady
distribution (a stream of their own, drawn once).
"""
import numpy as np

from ..core import sensors as K
from ..core.random import fill_normal
from .processes import gauss_markov_step, gm_components, random_walk_step

# source -> spawn key (append only: a renumbering would change every run's draws).
# The kernel's stream rows (rins.core.sensors.RNG_*) are per channel and component.
STREAMS = {"gyro.white": 0, "accel.white": 1,
           "gyro.bias_instability": 2, "accel.bias_instability": 3,
           "gyro.bias_random_walk": 4, "accel.bias_random_walk": 5,
           "gyro.turn_on_bias": 6, "accel.turn_on_bias": 7}


def stream_state(seed, name, *sub):
    """(1, 4) uint64 xoshiro256++ state of source ``name``'s stream (``sub``: the channel,
    the component) for ``seed``."""
    ss = np.random.SeedSequence(int(seed), spawn_key=(STREAMS[name],) + tuple(sub))
    state = ss.generate_state(4, np.uint64).reshape(1, 4)
    if not state.any():                      # the one state xoshiro cannot leave
        state[0, 0] = 1
    return np.ascontiguousarray(state)


def _draw(seed, name, n, *sub):
    """n normals of a stream used once (turn-on biases, initial Gauss-Markov states)."""
    out = np.empty(n)
    fill_normal(stream_state(seed, name, *sub), 0, out)
    return out


_INIT = 1000                               # sub-key of the initial-state draws


class SensorModel:
    """Deterministic and stochastic errors of one IMU (a scenario's ``imu`` block).

    ``imu`` has ``gyro`` and ``accel`` (``rins.config.records.SensorErrors``, SI);
    ``dt`` the sample interval [s]; ``seed`` an int. Attributes for the kernels: K_g, eps,
    K_a, nabla (Eq. (10); eps and nabla include the turn-on draws), and P, S, G, rng,
    flags of ``rins.core.sensors.apply_stochastic``; ``is_ideal`` (no error at all) and
    ``stochastic`` (apply_stochastic has work).
    """

    def __init__(self, imu, dt, seed):
        self.dt = h = float(dt)
        g, a = imu.gyro, imu.accel
        self.K_g = np.eye(3) + np.diag(g.scale_factor) + np.asarray(g.misalignment)
        self.K_a = np.eye(3) + np.diag(a.scale_factor) + np.asarray(a.misalignment)
        self.eps = np.array(g.bias, dtype=float)
        self.nabla = np.array(a.bias, dtype=float)
        self.turn_on = {}
        for name, s, bias in (("gyro", g, self.eps), ("accel", a, self.nabla)):
            sig = np.asarray(s.turn_on_bias, dtype=float)
            if sig.any():
                self.turn_on[name] = sig * _draw(seed, f"{name}.turn_on_bias", 3)
                bias += self.turn_on[name]
            else:
                self.turn_on[name] = np.zeros(3)

        comps = [[gm_components(s.bias_model, s.bias_instability[j], s.bias_correlation_time[j])
                  for j in range(3)] for s in (g, a)]
        n_gm = [max(len(c) for c in triad) for triad in comps]
        m = max(n_gm)
        self.P = np.zeros((6, K.P_SIZE + 4 * m))
        self.S = np.zeros((6, K.S_SIZE + m))
        # rows: K.RNG_WHITE + c, K.RNG_RW + c, K.RNG_GM + K.GM_MAX c + m; column 5 counts
        # the used quarters of the word in column 4 (4: none left)
        self.rng = np.zeros((K.RNG_ROWS, 6), dtype=np.uint64)
        self.rng[:, 5] = 4
        for c in range(6):
            sensor = "gyro" if c < 3 else "accel"
            self.rng[K.RNG_WHITE + c, :4] = stream_state(seed, f"{sensor}.white", c % 3)[0]
            self.rng[K.RNG_RW + c, :4] = stream_state(seed, f"{sensor}.bias_random_walk",
                                                      c % 3)[0]
            for k in range(K.GM_MAX):
                self.rng[K.RNG_GM + K.GM_MAX * c + k, :4] = stream_state(
                    seed, f"{sensor}.bias_instability", c % 3, k)[0]
        self.G = np.ascontiguousarray(g.g_sensitivity, dtype=float)
        white = [False, False]
        rw = [False, False]
        for t, s in enumerate((g, a)):
            for j in range(3):
                c = 3 * t + j
                self.P[c, K.P_ASYM] = 0.5 * s.scale_factor_asymmetry[j]
                self.P[c, K.P_QUANT] = s.quantization[j]
                var_white = s.noise[j] ** 2 * h
                if s.bias_random_walk.any():
                    rw[t] = True
                    sw, ca, cc, vr = random_walk_step(h, s.bias_random_walk[j])
                    self.P[c, K.P_RW_SW], self.P[c, K.P_RW_A], self.P[c, K.P_RW_C] = sw, ca, cc
                    var_white += vr
                for k, (T, sigma) in enumerate(comps[t][j]):
                    phi, sw, ca, cc, vr = gauss_markov_step(h, T, sigma)
                    self.P[c, K.P_SIZE + 4 * k:K.P_SIZE + 4 * k + 4] = phi, sw, ca, cc
                    var_white += vr
                self.P[c, K.P_WHITE] = np.sqrt(var_white)
            white[t] = bool(self.P[3 * t:3 * t + 3, K.P_WHITE].any())
            if n_gm[t]:
                # the steady-state start b(-dt) ~ N(0, sigma^2)
                name = ("gyro", "accel")[t] + ".bias_instability"
                for j in range(3):
                    z = _draw(seed, name, K.GM_MAX, j, _INIT)
                    for k, (_, sigma) in enumerate(comps[t][j]):
                        self.S[3 * t + j, K.S_SIZE + k] = sigma * z[k]
        self.flags = np.array([
            bool(g.scale_factor_asymmetry.any() or a.scale_factor_asymmetry.any()),
            bool(self.G.any()), white[0], white[1], n_gm[0], n_gm[1], rw[0], rw[1],
            bool(self.P[:, K.P_QUANT].any())], dtype=np.int64)
        self.stochastic = bool(self.flags.any())
        # the accelerometers' quadratic term and inner lever arms (core.sensors.
        # accel_calibration_terms), with the previous sample's rate as their state
        self.K2 = np.array(getattr(a, "quadratic", np.zeros(3)), dtype=float)
        self.R_acc = np.ascontiguousarray(getattr(a, "inner_lever_arm", np.zeros((3, 3))),
                                          dtype=float)
        self.w_prev = np.zeros(4)
        self.calibration_terms = bool(self.K2.any() or self.R_acc.any())
        self.is_ideal = (np.array_equal(self.K_g, np.eye(3)) and np.array_equal(self.K_a, np.eye(3))
                         and not self.eps.any() and not self.nabla.any() and not self.stochastic
                         and not self.calibration_terms)

    def corrupt(self, dtheta, dv, out_dtheta, out_dv):
        """Write the measured increments of the true (n, 3) ``dtheta``, ``dv`` into the
        outputs, advancing the model's state (call in sample order)."""
        if self.is_ideal:
            out_dtheta[:] = dtheta
            out_dv[:] = dv
            return
        K.apply_errors(dtheta, dv, self.dt, self.K_g, self.eps, self.K_a, self.nabla,
                       out_dtheta, out_dv)
        if self.calibration_terms:
            K.accel_calibration_terms(dtheta, dv, self.dt, self.K2, self.R_acc, self.w_prev,
                                      out_dv)
        if self.stochastic:
            K.apply_stochastic(dtheta, dv, self.P, self.S, self.G, self.rng, self.flags,
                               out_dtheta, out_dv)
