"""rins.sensors.allan: the estimator against allantools, and fits of simulated records."""
import math

import allantools
import numpy as np
import pytest

import rins
from rins.sensors import allan


def test_overlapping_adev_matches_allantools():
    x = np.cumsum(np.random.default_rng(0).standard_normal(20000)) * 1e-3
    ms = [1, 2, 5, 10, 50, 200, 1000]
    ours = allan.overlapping_adev(x, 0.01, ms)
    taus, ref, _, _ = allantools.oadev(x, rate=100.0, data_type="phase",
                                       taus=np.array(ms) * 0.01)
    np.testing.assert_allclose(ours, ref, rtol=1e-10)


def _scenario(rate, gyro, accel=""):
    return rins.parse_scenario(f"name: a\nduration: 1 h\nimu_rate: {rate} Hz\n"
                               f"imu:\n  gyro: {{{gyro}}}\n  accel: {{{accel}}}\nseed: 3\n")


@pytest.mark.parametrize("rate", [100, 400])
def test_white_noise_fits_its_density_at_both_rates(rate):
    sc = _scenario(rate, "arw: 0.26 deg/sqrt(h)", "vrw: 0.029 m/s/sqrt(h)")
    res = allan.allan(sc, 1800.0)
    for a, f in enumerate(allan.fit(res)):
        assert f["white"] / res["requested"][a]["white"] == pytest.approx(1, abs=0.03)
        assert f["adev_1s"] / res["requested"][a]["white"] == pytest.approx(1, abs=0.03)


def test_flicker_floor_random_walk_and_quantization():
    sc = _scenario(100, "bias_instability: 5 deg/h, bias_correlation_time: 5 s",
                   "bias_random_walk: 100 ug/sqrt(h)")
    res = allan.allan(sc, 4 * 3600.0)
    fits = allan.fit(res)
    for a in range(3):
        assert fits[a]["bias_fit"] / res["requested"][a]["bias"] == pytest.approx(1, abs=0.1)
        assert fits[3 + a]["rw"] / res["requested"][3 + a]["rw"] == pytest.approx(1, abs=0.1)
    # quantization with a white dither of half an LSB per sample
    q = 1e-6
    sc = _scenario(100, f"quantization: {q} rad, arw: {0.5 * q * 10} rad/sqrt(s)")
    res = allan.allan(sc, 600.0)
    for f in allan.fit(res)[:3]:
        assert f["q"] / q == pytest.approx(1, abs=0.1)


def test_report_and_plot(tmp_path):
    sc = _scenario(100, "arw: 0.1 deg/sqrt(h), bias_instability: 1 deg/h, bias_correlation_time: 10 s")
    res = allan.allan(sc, 600.0)
    rep = allan.report(res)
    assert set(rep["axes"]) == set(allan.AXES)
    assert rep["axes"]["gyro x"]["white"]["asked"] == pytest.approx(0.1)
    assert "bias instability" in allan.format_report(rep)
    allan.plot(res, tmp_path / "a.png")
    assert (tmp_path / "a.png").stat().st_size > 1000


# ------------------------------------------------ whole record, intervals, uncertainties

def _source(y, dt):
    """A Source of the (n, 6) increments y."""
    def read(c, out):
        out[:] = y[:, c]
    return allan.Source(y.shape[0], dt, read)


def test_every_tau_on_the_whole_record_matches_allantools():
    # 1.3 M samples (beyond the 2^20 samples the estimator once kept at full rate), a
    # large constant on top (gravity-like: cancelled digits if the phase kept it) and a
    # random walk: allantools' oadev on the same rates at the same taus
    rng = np.random.default_rng(7)
    n, dt = 1_300_000, 0.01
    w = rng.standard_normal((n, 6)) * 1e-4
    y = w + np.cumsum(rng.standard_normal((n, 6)), axis=0) * 1e-8 + 0.098
    res = allan.analyse(_source(y, dt))
    assert res["tau"][0] == dt and res["tau"][-1] >= 0.99 * (n + 1) // 4 * dt
    for c in (0, 5):
        r = (y[:, c] - y[:, c].mean()) / dt
        taus, ref, _, _ = allantools.oadev(r, rate=1 / dt, data_type="freq", taus=res["tau"])
        np.testing.assert_allclose(taus, res["tau"], rtol=1e-12)
        np.testing.assert_allclose(res["adev"][:, c], ref, rtol=1e-9, atol=0)


@pytest.mark.parametrize("model", ["flicker", "flicker_wide", "gauss_markov"])
def test_bias_models_allan_signature_is_their_closed_form(model):
    # the model alone on six channels (fixed seed) against processes.avar_bias_instability:
    # the channel-mean Allan variance within 3.5 standard deviations (2 / edf / 6 of
    # each point, Greenhall's edf of allantools) at every tau with edf >= 5
    sc = _scenario(100, f"bias_instability: 3 deg/h, bias_correlation_time: 100 s, "
                        f"bias_model: {model}",
                   f"bias_instability: 50 ug, bias_correlation_time: 100 s, "
                   f"bias_model: {model}")
    res = allan.allan(sc, 2 * 3600.0)
    from rins.sensors.processes import avar_bias_instability
    ratio = []
    for a, req in enumerate(res["requested"]):
        closed = avar_bias_instability(res["tau"], model, req["bias"], req["T"])
        ratio.append(res["adev"][:, a] ** 2 / closed)
    ratio = np.mean(ratio, axis=0)
    alpha = allan.noise_alpha(res["tau"], avar_bias_instability(res["tau"], model, 1.0, 100.0))
    edf, _, _ = allan.intervals(np.ones_like(res["tau"]), alpha, res["m"], res["N"])
    ok = edf >= 5
    z = (ratio[ok] - 1) / np.sqrt(2 / edf[ok] / 6)
    assert np.abs(z).max() < 3.5, (res["tau"][ok][np.argmax(np.abs(z))], z)
    assert ok.sum() > 30


