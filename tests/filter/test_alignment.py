"""Alignment from the measurements (rins.filter.alignment, ``rins filter --align``): the
analytic coarse alignment against the gyrocompass error equation (signs and sizes, with
and without a turning table), its prior against the closed-form bound, the filter on a
dataset with its /truth removed scored against the truth kept aside, the GNSS-course
start, and the one-line refusals."""
import shutil

import h5py
import numpy as np
import pytest

from rins.cli import main
from rins.config import load_scenario, parse_scenario, with_overrides
from rins.constants import DEG_H_RAD_S, DEG_RAD
from rins.dataset import DatasetWriter
from rins.earth import OMEGA_IE, gravity, wgs84
from rins.filter import FilterOptions, run_filter
from rins.filter import alignment as al
from rins.rotations import dcm_from_euler, dcm_from_quat, quat_conj, quat_from_dcm, quat_multiply
from rins.simulation import simulate
from rins.truth.turntable import from_config
from tests.helpers import SCENARIOS, refused

ARCMIN = DEG_RAD / 60.0
ARCSEC = ARCMIN / 60.0
UG = 9.80665e-6
LAT = 30 * DEG_RAD


def _dataset(sc, path):
    with DatasetWriter(path, sc, force=True, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink, aiding_sink=w.aiding_sink)
    return path


def _without_truth(path):
    bare = path.with_name(path.stem + "-bare.h5")
    shutil.copy(path, bare)
    with h5py.File(bare, "a") as f:
        del f["truth"]
    return bare


def _expected_phi(eps_n, nabla_n, g):
    """The gyrocompass error equation at rest (ENU; phi: C_n^{n'} = I - [phi x]): the
    computed up is the measured specific force, the computed east is omega x up."""
    wc = OMEGA_IE * np.cos(LAT)
    return np.array([-nabla_n[1] / g, nabla_n[0] / g,
                     -eps_n[0] / wc + nabla_n[0] * np.tan(LAT) / g])


def test_coarse_alignment_error_is_that_of_the_gyrocompass_equation():
    # increments written by hand: a level body at heading 30 deg, no table, constant
    # biases; the TRIAD's error must be the closed form's, sign and size
    earth = wgs84()
    g = gravity(earth, np.sin(LAT), 0.0)
    C_b_n = dcm_from_euler(30 * DEG_RAD, 0.0, 0.0)
    w_n = np.array([0.0, OMEGA_IE * np.cos(LAT), OMEGA_IE * np.sin(LAT)])
    f_n = np.array([0.0, 0.0, g])
    eps_b = np.array([0.01, -0.02, 0.005]) * DEG_H_RAD_S
    nab_b = np.array([30.0, -20.0, 50.0]) * UG
    dt, K = 0.01, 6000
    th = np.tile((C_b_n.T @ w_n + eps_b) * dt, (K, 1))
    dv = np.tile((C_b_n.T @ f_n + nab_b) * dt, (K, 1))
    table = from_config({"scheme": "none"})
    c = al.static_coarse(th, dv, np.arange(1, K + 1) * dt, dt, table, earth, (LAT, 0.0, 0.0),
                         np.zeros(3), np.zeros(3))
    phi = al.small_angle(c.C_b_n, C_b_n)
    want = _expected_phi(C_b_n @ eps_b, C_b_n @ nab_b, g)
    # heading -3.1 arcmin, level 4 and 2.5 arcsec: the linearisation holds to 1e-3
    np.testing.assert_allclose(phi, want, rtol=2e-3, atol=1e-3 * ARCSEC)
    assert c.still[0] < 1e-12 and c.still[1] < 1e-15


@pytest.fixture(scope="module")
def turning(tmp_path_factory):
    """60 s at rest on a table turning at 5 deg/s, biases only (no noise), output at the
    IMU rate so that the truth's table angles give an independent mean C_s^b."""
    sc = parse_scenario(
        "name: turning\nduration: 60 s\nimu_rate: 100 Hz\n"
        "site: {latitude: 30 deg, longitude: 108 deg, height: 0 m}\n"
        "attitude: {heading: 40 deg, pitch: 0.1 deg, roll: -0.2 deg}\n"
        "turntable: {scheme: continuous, rate: 5 deg/s}\n"
        "imu:\n  gyro: {bias: [0.01 deg/h, -0.02 deg/h, 0.005 deg/h]}\n"
        "  accel: {bias: [30 ug, -20 ug, 50 ug]}\n"
        "navigation: {vertical: fixed}\n"
        "output: {rate: 100 Hz, imu: true}\n")
    path = _dataset(sc, tmp_path_factory.mktemp("align") / "turning.h5")
    with h5py.File(path) as f:
        d = {k: f[f"imu/{k}"][1:] for k in ("dtheta", "dv")}
        d["alpha"] = f["truth/turntable_angle"][()]
        d["euler"] = f["truth/euler"][0]
    return sc, d


