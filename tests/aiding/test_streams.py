"""The aiding streams (rins.aiding): their noise against the specification, the GNSS lever
arm against a hand-computed offset and against the derivative of the antenna position,
outages and standstill, seeds, blocking, the dataset layout and the scenario's checks."""
import numpy as np
import pytest

from rins import aiding as aiding_pkg
from rins.aiding import models as streams_mod
from rins.config import parse_scenario
from rins.earth import metres_per_radian, wgs84
from rins.exceptions import ScenarioError
from rins.simulation import build_truth, simulate

STATIC = """
name: aid
duration: 1 h
imu_rate: 20 Hz
attitude: {heading: 90 deg}
aiding:
  gnss: {rate: 10 Hz, position_noise: [1 m, 2 m, 3 m], velocity_noise: [0.1 m/s, 0.2 m/s, 0.3 m/s],
         lever_arm: [1 m, 2 m, 3 m], outages: [{start: 10 min, duration: 100 s}]}
  baro: {rate: 10 Hz, noise: 0.5 m, bias: 3 m}
  odometer: {rate: 10 Hz, noise: 0.05 m/s}
  zupt: {rate: 10 Hz, noise: 0.02 m/s}
  position: {rate: 10 Hz, noise: [0.1 m, 0.2 m, 0.3 m]}
"""


@pytest.fixture(scope="module")
def static_streams():
    sc = parse_scenario(STATIC)
    truth, earth = build_truth(sc)
    out = {}
    for sensor, block in aiding_pkg.streams(sc, truth.vehicle, earth):
        out.setdefault(sensor, []).append(block)
    return sc, {s: {k: np.concatenate([b[k] for b in bl]) for k in bl[0]}
                for s, bl in out.items()}


def _metres(sc, lat, lon, h):
    """ENU metres of (lat, lon, h) from the site (independent of rins.aiding's helper)."""
    north_m, east_m = metres_per_radian(wgs84(), sc.site.latitude, sc.site.height)
    return np.column_stack([(lon - sc.site.longitude) * east_m,
                            (lat - sc.site.latitude) * north_m, h - sc.site.height])


def test_noise_matches_the_specification(static_streams):
    sc, st = static_streams
    n = st["zupt"]["t"].shape[0]
    assert n == 36000                              # 1 h at 10 Hz, all at standstill
    # the sample standard deviation of N = 36000 draws is within 0.4 % (1 sigma) of the
    # true one: 3 % is a margin of 8 sigma, and a wrong factor (sqrt 2, a variance for a
    # sigma, the wrong axis) is far outside it
    tol = 0.03
    pos = _metres(sc, st["position"]["lat"], st["position"]["lon"], st["position"]["h"])
    np.testing.assert_allclose(pos.std(axis=0), [0.1, 0.2, 0.3], rtol=tol)
    np.testing.assert_allclose(np.abs(pos.mean(axis=0)), 0.0, atol=4 * 0.3 / np.sqrt(n))
    np.testing.assert_allclose(st["zupt"]["v_n"].std(axis=0), [0.02] * 3, rtol=tol)
    np.testing.assert_allclose(st["odometer"]["speed"].std(), 0.05, rtol=tol)
    np.testing.assert_allclose(st["baro"]["h"].std(), 0.5, rtol=tol)
    np.testing.assert_allclose(st["baro"]["h"].mean(), 3.0, atol=4 * 0.5 / np.sqrt(n))
    g = st["gnss"]
    gp = _metres(sc, g["lat"], g["lon"], g["h"])
    np.testing.assert_allclose(gp.std(axis=0), [1, 2, 3], rtol=tol)
    np.testing.assert_allclose(g["v_n"].std(axis=0), [0.1, 0.2, 0.3], rtol=tol)


def test_gnss_lever_arm_on_a_static_vehicle(static_streams):
    # heading 90 deg: body y (forward) points East, body x (right) South, z Up, so the
    # antenna at [1, 2, 3] m in the body sits 2 m East, 1 m South and 3 m Up
    sc, st = static_streams
    g = st["gnss"]
    gp = _metres(sc, g["lat"], g["lon"], g["h"])
    n = gp.shape[0]
    np.testing.assert_allclose(gp.mean(axis=0), [2.0, -1.0, 3.0], atol=4 * 3 / np.sqrt(n))
    np.testing.assert_allclose(g["v_n"].mean(axis=0), 0.0, atol=4 * 0.3 / np.sqrt(n))


