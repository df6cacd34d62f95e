"""The reference filter (rins.filter): its feedback against the perturbation of the initial state, and its estimates against physics the
filter does not contain (the gyrocompass limit eps_E / (omega_ie cos L), the observability
that table rotation gives), its NEES against the chi-square distribution; the command's
output layout and its one-line refusals."""
import h5py
import numpy as np
import pytest
from scipy.stats import chi2

from rins.cli import main
from rins.config import load_scenario, parse_scenario, with_overrides
from rins.constants import DEG_RAD
from rins.dataset import DatasetWriter
from rins.earth import OMEGA_IE, metres_per_radian, wgs84
from rins.filter import run_filter
from rins.filter.kalman import _feedback
from rins.filter.output import write_estimate
from rins.nav.state import initial_state, new_hist
from rins.simulation import simulate
from tests.helpers import SCENARIOS

ARCMIN = DEG_RAD / 60.0


def _dataset(sc, path):
    with DatasetWriter(path, sc, force=True, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink, aiding_sink=w.aiding_sink)
    return path


def test_feedback_undoes_the_perturbation_of_the_initial_state():
    # initial_state perturbs the truth by phi, dv, dpos (computed minus true); feeding the
    # same errors back must give the truth again (to round-off)
    earth = wgs84()
    ref = np.array([0.5, 1.8, 10.0])
    q = np.array([0.9, 0.1, -0.2, 0.3])
    truth0 = {"q_s_n": (q / np.linalg.norm(q))[None], "v_n": np.array([[3.0, -2.0, 0.5]]),
              "dlat": np.array([1e-4]), "dlon": np.array([-2e-4]), "h": np.array([12.0])}

    class Init:
        attitude = np.array([1e-3, -2e-3, 5e-3])
        velocity = np.array([0.1, -0.2, 0.3])
        position = np.array([5.0, -3.0, 2.0])

    state = initial_state(earth, truth0, Init, ref)
    north_m, east_m = metres_per_radian(earth, ref[0] + 1e-4, 12.0)
    x = np.concatenate([Init.attitude, Init.velocity, [Init.position[1] / north_m,
                                                       Init.position[0] / east_m,
                                                       Init.position[2]]])
    hist = new_hist(state)
    _feedback(state, hist, x, free=True)
    d = state[0:4] - truth0["q_s_n"][0]
    # the rotation vectors compose to second order (|phi|^2 ~ 3e-5): exp(phi) exp(-phi) = I
    assert np.max(np.abs(d)) < 1e-12
    np.testing.assert_allclose(state[4:7], truth0["v_n"][0], atol=1e-14)
    np.testing.assert_allclose(state[7:9], [1e-4, -2e-4], atol=1e-15)
    np.testing.assert_allclose(state[9], 12.0, atol=1e-12)
    np.testing.assert_allclose(hist[6:9], truth0["v_n"][0], atol=1e-14)


@pytest.fixture(scope="module")
def static_runs(tmp_path_factory):
    """The filter on scenarios/filter-static.yaml for the three tables of issue 12."""
    folder = tmp_path_factory.mktemp("filter")
    base = load_scenario(SCENARIOS / "filter-static.yaml")
    tables = {"none": ["turntable.scheme=none"],
              "continuous": ["turntable.scheme=continuous", "turntable.rate=5 deg/s"],
              "four_position": ["turntable.scheme=four_position", "turntable.dwell=5 min"]}
    out = {}
    for name, over in tables.items():
        sc = with_overrides(base, over)
        path = _dataset(sc, folder / f"{name}.h5")
        out[name] = (sc, path, run_filter(path))
    return out