def test_the_table_is_taken_out_of_the_coarse_alignment(turning):
    sc, d = turning
    earth = wgs84()
    g = gravity(earth, np.sin(LAT), 0.0)
    K = d["dtheta"].shape[0]
    table = from_config(sc.turntable.config())
    c = al.static_coarse(d["dtheta"], d["dv"], np.arange(1, K + 1) * sc.dt, sc.dt, table,
                         earth, (LAT, 0.0, 0.0), np.zeros(3), np.zeros(3))
    C_b_n = dcm_from_euler(*d["euler"])
    # the IMU-frame biases reach the body-frame means through the mean of Rz(alpha) of the
    # truth's table angles (trapezoid over the samples' output rows)
    ca, sa = np.cos(d["alpha"]), np.sin(d["alpha"])
    Rz = np.zeros((ca.shape[0], 3, 3))
    Rz[:, 0, 0], Rz[:, 0, 1], Rz[:, 1, 0], Rz[:, 1, 1], Rz[:, 2, 2] = ca, -sa, sa, ca, 1.0
    M = 0.5 * (Rz[1:] + Rz[:-1]).mean(axis=0)
    want = _expected_phi(C_b_n @ M @ sc.imu.gyro.bias, C_b_n @ M @ sc.imu.accel.bias, g)
    phi = al.small_angle(c.C_b_n, C_b_n)
    # 300 deg of table turn in the window: the x/y biases mostly cancel, the table's own
    # 0.087 rad/s must go to below 1e-3 of the Earth rate
    assert abs(want[2]) > 0.3 * ARCMIN
    np.testing.assert_allclose(phi, want, atol=0.02 * abs(want[2]))
    np.testing.assert_allclose(c.M, M, atol=1e-4)


def test_the_prior_of_the_coarse_alignment_is_the_closed_form_bound():
    # the TRIAD's Jacobian through the bias and noise covariances against the textbook
    # bound (accelerometer bias / g, gyro bias / (omega_ie cos L) with the ARW over T)
    earth = wgs84()
    g = gravity(earth, np.sin(LAT), 0.0)
    C_b_n = np.eye(3)
    w_n = np.array([0.0, OMEGA_IE * np.cos(LAT), OMEGA_IE * np.sin(LAT)])
    dt, K = 0.01, 6000
    th = np.tile(w_n * dt, (K, 1))
    dv = np.tile(np.array([0.0, 0.0, g]) * dt, (K, 1))
    arw = np.full(3, 0.0005 * DEG_RAD / 60.0)           # 0.0005 deg/sqrt(h)
    vrw = np.full(3, 20 * UG)                           # 20 ug/sqrt(Hz)
    c = al.static_coarse(th, dv, np.arange(1, K + 1) * dt, dt, from_config({"scheme": "none"}),
                         earth, (LAT, 0.0, 0.0), arw, vrw)
    sg, sa = 0.01 * DEG_H_RAD_S, 20 * UG
    P = c.J_gyro @ c.M * sg ** 2 @ c.M.T @ c.J_gyro.T + c.J_accel @ c.M * sa ** 2 @ \
        c.M.T @ c.J_accel.T + c.W
    want = al.closed_form_sigma(sg, sa, sa, arw[0], vrw[0], K * dt, LAT, g)
    np.testing.assert_allclose(np.sqrt(np.diag(P)), want, rtol=0.01)
    # and the heading term is the gyrocompass limit: 2.6 arcmin of bias, 1 of noise
    assert 2.5 * ARCMIN < want[2] < 3.2 * ARCMIN
    assert np.allclose(C_b_n, c.C_b_n, atol=1e-9)


