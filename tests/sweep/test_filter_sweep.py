"""A filter sweep (a scenario with a ``filter:`` block, docs/sweep.md): the block's keys
follow FilterOptions, bad keys are one line; every run is the filter `rins filter` runs
on that run's dataset; one and two processes give the same bytes; a stopped sweep
resumes to the same file; the NEES band is the chi-square one (scipy.stats.chi2, not the
sweep's route); the plot and the summary show it."""
import dataclasses
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
from scipy.stats import chi2

from rins.cli import main
from tests.helpers import refused

CAR = """
name: {name}
duration: 120 s
imu_rate: 50 Hz
site: {{latitude: 30 deg, longitude: 108 deg, height: 100 m}}
attitude: {{heading: 30 deg, pitch: 0 deg, roll: 0 deg}}
trajectory:
  speed: 0 m/s
  segments:
    - {{type: static, duration: 20 s}}
    - {{type: accelerate, speed: 10 m/s, duration: 10 s}}
    - {{type: turn, angle: 90 deg, rate: 5 deg/s, bank: flat}}
    - {{type: cruise, duration: 200 s}}
turntable: {{scheme: continuous, rate: 6 deg/s}}
imu: {{preset: tactical_mems}}
navigation:
  vertical: free
  initial_errors: {{attitude: [0.05 deg, -0.05 deg, 0.5 deg], velocity: 0.05 m/s, position: 1 m}}
aiding:
  gnss: {{rate: 1 Hz, lever_arm: [0 m, 1 m, 1.2 m], outages: [{{start: 60 s, duration: 20 s}}]}}
output: {{rate: 1 Hz}}
seed: 3
filter: {filter}
sweep: {{runs: {runs}}}
"""
OUTAGE = (60.0, 20.0)


def write(tmp_path, name="car", filter="{}", runs=3):
    path = tmp_path / f"{name}.yaml"
    path.write_text(CAR.format(name=name, filter=filter, runs=runs))
    return path


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("filter_sweep")
    sc = write(tmp)
    outs = {}
    for label, workers in (("one", "1"), ("two", "2")):
        outs[label] = tmp / f"{label}.h5"
        assert main(["sweep", str(sc), "-o", str(outs[label]), "--workers", workers,
                     "-q"]) == 0
    return sc, tmp, outs


def test_the_block_has_a_key_for_every_field_of_filter_options(monkeypatch):
    from rins.config import filter as block
    from rins.filter import kalman
    keys = list(block.specs())
    assert keys == ["aiding"] + [f.name for f in dataclasses.fields(kalman.FilterOptions)]

    # a field added to FilterOptions is a key without more work: a word of its choices
    @dataclasses.dataclass
    class Wider(kalman.FilterOptions):
        alignment: str = dataclasses.field(default="none",
                                           metadata={"choices": ("none", "coarse")})
        settle: float = dataclasses.field(default=5.0, metadata={"kind": "time", "unit": "s"})
        mode: object = None
        window: float = 60.0
        plan: dict = dataclasses.field(default_factory=dict)
    monkeypatch.setattr(kalman, "FilterOptions", Wider)
    specs = block.specs()
    assert block.convert(specs["mode"], None, "filter.mode") is None
    assert block.convert(specs["mode"], "fine", "filter.mode") == "fine"
    assert specs["window"].default == 60.0
    assert block.convert(specs["window"], 30, "filter.window") == 30.0
    assert block.convert(specs["plan"], {"a": 1}, "filter.plan") == {"a": 1}
    assert specs["alignment"].choices == ("none", "coarse")
    assert specs["settle"].kind == "time" and specs["settle"].default == "5 s"
    assert block.convert(specs["settle"], "2 min", "filter.settle") == 120.0


@pytest.mark.parametrize("filter_block, phrases", [
    ("{gyro_bais: 0.01 deg/h}", ("filter.gyro_bais", "allowed under 'filter'", "gyro_bias")),
    ("{gyro_bias: 1 m}", ("filter.gyro_bias", "an angular rate")),
    ("{aiding: [zupt]}", ("filter.aiding", "gnss")),
    ("{states: [turn_on_bias]}", ("filter.states", "not a state")),
    ("{states: [scale_factr]}", ("filter.states", "expected names from scale_factor")),
    ("{attitude: [1 deg, 2 deg]}", ("filter.attitude", "a list of 3 (E, N, U)")),
    ("{max_step: 0 s}", ("filter.max_step", "a value > 0")),
    ("7", ("'filter'", "a mapping")),
])
def test_a_bad_filter_block_is_one_line_and_nothing_is_written(tmp_path, capsys,
                                                               filter_block, phrases):
    sc = write(tmp_path, filter=filter_block)
    refused(["sweep", sc, "-o", tmp_path / "o.h5", "-q", "--workers", "1"], capsys, *phrases)
    assert sorted(p.name for p in tmp_path.iterdir()) == [sc.name]


