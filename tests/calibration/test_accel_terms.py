"""The accelerometer terms of a systematic calibration (imu.accel.quadratic,
imu.accel.inner_lever_arm): the kernel against closed forms, the theory line against
quadrature, and the scenario keys in their datasheet units."""
import math

import numpy as np
import pytest

import rins
from rins.config.records import SensorErrors
from rins.sensors.model import SensorModel
from rins.theory import modulation as M

G0 = 9.80665
DT = 0.01


def _imu(quadratic=(0, 0, 0), lever=np.zeros((3, 3))):
    z = np.zeros(3)
    gyro = SensorErrors(z, z, np.zeros((3, 3)), z)
    accel = SensorErrors(z, z, np.zeros((3, 3)), z, quadratic=np.array(quadratic, float),
                         inner_lever_arm=np.array(lever, float))
    return type("Imu", (), {"gyro": gyro, "accel": accel})()


def _measure(model, dtheta, dv):
    out_th, out_dv = np.empty_like(dtheta), np.empty_like(dv)
    model.corrupt(np.ascontiguousarray(dtheta), np.ascontiguousarray(dv), out_th, out_dv)
    return out_th, out_dv


def test_quadratic_term_is_k2_f_squared():
    K2 = np.array([10.0, -20.0, 30.0]) * 1e-6 / G0          # ug/g^2 in s^2/m
    f = np.array([0.3, -4.0, G0])
    n = 50
    dv = np.tile(f * DT, (n, 1))
    _, out = _measure(SensorModel(_imu(K2), DT, 0), np.zeros((n, 3)), dv)
    # out - dv subtracts 0.1 m/s: its rounding, 1e-17, is the tolerance
    np.testing.assert_allclose(out - dv, np.tile(K2 * f * f * DT, (n, 1)), rtol=0, atol=1e-16)
    # 10 ug/g^2 at 1 g is 10 ug
    assert K2[0] * G0 ** 2 == pytest.approx(10e-6 * G0)


def test_lever_arm_constant_rate_is_centripetal():
    """A constant rate omega: accelerometer i reads [omega (omega . r_i) - |omega|^2 r_i]_i."""
    R = np.array([[0.02, -0.01, 0.03], [0.015, 0.04, -0.02], [-0.01, 0.02, 0.05]])
    w = np.array([0.3, -0.2, 0.5])
    n = 40
    _, out = _measure(SensorModel(_imu(lever=R), DT, 0), np.tile(w * DT, (n, 1)),
                      np.zeros((n, 3)))
    expected = np.array([(w * (w @ R[i]) - (w @ w) * R[i])[i] for i in range(3)])
    np.testing.assert_allclose(out, np.tile(expected * DT, (n, 1)), rtol=1e-12)
    # about z alone: -w^2 r_xx and -w^2 r_yy on x and y, nothing on z
    wz = np.array([0.0, 0.0, 0.5])
    _, out = _measure(SensorModel(_imu(lever=R), DT, 0), np.tile(wz * DT, (n, 1)),
                      np.zeros((n, 3)))
    np.testing.assert_allclose(out[-1] / DT, [-0.25 * R[0, 0], -0.25 * R[1, 1], 0.0],
                               rtol=1e-12, atol=1e-18)


def test_lever_arm_spin_up_integrates_to_the_closed_form():
    """omega = alpha t about z from rest for T: accelerometer x at r = (a, b, 0) gains
    int [omega' x r + omega x (omega x r)]_x dt = -alpha b T - alpha^2 a T^3 / 3."""
    alpha, a, b, T = 0.2, 0.03, 0.05, 5.0
    n = round(T / DT)
    t = np.arange(n + 1) * DT
    dth = np.zeros((n, 3))
    dth[:, 2] = 0.5 * alpha * (t[1:] ** 2 - t[:-1] ** 2)
    R = np.zeros((3, 3))
    R[0] = [a, b, 0.0]
    # the sample before the spin-up at rest, so that the rate's change starts from zero
    dth = np.vstack([np.zeros((1, 3)), dth])
    _, out = _measure(SensorModel(_imu(lever=R), DT, 0), dth, np.zeros((n + 1, 3)))
    exact = -alpha * b * T - alpha ** 2 * a * T ** 3 / 3.0
    # the sample-mean rates lag the rate by half a sample: relative error ~ dt / T
    assert out[:, 0].sum() == pytest.approx(exact, rel=2 * DT / T)


