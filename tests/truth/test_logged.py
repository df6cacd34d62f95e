"""trajectory.file (issue 14, part 1): a logged trajectory smoothed into a quintic spline,
checked against the analytic vehicle it was logged from, navigated error-free; the file
checks one line each."""
import math

import h5py
import numpy as np
import pytest
import yaml

from rins import earth as _earth
from rins.config import load_scenario, parse_scenario
from rins.exceptions import ScenarioError
from rins.io.trajectory_file import read_trajectory, write_csv
from rins.rotations import euler_from_quat
from rins.simulation import build_truth, simulate
from rins.truth.logged import LoggedVehicle
from tests.helpers import SCENARIOS

SHIP = SCENARIOS / "ship-dual-axis.yaml"


def _export(sc, path, rate=10.0):
    """The truth of ``sc`` at ``rate`` [Hz] as a CSV log; returns the truth's vehicle."""
    truth, _ = build_truth(sc)
    t = np.arange(int(round(sc.duration * rate)) + 1) / rate
    st = truth.vehicle.navigation_states(t)
    write_csv(path, t, st["lat"], st["lon"], st["h"],
              np.stack(euler_from_quat(st["q_b_n"]), -1), st["v_n"])
    return truth.vehicle


def _logged_scenario(sc0, path, **extra):
    raw = yaml.safe_load(sc0.text)
    raw.pop("site")
    raw.pop("attitude")
    raw["trajectory"] = {"file": str(path), **extra}
    return parse_scenario(yaml.safe_dump(raw))


@pytest.fixture(scope="module")
def ship_log(tmp_path_factory):
    sc0 = load_scenario(SHIP, ["duration=5 min"])
    path = tmp_path_factory.mktemp("log") / "ship.csv"
    vehicle = _export(sc0, path)
    return sc0, path, vehicle


def test_smoothed_path_follows_the_analytic_vehicle_between_rows(ship_log):
    """States and body rates of the spline through 10 Hz rows against the analytic ship
    (an independent route: closed-form kinematics) at every 100 Hz sample time."""
    sc0, path, v0 = ship_log
    sc = _logged_scenario(sc0, path)
    veh, _ = build_truth(sc)
    veh = veh.vehicle
    ts = np.arange(1, 30000) * 0.01 + 0.003
    a, b = veh.navigation_states(ts), v0.navigation_states(ts)
    earth = _earth.wgs84()
    r_m, r_n = _earth.radii_array(earth, np.sin(b["lat"]))
    north = (a["lat"] - b["lat"]) * (r_m + b["h"])
    east = (a["lon"] - b["lon"]) * (r_n + b["h"]) * np.cos(b["lat"])
    assert np.hypot(north, east).max() < 1e-6        # the acceptance asks 1 mm
    assert np.abs(a["h"] - b["h"]).max() < 1e-6
    assert np.abs(a["v_n"] - b["v_n"]).max() < 1e-5
    wa, wb = np.empty((ts.shape[0], 6)), np.empty((ts.shape[0], 6))
    veh.body_rates(ts, wa)
    v0.body_rates(ts, wb)
    # quintic interpolation at 10 Hz of 8-10 s ship motion: rates to ~1e-6 relative
    assert np.abs(wa[:, :3] - wb[:, :3]).max() < 1e-6      # rad/s (ship rates ~0.1)
    assert np.abs(wa[:, 3:] - wb[:, 3:]).max() < 1e-4      # m/s^2
    res = dict(sc.trajectory.residual)
    assert res["horizontal"] < 1e-9 and res["velocity"] < 1e-5


