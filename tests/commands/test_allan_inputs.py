"""rins allan on recorded data: a rins dataset's /imu (measured, true, error), a CSV
record, detection by content, and one line for each bad input."""
import json

import allantools
import h5py
import numpy as np
import pytest

from rins.cli import main
from tests.helpers import refused

SCENARIO = """name: rec
duration: 40 s
imu_rate: 100 Hz
site: {latitude: 30 deg}
turntable: {scheme: continuous, rate: 6 deg/s}
imu: {preset: tactical_mems}
output: {rate: 1 Hz}
seed: 4
"""
HEADER = "t [s],dtheta_x [rad],dtheta_y [rad],dtheta_z [rad],dv_x [m/s],dv_y [m/s],dv_z [m/s]"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("allan")
    sc = d / "rec.yaml"
    sc.write_text(SCENARIO)
    data, noimu = d / "rec.dat", d / "noimu.h5"     # a dataset by its content, not its name
    assert main(["run", str(sc), "--imu", "-o", str(data), "-q"]) == 0
    assert main(["run", str(sc), "-o", str(noimu), "-q"]) == 0
    with h5py.File(data, "r") as f:
        t, th, dv = f["imu/t"][()], f["imu/dtheta"][()], f["imu/dv"][()]
        th_true, dv_true = f["imu/dtheta_true"][()], f["imu/dv_true"][()]
    csv = d / "rec.csv"
    np.savetxt(csv, np.column_stack([t, th, dv]), delimiter=",", header=HEADER,
               comments="", fmt="%.17g")
    short = d / "short.csv"
    np.savetxt(short, np.column_stack([t, th, dv])[:500], delimiter=",", header=HEADER,
               comments="", fmt="%.17g")
    junk = d / "junk.bin"
    junk.write_bytes(bytes(range(256)) * 64)
    return {"dir": d, "scenario": sc, "data": data, "noimu": noimu, "csv": csv,
            "short": short, "junk": junk, "dt": t[1] - t[0],
            "measured": np.column_stack([th, dv])[1:],
            "true": np.column_stack([th_true, dv_true])[1:]}


def _json(capsys, *args):
    assert main(["allan", *map(str, args), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _oadev(y, dt, taus):
    return np.array([allantools.oadev((c - c.mean()) / dt, rate=1 / dt, data_type="freq",
                                      taus=taus)[1] for c in y.T])


@pytest.mark.parametrize("channel", [None, "true", "error"])
def test_dataset_channels_equal_allantools(files, capsys, channel):
    rep = _json(capsys, files["data"], *(["--channel", channel] if channel else []))
    y = {None: files["measured"], "true": files["true"],
         "error": files["measured"] - files["true"]}[channel]
    ref = _oadev(y, files["dt"], np.array(rep["tau_s"]))
    got = np.array(rep["adev_si"])
    # the true increments of a turning IMU are no noise: their curve is the motion's
    np.testing.assert_allclose(got, ref, rtol=1e-9, atol=0)
    assert np.shape(rep["adev_interval_si"]) == got.shape + (2,)
    assert np.shape(rep["edf"]) == got.shape
    asked = rep["axes"]["gyro x"]["bias_instability"]["asked"]
    assert (asked is None) == (channel == "true")
    if channel != "true":
        assert asked == pytest.approx(5.1)          # the stored scenario's terms


def test_csv_record_gives_the_datasets_curve(files, capsys):
    a = _json(capsys, files["data"])
    b = _json(capsys, files["csv"])
    np.testing.assert_allclose(b["adev_si"], a["adev_si"], rtol=1e-9)
    assert b["axes"]["accel z"]["white"]["asked"] is None
    assert "rate_ramp" in b["axes"]["accel z"]
    for term in ("white", "bias_instability", "random_walk", "quantization", "rate_ramp"):
        assert b["axes"]["gyro y"][term]["sigma"] >= 0


def test_figure_of_a_record(files, tmp_path):
    out = tmp_path / "r.png"
    assert main(["allan", str(files["csv"]), "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000


@pytest.mark.parametrize("case, phrases", [
    (lambda f: [f["noimu"]], ("/imu", "rins run --imu")),
    (lambda f: [f["junk"]], ("junk.bin", "binary and not HDF5")),
    (lambda f: [f["data"], "--channel", "raw"], ("--channel", "'raw'", "measured, true, error")),
    (lambda f: [f["scenario"], "--channel", "true"], ("--channel", "a rins dataset")),
    (lambda f: [f["short"]], ("short.csv", "at least 1000 samples")),
    (lambda f: [f["data"], "--set", "seed=3"], ("--set", "a scenario as INPUT")),
    (lambda f: [f["data"], "--duration", "10 s"], ("--duration", "a scenario as INPUT")),
    (lambda f: [f["dir"] / "missing.csv"], ("missing.csv", "no such file")),
    (lambda f: [f["data"], "--layout", "psins"], ("--layout", "is a dataset")),
    (lambda f: [f["csv"], "--layout", "nonsense"], ("--layout", "'nonsense'", "layout")),
])
def test_bad_input_is_one_line_and_writes_nothing(files, capsys, tmp_path, case, phrases):
    out = tmp_path / "a.png"
    refused(["allan", *map(str, case(files)), "-o", str(out)], capsys, *phrases)
    assert not out.exists()
    out.write_bytes(b"kept")
    refused(["allan", *map(str, case(files)), "-o", str(out), "--force"], capsys, *phrases)
    assert out.read_bytes() == b"kept"