def test_chunks_give_the_same_output():
    R = np.diag([0.02, 0.03, 0.04])
    rng = np.random.default_rng(3)
    dth = np.cumsum(rng.normal(0, 1e-4, (300, 3)), axis=0)
    dv = rng.normal(0, 0.1, (300, 3))
    whole = _measure(SensorModel(_imu([1e-6, 2e-6, 3e-6], R), DT, 0), dth, dv)[1]
    m = SensorModel(_imu([1e-6, 2e-6, 3e-6], R), DT, 0)
    parts = np.vstack([_measure(m, dth[:117], dv[:117])[1], _measure(m, dth[117:], dv[117:])[1]])
    np.testing.assert_array_equal(whole, parts)


def test_theory_period_average_closed_form_against_quadrature():
    """A continuous rotation about z averages out the x, y quadratic and lever-arm terms and
    keeps K2_z f_z^2 along the rotation axis."""
    K2 = np.array([3e-6, -2e-6, 5e-6])
    R = np.array([[0.02, 0.01, 0.0], [0.0, 0.03, 0.01], [0.01, 0.0, 0.02]])
    for C_b_n in (np.eye(3), rins.rotations.Rx(0.4) @ rins.rotations.Ry(-0.7)):
        closed = M.accel_calibration_period_average(C_b_n, 0.2, K2, R)
        quad = M.accel_calibration_period_average(C_b_n, 0.2, K2, R, method="quad")
        np.testing.assert_allclose(closed, quad, atol=1e-15)
    fz = G0 * math.cos(0.4) * math.cos(-0.7)
    assert np.linalg.norm(closed) == pytest.approx(K2[2] * fz ** 2, rel=1e-12)


def test_theory_point_formula_matches_kernel():
    R = np.array([[0.02, -0.01, 0.03], [0.015, 0.04, -0.02], [-0.01, 0.02, 0.05]])
    K2 = np.array([1e-6, 2e-6, -3e-6])
    w, f = np.array([0.1, 0.2, -0.3]), np.array([1.0, -2.0, 9.0])
    _, out = _measure(SensorModel(_imu(K2, R), DT, 0), np.tile(w * DT, (5, 1)),
                      np.tile(f * DT, (5, 1)))
    point = M.accel_calibration_error_s(f, w, np.zeros(3), K2, R)
    np.testing.assert_allclose(out[-1] / DT - f, point, rtol=1e-9)


def test_scenario_keys_and_a_run(tmp_path):
    sc = rins.parse_scenario("""name: q
duration: 2 s
attitude: {roll: 90 deg}
imu: {accel: {quadratic: [0, 0, 100 ug/g^2], inner_lever_arm: [1 cm, 2 cm, 3 cm]}}
""")
    np.testing.assert_allclose(sc.imu.accel.quadratic, [0, 0, 100e-6 / G0])
    np.testing.assert_allclose(sc.imu.accel.inner_lever_arm, np.diag([0.01, 0.02, 0.03]))
    assert "quadratic" in sc.imu.accel.stochastic
    sc = rins.parse_scenario("name: q\nduration: 2 s\nimu: {accel: {quadratic: 100 ug/g^2}}\n")
    seen = []
    rins.simulate(sc, imu_sink=lambda k, th, dv, mth, mdv: seen.append((dv.copy(), mdv.copy())))
    dv = np.vstack([s[0] for s in seen])
    mdv = np.vstack([s[1] for s in seen])
    # level, at rest: the z accelerometer reads K2 f_z^2 more, f_z = g at the site
    f_z = dv[10:, 2].mean() / sc.dt
    np.testing.assert_allclose((mdv - dv)[10:, 2] / sc.dt, 100e-6 / G0 * f_z ** 2, rtol=1e-6)


def test_bad_keys_refused():
    with pytest.raises(rins.ScenarioError, match="imu.accel.quadratic"):
        rins.parse_scenario("name: q\nduration: 2 s\nimu: {accel: {quadratic: 1 m}}\n")
    with pytest.raises(rins.ScenarioError, match="imu.gyro"):
        rins.parse_scenario("name: q\nduration: 2 s\nimu: {gyro: {quadratic: 1 ug/g^2}}\n")
