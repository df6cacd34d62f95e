"""rins mechanize (issue 14, part 2): a dataset's own /imu gives its /nav bit for bit; a
gnss-ins-sim record of a known motion (point rates) and a PSINS one (increments) match
their reference within what their own integration allows; bad input one line each."""
import os
import h5py
import numpy as np
import pytest

from rins.config import load_scenario
from rins.dataset import DatasetWriter
from rins.io.imu_record import write_gnss_ins_sim, write_psins
from rins.mechanize import mechanize_record
from rins.rotations import euler_from_quat
from rins.simulation import build_truth, simulate
from tests.helpers import SCENARIOS

SHIP = SCENARIOS / "ship-dual-axis.yaml"
STATIC = SCENARIOS / "paper-3.1-rotating.yaml"


def _run_with_imu(sc, path):
    with DatasetWriter(path, sc, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink)


def _groups(path):
    with h5py.File(path) as f:
        return {g: {k: f[g][k][()] for k in f[g] if isinstance(f[g][k], h5py.Dataset)}
                for g in ("truth", "nav", "error")}


@pytest.mark.parametrize("scenario, overrides", [
    (STATIC, ["duration=10 min", "imu.gyro.bias=0.01 deg/h", "output.imu=true"]),
    (SHIP, ["duration=2 min", "imu.accel.bias=20 ug", "output.imu=true"]),
    # a lever arm: the run stores every sample after removing the table's lever-arm term
    (STATIC, ["duration=1 min", "turntable.lever_arm=[0.1 m, 0.05 m, 0 m]",
              "output.imu=true"]),
    # the baro-damped channel: the loop fed by the dataset's own baro stream
    (SHIP, ["duration=2 min", "navigation.vertical=baro", "navigation.baro_time_constant=20 s",
            "aiding={baro: {rate: 1 Hz, noise: 0.5 m, bias: 1 m}}", "output.imu=true"]),
])
def test_own_imu_reproduces_nav_bit_for_bit(tmp_path, run_cli, scenario, overrides):
    sc = load_scenario(scenario, overrides)
    _run_with_imu(sc, tmp_path / "run.h5")
    r = run_cli("mechanize", tmp_path / "run.h5", "-o", tmp_path / "m.h5", "-q")
    assert r.returncode == 0, r.stderr
    a, b = _groups(tmp_path / "run.h5"), _groups(tmp_path / "m.h5")
    for g in ("nav", "truth", "error"):
        for k, v in a[g].items():
            if v.dtype.kind == "f":
                assert np.array_equal(v, b[g][k]), (g, k)
    # another algorithm on the same record is another solution
    r = run_cli("mechanize", tmp_path / "run.h5", "-o", tmp_path / "m2.h5", "-q",
                "--set", "navigation.algorithm=previous_sample",
                "--set", "navigation.midpoint=false", "--set", "navigation.samples=1")
    assert r.returncode == 0, r.stderr
    c = _groups(tmp_path / "m2.h5")
    if scenario == SHIP:
        assert not np.array_equal(a["nav"]["lat"], c["nav"]["lat"])


def test_init_replaces_the_reference(tmp_path):
    sc = load_scenario(SHIP, ["duration=1 min", "output.imu=true"])
    _run_with_imu(sc, tmp_path / "run.h5")
    res, ref = mechanize_record(tmp_path / "run.h5", init={"vE": 0.1})
    assert ref
    assert res.nav["v_n"][0, 0] == 0.1 and res.error["dv"][0, 0] == pytest.approx(0.1)
    # 0.1 m/s east for a minute: about 6 m east
    assert 4.0 < res.error["east"][-1] < 8.0


def _ship_record(tmp_path, minutes=2, rate=100):
    """A gnss-ins-sim results folder of the ship's motion (no turntable): point rates at
    ``rate`` Hz of a forward-right-down body, the reference in NED; and the truth."""
    sc = load_scenario(SHIP, [f"duration={minutes} min", "turntable.scheme=none",
                              f"imu_rate={rate} Hz"])
    truth, _ = build_truth(sc)
    v = truth.vehicle
    t = np.arange(sc.n_steps + 1) * sc.dt
    w = np.empty((t.shape[0], 6))
    v.body_rates(t, w)
    st = v.navigation_states(t)
    d = tmp_path / f"sim{rate}"
    write_gnss_ins_sim(d, t, w[:, :3], w[:, 3:], st["lat"], st["lon"], st["h"],
                       np.stack(euler_from_quat(st["q_b_n"]), -1), st["v_n"])
    return d, sc, w


