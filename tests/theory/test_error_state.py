"""The error-state model for filters (rins.theory.error_state): its static-base restriction
is the paper's Eq. (1), Van Loan's discrete form, and its propagation against the
nonlinear simulation on small errors (the growth over 10 min within 5 %)."""
import numpy as np
import pytest
from scipy.linalg import expm

from rins import earth as _earth
from rins.config.scenario import load_scenario
from rins.simulation import simulate
from rins.theory.error_state import (BASE_NAMES, PAIRS, ErrorStateModel, Markov, NavPoint,
                                     discretize, propagate, reference_trajectory,
                                     state_from_errors)
from rins.theory.linear import F_augmented, inputs_from_sensor_errors

from tests.helpers import SCENARIOS

LAT = np.radians(30.0)
R, G0 = 6378137.0, 9.80665
# the paper's order [dVE, dVN, dL, phiE, phiN, phiU, dlam] in the model's states
PAPER = [3, 4, 6, 0, 1, 2, 7]


def _static_point(C=np.eye(3)):
    return NavPoint(LAT, 0.0, np.zeros(3), np.array([0.0, 0.0, G0]), C)


def _rot(a, b, c):
    from rins.rotations import dcm_from_euler
    return dcm_from_euler(a, b, c)


def test_static_restriction_is_equation_1():
    """Static base, sphere, h = 0, vertical not modelled, no biases: the model's phi, dvE,
    dvN, dL, dlam block is Eq. (1)'s F (with the longitude of Eq. (7))."""
    model = ErrorStateModel(earth=_earth.spherical(R, G0), vertical="fixed")
    F = model.F(_static_point(_rot(0.3, 0.02, -0.01)))
    np.testing.assert_allclose(F[np.ix_(PAPER, PAPER)], F_augmented(LAT, R, G0),
                               rtol=1e-15, atol=1e-22)
    # the restriction is closed: dvU and dh stay zero (their rows are), and only the
    # biases (the paper's inputs u) drive the block from outside it
    assert not F[[5, 8]].any()
    outside = [i for i in range(15) if i not in PAPER + [5, 8, 9, 10, 11, 12, 13, 14]]
    assert outside == [] or not F[np.ix_(PAPER, outside)].any()
    assert F.shape == (15, 15) and model.names == BASE_NAMES


def test_bias_columns_are_the_papers_inputs_through_the_table():
    """The gyro and accelerometer biases enter through C_s^n(t): -C_s^n eps and +C_s^n
    nabla, the paper's u = inputs_from_sensor_errors(C_s^n eps, C_s^n nabla)."""
    model = ErrorStateModel(earth=_earth.spherical(R, G0), vertical="fixed")
    eps = np.radians([0.01, -0.02, 0.03]) / 3600
    nabla = np.array([5e-4, -3e-4, 2e-4])
    for alpha in (0.0, 0.7, 2.5):
        C = _rot(0.0, 0.0, 0.0) @ np.array([[np.cos(alpha), -np.sin(alpha), 0],
                                             [np.sin(alpha), np.cos(alpha), 0], [0, 0, 1]])
        F = model.F(_static_point(C))
        x = np.zeros(15)
        x[9:12], x[12:15] = eps, nabla
        u = inputs_from_sensor_errors(C @ eps, C @ nabla)
        np.testing.assert_allclose((F @ x)[PAPER[:6]], u, rtol=1e-14, atol=1e-22)


def test_van_loan_against_closed_forms():
    """Phi = exp(F dt); Q_d of a Gauss-Markov state, q tau / 2 (1 - e^(-2 dt / tau)), and of
    angle random walk on a non-rotating static base over a short step, N^2 dt."""
    proc = Markov([2e-6, 3e-6, 4e-6], [50.0, 100.0, 300.0])
    model = ErrorStateModel(gyro_noise=1e-6, accel_noise=2e-5, gyro_markov=(proc,))
    p = _static_point()
    F, Gm, Q = model.F(p), model.G(p), model.Q()
    dt = 7.0
    Phi, Qd = discretize(F, Gm, Q, dt)
    np.testing.assert_allclose(Phi, expm(F * dt), rtol=1e-13, atol=1e-15)
    s = slice(15, 18)
    exact = proc.sigma ** 2 * (1 - np.exp(-2 * dt / proc.tau))
    np.testing.assert_allclose(np.diag(Qd)[s], exact, rtol=1e-10)
    Phi, Qd = discretize(F, Gm, Q, 1e-3)
    np.testing.assert_allclose(np.diag(Qd)[:3], 1e-12 * 1e-3, rtol=1e-6)
    np.testing.assert_allclose(Qd, Qd.T, atol=0)
    eig = np.linalg.eigvalsh(Qd)
    assert eig.min() > -1e-12 * eig.max()                  # positive semi-definite
    assert model.names[15:18] == ("gyro_markov0_x", "gyro_markov0_y", "gyro_markov0_z")


