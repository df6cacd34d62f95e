"""Format 1 files (written by rins before the streaming writer) still read; files of a
format this rins does not know are refused with one line naming the attribute."""
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from rins.config.scenario import parse_scenario, with_overrides
from rins.dataset import FORMAT_V1, DatasetFormatError, read_dataset, write_dataset
from rins.simulation import simulate

# written by rins 0.1.0 at commit f15654c (format 1: no dimension scales, /imu gzip 4,
# the output groups contiguous):
#   rins run scenarios/paper-3.1-rotating.yaml --set "duration=20 s" --set "imu_rate=10 Hz"
#       --set "imu.accel.bias=[30 ug, -20 ug, 50 ug]" --imu -o format1.h5
FORMAT1 = Path(__file__).parent / "data" / "format1.h5"


def test_format_1_reads_as_format_2(tmp_path):
    old = read_dataset(FORMAT1)
    assert old["attrs"]["format"] == FORMAT_V1
    sc = parse_scenario(old["attrs"]["scenario"])       # the stored scenario re-runs
    res = simulate(sc)
    write_dataset(tmp_path / "new.h5", res)
    new = read_dataset(tmp_path / "new.h5")
    assert set(old) == set(new) | {"imu"}
    for g in ("truth", "nav", "error"):
        # format 2 adds /truth/imu_errors (the true sensor errors), format 1 has none
        assert set(old[g]) == set(new[g]) - {"imu_errors"}, g
        for k, v in old[g].items():
            assert v.shape == new[g][k].shape, (g, k)
            np.testing.assert_allclose(v, new[g][k], rtol=1e-12, atol=1e-15, err_msg=f"{g}/{k}")
    assert old["imu"]["dtheta"].shape == (201, 3)
    np.testing.assert_array_equal(old["imu"]["t"], np.arange(201) * 0.1)
    only = read_dataset(FORMAT1, groups=("error",))
    assert set(only) == {"attrs", "error"}


@pytest.mark.parametrize("value", ["rins-dataset 9", None])
def test_unknown_format_is_refused_naming_the_attribute(tmp_path, value):
    p = tmp_path / "odd.h5"
    shutil.copy(FORMAT1, p)
    with h5py.File(p, "r+") as f:
        if value is None:
            del f.attrs["format"]
        else:
            f.attrs["format"] = value
    with pytest.raises(DatasetFormatError) as e:
        read_dataset(p)
    msg = str(e.value)
    assert "\n" not in msg and str(p) in msg and "format" in msg
    if value:
        assert value in msg and "rins-dataset 2" in msg


def test_override_round_trip_of_the_fixture():
    # the fixture's scenario is an ordinary scenario of this version
    sc = parse_scenario(read_dataset(FORMAT1)["attrs"]["scenario"])
    assert with_overrides(sc, ["duration=20 s"]).n_out == 21