def test_a_filter_block_without_aiding_is_one_line(tmp_path, capsys):
    sc = write(tmp_path)
    text = sc.read_text()
    start = text.index("aiding:")
    sc.write_text(text[:start] + text[text.index("output:"):])
    refused(["sweep", sc, "-o", tmp_path / "o.h5", "-q"], capsys, "'filter'", "aiding block")


def test_one_and_two_processes_give_the_same_bytes(sweeps):
    _, _, outs = sweeps
    assert outs["one"].read_bytes() == outs["two"].read_bytes()


def test_each_run_is_the_filter_of_its_own_dataset(sweeps, tmp_path):
    # the independent route: `rins run` of run 1's scenario, then `rins filter` of it
    from rins.config import load_scenario, with_overrides
    from rins.config.sweep import run_seed
    from rins.filter import run_filter
    sc, _, outs = sweeps
    base = load_scenario(sc)
    seed = run_seed(base.seed, 1)
    one = tmp_path / "one.yaml"
    one.write_text(sc.read_text().replace("seed: 3", f"seed: {seed}")
                   .split("sweep:")[0])
    assert main(["run", str(one), "--imu", "-o", str(tmp_path / "d.h5"), "-q"]) == 0
    r = run_filter(tmp_path / "d.h5")
    with h5py.File(outs["one"], "r") as f:
        s = f["summary"]
        assert int(s["seed"][1]) == seed
        assert s["mean_nees"][1] == np.mean(r.nees[1:])
        assert s["final_horizontal"][1] == r.error["horizontal"][-1]
        np.testing.assert_array_equal(s["final_sigma_phi"][1], r.sigma["phi"][-1])
        np.testing.assert_array_equal(s["final_gyro_bias"][1], r.estimate["gyro_bias"][-1])
        rec = r.innovation["gnss"]
        assert s["nis_gnss"][1] == rec["nis"].sum() / rec["dof"].sum()
        np.testing.assert_array_equal(f["runs/1/filter/nees"][()], r.nees)
        np.testing.assert_array_equal(f["runs/1/filter/nis/gnss/nis"][()], rec["nis"])
    del with_overrides


def test_the_nees_band_is_the_chi_square_band_of_a_k_run_average(sweeps):
    _, _, outs = sweeps
    with h5py.File(outs["one"], "r") as f:
        g = f["stats/filter/0/nees"]
        K, dof = int(g.attrs["runs"]), int(g.attrs["dof"])
        assert (K, dof) == (3, 9)
        np.testing.assert_allclose(g["band"][()], chi2.ppf([0.025, 0.975], K * dof) / K,
                                   rtol=1e-10)
        runs = np.stack([f[f"runs/{r}/filter/nees"][()] for r in range(3)])
        np.testing.assert_array_equal(g["mean"][()], runs.mean(axis=0))
        lo, hi = g["band"][()]
        avg = runs.mean(axis=0)[1:]
        assert g.attrs["inside"] == np.mean((avg >= lo) & (avg <= hi))
        # the NIS band per epoch: 6 rows a GNSS fix
        n = f["stats/filter/0/nis/gnss"]
        np.testing.assert_allclose(n["hi"][()], chi2.ppf(0.975, K * 6) / K, rtol=1e-10)
        # the outage figures from the stored series and the outage of the scenario
        for r in range(3):
            t = f[f"runs/{r}/filter/t"][()]
            m = (t >= OUTAGE[0]) & (t <= sum(OUTAGE))
            ratio = f[f"runs/{r}/filter/horizontal"][()][m] / \
                f[f"runs/{r}/filter/sigma_horizontal"][()][m]
            assert f["summary/outage_inside"][r] == np.mean(ratio <= 3)
            assert f["summary/outage_peak_ratio"][r] == ratio.max()
        assert f.attrs["filter"] and f.attrs["filter_streams"] == '["gnss"]'


