"""The guarded HDF5 reader (``rins.io.hdf5``, issue 21): every hostile file class on
``rins.read_dataset`` and on an HDF5 ``trajectory.file`` (``rins run``), and the guard's
own rules (a good file and an in-file soft link pass, a FIFO is refused at once, a hostile
object is refused wherever it is)."""
import os
import threading

import h5py
import numpy as np
import pytest
import yaml

import rins
from rins.cli import main
from rins.config import load_scenario
from rins.dataset import DatasetFormatError
from rins.rotations import euler_from_quat
from rins.simulation import build_truth
from tests.helpers import SCENARIOS
from tests.io.helpers import (CLASSES, SECRET, assert_refused, base_dataset, digest,
                              make_hostile)

SHIP = SCENARIOS / "ship-dual-axis.yaml"


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return base_dataset(tmp_path_factory.mktemp("hdf5_base"))


@pytest.fixture(scope="module")
def log_h5(tmp_path_factory):
    """A logged trajectory as an HDF5 log (1-d datasets with units at the root), 10 Hz
    rows of the ship's truth over 30 s."""
    sc = load_scenario(SHIP, ["duration=30 s"])
    truth, _ = build_truth(sc)
    t = np.arange(301) / 10.0
    st = truth.vehicle.navigation_states(t)
    e = np.stack(euler_from_quat(st["q_b_n"]), -1)
    path = tmp_path_factory.mktemp("hdf5_log") / "log.h5"
    with h5py.File(path, "w") as f:
        for name, v, u in (("t", t, "s"), ("lat", st["lat"], "rad"), ("lon", st["lon"], "rad"),
                           ("h", st["h"], "m"), ("heading", e[:, 0], "rad"),
                           ("pitch", e[:, 1], "rad"), ("roll", e[:, 2], "rad")):
            f[name] = v
            f[name].attrs["units"] = u
    return path


@pytest.mark.parametrize("cls", list(CLASSES))
def test_read_dataset_refuses(base, tmp_path, cls):
    bad = make_hostile(base, tmp_path / "bad.h5", cls, "/truth/h")
    before = digest(bad)
    with pytest.raises(DatasetFormatError) as e:
        rins.read_dataset(bad)
    msg = str(e.value)
    assert len(msg.splitlines()) == 1 and str(bad) in msg and "/truth/h" in msg, msg
    assert CLASSES[cls] in msg and "TOPSEC" not in msg, msg
    assert digest(bad) == before


def test_read_dataset_reads_the_good_file(base):
    d = rins.read_dataset(base)
    n = d["truth"]["t"].shape[0]
    assert d["truth"]["v_n"].shape == (n, 3) and d["imu"]["dv"].shape[1] == 3
    assert d["attrs"]["format"] == "rins-dataset 2" and "zupt" in d["aiding"]


def test_read_dataset_refuses_beyond_max_memory_before_reading(base):
    from rins.exceptions import ResourceLimit
    d = rins.read_dataset(base, groups=["truth"])
    # /truth/imu_errors reads as a nested dict of its arrays
    held = sum(sum(x.nbytes for j, x in v.items() if j != "attrs") if isinstance(v, dict)
               else v.nbytes for k, v in d["truth"].items() if k != "attrs")
    rins.read_dataset(base, groups=["truth"], max_memory=held)
    with pytest.raises(ResourceLimit, match=f"reading '{base}'.*max_memory"):
        rins.read_dataset(base, groups=["truth"], max_memory=held // 2)


@pytest.mark.parametrize("cls", list(CLASSES))
def test_trajectory_file_hdf5_refuses(log_h5, tmp_path, capsys, cls):
    bad = make_hostile(log_h5, tmp_path / "log.h5", cls, "/lat", text=True)
    scen = tmp_path / "s.yaml"
    scen.write_text(yaml.safe_dump({"name": "logged", "duration": "20 s",
                                    "trajectory": {"file": "log.h5"}}))
    inputs = {bad: digest(bad), scen: digest(scen)}
    status = main(["run", str(scen), "-o", str(tmp_path / "out.h5"), "-q"])
    phrase = {"wrong dtype": "numbers, got values of type",
              "missing": "a dataset '/lat'", "wrong shape": "datasets of one length"}.get(cls)
    line = assert_refused(status, capsys.readouterr().err, cls, tmp_path, inputs,
                          tmp_path / "out.h5", phrase=phrase)
    assert "trajectory.file" in line


def test_soft_link_inside_the_file_is_followed(base, tmp_path):
    p = tmp_path / "soft.h5"
    p.write_bytes(base.read_bytes())
    with h5py.File(p, "a") as f:
        h = f["truth/h"][()]
        del f["truth/h"]
        f["truth/h_copy"] = h
        f["truth/h"] = h5py.SoftLink("/truth/h_copy")
    assert np.array_equal(rins.read_dataset(p)["truth"]["h"], h)


@pytest.mark.parametrize("cls", ["external link", "external storage", "virtual dataset",
                                 "soft-link loop", "huge declared size"])
def test_refused_wherever_it_is(base, tmp_path, cls):
    """A hostile object that no reader asks for (a group of its own) still refuses the file
    when it is opened: nothing in it is read first."""
    from rins.io.hdf5 import HDF5FormatError, open_hdf5
    p = tmp_path / "stray.h5"
    p.write_bytes(base.read_bytes())
    with h5py.File(p, "a") as f:
        f["stray/x"] = np.zeros(10)
    make_hostile(p, tmp_path / "bad.h5", cls, "/stray/x")
    with pytest.raises(HDF5FormatError, match=CLASSES[cls]) as e:
        open_hdf5(tmp_path / "bad.h5")
    assert "/stray/x" in str(e.value)


def test_fifo_and_folder_are_refused_at_once(tmp_path):
    from rins.io.hdf5 import HDF5FormatError, open_hdf5
    fifo = tmp_path / "pipe.h5"
    os.mkfifo(fifo)
    done = []
    t = threading.Thread(target=lambda: done.append(pytest.raises(HDF5FormatError,
                                                                  open_hdf5, fifo)))
    t.start()
    t.join(20)
    if not done:                        # unblock the reader before failing
        with open(fifo, "wb"):
            pass
    assert done and "not a FIFO" in str(done[0].value)
    with pytest.raises(HDF5FormatError, match="not a folder"):
        open_hdf5(tmp_path)
    with pytest.raises(HDF5FormatError, match="no such file"):
        open_hdf5(tmp_path / "nothere.h5")


def test_error_pickles_and_is_one_line(tmp_path):
    import pickle
    from rins.io.hdf5 import HDF5FormatError
    assert issubclass(HDF5FormatError, DatasetFormatError)
    e = HDF5FormatError(tmp_path / "x.h5", "/a", "a group\n(it is missing)")
    e2 = pickle.loads(pickle.dumps(e))
    assert str(e2) == str(e) and "\n" not in str(e)
    assert SECRET not in str(e).encode()