def test_correlated_prior_holds_the_phi_of_the_sensor_errors():
    # x = (phi, b) with phi = K b + w: the prior's covariance is that of samples drawn so
    rng = np.random.default_rng(3)
    n = 5
    P = np.diag([9.0, 9.0, 9.0, 4.0, 1.0])
    K = np.zeros((3, n))
    K[:, 3:] = rng.normal(size=(3, 2))
    W = np.diag([0.1, 0.2, 0.3])
    out = al.correlated_prior(P, K, W)
    b = rng.normal(size=(200000, 2)) * np.sqrt([4.0, 1.0])
    phi = b @ K[:, 3:].T + rng.normal(size=(200000, 3)) * np.sqrt(np.diag(W))
    x = np.concatenate([phi, b], axis=1)
    np.testing.assert_allclose(out, np.cov(x.T), atol=0.05 * np.max(out))


@pytest.fixture(scope="module")
def static_bare(tmp_path_factory):
    """The static case of docs/filter.md, 5 min without a table, and its copy without
    /truth."""
    base = load_scenario(SCENARIOS / "filter-static.yaml")
    sc = with_overrides(base, ["duration=5 min"])
    folder = tmp_path_factory.mktemp("align")
    full = _dataset(sc, folder / "static.h5")
    return sc, full, _without_truth(full)


def _heading_error(nav_q_s_n, full, j):
    """phi_U of the filter's body attitude at row j against the truth file's (its Euler
    angles and table attitude), computed here."""
    with h5py.File(full) as f:
        euler, q_s_n_true = f["truth/euler"][j], f["truth/q_s_n"][j]
    q_b_n_true = quat_from_dcm(dcm_from_euler(*euler))
    q_s_b = quat_multiply(quat_conj(q_b_n_true), q_s_n_true)
    C_nav = dcm_from_quat(quat_multiply(nav_q_s_n, quat_conj(q_s_b)))
    A = C_nav @ dcm_from_euler(*euler).T
    return -0.5 * (A[1, 0] - A[0, 1])


def test_without_truth_the_static_filter_reaches_the_gyrocompass_limit(static_bare, tmp_path):
    sc, full, bare = static_bare
    out = tmp_path / "est.h5"
    assert main(["filter", str(bare), "-o", str(out), "--align", "-q"]) == 0
    with h5py.File(out) as f:
        assert {"nav", "sigma", "estimate", "innovation", "aiding"} <= set(f)
        assert not {"truth", "error", "nees"} & set(f)
        assert f.attrs["alignment"] == "static"
        q_end = f["nav/q_s_n"][-1]
        sigma = f["sigma/phi"][-1, 2]
    # heading 0, no table: x points East; phi_U -> -eps_E / (omega_ie cos L) = -2.64'
    limit = sc.imu.gyro.bias[0] / (OMEGA_IE * np.cos(sc.site.latitude))
    err = _heading_error(q_end, full, -1)
    assert err < 0 and abs(abs(err) / limit - 1.0) < 0.2
    assert abs(err) < 3 * sigma and abs(sigma / limit - 1.0) < 0.2
    # the figure of an estimate without /error draws
    from rins.filter.plot import figure
    figure(out)


def test_the_aligned_filter_on_a_dataset_with_truth_reports_the_coarse_error(static_bare):
    _, full, bare = static_bare
    r = run_filter(full, options=FilterOptions(alignment="static"))
    rep = r.alignment
    # the truth is only scored against: with it or without it, the same solution, bit for bit
    rb = run_filter(bare, options=FilterOptions(alignment="static"))
    for k in ("q_s_n", "v_n", "lat", "lon", "h"):
        np.testing.assert_array_equal(r.nav[k], rb.nav[k])
    np.testing.assert_array_equal(r.sigma["phi"], rb.sigma["phi"])
    assert rep["mode"] == "static" and rep["t"] == 60.0
    # the coarse error is the filter's error at the start row, within 3 of its sigma
    assert np.all(np.abs(rep["error"]) < 3 * rep["sigma"])
    np.testing.assert_allclose(rep["error"][2], _heading_error(r.nav["q_s_n"][60], full, 60),
                               atol=1e-3 * ARCMIN)
    # the prior is the closed-form bound (same inputs, two routes)
    np.testing.assert_allclose(rep["sigma"], rep["bound"], rtol=0.02)