def test_rates_are_the_derivatives_of_the_states(ship_log):
    """omega_nb^b from the rates kernel against a central difference of the DCM of the
    states kernel: the same polynomial."""
    sc0, path, _ = ship_log
    veh = LoggedVehicle(read_trajectory(path))
    t = np.array([12.34, 100.05, 250.0])
    h = 1e-4
    from rins.rotations import dcm_from_euler
    e = [veh.state(t + s * h)["euler"] for s in (-1, 0, 1)]
    C = [dcm_from_euler(x[:, 0], x[:, 1], x[:, 2]) for x in e]
    dC = (C[2] - C[0]) / (2 * h)
    W = np.swapaxes(C[1], 1, 2) @ dC                    # [omega_nb^b x]
    w_nb = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1)
    st = veh.state(t)
    lat = veh.lat0 + st["dlat"]
    earth = veh.earth
    r_m, r_n = _earth.radii_array(earth, np.sin(lat))
    v = st["v_n"]
    w_in = np.stack([-v[:, 1] / (r_m + st["h"]),
                     earth[2] * np.cos(lat) + v[:, 0] / (r_n + st["h"]),
                     earth[2] * np.sin(lat) + v[:, 0] * np.tan(lat) / (r_n + st["h"])], -1)
    w_ib = w_nb + np.einsum("nji,nj->ni", C[1], w_in)
    out = np.empty((3, 6))
    veh.body_rates(t, out)
    assert np.abs(out[:, :3] - w_ib).max() < 1e-9


def test_round_trip_navigation_closes(ship_log):
    """Error-free navigation of the logged ship (5 min here; the 1 h voyage in the slow
    test and tools/logged_round_trip.py) stays on the smoothed path and on the original."""
    sc0, path, v0 = ship_log
    sc = _logged_scenario(sc0, path)
    assert sc.trajectory.moving and sc.site.latitude == pytest.approx(sc0.site.latitude)
    r = simulate(sc)
    assert r.error["horizontal"].max() < 1e-3
    assert np.abs(r.error["dh"]).max() < 1e-3
    b = v0.navigation_states(r.t)
    assert np.abs(r.nav["lat"] - b["lat"]).max() * 6.4e6 < 1e-3


def test_round_trip_of_the_one_hour_voyage(tmp_path):
    """The acceptance: the shipped 1 h voyage exported at 10 Hz and read back closes to
    <= 1 cm horizontal (measured 1.08 mm) and the smoothed path stays within 1 mm of the
    log (measured 2.6e-9 m against the original truth between the rows). ~10 s."""
    sc0 = load_scenario(SHIP)
    assert sc0.duration == 3600.0
    v0 = _export(sc0, tmp_path / "ship.csv")
    sc = _logged_scenario(sc0, tmp_path / "ship.csv")
    r = simulate(sc)
    assert r.error["horizontal"][-1] <= 0.01
    b = v0.navigation_states(r.t)
    earth = _earth.wgs84()
    r_m, r_n = _earth.radii_array(earth, np.sin(b["lat"]))
    hor = np.hypot((r.nav["lat"] - b["lat"]) * r_m,
                   (r.nav["lon"] - b["lon"]) * r_n * np.cos(b["lat"]))
    assert hor.max() <= 0.01
    # the smoothed path between the rows (mid-sample times) against the original truth
    ts = np.arange(sc.n_steps) * sc.dt + 0.005
    a = build_truth(sc)[0].vehicle.navigation_states(ts)
    c = v0.navigation_states(ts)
    r_m, r_n = _earth.radii_array(earth, np.sin(c["lat"]))
    hor = np.hypot((a["lat"] - c["lat"]) * r_m, (a["lon"] - c["lon"]) * r_n * np.cos(c["lat"]))
    assert hor.max() <= 1e-3 and np.abs(a["h"] - c["h"]).max() <= 1e-3
    assert dict(sc.trajectory.residual)["horizontal"] <= 1e-3


