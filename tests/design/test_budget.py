"""The designer's linear theory (rins.design.budget) against independent routes: the
nonlinear simulation, the constant-input response of rins.theory.propagation, the exact
rotating-frame covariance of rins.theory.stochastic, closed forms of what a scheme
leaves, and scipy's expm."""
import math

import numpy as np
import pytest

from rins.config import parse_scenario
from rins.design import budget
from rins.design.search import predicted_metric

DEG = math.pi / 180
DEG_H = DEG / 3600

BASE = """
name: budget-test
duration: {duration}
imu_rate: 10 Hz
site: {{latitude: 30 deg}}
attitude: {{heading: 20 deg}}
turntable: {turntable}
imu:
  gyro: {{bias: {gbias}, scale_factor: {gsf}, misalignment: {gmis}, scale_factor_asymmetry: {gasym},
          arw: {arw}, bias_instability: {gbi}, bias_correlation_time: 300 s, bias_model: gauss_markov}}
  accel: {{bias: {abias}, scale_factor: {asf}}}
output: {{rate: 1 Hz}}
seed: 3
"""


def scenario(duration="6 h", turntable="{scheme: none}", gbias="0 deg/h", gsf="0 ppm",
             gmis="0 arcsec", gasym="0 ppm", arw="0 deg/sqrt(h)", gbi="0 deg/h",
             abias="0 ug", asf="0 ppm"):
    return parse_scenario(BASE.format(**locals()))


FOUR = {"scheme": "four_position", "rate": 10 * DEG, "accel": 20 * DEG, "dwell": 5.0}
REV = {"scheme": "reversing", "rate": 10 * DEG, "accel": 20 * DEG, "dwell": 5.0,
       "angle": 2 * math.pi}
PSINS = {"scheme": "dual_axis_16_psins", "rate": 10 * DEG, "accel": 20 * DEG, "dwell": 5.0}
CASES = [("{scheme: four_position, rate: 10 deg/s, accel: 20 deg/s^2, dwell: 5 s}", FOUR,
          "0 ppm"),
         ("{scheme: reversing, rate: 10 deg/s, accel: 20 deg/s^2, dwell: 5 s}", REV, "30 ppm"),
         ("{scheme: dual_axis_16_psins, rate: 10 deg/s, accel: 20 deg/s^2, dwell: 5 s}", PSINS,
          "0 ppm")]


@pytest.mark.parametrize("written, config, asym", CASES)
def test_prediction_matches_the_nonlinear_simulation(written, config, asym):
    """Biases, scale factors, misalignments (and an asymmetry) on three schemes: the
    predicted dL, dlon and phi_U at 6 h against rins.simulate's errors, within 3 %."""
    from rins.simulation import simulate
    sc = scenario(turntable=written, gbias="[0.01 deg/h, -0.008 deg/h, 0.006 deg/h]",
                  gsf="[20 ppm, -10 ppm, 30 ppm]",
                  gmis="[5 arcsec, -3 arcsec, 4 arcsec, 2 arcsec, -6 arcsec, 3 arcsec]",
                  gasym=f"[0 ppm, 0 ppm, {asym}]", abias="[30 ug, -20 ug, 10 ug]",
                  asf="50 ppm")
    x = budget.predict(sc, config).final.sum(axis=0)
    e = simulate(sc).error
    for sim, pred in ((e["dlat"][-1], x[2]), (e["dlon"][-1], x[6]), (e["phi"][-1][2], x[5])):
        assert pred == pytest.approx(float(sim), rel=0.03)


def test_table_at_rest_is_the_constant_input_response():
    """No rotation: the gyro and accelerometer biases give the response of Eq. (1) to
    the constant input (rins.theory.propagation.response), to 1e-6."""
    from rins.theory.linear import inputs_from_sensor_errors
    from rins.theory.propagation import response
    sc = scenario(gbias="[0.01 deg/h, -0.008 deg/h, 0.006 deg/h]", abias="[30 ug, -20 ug, 10 ug]")
    site = budget.site_of(sc)
    x = budget.predict(sc, {"scheme": "none"}).final.sum(axis=0)
    C = site["C_b_n"]
    u = inputs_from_sensor_errors(C @ np.asarray(sc.imu.gyro.bias), C @ np.asarray(sc.imu.accel.bias))
    ref = response(site["lat"], site["R"], site["g"], np.zeros(7), u, np.array([sc.duration]))[0]
    np.testing.assert_allclose(x, ref, rtol=1e-6, atol=1e-12)