def test_without_rotation_heading_sits_at_the_gyrocompass_limit(static_runs):
    sc, _, r = static_runs["none"]
    # heading 0, no table angle: the IMU's x axis points East
    eps_E = sc.imu.gyro.bias[0]
    limit = eps_E / (OMEGA_IE * np.cos(sc.site.latitude))
    phi_U, sigma = r.error["phi"][-1, 2], r.sigma["phi"][-1, 2]
    # phi_E' = ... - phi_U Omega cos L - eps_E = 0 at rest: phi_U = -eps_E / (Omega cos L)
    assert phi_U < 0
    assert abs(abs(phi_U) / limit - 1.0) < 0.2
    # and the filter says so: its heading sigma is that of the unseparated bias
    assert abs(phi_U) < 3 * sigma
    assert sigma > 0.8 * limit
    # the east gyro bias stays at its prior, the north one is estimated
    s0, s1 = r.sigma["gyro_bias"][0], r.sigma["gyro_bias"][-1]
    assert s1[0] > 0.95 * s0[0]
    assert s1[1] < 0.5 * s0[1]


@pytest.mark.parametrize("table", ["continuous", "four_position"])
def test_rotation_brings_heading_below_one_arcmin(static_runs, table):
    _, _, r = static_runs[table]
    phi_U, sigma = r.error["phi"][-1, 2], r.sigma["phi"][-1, 2]
    assert abs(phi_U) < 1 * ARCMIN
    assert abs(phi_U) < 3 * sigma
    assert sigma < 0.5 * ARCMIN


def test_four_position_makes_the_level_gyro_biases_observable(static_runs):
    s0 = static_runs["four_position"][2].sigma["gyro_bias"][0]
    s1 = static_runs["four_position"][2].sigma["gyro_bias"][-1]
    assert np.all(s1[:2] <= s0[:2] / 3)
    # continuous rotation cancels their effect on the navigation without estimating them
    c0 = static_runs["continuous"][2].sigma["gyro_bias"][0]
    c1 = static_runs["continuous"][2].sigma["gyro_bias"][-1]
    assert np.all(c1[:2] > 0.9 * c0[:2])


def test_car_nees_and_the_outage(tmp_path):
    # 3 seeds of the car: the per-epoch average of 3 NEES of 9 states is chi2(27)/3 for a
    # consistent filter; a filter whose sigma were off by 1.5x would put almost every
    # epoch outside its 95 % band, a consistent one about 5 % (correlated in time, so the
    # fraction's spread is wider than binomial: at least 80 % inside is asked)
    base = load_scenario(SCENARIOS / "filter-car.yaml")
    seeds = 3
    outage = base.aiding.gnss.outages[0]
    nees = []
    for seed in range(seeds):
        r = run_filter(_dataset(with_overrides(base, [f"seed={seed + 100}"]),
                                tmp_path / f"car{seed}.h5"))
        nees.append(r.nees[1:])
        m = (r.t >= outage[0]) & (r.t <= outage[0] + outage[1])
        north_m, east_m = metres_per_radian(wgs84(), float(r.truth["lat"][m][0]), 100.0)
        sig_h = np.hypot(r.sigma["dlat"][m] * north_m, r.sigma["dlon"][m] * east_m)
        assert np.all(r.error["horizontal"][m] <= 3 * sig_h)
        assert r.error["horizontal"][m].max() > 1.0      # the outage is felt
        # the innovations of a consistent filter: nu^2 / S averages 1 per scalar update
        g = r.innovation["gnss"]
        assert g["t"].shape[0] == r.updates["gnss"] == g["dof"].sum()
        assert 0.9 < g["nis"].sum() / g["dof"].sum() < 1.1
        assert np.allclose(np.bincount(g["component"].astype(int)), g["epoch_t"].shape[0])
        # the metre sigmas on /error's axes, by the WGS-84 radii written out here
        a, e2 = 6378137.0, 6.69437999014e-3
        lat, h = r.truth["lat"], r.truth["h"]
        w = 1 - e2 * np.sin(lat) ** 2
        np.testing.assert_allclose(r.sigma["north"], r.sigma["dlat"] * (a * (1 - e2) / w ** 1.5
                                                                         + h), rtol=1e-12)
        np.testing.assert_allclose(r.sigma["east"], r.sigma["dlon"] * (a / w ** 0.5 + h)
                                   * np.cos(lat), rtol=1e-12)
    avg = np.mean(nees, axis=0)
    lo, hi = chi2.ppf([0.025, 0.975], seeds * 9) / seeds
    inside = np.mean((avg >= lo) & (avg <= hi))
    assert inside >= 0.8, (inside, avg.mean())
    assert 0.8 * 9 < avg.mean() < 1.2 * 9


