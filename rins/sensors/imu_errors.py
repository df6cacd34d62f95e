"""The true sensor errors of a run at its output rows (``/truth/imu_errors``, docs/dataset.md).

``ImuErrorTruth`` wraps a ``SensorModel``: its ``corrupt`` corrupts a chunk exactly as
``SensorModel.corrupt`` does (the same call, the same bits) and returns, for each output
row in the chunk, the total gyro bias [rad/s] and accelerometer bias [m/s^2] in the IMU
frame s that corrupted the sample ending at that row's time:

    gyro_bias_k = eps + b_on + (int over sample k of (b_GM + b_RW) dt) / dt

(accelerometers alike with nabla). The constant and turn-on part is the model's ``eps``,
``nabla`` (the values ``apply_errors`` multiplies by dt); the Markov part (Gauss-Markov,
flicker-like components, random walk) is each sample's integral of those states, which
is the increment error they made, divided by dt. It comes from
``rins.core.sensors.bias_integrals`` run on copies of the model's states and streams
taken just before the model's own call: the same kernel on the same draws, so the
values are the ones that corrupted the increments, read and not drawn again, and the
model's states and streams (hence every other array of the run) are untouched. The
part of a state's sample integral that is independent of the states (its residual,
``rins.sensors.processes``) is drawn with the white noise and is not a bias: it is not
in these rows, as the white noise is not.

Cost: the Markov kernel a second time over every sample (the states must be followed
through every sample to know them at the output rows), in pieces of PIECE samples so
that its buffers stay small; none for an IMU whose bias is constant.

``attributes(imu, model)``: the deterministic terms (scale factors, misalignments,
g-sensitivity, asymmetry, quantization, the constant and the drawn turn-on bias) as the
group's attributes, each with its units in ``<name>_units``.
"""
import numpy as np

from ..core.sensors import bias_integrals

PIECE = 4096        # samples per call of the Markov kernel's second pass: two (PIECE, 3)
#                     buffers (192 KiB) whatever the chunk, no cost measured against one
#                     call per chunk

# the deterministic attributes of /truth/imu_errors: name -> (field of SensorErrors or of
# the model, units); "gyro_" / "accel_" prefixed
_TERMS = {
    "bias_constant": ("bias", {"gyro": "rad/s", "accel": "m/s^2"}),
    "turn_on_bias": (None, {"gyro": "rad/s", "accel": "m/s^2"}),
    "scale_factor": ("scale_factor", {"gyro": "1", "accel": "1"}),
    "misalignment": ("misalignment", {"gyro": "rad", "accel": "rad"}),
    "scale_factor_asymmetry": ("scale_factor_asymmetry", {"gyro": "1", "accel": "1"}),
    "quantization": ("quantization", {"gyro": "rad", "accel": "m/s"}),
}


def attributes(imu, model):
    """{name: (value, units)} of the deterministic terms of ``imu`` (a scenario's
    ``rins.config.records.Imu``, SI) and the turn-on bias ``model`` (its ``SensorModel``)
    drew: ``gyro_`` and ``accel_`` + bias_constant [rad/s, m/s^2] (3,), turn_on_bias (the
    drawn values) [rad/s, m/s^2] (3,), scale_factor [1] (3,), misalignment [rad] (3, 3)
    (M[i, j]: sensitivity of axis i to axis j), scale_factor_asymmetry [1] (3,),
    quantization [rad, m/s] (3,); ``gyro_g_sensitivity`` [rad/s/(m/s^2)] (3, 3);
    ``accel_quadratic`` [s^2/m] (3,) and ``accel_inner_lever_arm`` [m] (3, 3), row i the
    offset of accelerometer i (rate-dependent terms: attributes only, not in the rows)."""
    out = {}
    for sensor in ("gyro", "accel"):
        s = getattr(imu, sensor)
        for name, (key, units) in _TERMS.items():
            value = model.turn_on[sensor] if key is None else getattr(s, key)
            out[f"{sensor}_{name}"] = (np.array(value, dtype=float), units[sensor])
    out["gyro_g_sensitivity"] = (np.array(imu.gyro.g_sensitivity, dtype=float),
                                 "rad/s/(m/s^2)")
    out["accel_quadratic"] = (np.array(imu.accel.quadratic, dtype=float), "s^2/m")
    out["accel_inner_lever_arm"] = (np.array(imu.accel.inner_lever_arm, dtype=float), "m")
    return out


class ImuErrorTruth:
    """The total biases of ``model`` (a ``SensorModel``) at the output rows (samples k
    with k % every == 0) as the run corrupts its chunks in sample order."""

    def __init__(self, model, every):
        self.model, self.every = model, int(every)
        self.constant = np.concatenate([model.eps, model.nabla])     # (6,) rad/s, m/s^2
        self.markov = bool(model.stochastic and np.any(model.flags[4:8]))
        if self.markov:
            self.S = np.empty_like(model.S)
            self.rng = np.empty_like(model.rng)
            self.buf = (np.empty((PIECE, 3)), np.empty((PIECE, 3)))

    def corrupt(self, k, dtheta, dv, out_dtheta, out_dv, out=None):
        """``model.corrupt`` of samples k .. k + n - 1 (dtheta, dv (n, 3)); returns the
        (r, 6) biases of its output rows in sample order: gyro x, y, z [rad/s], then
        accelerometer x, y, z [m/s^2] (the first r rows of ``out`` when given)."""
        model = self.model
        if self.markov:
            np.copyto(self.S, model.S)
            np.copyto(self.rng, model.rng)
        model.corrupt(dtheta, dv, out_dtheta, out_dv)
        n = dtheta.shape[0]
        at = np.arange((-k) % self.every, n, self.every)   # output rows' samples, in chunk
        rows = np.empty((at.shape[0], 6)) if out is None else out[:at.shape[0]]
        rows[:] = self.constant
        if self.markov and at.shape[0]:
            g, a = self.buf
            dt = model.dt
            done = 0                        # rows filled
            # the copies are taken again before the next chunk: the samples after the
            # chunk's last output row need not be followed
            for p in range(0, at[-1] + 1, PIECE):
                m = min(PIECE, n - p)
                bias_integrals(model.P, self.S, self.rng, model.flags, g[:m], a[:m])
                j = int(np.searchsorted(at, p + m))
                sel = at[done:j] - p
                rows[done:j, :3] += g[sel] / dt
                rows[done:j, 3:] += a[sel] / dt
                done = j
        return rows