def test_outages_and_epochs(static_streams):
    sc, st = static_streams
    t = st["gnss"]["t"]
    assert not np.any((t >= 600) & (t < 700))
    assert t.shape[0] == 36000 - 1000               # 100 s at 10 Hz dropped
    np.testing.assert_allclose(st["baro"]["t"], np.arange(1, 36001) / 10.0)
    # every epoch on an IMU sample time (20 Hz)
    assert np.all(np.abs(t * 20 - np.rint(t * 20)) < 1e-9)


def test_gnss_velocity_lever_arm_is_the_rate_of_the_antenna_position():
    # a car turning at 10 deg/s with the antenna 2 m ahead and 1 m right: the antenna's
    # velocity differs from the vehicle's by omega x l (0.35 m/s); the stream's velocity
    # must equal the central difference of its own positions (noise ~1 nm)
    sc = parse_scenario("""
name: turn
duration: 60 s
trajectory:
  speed: 10 m/s
  segments: [{type: cruise, duration: 10 s}, {type: turn, angle: 300 deg, rate: 10 deg/s},
             {type: cruise, duration: 20 s}]
navigation: {vertical: free}
aiding:
  gnss: {rate: 100 Hz, position_noise: 1e-9 m, velocity_noise: 1e-9 m/s,
         lever_arm: [1 m, 2 m, 0.5 m]}
""")
    truth, earth = build_truth(sc)
    block = dict(next(aiding_pkg.streams(sc, truth.vehicle, earth))[1])
    t = block["t"]
    lat, lon, h = block["lat"], block["lon"], block["h"]
    north_m, east_m = metres_per_radian(earth, float(lat.mean()), 0.0)
    e, n, u = lon * east_m, lat * north_m, h
    dt = t[1] - t[0]
    v_fd = np.column_stack([(x[2:] - x[:-2]) / (2 * dt) for x in (e, n, u)])
    v = block["v_n"][1:-1]
    veh = truth.vehicle.navigation_states(t[1:-1])["v_n"]
    turning = (t[1:-1] > 15) & (t[1:-1] < 35)
    lever_v = np.linalg.norm(v - veh, axis=1)[turning]
    assert lever_v.min() > 0.3                       # the lever arm's share is there
    # the finite difference's error: (dt^2 / 6) |v''| ~ 1e-5 m/s, the metres-per-radian
    # scale held at the mean latitude over 600 m: ~1e-7 relative
    np.testing.assert_allclose(v[turning], v_fd[turning], atol=2e-4)


def test_streams_do_not_depend_on_blocking_and_follow_the_seed(monkeypatch):
    sc = parse_scenario(STATIC.replace("duration: 1 h", "duration: 20 min"))
    truth, earth = build_truth(sc)

    def gather(s):
        out = {}
        for sensor, block in aiding_pkg.streams(s, truth.vehicle, earth):
            out.setdefault(sensor, []).append(block)
        return {k: {n: np.concatenate([b[n] for b in v]) for n in v[0]} for k, v in out.items()}

    whole = gather(sc)
    monkeypatch.setattr(streams_mod, "BLOCK", 777)
    blocked = gather(sc)
    for s in whole:
        for k in whole[s]:
            np.testing.assert_array_equal(whole[s][k], blocked[s][k])
    other = gather(parse_scenario(STATIC.replace("duration: 1 h", "duration: 20 min")
                                  + "seed: 5\n"))
    assert not np.array_equal(other["baro"]["h"], whole["baro"]["h"])
    # one sensor's draws do not depend on the others being simulated
    alone = parse_scenario("""
name: aid
duration: 20 min
imu_rate: 20 Hz
attitude: {heading: 90 deg}
aiding:
  baro: {rate: 10 Hz, noise: 0.5 m, bias: 3 m}
""")
    np.testing.assert_array_equal(gather(alone)["baro"]["h"], whole["baro"]["h"])


def test_baro_bias_random_walk():
    # e_k = b_k + n_k with b a random walk: var(e_k - e_{k-1}) = q dt + 2 sigma^2
    sc = parse_scenario("""
name: baro
duration: 10 h
imu_rate: 10 Hz
aiding:
  baro: {rate: 1 Hz, noise: 0.2 m, bias: 0 m, bias_drift: 3 m/sqrt(h)}
""")
    truth, earth = build_truth(sc)
    h = np.concatenate([b["h"] for _, b in aiding_pkg.streams(sc, truth.vehicle, earth)])
    q = (3.0 / 60.0) ** 2                 # (m/sqrt(s))^2
    expected = q * 1.0 + 2 * 0.2 ** 2
    n = h.shape[0] - 1
    # 36000 differences (MA(1)-correlated): the sample variance is within ~1 % (1 sigma)
    np.testing.assert_allclose(np.var(np.diff(h)), expected, rtol=0.05)
    assert n == 35999