def test_continuous_rotation_leaves_scale_factor_times_rate():
    """10 ppm of z scale factor on a 6 deg/s continuous table: 0.216 deg/h about Up
    (dK_z (omega_c + omega_ie sin L) for a level IMU), while every closed indexing path
    leaves none of it."""
    from rins.earth import OMEGA_IE
    sc = scenario(gsf="[0 ppm, 0 ppm, 10 ppm]")
    p = budget.predict(sc, {"scheme": "continuous", "rate": 6 * DEG})
    up = p.drift[0][2]
    expected = 10e-6 * (6 * DEG + OMEGA_IE * math.sin(30 * DEG))
    assert up == pytest.approx(expected, rel=1e-9)
    assert 10e-6 * 6 * DEG / DEG_H == pytest.approx(0.216)
    for cfg in (FOUR, REV):
        q = budget.predict(sc, cfg)
        earth = 10e-6 * OMEGA_IE * math.sin(30 * DEG)     # the Earth's rate on the axis
        assert q.drift[0][2] == pytest.approx(earth, rel=1e-6)
        assert q.per_period[0] == pytest.approx(earth * q.period, rel=1e-6)


def test_asymmetry_per_reversal():
    """A z scale-factor asymmetry A on a reversing table: y += A/2 |x|, so each reversal
    of swing S leaves A/2 S (the rate-induced part); over a period (two reversals and
    the dwells at the Earth's rate) A/2 (2 S + omega_ie sin L T_dwell)."""
    from rins.earth import OMEGA_IE
    sc = scenario(gasym="[0 ppm, 0 ppm, 10 ppm]")
    p = budget.predict(sc, REV)
    S = 2 * math.pi
    expected = 5e-6 * (2 * S + OMEGA_IE * math.sin(30 * DEG) * 2 * REV["dwell"])
    assert p.per_period[0] == pytest.approx(expected, rel=1e-4)
    assert 5e-6 * S / (DEG / 3600) == pytest.approx(6.48, rel=1e-3)   # arcsec per reversal


def test_single_axis_never_removes_the_axis_parallel_bias():
    """A z gyro bias on every single-axis family: the same final errors as the table at
    rest (the bias is not modulated), and the report says so."""
    from rins.config.design import Table
    from rins.design.families import candidates
    sc = scenario(gbias="[0 deg/h, 0 deg/h, 0.005 deg/h]")
    rest = budget.predict(sc, {"scheme": "none"}).final.sum(axis=0)
    table = Table(1, 20 * DEG, 20 * DEG, 5.0)
    for fam in ("continuous", "reversing", "four_position", "eight_position", "moves"):
        for cand in candidates(fam, table)[:3]:
            x = budget.predict(sc, cand.config).final.sum(axis=0)
            np.testing.assert_allclose(x, rest, rtol=1e-6, atol=1e-12)


def test_psins_order_beats_the_plain_order_under_gyro_misalignment():
    """Gyro misalignment on the two 16-position orders: both cancel it over a period, but
    PSINS' improved order halves the swing within it; predicted and simulated final
    horizontal errors both favour it."""
    from rins.simulation import simulate
    mis = "[20 arcsec, -15 arcsec, 10 arcsec, 25 arcsec, -20 arcsec, 15 arcsec]"
    site = None
    out = {}
    for scheme in ("dual_axis_16", "dual_axis_16_psins"):
        sc = scenario(duration="4 h", gmis=mis, turntable=f"{{scheme: {scheme}, rate: 10 deg/s, "
                                                          f"accel: 20 deg/s^2, dwell: 5 s}}")
        site = budget.site_of(sc)
        cfg = dict(PSINS, scheme=scheme)
        pred = predicted_metric("final_horizontal", budget.predict(sc, cfg), site)[0]
        sim = float(simulate(sc).error["horizontal"][-1])
        out[scheme] = (pred, sim)
    assert out["dual_axis_16_psins"][0] < 0.8 * out["dual_axis_16"][0]
    assert out["dual_axis_16_psins"][1] < 0.8 * out["dual_axis_16"][1]


