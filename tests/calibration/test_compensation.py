"""``rins.calibration_compensation.Compensation`` inverts the sensor model: the
increments ``rins.sensors.SensorModel`` makes of true ones come back to the true ones,
to second order in the errors."""
import numpy as np

from rins.calibration_compensation import Compensation
from rins.config.records import Imu, SensorErrors
from rins.sensors.model import SensorModel

DT = 0.01


def _imu():
    z = np.zeros(3)
    gyro = SensorErrors(np.array([1e-7, -2e-7, 3e-7]), np.array([20e-6, -10e-6, 30e-6]),
                        np.array([[0, 5e-5, -3e-5], [2e-5, 0, 4e-5], [-1e-5, 3e-5, 0]]), z,
                        scale_factor_asymmetry=np.array([4e-6, -2e-6, 3e-6]),
                        g_sensitivity=np.diag([1e-8, -2e-8, 3e-8]))
    accel = SensorErrors(np.array([5e-4, -3e-4, 2e-4]), np.array([40e-6, -20e-6, 10e-6]),
                         np.array([[0, 0, 0], [3e-5, 0, 0], [-2e-5, 4e-5, 0]]), z,
                         scale_factor_asymmetry=np.array([5e-6, 3e-6, -4e-6]),
                         quadratic=np.array([1e-6, -2e-6, 1.5e-6]),
                         inner_lever_arm=np.array([[0.02, 0.01, 0], [0, -0.015, 0.01],
                                                   [0.005, 0, 0.03]]))
    return Imu(gyro, accel)


def test_compensation_undoes_the_sensor_model():
    rng = np.random.default_rng(7)
    n = 2000
    t = np.arange(n) * DT
    # a turning IMU: rates of 0.2 rad/s changing smoothly, gravity turning with it
    w = 0.2 * np.column_stack([np.sin(0.3 * t), np.cos(0.2 * t), np.sin(0.1 * t + 1)])
    dth = w * DT
    f = np.column_stack([3 * np.cos(0.1 * t), -4 * np.sin(0.07 * t), 9.8 + 0 * t])
    dv = f * DT + rng.normal(0, 1e-6, (n, 3))
    imu = _imu()
    m = SensorModel(imu, DT, 0)
    mth, mdv = np.empty_like(dth), np.empty_like(dv)
    m.corrupt(dth, dv, mth, mdv)
    before_th, before_dv = np.abs(mth - dth).max(), np.abs(mdv - dv).max()
    c = Compensation(imu, DT)
    # in two chunks: the lever arms' rate change carries across
    a, b = mth.copy(), mdv.copy()
    c.apply(a[:777], b[:777])
    c.apply(a[777:], b[777:])
    # second order: (error)^2 of the 1e-4 relative errors times the increments
    assert np.abs(a - dth).max() < 1e-3 * before_th
    assert np.abs(b - dv).max() < 1e-3 * before_dv


def test_scenario_key_reads_the_file_and_keeps_the_block(tmp_path):
    """navigation.compensation: a CAL.yaml beside the scenario (a relative path) is read
    into the navigation's Imu; the effective text holds the block, so the scenario parses
    again without the file (a dataset's stored scenario)."""
    import rins
    (tmp_path / "CAL.yaml").write_text(
        "imu:\n  gyro: {bias: [0.01 deg/h, 0.02 deg/h, 0.03 deg/h]}\n"
        "  accel: {bias: 10 ug, inner_lever_arm: [1 cm, 2 cm, 3 cm]}\n")
    sc_file = tmp_path / "s.yaml"
    sc_file.write_text("name: s\nduration: 10 s\nnavigation: {compensation: CAL.yaml}\n")
    sc = rins.load_scenario(sc_file)
    comp = sc.navigation.compensation
    np.testing.assert_allclose(comp.gyro.bias, np.radians([0.01, 0.02, 0.03]) / 3600)
    np.testing.assert_allclose(comp.accel.bias, 10e-6 * 9.80665)
    np.testing.assert_allclose(comp.accel.inner_lever_arm, np.diag([0.01, 0.02, 0.03]))
    (tmp_path / "CAL.yaml").unlink()
    again = rins.parse_scenario(sc.text)
    assert again == sc and again.navigation.compensation == comp
