"""A dataset as the PyData stack opens it: xarray through h5netcdf, every group with time
as its coordinate (the dimension scales of format 2)."""
import h5py
import numpy as np
import pytest
import xarray as xr

from tests.helpers import SCENARIOS

GROUP_DIMS = {"truth": {"t", "enu", "hpr", "quaternion", "gimbal"},
              "nav": {"t", "enu", "hpr", "quaternion", "gimbal"},
              "error": {"t", "enu", "hpr"}, "imu": {"t", "xyz", "gimbal"}}


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    import subprocess
    import sys
    tmp = tmp_path_factory.mktemp("xr")
    r = subprocess.run([sys.executable, "-m", "rins.cli", "run",
                        str(SCENARIOS / "paper-3.1-rotating.yaml"), "-o", "x.h5", "-q", "--imu",
                        "--set", "duration=2 min", "--set", "output.rate=10 Hz"],
                       cwd=tmp, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return tmp / "x.h5"


@pytest.mark.parametrize("group", ["truth", "nav", "error", "imu"])
def test_every_group_opens_with_time_as_its_coordinate(path, group):
    with xr.open_dataset(path, engine="h5netcdf", group=group) as ds, h5py.File(path) as f:
        g = f[group]
        assert "t" in ds.coords and ds.t.dims == ("t",)
        np.testing.assert_array_equal(ds.t.values, g["t"][()])
        assert set(ds.dims) == GROUP_DIMS[group]
        assert not any(d.startswith("phony") for d in ds.dims)
        # /truth/imu_errors is a group of its own (opened with group="truth/imu_errors")
        names = {k for k in g if k not in ds.coords and isinstance(g[k], h5py.Dataset)}
        assert set(ds.data_vars) == names
        for name in names:
            v = ds[name]
            assert v.dims[0] == "t", name
            np.testing.assert_array_equal(v.values, g[name][()])
            assert v.attrs["units"] == g[name].attrs["units"]
            assert {"frame", "description"} <= set(v.attrs)


def test_labels_select_components(path):
    with xr.open_dataset(path, engine="h5netcdf", group="error") as ds, h5py.File(path) as f:
        assert list(ds.enu.values) == ["E", "N", "U"]
        np.testing.assert_array_equal(ds.phi.sel(enu="U").values, f["error/phi"][:, 2])
        np.testing.assert_array_equal(ds.euler.sel(hpr="heading").values, f["error/euler"][:, 0])
        # time selection on the coordinate
        assert float(ds.dh.sel(t=60.0, method="nearest").t) == 60.0
    with xr.open_dataset(path, engine="h5netcdf", group="imu") as ds:
        assert ds.dtheta.dims == ("t", "xyz") and ds.t.size == 12001