def test_the_bias_share_counts_the_rows_within_3_sigma_after_5_min():
    from types import SimpleNamespace
    from rins.sweep.filtered import BIAS_SETTLE, reduce
    t = np.arange(0.0, 601.0)
    n = t.shape[0]
    sig = np.full((n, 3), 1e-6)
    est = np.zeros((n, 3))
    true = np.zeros((n, 3))
    true[:, 0] = 4e-6                      # x: 4 sigma off at every row
    true[t >= 450, 1] = 2.9e-6             # y: inside; z: exact
    true[t >= 500, 1] = 3.1e-6             # y: outside from 500 s
    r = SimpleNamespace(
        t=t, nees=np.ones(n), dof=9,
        error={"horizontal": np.ones(n), "phi": np.zeros((n, 3)), "dv": np.zeros((n, 3)),
               "dlat": np.zeros(n), "dlon": np.zeros(n)},
        sigma={"north": np.ones(n), "east": np.ones(n), "phi": np.ones((n, 3)),
               "dv": np.ones((n, 3)), "dlat": np.ones(n), "dlon": np.ones(n),
               "gyro_bias": sig, "accel_bias": sig},
        estimate={"gyro_bias": est, "accel_bias": est}, innovation={})
    sc = SimpleNamespace(aiding=None)
    row, _ = reduce(sc, r, (), (true, np.zeros((n, 3))))
    late = t >= BIAS_SETTLE
    assert BIAS_SETTLE == 300.0
    np.testing.assert_array_equal(row["gyro_bias_inside"],
                                  [0.0, np.mean(t[late] < 500), 1.0])
    np.testing.assert_array_equal(row["accel_bias_inside"], [1.0, 1.0, 1.0])
    row, _ = reduce(sc, r, (), None)
    assert np.isnan(row["gyro_bias_inside"]).all() and np.isnan(row["outage_inside"])


def test_summary_and_plot_show_the_filter(sweeps, tmp_path, capsys):
    import matplotlib.image as mpimg
    _, _, outs = sweeps
    assert main(["sweep", str(outs["one"]), "--summary"]) == 0
    text = capsys.readouterr().out
    for phrase in ("average NEES of the 3 runs (9 states)", "95 % band of a 3-run average",
                   "mean NIS per scalar update, gnss", "GNSS outage:", "of 3 runs"):
        assert phrase in text, text
    png = tmp_path / "f.png"
    assert main(["plot", str(outs["one"]), "-o", str(png), "-q"]) == 0
    img = mpimg.imread(png)
    assert img.shape[0] > 500 and img.std() > 0.01


def _journal_runs(out):
    d = out.parent / (out.name + ".partial")
    return len(list(d.glob("run-*.npz"))) if d.exists() else 0


def test_a_stopped_filter_sweep_resumes_to_the_same_file(sweeps, tmp_path):
    sc, _, outs = sweeps
    out = tmp_path / "out.h5"
    cmd = [sys.executable, "-m", "rins.cli", "sweep", str(sc), "--workers", "1", "-o",
           str(out)]
    p = subprocess.Popen(cmd + ["-q"], stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while _journal_runs(out) < 1 and p.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.02)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143, err
    kept = _journal_runs(out)
    assert 0 < kept < 3 and not out.exists()
    leftovers = [x for x in os.listdir(__import__("tempfile").gettempdir())
                 if x.startswith(f"rins-sweep-{p.pid}-")]
    assert leftovers == []
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert f"{kept} of 3 runs already done, {3 - kept} to compute" in again.stdout
    assert out.read_bytes() == outs["one"].read_bytes()


@pytest.mark.slow
def test_a_dask_local_cluster_gives_the_same_bytes(sweeps):
    distributed = pytest.importorskip("distributed")
    sc, tmp, outs = sweeps
    out = tmp / "dask.h5"
    with distributed.LocalCluster(n_workers=2, processes=True, host="127.0.0.1",
                                  threads_per_worker=1, dashboard_address=None) as cluster:
        assert main(["sweep", str(sc), "-o", str(out), "-q", "--scheduler",
                     cluster.scheduler_address]) == 0
    assert out.read_bytes() == outs["one"].read_bytes()


def test_the_bias_truth_of_a_dataset_that_has_it_is_scored(tmp_path, monkeypatch, capsys):
    # /truth/imu_errors overwritten with zeros for the test (so that the error must equal
    # the estimate): the sweep reads it from each run's dataset, scores the estimates
    # against it and prints the shares instead of n/a
    from rins.sweep import filtered
    write_dataset = filtered._dataset

    def with_truth(sc, folder):
        path = write_dataset(sc, folder)
        with h5py.File(path, "r+") as f:
            for k in ("gyro_bias", "accel_bias"):
                f[f"truth/imu_errors/{k}"][...] = 0.0
        return path
    monkeypatch.setattr(filtered, "_dataset", with_truth)
    monkeypatch.setattr(filtered, "BIAS_SETTLE", 60.0)
    sc = write(tmp_path, runs=1)
    out = tmp_path / "o.h5"
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"]) == 0
    with h5py.File(out, "r") as f:
        s = f["summary"]
        np.testing.assert_array_equal(s["final_gyro_bias_error"][0], s["final_gyro_bias"][0])
        share = s["gyro_bias_inside"][0]
        assert np.isfinite(share).all() and ((share >= 0) & (share <= 1)).all()
    assert main(["sweep", str(out), "--summary"]) == 0
    text = capsys.readouterr().out
    assert "gyro bias estimate - truth within 3 sigma after 60 s, x, y, z:" in text
    assert "n/a" not in text.split("GNSS outage")[1]
