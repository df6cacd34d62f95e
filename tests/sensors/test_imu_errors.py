"""The true sensor errors of a run (``rins.sensors.imu_errors``, ``/truth/imu_errors``):
the bias that corrupted each output row's sample, read from the model's own states and
draws; every other array as without them.

Independent routes: the increment error the production path (``SensorModel.corrupt``:
``apply_errors`` then ``apply_stochastic``) made, divided by dt; the Gauss-Markov closed
form (steady sigma, autocorrelation exp(-tau/T)); the residual left over against the
closed-form white variance of ``rins.sensors.processes``.
"""
import h5py
import numpy as np
import pytest

import rins
from rins.constants import DEG_H_RAD_S, G0_M_S2
from rins.core import sensors as K
from rins.sensors import SensorModel
from rins.sensors.imu_errors import PIECE, ImuErrorTruth, attributes
from rins.sensors.processes import gauss_markov_step, gm_components
from tests.sensors.test_model import ALL, BASE, imu, increments   # every error term

# the Markov terms alone (flicker gyros, Gauss-Markov accelerometers, random walks), a
# constant and a turn-on bias, no white noise, no scale factor
MARKOV = {"gyro": {"bias_instability": "5.1 deg/h", "bias_correlation_time": "50 s",
                   "bias_random_walk": "2 deg/h/sqrt(h)", "turn_on_bias": "10 deg/h",
                   "bias": "1 deg/h"},
          "accel": {"bias_instability": "100 ug", "bias_model": "gauss_markov",
                    "bias_correlation_time": "20 s", "bias_random_walk": "10 ug/sqrt(h)",
                    "turn_on_bias": "1 mg", "bias": "50 ug"}}


def without_white(model):
    """The model with its white stream off: the measured increments then hold exactly the
    bias terms (the Markov states' residuals are drawn with the white noise)."""
    model.P[:, K.P_WHITE] = 0.0
    model.flags[2] = model.flags[3] = 0
    return model


def run(wrapper, th, dv, chunk):
    mth, mdv = np.empty_like(th), np.empty_like(dv)
    rows = []
    for a in range(0, th.shape[0], chunk):
        b = a + chunk
        rows.append(wrapper.corrupt(a, th[a:b], dv[a:b], mth[a:b], mdv[a:b]))
    return mth, mdv, np.concatenate(rows)


def test_the_wrapper_leaves_every_measured_bit_and_state_as_the_model_alone():
    th, dv = increments(5003)
    sc_imu = imu(**ALL)
    alone = SensorModel(sc_imu, 0.01, 4)
    mth, mdv = np.empty_like(th), np.empty_like(dv)
    for a in range(0, 5003, 1000):
        alone.corrupt(th[a:a + 1000], dv[a:a + 1000], mth[a:a + 1000], mdv[a:a + 1000])
    for chunk in (1, 777, 5003):
        wrapped = SensorModel(sc_imu, 0.01, 4)
        got = run(ImuErrorTruth(wrapped, 10), th, dv, chunk)
        assert np.array_equal(got[0], mth) and np.array_equal(got[1], mdv), chunk
        assert np.array_equal(wrapped.S, alone.S) and np.array_equal(wrapped.rng, alone.rng)


@pytest.mark.parametrize("every", [1, 7])
def test_the_biases_are_the_increment_error_of_their_sample_over_dt(every):
    # zero true increments: the measured increment is the errors alone, no rounding
    # against a large input
    n, dt = 3 * PIECE + 11, 0.01
    th, dv = np.zeros((n, 3)), np.zeros((n, 3))
    model = without_white(SensorModel(imu(**MARKOV), dt, 3))
    mth, mdv, rows = run(ImuErrorTruth(model, every), th, dv, 5000)
    at = np.arange(0, n, every)
    err = np.concatenate([mth[at], mdv[at]], axis=1) / dt
    assert rows.shape == (at.shape[0], 6)
    # 1e-12 of each column's size: a row where the terms cancel (the bias crossing zero)
    # keeps the rounding of the terms, not of their sum
    np.testing.assert_allclose(rows, err, rtol=1e-12, atol=1e-12 * np.abs(err).max())
    assert np.max(np.abs(rows - err) / np.abs(err).max(axis=0)) < 1e-14
    # the rows move: the Markov states are in them, not only the constant part
    assert np.all(np.ptp(rows, axis=0) > 0)


