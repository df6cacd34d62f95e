"""/truth/imu_errors in the dataset: layout, reading, export, and datasets without it
(format 1, format 2 written before the group) still read, export and filter."""
import h5py
import numpy as np
import pytest

import rins
from rins.dataset import DatasetFormatError, DatasetWriter, read_dataset
from rins.simulation import OutputBlock, simulate

from tests.helpers import SCENARIOS, refused

STATIC = SCENARIOS / "filter-static.yaml"
OVERRIDES = ["duration=3 min", "imu.gyro.turn_on_bias=1 deg/h",
             "imu.accel.bias_instability=30 ug", "imu.accel.bias_model=gauss_markov"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(scenario, Result held whole, dataset with the group, dataset without it)."""
    d = tmp_path_factory.mktemp("imu_errors")
    sc = rins.load_scenario(STATIC, OVERRIDES)
    res = simulate(sc)
    with_, without = d / "with.h5", d / "without.h5"
    with DatasetWriter(with_, sc, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink, aiding_sink=w.aiding_sink)

    def strip(block):
        # a source without sensor truth (a record, a dataset of an earlier format 2)
        w.sink(OutputBlock(block.start, block.t, block.truth, block.nav, block.error))
    with DatasetWriter(without, sc, imu=True) as w:
        simulate(sc, sink=strip, imu_sink=w.imu_sink, aiding_sink=w.aiding_sink)
    return sc, res, with_, without


def test_layout_shapes_units_and_attributes(runs):
    sc, res, path, _ = runs
    with h5py.File(path, "r") as f:
        g = f["truth/imu_errors"]
        for name, units in (("gyro_bias", "rad/s"), ("accel_bias", "m/s^2")):
            ds = g[name]
            assert ds.shape == (sc.n_out, 3) and ds.dtype == np.float64
            assert ds.attrs["units"] == units and ds.attrs["frame"] == "s"
            assert ds.dims[0][0] == f["truth/t"]
            assert [x.decode() if isinstance(x, bytes) else x for x in ds.dims[1][0][()]] == \
                ["x", "y", "z"]
            assert ds[()].tobytes() == res.imu_errors[name].tobytes()
        for name in ("gyro_scale_factor", "gyro_misalignment", "gyro_g_sensitivity",
                     "gyro_scale_factor_asymmetry", "accel_scale_factor", "accel_misalignment",
                     "accel_scale_factor_asymmetry", "gyro_turn_on_bias", "accel_bias_constant"):
            assert name in g.attrs and name + "_units" in g.attrs, name
        assert g.attrs["gyro_misalignment"].shape == (3, 3)
        # the drawn turn-on plus the constant bias: the stored gyro bias (no Markov gyro)
        const = g.attrs["gyro_bias_constant"] + g.attrs["gyro_turn_on_bias"]
        np.testing.assert_allclose(g["gyro_bias"][()], np.broadcast_to(const, (sc.n_out, 3)),
                                   rtol=1e-15)
        assert np.ptp(g["accel_bias"][()], axis=0).min() > 0       # the Gauss-Markov states


def test_the_same_bits_with_and_without_the_group(runs):
    _, _, a, b = runs
    n = 0
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        assert "imu_errors" in fa["truth"] and "imu_errors" not in fb["truth"]
        assert fb["truth/t"].attrs.get("REFERENCE_LIST") is None or all(
            r[0] for r in fb["truth/t"].attrs["REFERENCE_LIST"])
        for g in ("truth", "nav", "error", "imu", "aiding/zupt", "aiding/position"):
            for k in fb[g]:
                if isinstance(fb[g][k], h5py.Dataset) and fb[g][k].dtype.kind == "f":
                    assert fa[g][k][()].tobytes() == fb[g][k][()].tobytes(), (g, k)
                    n += 1
    assert n > 30


def test_read_dataset_with_and_without_the_group(runs):
    _, res, a, b = runs
    d = read_dataset(a)
    assert set(d["truth"]["imu_errors"]) == {"gyro_bias", "accel_bias", "attrs"}
    assert d["truth"]["imu_errors"]["accel_bias"].tobytes() == res.imu_errors["accel_bias"].tobytes()
    old = read_dataset(b)
    assert "imu_errors" not in old["truth"]
    assert old["truth"]["lat"].tobytes() == d["truth"]["lat"].tobytes()


@pytest.mark.parametrize("damage", ["width", "rows", "type"])
def test_a_damaged_group_is_refused_naming_its_path(runs, tmp_path, damage, capsys):
    _, _, a, _ = runs
    p = tmp_path / "bad.h5"
    p.write_bytes(a.read_bytes())
    with h5py.File(p, "r+") as f:
        n = f["truth/t"].shape[0]
        del f["truth/imu_errors/gyro_bias"]
        shape = {"width": (n, 2), "rows": (n - 1, 3), "type": (n, 3)}[damage]
        f["truth/imu_errors"].create_dataset(
            "gyro_bias", data=np.zeros(shape, dtype=np.float32 if damage == "type" else float))
    with pytest.raises(DatasetFormatError, match="/truth/imu_errors/gyro_bias"):
        read_dataset(p)
    refused(["export", p, "-o", tmp_path / "out", "--groups", "truth"], capsys,
            "/truth/imu_errors/gyro_bias")
    assert not (tmp_path / "out").exists()


def test_export_truth_writes_the_biases_and_skips_them_when_absent(runs, tmp_path):
    from rins.io.export import export_dataset
    _, res, a, b = runs
    export_dataset(a, tmp_path / "a", groups=("truth",))
    lines = (tmp_path / "a" / "truth-imu_errors.csv").read_text().splitlines()
    assert lines[0] == ("t [s],gyro_bias_x [rad/s],gyro_bias_y [rad/s],gyro_bias_z [rad/s],"
                        "accel_bias_x [m/s^2],accel_bias_y [m/s^2],accel_bias_z [m/s^2]")
    v = np.loadtxt(tmp_path / "a" / "truth-imu_errors.csv", delimiter=",", skiprows=1)
    assert v.shape == (res.t.shape[0], 7)
    assert v[:, 1:4].tobytes() == res.imu_errors["gyro_bias"].tobytes()
    assert v[:, 4:].tobytes() == res.imu_errors["accel_bias"].tobytes()
    export_dataset(b, tmp_path / "b", groups=("truth",))
    assert not (tmp_path / "b" / "truth-imu_errors.csv").exists()
    assert (tmp_path / "b" / "truth.csv").read_bytes() == (tmp_path / "a" / "truth.csv").read_bytes()


def test_filter_reads_a_dataset_without_the_group(runs, tmp_path):
    from rins.cli import main
    _, _, a, b = runs
    for src, name in ((a, "ea.h5"), (b, "eb.h5")):
        assert main(["filter", str(src), "-o", str(tmp_path / name), "-q"]) == 0
    with h5py.File(tmp_path / "ea.h5", "r") as fa, h5py.File(tmp_path / "eb.h5", "r") as fb:
        assert fa["estimate/gyro_bias"][()].tobytes() == fb["estimate/gyro_bias"][()].tobytes()