def test_covariance_of_angle_random_walk():
    """60 s of ARW on a static base: var(phi) = N^2 t, less (w_s t)^2 / 3 = 0.18 % of it
    for phi_E, phi_N (the Schuler loop, w_s = sqrt(g / R))."""
    N = np.radians(0.01) / 60                      # 0.01 deg/sqrt(h)
    model = ErrorStateModel(gyro_noise=N, vertical="fixed")
    pts = [_static_point()] * 60
    _, P = propagate(model, pts, 1.0, np.zeros(15), P0=np.zeros((15, 15)))
    var = np.diag(P[-1])[:3]
    schuler = (G0 / R) * 60.0 ** 2 / 3
    np.testing.assert_allclose(var[:2], N ** 2 * 60 * (1 - schuler), rtol=2e-4)
    np.testing.assert_allclose(var[2], N ** 2 * 60, rtol=1e-5)


def test_from_scenario_takes_the_imus_processes():
    sc = load_scenario(SCENARIOS / "exact-level.yaml",
                       ["imu.gyro.bias_instability=0.01 deg/h", "imu.gyro.bias_model=flicker",
                        "imu.accel.bias_instability=20 ug", "imu.accel.bias_model=gauss_markov",
                        "imu.gyro.arw=0.005 deg/sqrt(h)"])
    model = ErrorStateModel.from_scenario(sc, scale_factors=True)
    assert len(model.gyro_markov) == 3 and len(model.accel_markov) == 1
    assert model.n == 15 + 3 * 4 + 6
    assert model.vertical == "fixed"
    np.testing.assert_allclose(model.gyro_noise, np.radians(0.005) / 60)
    assert len(model.noise_names) == model.G(_static_point()).shape[1] == model.Q().shape[0]


CASES = {
    # static base on a continuous 5 deg/s table, tilted; biases, scale factors and the
    # initial errors small: the linear regime
    "static, rotating table": (SCENARIOS / "exact-level.yaml", [
        "attitude.pitch=2 deg", "attitude.roll=-3 deg",
        "imu.gyro.scale_factor=[1 ppm, -2 ppm, 3 ppm]", "imu.accel.scale_factor=20 ppm"]),
    # the ship voyage: moving base, dual-axis table, free vertical channel
    "ship, dual-axis table": (SCENARIOS / "ship-dual-axis.yaml", [
        "navigation.initial_errors.velocity=[0.01 m/s, -0.02 m/s, 0.005 m/s]",
        "navigation.initial_errors.position=[5 m, -3 m, 2 m]"]),
    # the same voyage with both triads' misalignments and the gyros' g-sensitivity: the
    # dual-axis table turns every axis and tilts every accelerometer
    "ship, dual-axis table, misalignment and g-sensitivity": (
        SCENARIOS / "ship-dual-axis.yaml", [
            "imu.gyro.misalignment=[20 arcsec, -30 arcsec, 40 arcsec, 20 arcsec, -20 arcsec, "
            "30 arcsec]",
            "imu.accel.misalignment=[-25 arcsec, 15 arcsec, 30 arcsec, -20 arcsec, 35 arcsec, "
            "10 arcsec]",
            "imu.gyro.g_sensitivity=[[0.05 deg/h/g, 0.02 deg/h/g, 0 deg/h/g], "
            "[0 deg/h/g, 0.03 deg/h/g, 0.01 deg/h/g], [0.02 deg/h/g, 0 deg/h/g, 0.04 deg/h/g]]"]),
}
#: the constant blocks each case's model carries (the scale factors unless named)
CASE_STATES = {"ship, dual-axis table, misalignment and g-sensitivity": (
    "gyro_misalignment", "accel_misalignment", "g_sensitivity")}
SMALL = ["duration=10 min", "output.rate=10 Hz",
         "imu.gyro.bias=[0.01 deg/h, -0.02 deg/h, 0.015 deg/h]",
         "imu.accel.bias=[50 ug, -30 ug, 40 ug]",
         "navigation.initial_errors.attitude=[10 arcsec, -8 arcsec, 60 arcsec]"]