def test_gnss_ins_sim_record_within_its_integration_error(tmp_path):
    """Point rates integrated by the trapezoidal rule (rins.io.imu_record): the increments
    are off by -dt^3/12 times the rates' second derivative per sample, which leaves an
    attitude error of about dt^2/12 |d omega/dt| and a position error g t^2/2 times the
    starting tilt dt^2/12 |C d omega/dt (0)|_h, both in dt^2: at 200 Hz the errors are 4
    times smaller than at 100 Hz (exact increments of the same motion navigate to ~1e-7 m,
    the PSINS test). Measured on the 2 min ship at 100 Hz: 1.60 cm horizontal (estimate
    1.58 cm), phi 6.7e-7 rad (estimate 5.7e-7)."""
    errs = {}
    for rate in (100, 200):
        d, sc, w = _ship_record(tmp_path, rate=rate)
        # gnss-ins-sim's own signs, not through rins's reader: the forward-right-down
        # accelerometer reads about -g on z (9.79 less the heave), the ship goes north at 10 m/s
        acc = np.loadtxt(d / "accel-0.csv", delimiter=",", skiprows=1)
        vel = np.loadtxt(d / "ref_vel.csv", delimiter=",", skiprows=1)
        assert -10.3 < acc[0, 2] < -9.3 and vel[0, 0] == pytest.approx(10.0, abs=0.5)
        res, ref = mechanize_record(d)
        assert ref and res.scenario.navigation.algorithm == "ignagni"
        dt = sc.dt
        wdot = np.abs(np.gradient(w[:, :3], dt, axis=0)).max()
        phi = np.abs(res.error["phi"]).max()
        assert phi < 2 * (dt ** 2 / 12 * wdot), (phi, dt ** 2 / 12 * wdot)
        errs[rate] = (phi, res.error["horizontal"][-1], np.abs(res.error["dv"]).max())
        # the trapezoid's attitude is off by dt^2/12 C_b^n d omega/dt at every time, so
        # starting it on the reference leaves a tilt of dt^2/12 |C_b^n d omega/dt (0)|
        # horizontally: a specific-force error g times that, t^2/2 of it in position
        from rins.rotations import dcm_from_quat
        st = build_truth(sc)[0].vehicle.navigation_states(np.zeros(1))
        wdot0 = (-3 * w[0, :3] + 4 * w[1, :3] - w[2, :3]) / (2 * dt)
        tilt = dt ** 2 / 12 * np.linalg.norm((dcm_from_quat(st["q_b_n"])[0] @ wdot0)[:2])
        estimate = 0.5 * 9.79 * tilt * sc.duration ** 2
        assert 0.8 < errs[rate][1] / estimate < 1.25, (errs[rate][1], estimate)
    for a, b in zip(errs[100], errs[200]):
        assert 3.0 < a / b < 5.0, errs          # second order in dt


