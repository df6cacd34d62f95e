"""``rins mechanize`` on hostile datasets (issue 21): each class of ``tests.io.helpers``
on the increments it navigates (/imu/dv) ends with one line, exit 2, no output, the
input unchanged; so does an HDF5 record (the csv layout's names as datasets)."""
import h5py
import numpy as np
import pytest

from rins.cli import main
from tests.io.helpers import CLASSES, assert_refused, base_dataset, digest, make_hostile


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return base_dataset(tmp_path_factory.mktemp("mechanize_hostile"))


@pytest.fixture(scope="module")
def record(base, tmp_path_factory):
    """The base run's /imu as an HDF5 record (t, dtheta_*, dv_* with units)."""
    path = tmp_path_factory.mktemp("mechanize_record") / "rec.h5"
    with h5py.File(base) as f, h5py.File(path, "w") as g:
        t, th, dv = f["imu/t"][()], f["imu/dtheta"][()], f["imu/dv"][()]
        for name, v, u in (("t", t, "s"), *((f"dtheta_{c}", th[:, i], "rad")
                                           for i, c in enumerate("xyz")),
                           *((f"dv_{c}", dv[:, i], "m/s") for i, c in enumerate("xyz"))):
            g[name] = v
            g[name].attrs["units"] = u
    return path


@pytest.mark.parametrize("cls", list(CLASSES))
def test_mechanize_refuses(base, tmp_path, capsys, cls):
    bad = make_hostile(base, tmp_path / "bad.h5", cls, "/imu/dv")
    out = tmp_path / "m.h5"
    inputs = {bad: digest(bad)}
    status = main(["mechanize", str(bad), "-o", str(out), "-q"])
    # (a missing /imu/dv and one of another length were one line before the guard too)
    phrase = {"missing": "with /imu/dtheta and /imu/dv",
              "wrong shape": "samples for its scenario"}.get(cls)
    line = assert_refused(status, capsys.readouterr().err, cls, tmp_path, inputs, out, phrase)
    assert "/imu/dv" in line or phrase


@pytest.mark.parametrize("cls", list(CLASSES))
def test_mechanize_hdf5_record_refuses(record, tmp_path, capsys, cls):
    bad = make_hostile(record, tmp_path / "rec.h5", cls, "/dv_x", text=True)
    out = tmp_path / "m.h5"
    inputs = {bad: digest(bad)}
    status = main(["mechanize", str(bad), "--layout", "hdf5", "--init", "lat=30 deg",
                   "--init", "lon=108 deg", "--init", "h=0 m", "--init", "heading=0 deg",
                   "--init", "pitch=0 deg", "--init", "roll=0 deg", "--init", "at-rest", "-o", str(out), "-q"])
    phrase = {"missing": "a dataset '/dv_x'", "wrong shape": "datasets of one length",
              "wrong dtype": "numbers, got values of type"}.get(cls)
    assert_refused(status, capsys.readouterr().err, cls, tmp_path, inputs, out, phrase)


def test_mechanize_reads_the_good_files(base, record, tmp_path):
    assert main(["mechanize", str(base), "-o", str(tmp_path / "m.h5"), "-q"]) == 0
    assert main(["mechanize", str(record), "--layout", "hdf5", "--init", "lat=30 deg",
                 "--init", "lon=108 deg", "--init", "h=0 m", "--init", "heading=0 deg",
                 "--init", "pitch=0 deg", "--init", "roll=0 deg", "--init", "at-rest",
                 "-o", str(tmp_path / "m2.h5"), "-q"]) == 0
    with h5py.File(tmp_path / "m2.h5") as f:
        assert np.isfinite(f["nav/lat"][()]).all()