@pytest.mark.parametrize("case", list(CASES))
def test_discrete_propagation_matches_the_nonlinear_simulation(case):
    """From the run's own errors at t = 0, the model stepped by its exact discrete form
    (0.1 s, F at mid-step) along the reference trajectory reproduces the growth of every
    error of the nonlinear simulation over 10 min within 5 % of that growth (it comes out
    within 0.5 %)."""
    path, extra = CASES[case]
    sc = load_scenario(path, SMALL + extra)
    res = simulate(sc)
    imu = sc.imu
    states = CASE_STATES.get(case)
    if states is None:
        model = ErrorStateModel.from_scenario(sc, markov=False, scale_factors=True)
        const = np.concatenate([imu.gyro.bias, imu.accel.bias, imu.gyro.scale_factor,
                                imu.accel.scale_factor])
    else:
        # the truth's terms in the blocks' order, read from the scenario's matrices
        model = ErrorStateModel.from_scenario(sc, markov=False, states=states)
        const = np.concatenate([
            imu.gyro.bias, imu.accel.bias,
            [imu.gyro.misalignment[r, c] for r, c in PAIRS],
            [imu.accel.misalignment[r, c] for r, c in PAIRS],
            np.asarray(imu.gyro.g_sensitivity).ravel()])
        # without the blocks the model misses the growth: the terms matter here
        bare = ErrorStateModel.from_scenario(sc, markov=False)
        x_bare, _ = propagate(bare, reference_trajectory(
            sc, res.t[:-1] + float(res.t[1] - res.t[0]) / 2), float(res.t[1] - res.t[0]),
            state_from_errors(res.error, const[:6], n=15)[0])
        x_ref = state_from_errors(res.error, const[:6], n=15)
        assert max(np.abs(x_bare[:, i] - x_ref[:, i]).max()
                   / np.abs(x_ref[:, i] - x_ref[0, i]).max() for i in range(8)) > 0.5
    x_sim = state_from_errors(res.error, const, n=model.n)
    dt = float(res.t[1] - res.t[0])
    pts = reference_trajectory(sc, res.t[:-1] + dt / 2)
    x_mod, _ = propagate(model, pts, dt, x_sim[0])
    worst = {}
    for i, name in enumerate(model.names[:9]):
        grow_sim = x_sim[:, i] - x_sim[0, i]
        scale = np.abs(grow_sim).max()
        if scale == 0.0:                       # the held vertical channel
            assert np.abs(x_mod[:, i] - x_mod[0, i]).max() == 0.0, name
            continue
        worst[name] = np.abs(x_mod[:, i] - x_sim[:, i]).max() / scale
    assert max(worst.values()) < 0.05, worst
    assert len(worst) >= 7


def test_reference_trajectory_of_a_static_base():
    sc = load_scenario(SCENARIOS / "exact-level.yaml", ["duration=1 min"])
    p = reference_trajectory(sc, np.array([10.0]))[0]
    g = _earth.gravity(_earth.wgs84(), np.sin(p.lat), 0.0)
    w_ie = _earth.OMEGA_IE * np.array([0.0, np.cos(p.lat), np.sin(p.lat)])
    np.testing.assert_allclose(p.f_n, [0.0, 0.0, g], atol=1e-8)
    np.testing.assert_allclose(p.C_s_n @ p.f_s, p.f_n, atol=1e-12)
    # omega_is^s = the Earth rate plus the table's 5 deg/s about the IMU's z
    np.testing.assert_allclose(p.C_s_n @ (p.omega_is_s - [0, 0, np.radians(5)]), w_ie,
                               atol=1e-9)


def test_the_filter_example_of_docs_dataset_runs():
    """docs/dataset.md's filterpy example, with a zero measurement: it runs, and the
    position fixes bound the position sigma while the heading's stays open."""
    from tests.helpers import ROOT
    src = (ROOT / "docs" / "dataset.md").read_text()
    block = src.split("fusing a known-position fix every 10 s:\n\n")[1].split("\n\nThe reference")[0]
    code = "\n".join(line[4:] for line in block.splitlines())
    assert "kf.update(z)" in code
    env = {"z": np.zeros(3)}
    exec(compile(code, "docs/dataset.md", "exec"), env)
    kf = env["kf"]
    sig = np.sqrt(np.diag(kf.P))
    assert sig[6] < 2e-7 and sig[2] > 1e-5