def test_psins_record(tmp_path):
    """PSINS's imu [wx wy wz ax ay az t] increments and avp [pitch roll yaw(ccw) vE vN vU
    lat lon h t] of a rins run: the same increments, so the solution is the run's to the
    rounding of its initial attitude."""
    sc = load_scenario(SHIP, ["duration=1 min", "turntable.scheme=none", "output.imu=true"])
    _run_with_imu(sc, tmp_path / "run.h5")
    with h5py.File(tmp_path / "run.h5") as f:
        th, dv, t = f["imu/dtheta"][()], f["imu/dv"][()], f["imu/t"][()]
        tr = {k: f["truth"][k][()] for k in f["truth"] if isinstance(f["truth"][k], h5py.Dataset)}
        nav_h = f["nav/h"][()]
    d = tmp_path / "psins"
    write_psins(d, t, th, dv, tr["t"], tr["lat"], tr["lon"], tr["h"], tr["euler"], tr["v_n"])
    res, ref = mechanize_record(d)
    assert ref
    assert res.error["horizontal"].max() < 1e-4
    assert np.abs(res.nav["h"] - nav_h).max() < 1e-4
    # the same arrays in a MATLAB v7.3 file (HDF5, stored transposed) and as named
    # HDF5 datasets with units: the same solution
    imu = np.loadtxt(d / "imu.txt")
    avp = np.loadtxt(d / "avp.txt")
    with h5py.File(tmp_path / "trj.mat", "w") as f:
        f["imu"], f["avp"] = imu.T, avp.T
    with h5py.File(tmp_path / "rec.h5", "w") as f:
        for i, (name, unit) in enumerate([("dtheta_x", "rad"), ("dtheta_y", "rad"),
                                          ("dtheta_z", "rad"), ("dv_x", "m/s"),
                                          ("dv_y", "m/s"), ("dv_z", "m/s"), ("t", "s")]):
            f[name] = imu[:, i]
            f[name].attrs["units"] = unit
    res2, ref2 = mechanize_record(tmp_path / "trj.mat")
    assert ref2 and np.array_equal(res2.nav["lat"], res.nav["lat"])
    a0 = avp[0]
    init = {"lat": a0[6], "lon": a0[7], "h": a0[8], "heading": -a0[2], "pitch": a0[0],
            "roll": a0[1], "vE": a0[3], "vN": a0[4], "vU": a0[5]}
    res3, ref3 = mechanize_record(tmp_path / "rec.h5", init=init)
    assert not ref3 and np.array_equal(res3.nav["lat"], res.nav["lat"])


def test_csv_record_without_reference_needs_init(tmp_path, run_cli):
    p = tmp_path / "r.csv"
    rows = ["t [s],wx [deg/s],wy [deg/s],wz [deg/s],ax [m/s^2],ay [m/s^2],az [m/s^2]"]
    rows += [f"{k * 0.01!r},0,0,0,0,0,9.79" for k in range(201)]
    p.write_text("\n".join(rows) + "\n")
    r = run_cli("mechanize", p, "-o", tmp_path / "o.h5")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--init" in r.stderr
    init = ["--init", "lon=108 deg", "--init", "h=0 m", "--init", "heading=0 deg",
            "--init", "roll=0 deg"]
    for bad, phrase in ((["--init", "lat=95 deg", "--init", "pitch=0 deg"], "--init lat"),
                        (["--init", "lat=30 deg", "--init", "pitch=90 deg"], "--init pitch")):
        r = run_cli("mechanize", p, "-o", tmp_path / "o.h5", *init, *bad)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and phrase in r.stderr, r.stderr
        assert not (tmp_path / "o.h5").exists()
    # no velocity: never a silent 0 m/s (the record has no reference velocity)
    r = run_cli("mechanize", p, "-o", tmp_path / "o.h5", "--init", "lat=30 deg",
                "--init", "pitch=0 deg", *init)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "vE, vN, vU" in r.stderr and "at-rest" in r.stderr, r.stderr
    r = run_cli("mechanize", p, "-o", tmp_path / "o.h5", "--init", "lat=30 deg",
                "--init", "pitch=0 deg", "--init", "vE=0 m/s", *init)
    assert r.returncode == 2 and "vN, vU" in r.stderr and "vE=?" not in r.stderr, r.stderr
    r = run_cli("mechanize", p, "-o", tmp_path / "o.h5", "--init", "lat=30 deg",
                "--init", "pitch=0 deg", "--init", "velocity=1 m/s", *init)
    assert r.returncode == 2 and "--init velocity" in r.stderr, r.stderr
    assert not (tmp_path / "o.h5").exists()
    r = run_cli("mechanize", p, "-o", tmp_path / "o.h5", "--init", "lat=30 deg",
                "--init", "pitch=0 deg", "--init", "velocity=0 m/s", *init)
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "o.h5") as f:
        assert f["nav/t"].shape == (3,) and np.isnan(f["error/dh"][()]).all()


def _sim(tmp_path, lines, name="gyro-0.csv"):
    d = tmp_path / "sim"
    d.mkdir(exist_ok=True)
    (d / "time.csv").write_text("time (sec)\n" + "\n".join(f"{k * 0.01!r}" for k in range(5)))
    (d / "accel-0.csv").write_text("accel_x (m/s^2),accel_y (m/s^2),accel_z (m/s^2)\n" +
                                   "0,0,-9.8\n" * 5)
    (d / "gyro-0.csv").write_text("gyro_x (deg/s),gyro_y (deg/s),gyro_z (deg/s)\n" +
                                  "0,0,0\n" * 5)
    (d / name).write_text(lines)
    return d