def test_ned_log_is_the_same_trajectory(ship_log, tmp_path):
    """The same log written in NED with a forward-right-down body reads to the same
    smoothed path (the frame conversion checked through DCMs, not through the names)."""
    sc0, path, _ = ship_log
    enu = read_trajectory(path)
    text = path.read_text().splitlines()
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    # the FRD body in NED: C_frd^ned = P C_b^n P with P swapping x, y and negating z
    from rins.rotations import dcm_from_euler
    P = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])
    C = P @ dcm_from_euler(*np.radians(data[:, 4:7]).T) @ P
    yaw = np.arctan2(C[:, 1, 0], C[:, 0, 0])
    pitch = -np.arcsin(C[:, 2, 0])
    roll = np.arctan2(C[:, 2, 1], C[:, 2, 2])
    ned = np.column_stack([data[:, :4], np.degrees(np.column_stack([yaw, pitch, roll])),
                           data[:, 8], data[:, 7], -data[:, 9]])
    p2 = tmp_path / "ned.csv"
    np.savetxt(p2, ned, delimiter=",", fmt="%.17g", comments="",
               header="t [s],lat [deg],lon [deg],h [m],yaw [deg],pitch [deg],roll [deg],"
                      "vN [m/s],vE [m/s],vD [m/s]")
    assert text[0].startswith("t [s]")
    log = read_trajectory(p2, "ned")
    np.testing.assert_allclose(log.heading, enu.heading, atol=1e-12)
    np.testing.assert_allclose(log.pitch, enu.pitch, atol=1e-12)
    np.testing.assert_allclose(log.roll, enu.roll, atol=1e-12)
    np.testing.assert_allclose(log.v_n, enu.v_n, atol=1e-12)


def test_hdf5_logs_and_rins_datasets(ship_log, tmp_path):
    """An HDF5 log with units attributes and a rins dataset's /truth read as the CSV."""
    sc0, path, _ = ship_log
    csv_log = read_trajectory(path)
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    p = tmp_path / "log.h5"
    with h5py.File(p, "w") as f:
        for i, (name, unit) in enumerate([("t", "s"), ("lat", "deg"), ("lon", "deg"),
                                          ("h", "m"), ("heading", "deg"), ("pitch", "deg"),
                                          ("roll", "deg")]):
            f.create_dataset(name, data=data[:, i]).attrs["units"] = unit
    log = read_trajectory(p)
    np.testing.assert_array_equal(log.dlat, csv_log.dlat)
    assert log.v_n is None
    with h5py.File(p, "a") as f:
        del f["pitch"].attrs["units"]
    with pytest.raises(ScenarioError, match="a unit for column '/pitch'"):
        read_trajectory(p)
    from rins.dataset import write_dataset
    sc = load_scenario(SHIP, ["duration=60 s", "output.rate=10 Hz"])
    res = simulate(sc)
    write_dataset(tmp_path / "run.h5", res)
    log = read_trajectory(tmp_path / "run.h5")
    np.testing.assert_array_equal(log.h, res.truth["h"])
    assert log.span == 60.0


def _csv(tmp_path, header, rows, name="bad.csv"):
    p = tmp_path / name
    p.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return p


HEADER = "t [s],lat [deg],lon [deg],h [m],heading [deg],pitch [deg],roll [deg]"


def _rows(n=20, dt=0.1):
    return [[k * dt, 30.0 + 1e-6 * k * dt, 108.0, 0.0, 10.0, 0.0, 0.0] for k in range(n)]


def test_a_log_is_read_in_blocks_with_the_same_values_and_line_numbers(tmp_path,
                                                                     monkeypatch):
    # streamed: floats per row, never the text's cells; the block size changes nothing
    from rins.io import trajectory_file as tf
    rows = _rows(40)
    whole = read_trajectory(_csv(tmp_path, HEADER, rows, "a.csv"))
    monkeypatch.setattr(tf, "BLOCK_ROWS", 7)
    blocked = read_trajectory(_csv(tmp_path, HEADER, rows, "b.csv"))
    for name in ("t", "dlat", "dlon", "h", "heading", "pitch", "roll"):
        assert np.array_equal(getattr(whole, name), getattr(blocked, name)), name
    bad = rows[:30] + [[3.0, "x", 108, 0, 10, 0, 0]] + rows[31:]
    with pytest.raises(ScenarioError, match="line 32, column 'lat \\[deg\\]' is 'x'"):
        read_trajectory(_csv(tmp_path, HEADER, bad, "c.csv"))
    with pytest.raises(ScenarioError, match="line 12 has 0"):      # a blank row inside
        read_trajectory(_csv(tmp_path, HEADER, rows[:10] + [[]] + rows[10:], "d.csv"))
    # blank rows at the end are no rows; a byte-order mark is no part of the header
    p = _csv(tmp_path, HEADER, rows + [[], []], "e.csv")
    p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())
    assert np.array_equal(read_trajectory(p).h, whole.h)