def test_with_white_noise_the_rest_is_the_white_part_alone():
    """With the white stream on, increment error / dt minus the stored bias has the
    closed-form white variance (ARW^2 h + the states' residuals, rins.sensors.processes)
    and does not follow the stored bias."""
    n, dt = 200_000, 0.01
    spec = {"gyro": dict(MARKOV["gyro"], arw="0.05 deg/sqrt(h)"),
            "accel": dict(MARKOV["accel"], vrw="0.02 m/s/sqrt(h)")}
    sc_imu = imu(**spec)
    th, dv = np.zeros((n, 3)), np.zeros((n, 3))
    mth, mdv, rows = run(ImuErrorTruth(SensorModel(sc_imu, dt, 5), 1), th, dv, 65536)
    rest = np.concatenate([mth, mdv], axis=1) - rows * dt
    for c, s in enumerate((sc_imu.gyro, sc_imu.accel)):
        var = s.noise[0] ** 2 * dt + s.bias_random_walk[0] ** 2 * dt ** 3 / 12.0
        for T, sigma in gm_components(s.bias_model, s.bias_instability[0],
                                      s.bias_correlation_time[0]):
            var += gauss_markov_step(dt, T, sigma)[4]
        got = np.std(rest[:, 3 * c:3 * c + 3], axis=0)
        np.testing.assert_allclose(got, np.sqrt(var), rtol=0.01)
        for j in range(3):
            r = np.corrcoef(rest[:, 3 * c + j], rows[:, 3 * c + j])[0, 1]
            assert abs(r) < 0.01, (c, j, r)


def test_gauss_markov_truth_has_the_closed_form_statistics():
    dt, T, every, n = 0.01, 1.0, 10, 400_000
    spec = {"accel": {"bias_instability": "100 ug", "bias_model": "gauss_markov",
                      "bias_correlation_time": f"{T} s"}}
    sc_imu = imu(**spec)
    sigma = gm_components("gauss_markov", sc_imu.accel.bias_instability[0], T)[0][1]
    th, dv = np.zeros((n, 3)), np.zeros((n, 3))
    rows = run(ImuErrorTruth(SensorModel(sc_imu, dt, 11), every), th, dv, 65536)[2][:, 3:]
    np.testing.assert_allclose(np.std(rows, axis=0), sigma, rtol=0.1)
    lag = np.mean([np.corrcoef(rows[:-1, j], rows[1:, j])[0, 1] for j in range(3)])
    assert abs(lag - np.exp(-every * dt / T)) < 0.01, lag


def test_the_biases_do_not_depend_on_the_chunk_size():
    th, dv = increments(5003)
    sc_imu = imu(**ALL)
    ref = run(ImuErrorTruth(SensorModel(sc_imu, 0.01, 4), 7), th, dv, 5003)[2]
    for chunk in (1, 3, 777, 4097):
        got = run(ImuErrorTruth(SensorModel(sc_imu, 0.01, 4), 7), th, dv, chunk)[2]
        assert np.array_equal(got, ref), chunk