def _rec_csv(tmp_path, header, times=None):
    p = tmp_path / "r.csv"
    times = times if times is not None else [k * 0.01 for k in range(5)]
    p.write_text(header + "\n" + "".join(f"{t!r},0,0,0,0,0,9.8\n" for t in times))
    return p


RATES = "t [s],wx [deg/s],wy [deg/s],wz [deg/s],ax [m/s^2],ay [m/s^2],az [m/s^2]"


@pytest.mark.parametrize("make, match", [
    (lambda p: p / "none.csv", "no such file"),
    (lambda p: _rec_csv(p, RATES.replace("wy [deg/s]", "wy")), "a unit for column 'wy'"),
    (lambda p: _rec_csv(p, RATES.replace("wy [deg/s]", "gy [deg/s]")), "column 3 is 'gy"),
    (lambda p: _rec_csv(p, RATES.replace("wy [deg/s]", "wy [m]")),
     "a unit of angular rate for column 'wy'"),
    (lambda p: _rec_csv(p, RATES, [0, 0.01, 0.02, 0.02, 0.04]), "increasing times; line 5"),
    (lambda p: _rec_csv(p, RATES, [0]), "at least two samples"),
    (lambda p: _rec_csv(p, RATES, [0, 0.01, 0.02]), "at least one output interval"),
    (lambda p: _sim(p, "gyro_x,gyro_y,gyro_z\n0,0,0\n" * 1), "a unit for column 'gyro_x'"),
    (lambda p: _sim(p, "gx (deg/s),gyro_y (deg/s),gyro_z (deg/s)\n0,0,0\n"), "got 'gx"),
    (lambda p: _sim(p, "time (sec)\n0\n0.01\n0.005\n0.03\n0.04\n", "time.csv"),
     "increasing times; line 4"),
    (lambda p: _sim(p, "time (sec)\n0\n", "time.csv"), "at least two samples"),
])
def test_bad_records_one_line(tmp_path, make, match):
    # in process (the command turns a ScenarioError into its one line and exit 2, as the
    # subprocess tests below show)
    from rins.exceptions import ScenarioError
    from rins.mechanize import prepare_record
    with pytest.raises(ScenarioError) as e:
        prepare_record(make(tmp_path))
    assert "\n" not in str(e.value) and match in str(e.value), str(e.value)


def test_dataset_without_imu_and_existing_output(tmp_path, run_cli):
    sc = load_scenario(STATIC, ["duration=1 min"])
    from rins.dataset import write_dataset
    write_dataset(tmp_path / "run.h5", simulate(sc))
    r = run_cli("mechanize", tmp_path / "run.h5", "-o", tmp_path / "o.h5")
    assert r.returncode == 2 and "rins run --imu" in r.stderr and r.stderr.count("\n") == 1
    (tmp_path / "o.h5").write_text("keep")
    r = run_cli("mechanize", tmp_path / "run.h5", "-o", tmp_path / "o.h5")
    assert r.returncode == 2 and "--force" in r.stderr
    assert (tmp_path / "o.h5").read_text() == "keep"
    r = run_cli("mechanize", tmp_path / "run.h5", "-o", tmp_path / "run.h5", "--force")
    assert r.returncode == 2 and "the record itself" in r.stderr


def test_the_layout_is_read_from_the_content_not_the_name(tmp_path, run_cli):
    # a rins dataset named .dat was read as a CSV; a FIFO was "no such file"
    sc = load_scenario(STATIC, ["duration=1 min", "output.imu=true"])
    from rins.dataset import DatasetWriter
    with DatasetWriter(tmp_path / "run.dat", sc, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink)
    r = run_cli("mechanize", tmp_path / "run.dat", "-o", tmp_path / "o.h5", "-q")
    assert r.returncode == 0, r.stderr
    (tmp_path / "text.h5").write_text("t [s],wx [deg/s]\n0,0\n")
    os.mkfifo(tmp_path / "fifo")
    for name, phrase in (("text.h5", "signature is missing"), ("fifo", "a FIFO")):
        r = run_cli("mechanize", tmp_path / name, "-o", tmp_path / "x.h5")
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and phrase in r.stderr, r.stderr
    assert not (tmp_path / "x.h5").exists()