@pytest.mark.parametrize("header, rows, match", [
    (HEADER.replace("lat [deg]", "lat"), _rows(), "a unit for column 'lat'"),
    (HEADER.replace("lat [deg]", "latitude [deg]"), _rows(), "column 2 is 'latitude"),
    (HEADER.replace(",roll [deg]", ""), [r[:6] for r in _rows()], "a column 'roll'"),
    (HEADER.replace("h [m]", "h [deg]"), _rows(), "a unit of length for column 'h'"),
    # units are units, never arithmetic: these negated or zeroed the column
    (HEADER.replace("heading [deg]", "heading [-deg]"), _rows(), "column 'heading'"),
    (HEADER.replace("lat [deg]", "lat [deg*0]"), _rows(), "column 'lat'"),
    (HEADER + ",vE [m/s]", [r + [0] for r in _rows()], "all of vE, vN, vU or none"),
    (HEADER, _rows()[:4], "at least 6 rows"),
    (HEADER, _rows()[:5] + [[0.5, "nan", 108, 0, 10, 0, 0]] + _rows()[6:],
     "line 7, column 'lat' is nan"),
    (HEADER, _rows()[:5] + [[0.5, "x", 108, 0, 10, 0, 0]] + _rows()[6:],
     "line 7, column 'lat \\[deg\\]' is 'x'"),
    (HEADER, _rows()[:5] + [[0.35, 30, 108, 0, 10, 0, 0]] + _rows()[6:],
     "increasing times; line 7"),
    (HEADER, _rows()[:5] + _rows()[7:], "without gaps; line 7"),
    (HEADER, _rows()[:8] + [[0.8, 30.0, 108.0, 1.0, 10.0, 0.0, 0.0]] + _rows()[9:],
     "jump at line 10, column 'h'"),
    (HEADER, _rows()[:8] + [[0.8, 30.0, 108.0, 0.0, 20.0, 0.0, 0.0]] + _rows()[9:],
     "jump at line 10, column 'heading'"),
])
def test_bad_logs_get_one_line(tmp_path, header, rows, match):
    p = _csv(tmp_path, header, rows)
    with pytest.raises(ScenarioError, match=match) as e:
        read_trajectory(p)
    assert "\n" not in str(e.value) and p.name in str(e.value)
    assert e.value.key == "trajectory.file"


def test_heading_through_north_is_no_jump(tmp_path):
    rows = [[k * 0.1, 30.0, 108.0, 0.0, (355.0 + 2.0 * k * 0.1) % 360, 0.0, 0.0]
            for k in range(60)]
    log = read_trajectory(_csv(tmp_path, HEADER, rows))
    assert np.all(np.diff(log.heading) > 0)