def test_a_constant_bias_is_the_model_s_constant_and_turn_on():
    sc_imu = imu(gyro={"bias": "1 deg/h", "turn_on_bias": "10 deg/h"},
                 accel={"bias": "20 ug", "turn_on_bias": "1 mg", "scale_factor": "100 ppm"})
    model = SensorModel(sc_imu, 0.01, 2)
    th, dv = increments(50)
    rows = run(ImuErrorTruth(model, 5), th, dv, 13)[2]
    on = model.turn_on
    assert np.all(on["gyro"] != 0) and np.all(on["accel"] != 0)
    assert np.array_equal(rows[:, :3], np.broadcast_to(1.0 * DEG_H_RAD_S + on["gyro"], (10, 3)))
    assert np.array_equal(rows[:, 3:], np.broadcast_to(20e-6 * G0_M_S2 + on["accel"], (10, 3)))
    a = attributes(sc_imu, model)
    assert a["accel_scale_factor"][1] == "1"
    np.testing.assert_allclose(a["accel_scale_factor"][0], 100e-6)
    assert np.array_equal(a["gyro_turn_on_bias"][0], on["gyro"])


# ---------------------------------------------------------------- through a run

RUN = """\
name: imu-errors
duration: 2 min
imu_rate: 100 Hz
site: {latitude: 30 deg, longitude: 108 deg, height: 0 m}
turntable: {scheme: continuous, rate: 5 deg/s}
imu:
  gyro: {bias: 0.5 deg/h, turn_on_bias: 10 deg/h}
  accel: {bias: 50 ug, turn_on_bias: 1 mg}
output: {rate: 2 Hz, imu: true}
seed: 3
"""


def _rows_error(path):
    """(stored biases (N, 6), increment error over dt at the output rows (N, 6))."""
    with h5py.File(path, "r") as f:
        every = round((f["truth/t"][1] - f["truth/t"][0]) / (f["imu/t"][1] - f["imu/t"][0]))
        dt = f["imu/t"][1] - f["imu/t"][0]
        stored = np.concatenate([f["truth/imu_errors/gyro_bias"][()],
                                 f["truth/imu_errors/accel_bias"][()]], axis=1)
        at = np.arange(stored.shape[0]) * every
        err = np.concatenate([f["imu/dtheta"][()][at] - f["imu/dtheta_true"][()][at],
                              f["imu/dv"][()][at] - f["imu/dv_true"][()][at]], axis=1)
        assert np.allclose(f["imu/t"][()][at], f["truth/t"][()], rtol=0, atol=1e-9)
    return stored, err / dt, dt


def test_run_static_noise_free_turn_on_bias_equals_the_increment_error(tmp_path, run_cli):
    """Acceptance: on a static noise-free run with turn-on bias and no scale factor,
    /truth/imu_errors = (dtheta - dtheta_true) / dt at every output row to 1e-12."""
    (tmp_path / "s.yaml").write_text(RUN)
    p = run_cli("run", "s.yaml", "-o", "d.h5", "-q")
    assert p.returncode == 0, p.stderr
    stored, err, dt = _rows_error(tmp_path / "d.h5")
    assert dt == pytest.approx(0.01)
    assert stored.shape == (241, 6)
    np.testing.assert_allclose(stored, err, rtol=1e-12, atol=0)
    with h5py.File(tmp_path / "d.h5", "r") as f:
        g = f["truth/imu_errors"]
        assert g.attrs["gyro_turn_on_bias_units"] == "rad/s"
        assert np.array_equal(g.attrs["gyro_turn_on_bias"] + 0.5 * DEG_H_RAD_S, stored[0, :3])
        assert g["gyro_bias"].attrs["units"] == "rad/s"
        assert g["gyro_bias"].dims[0][0].name == "/truth/t"


