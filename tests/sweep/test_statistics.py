"""The Monte Carlo spread of a sweep against the linear covariance of the same scenario
(the fast version of ``python -m tools.sweep_checks``), and the linear 1-sigma of white
noise against its closed form."""
import h5py
import numpy as np
import pytest

import rins
from rins.cli import main
from rins.sweep.stats import linear_sigma, spread
from tests.sweep.helpers import write

RUNS = 120
# the sample std of n Gaussian draws has a relative standard error of 1/sqrt(2 (n - 1))
# (6.5 % at n = 120): a band of 3 of them; the linear model itself agrees to a few %
BAND = 3.0 / np.sqrt(2.0 * (RUNS - 1))


@pytest.mark.parametrize("scheme", ["continuous", "none"])
def test_monte_carlo_spread_matches_the_linear_covariance(tmp_path, scheme):
    # navigation grade (ARW, VRW, flicker bias instability, turn-on biases zero), 2 h at
    # 10 Hz, fixed base seed 11: dL and phi_U at 2 h over 120 runs
    sc = write(tmp_path, f"{{runs: {RUNS}}}", duration="2 h", out_rate="0.01 Hz")
    sc.write_text(sc.read_text().replace("scheme: continuous", f"scheme: {scheme}"))
    out = tmp_path / "mc.h5"
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"]) == 0
    with h5py.File(out, "r") as f:
        assert f["stats/n"][0] == RUNS
        dlat, phi = f["summary/final_dlat"][()], f["summary/final_phi"][()]
        lin_dlat, lin_phi = f["stats/linear/final_dlat"][0], f["stats/linear/final_phi"][0]
        assert f["stats/final_dlat/std"][0] == np.std(dlat, ddof=1)
        assert f["stats/linear"].attrs["not_modelled"] == "[]"
    for mc, lin in ((np.std(dlat, ddof=1), lin_dlat), (np.std(phi[:, 2], ddof=1), lin_phi[2])):
        assert abs(mc / lin - 1) < BAND, (mc, lin)


def test_linear_sigma_of_white_noise_is_the_random_walk_at_short_times():
    # ARW alone, no rotation: phi_U = -integral of the noise, sigma = N sqrt(t) while the
    # Earth-rate coupling (omega_ie t ~ 4e-3 at 60 s) is negligible; VRW alone likewise
    # for dV_E (alone: with ARW the tilt's g phi would dominate dV within a minute)
    text = """
name: white
duration: 60 s
imu_rate: 10 Hz
site: {latitude: 30 deg}
"""
    t = np.array([0.0, 10.0, 30.0, 60.0])
    gyro = rins.parse_scenario(text + "imu: {gyro: {arw: 0.01 deg/sqrt(h)}}\n")
    accel = rins.parse_scenario(text + "imu: {accel: {vrw: 0.02 m/s/sqrt(h)}}\n")
    N, V = gyro.imu.gyro.noise[2], accel.imu.accel.noise[0]
    assert N == pytest.approx(0.01 * np.pi / 180 / 60) and V == pytest.approx(0.02 / 60)
    sig_g, sig_a = linear_sigma(gyro, t), linear_sigma(accel, t)
    np.testing.assert_allclose(sig_g["phi"][1:, 2], N * np.sqrt(t[1:]), rtol=2e-3)
    np.testing.assert_allclose(sig_a["dv"][1:, 0], V * np.sqrt(t[1:]), rtol=2e-3)
    assert np.isnan(sig_a["dv"][:, 2]).all()       # the vertical channel is not modelled


def test_linear_sigma_of_a_turn_on_bias_is_sigma_t_at_short_times():
    # a random constant bias b, no rotation, level: phi_U = -b_z t, dV_E = b_x t (accel
    # alone, so no tilt feeds dV), while the Earth-rate coupling is negligible (60 s)
    text = "name: turn-on\nduration: 60 s\nimu_rate: 10 Hz\nsite: {latitude: 30 deg}\n"
    t = np.array([0.0, 10.0, 30.0, 60.0])
    gyro = rins.parse_scenario(text + "imu: {gyro: {turn_on_bias: 0.02 deg/h}}\n")
    accel = rins.parse_scenario(text + "imu: {accel: {turn_on_bias: 30 ug}}\n")
    b_g, b_a = gyro.imu.gyro.turn_on_bias[2], accel.imu.accel.turn_on_bias[0]
    np.testing.assert_allclose(linear_sigma(gyro, t)["phi"][1:, 2], b_g * t[1:], rtol=2e-3)
    np.testing.assert_allclose(linear_sigma(accel, t)["dv"][1:, 0], b_a * t[1:], rtol=2e-3)


def test_monte_carlo_with_turn_on_biases_matches_the_linear_covariance(tmp_path):
    # the full navigation preset (turn-on biases 0.005 deg/h, 20 ug beside the rest) on a
    # table at rest (a turning table averages a constant bias out), the second route to the
    # turn-on term: 120 runs of 2 h
    sc = write(tmp_path, f"{{runs: {RUNS}}}", duration="2 h", out_rate="0.01 Hz")
    sc.write_text(sc.read_text().replace(
        "imu: {preset: navigation, gyro: {turn_on_bias: 0 deg/h}, accel: {turn_on_bias: 0 ug}}",
        "imu: {preset: navigation}").replace("scheme: continuous", "scheme: none"))
    out = tmp_path / "mc.h5"
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"]) == 0
    with h5py.File(out, "r") as f:
        dlat, phi = f["summary/final_dlat"][()], f["summary/final_phi"][()]
        lin_dlat, lin_phi = f["stats/linear/final_dlat"][0], f["stats/linear/final_phi"][0]
        assert f["stats/linear"].attrs["not_modelled"] == "[]"
    without = rins.parse_scenario(sc.read_text().replace(
        "imu: {preset: navigation}", "imu: {preset: navigation, gyro: {turn_on_bias: 0 deg/h}, "
        "accel: {turn_on_bias: 0 ug}}"))
    assert lin_dlat > 1.2 * linear_sigma(without, [0.0, 7200.0])["dlat"][-1]   # it matters
    for mc, lin in ((np.std(dlat, ddof=1), lin_dlat), (np.std(phi[:, 2], ddof=1), lin_phi[2])):
        assert abs(mc / lin - 1) < BAND, (mc, lin)


def test_spread_is_numpy_over_the_runs_and_nan_below_two():
    x = np.random.default_rng(3).normal(size=(50, 4, 3))
    s = spread(x)
    np.testing.assert_array_equal(s["mean"], x.mean(axis=0))
    np.testing.assert_array_equal(s["std"], x.std(axis=0, ddof=1))
    np.testing.assert_array_equal(s["p95"], np.percentile(x, 95, axis=0))
    one = spread(x[:1])
    assert np.isnan(one["std"]).all() and (one["mean"] == x[0]).all()
    assert np.isnan(spread(x[:0])["mean"]).all()