def test_scenario_keys_with_a_file(tmp_path, run_cli):
    p = _csv(tmp_path, HEADER, _rows(60), "ok.csv")
    base = f"name: x\nduration: 5 s\ntrajectory: {{file: {p}}}\nnavigation: {{vertical: free}}\n"
    sc = parse_scenario(base)
    assert sc.trajectory.file == str(p) and sc.trajectory.moving
    assert sc.attitude.heading == pytest.approx(math.radians(10.0))
    assert parse_scenario(sc.text) == sc
    for extra, key in (("site: {latitude: 10 deg}\n", "site"),
                       ("attitude: {heading: 1 deg}\n", "attitude")):
        with pytest.raises(ScenarioError, match="nothing with trajectory.file") as e:
            parse_scenario(base + extra)
        assert e.value.key == key
    with pytest.raises(ScenarioError, match="at most the span of trajectory.file") as e:
        parse_scenario(base.replace("5 s", "6 s"))
    with pytest.raises(ScenarioError, match="a knot spacing from two row intervals") as e:
        parse_scenario(base.replace("file: ", "smoothing: 0.1 s, file: "))
    assert e.value.key == "trajectory.smoothing"
    with pytest.raises(ScenarioError, match="0 m/s with trajectory.file"):
        parse_scenario(base.replace("file: ", "speed: 1 m/s, file: "))
    with pytest.raises(ScenarioError, match="no such file"):
        parse_scenario(base.replace(str(p), str(tmp_path / "none.csv")))
    # relative to the scenario file's folder
    (tmp_path / "s.yaml").write_text(base.replace(str(p), "ok.csv"))
    assert load_scenario(tmp_path / "s.yaml").trajectory.file == str(p)
    r = run_cli("run", tmp_path / "s.yaml", "-o", tmp_path / "o.h5", "--imu")
    assert r.returncode == 0, r.stderr
    assert "trajectory file" in r.stdout and "smoothed path is within" in r.stdout
    with h5py.File(tmp_path / "o.h5") as f:
        assert "trajectory_residual_horizontal" in f.attrs
        nav = f["nav/lat"][()], f["nav/q_s_n"][()]
    # the dataset names its log by the resolved path: rins mechanize rebuilds its truth
    r = run_cli("mechanize", tmp_path / "o.h5", "-o", tmp_path / "m.h5", "-q")
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "m.h5") as f:
        assert np.array_equal(f["nav/lat"][()], nav[0])
        assert np.array_equal(f["nav/q_s_n"][()], nav[1])
    r = run_cli("run", tmp_path / "s.yaml", "-o", tmp_path / "o2.h5", "--set", "duration=1 min")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "at most the span of trajectory.file" in r.stderr


def test_noisy_log_smoothed(ship_log, tmp_path):
    """1 cm of white noise on the positions and 0.01 deg on the attitude of the 10 Hz
    ship log (seeded): a least-squares quintic with knots every 1 s leaves the noise in
    the residual (rms sigma sqrt(1 - p / n) per axis, p ~ 305 coefficients of n = 3001
    rows) and follows the true path to ~sigma sqrt(p / n) = 0.32 sigma per axis."""
    sc0, path, v0 = ship_log
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    header = path.read_text().splitlines()[0]
    rng = np.random.default_rng(14)
    sigma, sigma_att = 0.01, 0.01
    earth = _earth.wgs84()
    lat = np.radians(data[:, 1])
    r_m, r_n = _earth.radii_array(earth, np.sin(lat))
    noisy = data.copy()
    n = data.shape[0]
    noisy[:, 1] += np.degrees(sigma * rng.standard_normal(n) / r_m)
    noisy[:, 2] += np.degrees(sigma * rng.standard_normal(n) / (r_n * np.cos(lat)))
    noisy[:, 3] += sigma * rng.standard_normal(n)
    noisy[:, 4:7] += sigma_att * rng.standard_normal((n, 3))
    p = tmp_path / "noisy.csv"
    np.savetxt(p, noisy, delimiter=",", header=header, comments="", fmt="%.17g")
    # unsmoothed, the spline goes through the noise (4 m/s^2 second differences, no jump)
    assert dict(_logged_scenario(sc0, p).trajectory.residual)["horizontal"] < 1e-9
    sc = _logged_scenario(sc0, p, smoothing="1 s")
    res = dict(sc.trajectory.residual)
    keep = np.sqrt(1 - 305 / n)
    assert 0.9 * keep < res["horizontal_rms"] / (sigma * np.sqrt(2)) < 1.1 * keep
    assert 0.9 * keep < res["height_rms"] / sigma < 1.1 * keep
    veh = build_truth(sc)[0].vehicle
    ts = np.arange(1, 30000) * 0.01
    a, b = veh.navigation_states(ts), v0.navigation_states(ts)
    rb_m, rb_n = _earth.radii_array(earth, np.sin(b["lat"]))
    north = (a["lat"] - b["lat"]) * rb_m
    assert np.sqrt(np.mean(north ** 2)) < 0.5 * sigma
    assert np.sqrt(np.mean((a["h"] - b["h"]) ** 2)) < 0.5 * sigma
    r = simulate(sc)
    assert r.error["horizontal"].max() < 1e-3          # on its own (smoothed) path