def test_zupt_only_at_standstill():
    sc = parse_scenario("""
name: car
duration: 100 s
trajectory:
  segments: [{type: static, duration: 30 s}, {type: accelerate, speed: 5 m/s, duration: 10 s},
             {type: accelerate, speed: 0 m/s, duration: 10 s}, {type: static, duration: 50 s}]
navigation: {vertical: free}
aiding: {zupt: {rate: 10 Hz}, odometer: {rate: 10 Hz, noise: 1e-6 m/s, scale_factor: 0.01}}
""")
    res = simulate(sc)
    t = res.aiding["zupt"]["t"]
    v = np.linalg.norm(build_truth(sc)[0].vehicle.navigation_states(t)["v_n"], axis=1)
    assert np.all(v < 1e-9)
    assert t.min() < 30 and t.max() > 80 and not np.any((t > 31) & (t < 49))
    # odometer: 1.01 times the forward speed
    to = res.aiding["odometer"]["t"]
    veh = build_truth(sc)[0].vehicle.navigation_states(to)
    speed = np.linalg.norm(veh["v_n"], axis=1)
    np.testing.assert_allclose(res.aiding["odometer"]["speed"], 1.01 * speed, atol=1e-5)


@pytest.mark.parametrize("text, key", [
    ("aiding: {gnss: {rate: 3 Hz}}", "aiding.gnss.rate"),           # 100/3 not whole
    ("aiding: {gnss: {rate: 200 Hz}}", "aiding.gnss.rate"),
    ("aiding: {gnss: {outages: [{start: 50 min, duration: 20 min}]}}", "aiding.gnss.outages[0]"),
    ("aiding: {gnss: {outages: [{start: -1 s, duration: 20 s}]}}", "aiding.gnss.outages[0].start"),
    ("aiding: {gnss: {outages: [{start: 1 s}]}}", "aiding.gnss.outages[0].duration"),
    ("aiding: {gnss: {position_noise: 0 m}}", "aiding.gnss.position_noise"),
    ("aiding: {baro: {noise: 1 m/s}}", "aiding.baro.noise"),
    ("aiding: {baro: {bias_drift: 1 m/h}}", "aiding.baro.bias_drift"),
    ("aiding: {odometer: {scale_factor: 0.9}}", "aiding.odometer.scale_factor"),
    ("aiding: {lidar: {rate: 1 Hz}}", "aiding.lidar"),
    ("aiding: {zupt: {rate: 1 Hz}}\ntrajectory: {speed: 1 m/s}\nnavigation: {vertical: free}",
     "aiding.zupt.rate"),
])
def test_bad_aiding_input_names_the_key(text, key):
    with pytest.raises(ScenarioError) as e:
        parse_scenario("name: x\nduration: 1 h\n" + text)
    assert e.value.key == key
    assert "\n" not in str(e.value)


def test_cli_bad_aiding_rate_is_one_line(tmp_path, capsys):
    from rins.cli import main
    p = tmp_path / "s.yaml"
    p.write_text("name: x\nduration: 1 min\naiding: {gnss: {rate: 3 Hz}}\n")
    assert main(["run", str(p), "-o", str(tmp_path / "o.h5")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "aiding.gnss.rate" in err and "divides imu_rate" in err
    assert not (tmp_path / "o.h5").exists()


def test_dataset_layout_and_xarray(tmp_path):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    from rins.cli import main
    from rins.dataset import read_dataset
    p = tmp_path / "s.yaml"
    p.write_text(STATIC.replace("duration: 1 h", "duration: 15 min"))
    out = tmp_path / "o.h5"
    assert main(["run", str(p), "-o", str(out), "-q"]) == 0
    d = read_dataset(out)["aiding"]
    assert set(d) == {"gnss", "baro", "odometer", "zupt", "position"}
    np.testing.assert_array_equal(d["gnss"]["attrs"]["position_noise"], [1, 2, 3])
    assert d["baro"]["attrs"]["noise_units"] == "m"
    for sensor, names in aiding_pkg.STREAM_META.items():
        ds = xr.open_dataset(out, engine="h5netcdf", group=f"aiding/{sensor}")
        assert "t" in ds.coords
        for name in names:
            assert ds[name].dims[0] == "t"
            assert ds[name].attrs["units"] == names[name][0]
        ds.close()