def test_estimate_file_layout_and_xarray(static_runs, tmp_path):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    _, path, r = static_runs["none"]
    out = tmp_path / "est.h5"
    assert main(["filter", str(path), "-o", str(out), "-q"]) == 0
    with h5py.File(out, "r") as f:
        assert f.attrs["format"] == "rins-dataset 2"
        assert f["nees"].attrs["dof"] == 7              # held vertical channel
        for g, names in {"sigma": ("phi", "dv", "dlat", "dlon", "dh", "gyro_bias",
                                   "accel_bias"),
                         "estimate": ("gyro_bias", "accel_bias"), "nees": ("nees",),
                         "error": ("phi", "dv", "horizontal")}.items():
            for n in names:
                assert f[g][n].shape[0] == r.t.shape[0]
                assert "units" in f[g][n].attrs
    with h5py.File(out, "r") as f, h5py.File(path, "r") as src:
        # the input's streams copied, bit for bit; the innovations of every stream fused
        for sensor in src["aiding"]:
            for k in src["aiding"][sensor]:
                assert f["aiding"][sensor][k][()].tobytes() == \
                    src["aiding"][sensor][k][()].tobytes()
        for sensor in r.aiding:
            inn, ep = f["innovation"][sensor], f["innovation"][sensor]["epoch"]
            assert inn["nu"].shape == inn["S"].shape == inn["t"].shape
            assert ep["nis"].shape == ep["t"].shape and (inn["S"][()] > 0).all()
        assert f["sigma"]["north"].attrs["units"] == "m"
    import rins
    assert set(rins.read_dataset(out)["innovation"]) == set(r.aiding)
    for g in ("error", "sigma", "estimate", "nees", "truth", "nav"):
        ds = xr.open_dataset(out, engine="h5netcdf", group=g)
        assert "t" in ds.coords and ds.sizes["t"] == r.t.shape[0]
        ds.close()
    np.testing.assert_array_equal(h5py.File(out, "r")["sigma"]["phi"][()], r.sigma["phi"])


def test_command_refusals_are_one_line(static_runs, tmp_path, capsys):
    _, path, _ = static_runs["none"]

    def run(*args):
        status = main(["filter", *map(str, args)])
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0, err
        return status, err

    no_imu = tmp_path / "noimu.h5"
    sc = parse_scenario("name: x\nduration: 2 min\naiding: {zupt: {}}\n")
    with DatasetWriter(no_imu, sc) as w:
        simulate(sc, sink=w.sink, aiding_sink=w.aiding_sink)
    status, err = run(no_imu, "-o", tmp_path / "a.h5")
    assert status == 2 and "/imu" in err
    newer = tmp_path / "newer.h5"
    newer.write_bytes(path.read_bytes())
    with h5py.File(newer, "a") as f:
        f.attrs["format"] = "rins-dataset 99"
    status, err = run(newer, "-o", tmp_path / "b.h5")
    assert status == 2 and "/format" in err and "rins-dataset 99" in err
    status, err = run(path, "-o", tmp_path / "c.h5", "--aiding", "gnss")
    assert status == 2 and "/aiding/gnss" in err
    status, err = run(tmp_path / "missing.h5", "-o", tmp_path / "d.h5")
    assert status == 2 and "no such file" in err
    (tmp_path / "e.h5").write_text("keep")
    status, err = run(path, "-o", tmp_path / "e.h5")
    assert status == 2 and "--force" in err
    assert (tmp_path / "e.h5").read_text() == "keep"
    for name in "abcd":
        assert not (tmp_path / f"{name}.h5").exists()