@pytest.mark.slow
def test_four_position_alignment_without_truth(tmp_path):
    # the acceptance case: 10 min coarse + fine on a 4-position table, /truth removed
    base = load_scenario(SCENARIOS / "filter-static.yaml")
    sc = with_overrides(base, ["duration=10 min", "turntable.scheme=four_position",
                               "turntable.dwell=2 min"])
    full = _dataset(sc, tmp_path / "four.h5")
    r = run_filter(_without_truth(full), options=FilterOptions(alignment="static"))
    err = _heading_error(r.nav["q_s_n"][-1], full, -1)
    sigma = r.sigma["phi"][-1, 2]
    assert abs(err) < 3 * sigma
    C = dcm_from_quat(r.nav["q_s_n"][-1])
    limit = np.sqrt(np.sum((C[0] * r.sigma["gyro_bias"][-1]) ** 2)) / \
        (OMEGA_IE * np.cos(sc.site.latitude))
    assert abs(sigma / limit - 1.0) < 0.2


def test_gnss_course_starts_a_moving_car_without_truth(tmp_path):
    base = load_scenario(SCENARIOS / "filter-car.yaml")
    sc = with_overrides(base, ["duration=4 min", "aiding.gnss.outages=[]"])
    full = _dataset(sc, tmp_path / "car.h5")
    r = run_filter(_without_truth(full), options=FilterOptions(alignment="auto"))
    rep = r.alignment
    # the MEMS gyrocompass bound is degrees: auto takes the course, once at 2 m/s
    assert rep["mode"] == "gnss" and 60.0 < rep["t"] < 70.0
    j = int(rep["t"])
    err0 = _heading_error(r.nav["q_s_n"][j], full, j)
    assert abs(err0) < 3 * rep["sigma"][2]
    # the body's forward axis along the course: the heading is the car's 30 deg
    assert abs(rep["euler"][0] - 30 * DEG_RAD) < 3 * rep["sigma"][2]
    err1 = _heading_error(r.nav["q_s_n"][-1], full, -1)
    assert abs(err1) < 3 * r.sigma["phi"][-1, 2]


def test_refusals_of_an_alignment_the_record_cannot_give(static_bare, tmp_path, capsys):
    _, full, bare = static_bare
    out = tmp_path / "o.h5"
    refused(["filter", bare, "-o", out], capsys, "no /truth", "--align")
    refused(["filter", full, "-o", out, "--align", "gnss"], capsys, "GNSS")
    refused(["filter", full, "-o", out, "--align", "north"], capsys, "--align", "north",
            "static")
    refused(["filter", full, "-o", out, "--align", "--align-time", "1 h"], capsys,
            "--align-time")
    assert not out.exists()
    # a car that never stands still, aided by an odometer only
    sc = parse_scenario(
        "name: moving\nduration: 40 s\nimu_rate: 100 Hz\n"
        "trajectory:\n  speed: 10 m/s\n  segments:\n"
        "    - {type: turn, angle: 90 deg, rate: 5 deg/s, bank: flat}\n"
        "    - {type: accelerate, speed: 15 m/s, duration: 20 s}\n"
        "imu: {preset: tactical_mems}\n"
        "aiding: {odometer: {rate: 10 Hz}}\noutput: {rate: 1 Hz, imu: true}\n")
    moving = _without_truth(_dataset(sc, tmp_path / "moving.h5"))
    keep = tmp_path / "keep.h5"
    keep.write_bytes(b"kept")
    refused(["filter", moving, "-o", keep, "--force", "--align", "--align-time", "20 s"],
            capsys, "does not stand still", "GNSS")
    assert keep.read_bytes() == b"kept"


def test_a_non_finite_increment_in_the_window_is_named(static_bare, tmp_path, capsys):
    _, _, bare = static_bare
    bad = tmp_path / "nan.h5"
    shutil.copy(bare, bad)
    with h5py.File(bad, "a") as f:
        a = f["imu/dtheta"][()]
        a[100, 0] = np.nan
        f["imu/dtheta"][...] = a
    refused(["filter", bad, "-o", tmp_path / "o.h5", "--align"], capsys, "/imu sample 100",
            "non-finite")
    refused(["filter", bare, "-o", tmp_path / "o.h5", "--align", "gnss", "--align-speed",
             "0 m/s"], capsys, "--align-speed")
    assert not (tmp_path / "o.h5").exists()