def test_flicker_wide_holds_its_documented_floor():
    # docs/sensors.md: within 1.00-1.26 of 0.664 B over [1.79e-4 T, 6.13 T]
    from rins.sensors.processes import ALLAN_FLOOR, avar_bias_instability
    tau = np.logspace(np.log10(1.79e-4), np.log10(6.13), 2000)
    a = np.sqrt(avar_bias_instability(tau, "flicker_wide", 1.0, 1.0)) / ALLAN_FLOOR
    assert a.min() >= 0.999 and a.max() <= 1.26
    assert np.sqrt(avar_bias_instability(np.array([1e-4, 10.0]), "flicker_wide", 1.0,
                                         1.0)).max() / ALLAN_FLOOR < 0.97   # and not beyond


RECORD_H = {"consumer_mems": 2, "tactical_mems": 2, "tactical_fog": 2, "navigation": 24,
            "strategic": 24}


@pytest.mark.parametrize("name", list(RECORD_H))
def test_presets_closed_form_curve_reads_their_bias_instability(name):
    # the asked terms' own Allan curve on the record the acceptance names (2 h for MEMS
    # and tactical FOG, 24 h for navigation and strategic grade): its minimum / 0.664
    # within 10 % of B and no dip of more than 10 % below the floor anywhere
    from rins.sensors.processes import ALLAN_FLOOR
    sc = rins.parse_scenario(f"name: p\nduration: 1 h\nimu_rate: 100 Hz\n"
                             f"imu: {{preset: {name}}}\n")
    n = RECORD_H[name] * 3600 * 100
    tau = np.asarray(allan._grid(n + 1)) * 0.01
    for req in allan.requested(sc):
        curve = np.sqrt(allan.model_avar(tau, req)) / (ALLAN_FLOOR * req["bias"])
        assert 0.97 <= curve.min() <= 1.10, (name, req, curve.min())


@pytest.mark.parametrize("name", ["consumer_mems", "tactical_mems", "tactical_fog"])
def test_presets_white_noise_fits_within_3_percent_on_2_h(name):
    sc = rins.parse_scenario(f"name: p\nduration: 2 h\nimu_rate: 100 Hz\n"
                             f"imu: {{preset: {name}}}\nseed: 1\n")
    res = allan.allan(sc)
    for a, f in enumerate(allan.fit(res)):
        assert f["white"] / res["requested"][a]["white"] == pytest.approx(1, abs=0.03)


def test_intervals_cover_and_stated_uncertainties_match_the_spread_over_seeds():
    # white noise and a flicker floor, 16 seeds of 20 min: the 68 % interval of each
    # point holds the closed-form curve in 68 +- 8 % of the points, and the 1-sigma of
    # the fitted white noise and bias instability is the seeds' spread within a factor 2
    inside, white, bias, s_white, s_bias = [], [], [], [], []
    for seed in range(16):
        sc = rins.parse_scenario(
            "name: u\nduration: 20 min\nimu_rate: 100 Hz\nimu:\n  gyro: {arw: 0.1 deg/sqrt(h), "
            "bias_instability: 2 deg/h, bias_correlation_time: 60 s}\n  accel: {}\n"
            f"seed: {seed}\n")
        res = allan.allan(sc)
        fits = allan.fit(res)
        for a in range(3):
            f, req = fits[a], res["requested"][a]
            closed = np.sqrt(allan.model_avar(res["tau"], req))
            inside.append((f["lower"] <= closed) & (closed <= f["upper"]))
            white.append(f["white"])
            bias.append(f["bias_fit"])
            s_white.append(f["sigma"]["white"])
            s_bias.append(f["sigma"]["bias_fit"])
    cover = np.mean(inside)
    assert 0.60 <= cover <= 0.76, cover
    for vals, sig in ((white, s_white), (bias, s_bias)):
        ratio = np.mean(sig) / np.std(vals, ddof=1)
        assert 0.5 <= ratio <= 2.0, ratio


def test_report_keys_intervals_and_record_terms():
    rng = np.random.default_rng(2)
    n, dt = 200_000, 0.01
    y = rng.standard_normal((n, 6)) * 1e-5
    res = allan.analyse(_source(y, dt))
    rep = allan.report(res)
    k = len(rep["tau_s"])
    assert np.shape(rep["adev_si"]) == (6, k) and np.shape(rep["adev_interval_si"]) == (6, k, 2)
    assert np.shape(rep["edf"]) == (6, k)
    lo, hi = np.moveaxis(np.array(rep["adev_interval_si"]), 2, 0)
    assert (lo < np.array(rep["adev_si"])).all() and (np.array(rep["adev_si"]) < hi).all()
    axis = rep["axes"]["gyro x"]
    assert axis["white"]["asked"] is None and "rate_ramp" in axis   # a record: nothing asked
    # white noise of 1e-5 per sample: N = 1e-5 / sqrt(dt) [rad/sqrt(s)]
    assert axis["white"]["fitted"] * math.radians(1) / 60 == pytest.approx(1e-4, rel=0.01)
    assert "min adev/0.664" in allan.format_report(rep)