def test_run_gauss_markov_without_white_noise_stores_the_state_that_corrupted_the_sample(
        monkeypatch):
    """Acceptance: with Gauss-Markov (and flicker, random-walk) states and the white stream
    off (their residuals are drawn in it), the stored bias of each output row is the
    increment error of that row's sample over dt, through ``simulate`` (chunks, the
    threaded stages)."""
    import rins.simulation as S

    class NoWhite(SensorModel):
        def __init__(self, *a):
            super().__init__(*a)
            without_white(self)

    monkeypatch.setattr(S, "SensorModel", NoWhite)
    sc = rins.parse_scenario(RUN.replace(
        "  gyro: {bias: 0.5 deg/h, turn_on_bias: 10 deg/h}\n"
        "  accel: {bias: 50 ug, turn_on_bias: 1 mg}\n",
        "  gyro: {bias_instability: 5 deg/h, bias_correlation_time: 30 s, turn_on_bias: 10 deg/h,"
        " bias_random_walk: 2 deg/h/sqrt(h)}\n"
        "  accel: {bias_instability: 200 ug, bias_model: gauss_markov, "
        "bias_correlation_time: 20 s, turn_on_bias: 1 mg}\n"))
    got = {}

    def imu_sink(k, th, dv, mth, mdv):
        for name, a in zip(("th", "dv", "mth", "mdv"), (th, dv, mth, mdv)):
            got.setdefault(name, []).append(a.copy())

    r = S.simulate(sc, chunk_size=3000, imu_sink=imu_sink)
    inc = {k: np.concatenate(v) for k, v in got.items()}
    at = np.arange(sc.n_out) * sc.output_every
    err = np.concatenate([inc["mth"][at] - inc["th"][at], inc["mdv"][at] - inc["dv"][at]],
                         axis=1) / sc.dt
    stored = np.concatenate([r.imu_errors["gyro_bias"], r.imu_errors["accel_bias"]], axis=1)
    assert np.all(np.ptp(stored, axis=0) > 0)
    # the rows' increments are ~1e3 times the bias terms (5 deg/s table, gravity): the
    # subtraction loses up to ~10 bits of the error, not more
    np.testing.assert_allclose(stored, err, rtol=1e-12, atol=1e-12 * np.abs(stored).max())


def test_other_arrays_are_the_same_bits_without_the_second_pass(tmp_path, monkeypatch):
    """Every dataset but /truth/imu_errors is the same bits as from a run whose sensor
    errors are made by ``SensorModel.corrupt`` alone (no copy of the states, no second
    pass of the Markov kernel): the errors' truth is read, never drawn."""
    import rins.simulation as S
    from rins.dataset import DatasetWriter
    sc = rins.parse_scenario(RUN.replace("seed: 3", "seed: 4").replace(
        "  gyro: {bias: 0.5 deg/h, turn_on_bias: 10 deg/h}\n", "").replace(
        "  accel: {bias: 50 ug, turn_on_bias: 1 mg}\n", "").replace(
        "imu:\n", "imu: {preset: tactical_mems}\n"))
    with DatasetWriter(tmp_path / "with.h5", sc, imu=True) as w:
        S.simulate(sc, sink=w.sink, imu_sink=w.imu_sink)

    class Plain:
        def __init__(self, model, every):
            self.model, self.every = model, every

        def corrupt(self, k, th, dv, mth, mdv, out=None):
            self.model.corrupt(th, dv, mth, mdv)
            return np.zeros((len(range((-k) % self.every, th.shape[0], self.every)), 6))

    monkeypatch.setattr(S, "ImuErrorTruth", Plain)
    with DatasetWriter(tmp_path / "plain.h5", sc, imu=True) as w:
        S.simulate(sc, sink=w.sink, imu_sink=w.imu_sink)
    n = 0
    with h5py.File(tmp_path / "with.h5", "r") as a, h5py.File(tmp_path / "plain.h5", "r") as b:
        for g in ("truth", "nav", "error", "imu"):
            for k in a[g]:
                if isinstance(a[g][k], h5py.Dataset) and a[g][k].dtype.kind == "f":
                    assert a[g][k][()].tobytes() == b[g][k][()].tobytes(), f"/{g}/{k}"
                    n += 1
        assert np.ptp(a["truth/imu_errors/gyro_bias"][()], axis=0).min() > 0
    assert n >= 30