def test_series_van_loan_matches_scipy_expm():
    from rins.theory import stochastic as st
    rng = np.random.default_rng(4)
    n = 13
    A = rng.normal(size=(n, n)) * 0.01
    Q = rng.normal(size=(n, n))
    Q = Q @ Q.T * 1e-4
    scale = np.abs(rng.normal(size=n)) + 0.5
    for h in (0.3, 2.0, 60.0):
        P1, Q1 = budget.van_loan_series(A, Q, h, scale)
        P2, Q2 = st._van_loan(A, Q, h, scale)
        np.testing.assert_allclose(P1, P2, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(Q1, Q2, rtol=1e-9, atol=1e-14 * np.abs(Q2).max())


def test_covariance_under_continuous_rotation_matches_the_rotating_route():
    """Gauss-Markov gyro bias instability and ARW on a 6 deg/s table: the periodic
    stepped covariance against rins.theory.stochastic's exact rotating-frame route."""
    from rins.theory.stochastic import covariance_for_scenario
    sc = scenario(duration="4 h", turntable="{scheme: continuous, rate: 6 deg/s}",
                  arw="0.002 deg/sqrt(h)", gbi="0.01 deg/h")
    p = budget.predict(sc, {"scheme": "continuous", "rate": 6 * DEG})
    ref = covariance_for_scenario(sc, np.array([sc.duration]), method="rotating")["P"][-1]
    for i in (2, 5, 6):
        assert math.sqrt(p.P[i, i]) == pytest.approx(math.sqrt(ref[i, i]), rel=0.01)


def test_white_noise_is_not_reduced_by_rotation():
    """ARW alone: the same covariance on every scheme (isotropic white noise)."""
    sc = scenario(arw="0.002 deg/sqrt(h)")
    P0 = budget.predict(sc, {"scheme": "none"}).P
    for cfg in (FOUR, REV, {"scheme": "continuous", "rate": 6 * DEG}):
        np.testing.assert_allclose(budget.predict(sc, cfg).P[2, 2], P0[2, 2], rtol=1e-6)


def test_rotation_reduces_bias_instability_once_omega_T_exceeds_one():
    """Gauss-Markov gyro bias instability of T = 300 s: the latitude sigma at 6 h on a
    continuous table at omega T = 0.1 is close to the table at rest's, at omega T = 30
    far below it (the x and y gyros: the z gyro's is along the table axis)."""
    sc = scenario(gbi="[0.01 deg/h, 0.01 deg/h, 0 deg/h]")
    s0 = math.sqrt(budget.predict(sc, {"scheme": "none"}).P[2, 2])
    slow = math.sqrt(budget.predict(sc, {"scheme": "continuous", "rate": 0.1 / 300}).P[2, 2])
    fast = math.sqrt(budget.predict(sc, {"scheme": "continuous", "rate": 30 / 300}).P[2, 2])
    assert slow > 0.8 * s0
    assert fast < 0.3 * s0


def test_report_names_the_asymmetry_per_reversal():
    """The fate of a z asymmetry on a reversing table, in the report's words: A/2 x the
    swing per reversal (10 ppm x 360 deg / 2 = 6.48 arcsec)."""
    from rins.config.design import read_design
    from rins.design.families import Candidate
    from rins.design.search import Ranked, describe
    sc = scenario(gasym="[0 ppm, 0 ppm, 10 ppm]", arw="0.001 deg/sqrt(h)")
    design = read_design({"design": {"table": {"axes": 1}}})
    cand = Candidate("reversing", "reversing", {}, REV)
    r = describe(sc, design, Ranked(cand, 0.0, 0.0, budget.predict(sc, REV)))
    line = next(f for f in r.fates if "asymmetry" in f)
    assert "arcsec per reversal" in line
    value = float(line.split("(")[1].split(" arcsec")[0])
    assert value == pytest.approx(6.48 + 5e-6 * 7.292115e-5 * 0.5 * 10 / 2 * 206264.8, rel=2e-3)
    assert "z gyro scale-factor asymmetry" in r.dominant