def _replace(g, name, value):
    del g[name]
    g[name] = value


# each a way a file's aiding stream can be wrong, and a word of the one-line refusal;
# before, each was fused (the times rounded to the nearest sample, the NaN carried into
# the estimate) or ended in a traceback (LinAlgError: Singular matrix for a zero noise)
BAD_STREAMS = {
    "reversed": (lambda g: _replace(g, "t", g["t"][()][::-1]), "strictly increasing"),
    "duplicated": (lambda g: _replace(g, "t", np.repeat(g["t"][()][:g["t"].shape[0] // 2 + 1],
                                                        2)[:g["t"].shape[0]]),
                   "strictly increasing"),
    "half a sample off": (lambda g: _replace(g, "t", g["t"][()] - 0.005), "sample grid"),
    "NaN time": (lambda g: g["t"].__setitem__(3, np.nan), "finite times"),
    "NaN fix": (lambda g: g["v_n"].__setitem__((5, 1), np.nan), "finite values"),
    "1-D v_n": (lambda g: _replace(g, "v_n", g["v_n"][()][:, 0]), "shape"),
    "no epoch": (lambda g: (_replace(g, "t", np.empty(0)), _replace(g, "v_n", np.empty((0, 3)))),
                 "non-empty"),
    "zero noise": (lambda g: g.attrs.__setitem__("noise", 0.0), ">= 1e-09"),
    "1e-200 noise": (lambda g: g.attrs.__setitem__("noise", 1e-200), ">= 1e-09"),
    "NaN noise": (lambda g: g.attrs.__setitem__("noise", np.nan), "finite 1-sigma"),
    "after the run": (lambda g: _replace(g, "t", g["t"][()] + 3600.0), "within (0"),
}


@pytest.mark.parametrize("case", sorted(BAD_STREAMS))
def test_an_aiding_stream_the_filter_cannot_fuse_is_one_line(static_runs, tmp_path, capsys,
                                                             case):
    _, path, _ = static_runs["none"]
    bad = tmp_path / "bad.h5"
    bad.write_bytes(path.read_bytes())
    mutate, phrase = BAD_STREAMS[case]
    with h5py.File(bad, "a") as f:
        mutate(f["aiding/zupt"])
    before = bad.read_bytes()
    status = main(["filter", str(bad), "-o", str(tmp_path / "e.h5"), "-q"])
    err = capsys.readouterr().err.strip()
    assert status == 2 and err.count("\n") == 0 and err.startswith("rins: error: "), err
    assert "/aiding/zupt" in err and phrase in err, err
    assert bad.read_bytes() == before and not (tmp_path / "e.h5").exists()


def test_a_noise_below_the_floor_is_refused_by_rins_run_too(tmp_path):
    from rins.exceptions import ScenarioError
    for text, key in (("zupt: {rate: 1 Hz, noise: 1e-200 m/s}", "aiding.zupt.noise"),
                      ("position: {rate: 1 Hz, noise: 0 m}", "aiding.position.noise")):
        with pytest.raises(ScenarioError, match=">= 1e-09") as e:
            parse_scenario(f"name: x\nduration: 1 min\naiding: {{{text}}}\n")
        assert e.value.key == key
    parse_scenario("name: x\nduration: 1 min\naiding: {zupt: {rate: 1 Hz, noise: 1e-9 m/s}}\n")


def test_a_non_finite_increment_is_refused_by_filter_and_mechanize(static_runs, tmp_path,
                                                                   capsys):
    # one NaN in /imu: before, `rins filter` wrote an estimate mostly NaN and `rins
    # mechanize` a table of nan, both with exit 0
    _, path, _ = static_runs["none"]
    bad = tmp_path / "bad.h5"
    bad.write_bytes(path.read_bytes())
    with h5py.File(bad, "a") as f:
        f["imu/dtheta"][100, 0] = np.nan
    before = bad.read_bytes()
    for command in ("filter", "mechanize"):
        status = main([command, str(bad), "-o", str(tmp_path / f"{command}.h5"), "-q"])
        err = capsys.readouterr().err.strip()
        assert status == 2 and err.count("\n") == 0 and err.startswith("rins: error: "), err
        assert "non-finite" in err, err
        assert not (tmp_path / f"{command}.h5").exists()
    assert bad.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.h5"]


@pytest.mark.parametrize("delay", [1.0, 3.0])
def test_a_signal_leaves_the_existing_estimate(static_runs, tmp_path, delay):
    import signal
    import subprocess
    import sys
    import time
    _, path, _ = static_runs["none"]
    existing = tmp_path / "est.h5"
    existing.write_bytes(b"precious" * 100)
    p = subprocess.Popen([sys.executable, "-m", "rins.cli", "filter", str(path), "-o",
                          str(existing), "--force", "-q"], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=120)
    if p.returncode == 0:                # done before the signal: a whole new file
        with h5py.File(existing, "r") as f:
            assert "nees" in f
    else:
        assert p.returncode == 143, err
        assert err.strip().count("\n") == 0 and "interrupted (SIGTERM)" in err
        assert existing.read_bytes() == b"precious" * 100
    assert sorted(x.name for x in tmp_path.iterdir()) == ["est.h5"]


def test_every_stream_with_its_own_errors_stays_consistent(tmp_path):
    # the car with GNSS, a biased and drifting baro, an odometer with a scale-factor error
    # and ZUPTs at its standstills: the baro bias and the scale factor are states of the
    # filter; left as white noise (or an estimate not fed back) the filter is
    # overconfident in height and along-track speed, and its NEES far above 9
    base = load_scenario(SCENARIOS / "filter-car.yaml", [
        "aiding.baro={rate: 1 Hz, noise: 0.5 m, bias: 2 m, bias_drift: 1 m/sqrt(h)}",
        "aiding.odometer={rate: 10 Hz, noise: 0.05 m/s, scale_factor: 0.002}",
        "aiding.zupt={rate: 1 Hz}", "seed=7"])
    path = _dataset(base, tmp_path / "all.h5")
    r = run_filter(path)
    assert set(r.aiding) == {"gnss", "baro", "odometer", "zupt"}
    assert 0.7 * 9 < r.nees[1:].mean() < 1.3 * 9
    # the sensor states converge on the sensors' errors
    assert abs(r.estimate["odometer_scale_factor"][-1] - 0.002) < \
        3 * r.sigma["odometer_scale_factor"][-1]
    assert r.sigma["odometer_scale_factor"][-1] < 0.3 * 0.002
    assert r.sigma["baro_bias"][-1] < 0.5
    # the sensor states in the file (`rins filter` itself: test_estimate_file_layout_and_xarray;
    # filtering this dataset a second time through it would double the test's minute)
    out = tmp_path / "est.h5"
    write_estimate(out, r)
    with h5py.File(out, "r") as f:
        assert f["estimate"]["baro_bias"].attrs["units"] == "m"
        assert f["sigma"]["odometer_scale_factor"].shape == r.t.shape


def test_the_estimate_figure_draws_sigma_nees_nis_biases_and_the_outage(tmp_path):
    import matplotlib.pyplot as plt
    from rins.filter.plot import outages
    from rins.plot import figure
    sc = load_scenario(SCENARIOS / "filter-car.yaml", ["duration=20 min"])
    path = _dataset(sc, tmp_path / "car.h5")
    out = tmp_path / "est.h5"
    assert main(["filter", str(path), "-o", str(out), "-q"]) == 0
    with h5py.File(out, "r") as f:
        # the scenario's outage, 900-960 s, from the epochs alone (1 Hz: within a second)
        (start, end), = outages(f["aiding/gnss/t"][()])
    assert abs(start - 900) <= 1 and abs(end - 960) <= 1
    fig = figure(out)
    assert len(fig.axes) == 10
    by_label = {a.get_ylabel(): a for a in fig.axes}
    nees = by_label["NEES [1]"]
    (band,) = [p for p in nees.patches if p.get_facecolor()[:3] != (0.5, 0.5, 0.5)]
    y0, y1 = band.get_y(), band.get_y() + band.get_height()
    np.testing.assert_allclose((y0, y1), chi2.ppf([0.025, 0.975], 9), rtol=1e-12)
    north = by_label["north position error [m]"]
    spans = [p for p in north.patches if p.get_facecolor()[:3] == (0.5, 0.5, 0.5)]
    assert len(spans) == 1 and abs(spans[0].get_x() - 15.0) < 0.05    # minutes
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    for a in fig.axes:
        assert a.get_legend().get_window_extent(r).y0 >= a.get_window_extent(r).y1 - 1
    plt.close(fig)


def test_a_turning_table_makes_the_scale_factor_state_observable(tmp_path, capsys):
    # 100 ppm on the z gyro under 5 deg/s about z: 1.8 deg/h of heading drift that no
    # bias state explains; with the scale-factor states the filter finds the 100 ppm
    from rins.filter.kalman import FilterOptions
    sc = load_scenario(SCENARIOS / "filter-static.yaml", [
        "turntable.scheme=continuous", "turntable.rate=5 deg/s",
        "imu.gyro.scale_factor=[0 ppm, 0 ppm, 100 ppm]"])
    path = _dataset(sc, tmp_path / "sf.h5")
    without = run_filter(path)
    with_sf = run_filter(path, options=FilterOptions(states=("scale_factor",)))
    assert np.mean(without.nees[1:]) > 10 * without.dof           # inconsistent
    assert np.mean(with_sf.nees[1:]) < 1.5 * with_sf.dof
    est, sig = with_sf.estimate["gyro_scale_factor"][-1], with_sf.sigma["gyro_scale_factor"][-1]
    assert abs(est[2] - 100e-6) < 3 * sig[2] and sig[2] < 5e-6
    assert ("gyro_scale_factor", "z") in with_sf.learned()
    assert ("gyro_scale_factor", "x") not in with_sf.learned()   # x, y: not made observable
    out = tmp_path / "est.h5"
    assert main(["filter", str(path), "-o", str(out), "--states", "scale_factor"]) == 0
    assert "sigma below half its prior: " in capsys.readouterr().out
    with h5py.File(out, "r") as f:
        np.testing.assert_array_equal(f["estimate/gyro_scale_factor"][()],
                                      with_sf.estimate["gyro_scale_factor"])
    for words, phrase in (("scale_factor_asymmetry", "not a state of the filter"),
                          ("scale", "expected names from scale_factor")):
        assert main(["filter", str(path), "-o", str(tmp_path / "x.h5"), "--states",
                     words]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and phrase in err, err
    assert not (tmp_path / "x.h5").exists()


def test_a_dual_axis_table_makes_misalignment_and_g_sensitivity_observable(tmp_path):
    # both triads' misalignments and the gyros' g-sensitivity on dual_axis_16: without
    # their states the filter is inconsistent; with them the NEES is its dof's and every
    # term the run made observable is within 3 sigma of the scenario's value. The inner
    # axis is the IMU's x: f_x stays 0, so the accelerometer terms M[y, x], M[z, x]
    # (d f_i = M[i, j] f_j) stay at their prior
    from rins.filter.kalman import FilterOptions, _scenario_terms
    from rins.theory.error_state import AXES
    sc = load_scenario(SCENARIOS / "filter-static.yaml", [
        "turntable.scheme=dual_axis_16", "duration=40 min",
        "imu.gyro.misalignment=[20 arcsec, -30 arcsec, 40 arcsec, 20 arcsec, -20 arcsec, "
        "30 arcsec]",
        "imu.accel.misalignment=[20 arcsec, -30 arcsec, 40 arcsec, 20 arcsec, -20 arcsec, "
        "30 arcsec]", "imu.gyro.g_sensitivity=0.05 deg/h/g"])
    path = _dataset(sc, tmp_path / "mis.h5")
    without = run_filter(path)
    states = ("misalignment", "g_sensitivity")
    r = run_filter(path, options=FilterOptions(states=states))
    assert np.mean(without.nees[1:]) > 100 * without.dof
    assert np.mean(r.nees[1:]) < 1.5 * r.dof
    learned = r.learned()
    names = {k for k, _ in learned}
    assert {"gyro_misalignment", "accel_misalignment", "g_sensitivity"} <= names
    for k, axis in learned:
        if k in ("gyro_bias", "accel_bias"):
            continue
        i = AXES[r.sigma[k].shape[1]].index(axis)
        truth = _scenario_terms(sc, k)[i]
        assert abs(r.estimate[k][-1, i] - truth) < 3 * r.sigma[k][-1, i], (k, axis)
    assert ("accel_misalignment", "yx") not in learned
    assert ("accel_misalignment", "zx") not in learned


def test_the_epoch_nis_of_sequential_scalar_updates_is_the_joint_nis():
    # what /innovation/<sensor>/epoch/nis stores (the sum of nu^2 / S of the epoch's
    # scalar updates, filterpy's sequential updates) against the batch NIS nu' S^-1 nu of
    # the same epoch's rows at once, S = H P H' + R: equal for independent rows
    from filterpy.kalman import KalmanFilter
    rng = np.random.default_rng(5)
    n, m = 9, 6
    A = rng.normal(size=(n, n))
    P = A @ A.T + n * np.eye(n)
    H = rng.normal(size=(m, n))
    R = np.diag(rng.uniform(0.5, 2.0, m))
    x = rng.normal(size=n)
    z = H @ x + rng.normal(size=m)
    nu = z - H @ x
    joint = nu @ np.linalg.solve(H @ P @ H.T + R, nu)
    kf = KalmanFilter(dim_x=n, dim_z=1)
    kf.x, kf.P = x[:, None].copy(), P.copy()
    seq = 0.0
    for i in range(m):
        kf.update(np.array([[z[i]]]), R=np.array([[R[i, i]]]), H=H[i][None, :])
        seq += float(kf.y[0, 0]) ** 2 / float(kf.S[0, 0])
    assert seq == pytest.approx(joint, rel=1e-10)


def test_rins_filter_takes_the_stored_filter_block_and_the_command_line_wins(tmp_path):
    # a run whose scenario has filter: {states: [scale_factor], aiding: [zupt]}: rins
    # filter fuses only the ZUPTs and carries the scale-factor states; --states and
    # --aiding on the command line replace the block's
    path = tmp_path / "fs.h5"
    assert main(["run", str(SCENARIOS / "filter-static.yaml"), "--set", "duration=3 min",
                 "--set", "filter={states: [scale_factor], aiding: [zupt]}", "-o", str(path),
                 "-q"]) == 0
    out = tmp_path / "est.h5"
    assert main(["filter", str(path), "-o", str(out), "-q"]) == 0
    with h5py.File(out, "r") as f, h5py.File(path, "r") as src:
        assert "gyro_scale_factor" in f["estimate"] and "gyro_misalignment" not in f["estimate"]
        assert f.attrs["filter_aiding"] == "zupt"
        # the input's true biases beside the estimates, the same rows
        for k in ("gyro_bias", "accel_bias"):
            np.testing.assert_array_equal(f[f"truth/imu_errors/{k}"][()],
                                          src[f"truth/imu_errors/{k}"][()])
            assert f[f"estimate/{k}"].shape == f[f"truth/imu_errors/{k}"].shape
    assert main(["filter", str(path), "-o", str(out), "-q", "--force", "--states",
                 "misalignment", "--aiding", "zupt,position"]) == 0
    with h5py.File(out, "r") as f:
        assert "gyro_misalignment" in f["estimate"] and "gyro_scale_factor" not in f["estimate"]
        assert f.attrs["filter_aiding"] == "zupt,position"
