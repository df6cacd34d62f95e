"""Datasets are self-contained (issue 21): a run on a logged trajectory stores the log it
followed (/trajectory_log), and ``rins filter`` and ``rins mechanize`` rebuild the truth
from that copy only. The navigation is the same bits from the file and from the copy; a
log edited or removed after the run changes nothing; a path the dataset names (a FIFO,
watched for a reader, or /etc/passwd) is never opened; a dataset without
the copy is refused with one line."""
import os
import shutil
import threading
import time

import h5py
import numpy as np
import pytest
import yaml

from rins.cli import main
from rins.config import load_scenario
from rins.io.trajectory_file import read_trajectory, write_csv
from rins.rotations import euler_from_quat
from rins.simulation import build_truth
from tests.helpers import SCENARIOS
from tests.io.helpers import digest

SHIP = SCENARIOS / "ship-dual-axis.yaml"
GROUPS = ("truth", "nav", "error", "sigma", "estimate", "nees")


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    """(folder, scenario, run.h5): 60 s on a 10 Hz CSV log of the ship's motion, with
    /imu and a GNSS stream (rins run, in this process)."""
    tmp = tmp_path_factory.mktemp("self_contained")
    sc0 = load_scenario(SHIP, ["duration=90 s"])
    truth, _ = build_truth(sc0)
    t = np.arange(901) / 10.0
    st = truth.vehicle.navigation_states(t)
    write_csv(tmp / "log.csv", t, st["lat"], st["lon"], st["h"],
              np.stack(euler_from_quat(st["q_b_n"]), -1), st["v_n"])
    raw = yaml.safe_load(SHIP.read_text())
    for k in ("site", "attitude"):
        raw.pop(k)
    raw.update(name="logged", duration="60 s", trajectory={"file": "log.csv"}, seed=3,
               imu={"accel": {"bias": "20 ug"}}, aiding={"gnss": {"rate": "1 Hz"}},
               output={"rate": "1 Hz", "imu": True})
    scen = tmp / "logged.yaml"
    scen.write_text(yaml.safe_dump(raw, sort_keys=False))
    run = tmp / "run.h5"
    assert main(["run", str(scen), "-o", str(run), "-q"]) == 0
    return tmp, scen, run


def _groups(path):
    with h5py.File(path) as f:
        return {g: {k: f[g][k][()] for k in f[g]
                    if isinstance(f[g][k], h5py.Dataset) and f[g][k].dtype.kind == "f"}
                for g in GROUPS if g in f}


def _same(a, b):
    assert a.keys() == b.keys()
    for g in a:
        assert a[g].keys() == b[g].keys(), g
        for k in a[g]:
            assert np.array_equal(a[g][k], b[g][k], equal_nan=True), (g, k)


def _retarget(src, dst, target, keep_log=True):
    """A copy of dataset ``src`` whose stored scenario names ``target`` as its
    trajectory.file (the stored copy's path too; without ``keep_log`` no copy)."""
    shutil.copyfile(src, dst)
    with h5py.File(dst, "a") as f:
        raw = yaml.safe_load(f.attrs["scenario"])
        raw["trajectory"]["file"] = str(target)
        f.attrs["scenario"] = yaml.safe_dump(raw, sort_keys=False)
        if "trajectory_log" in f:        # (rins before the copy: none to change)
            if keep_log:
                f["trajectory_log"].attrs["path"] = str(target)
            else:
                del f["trajectory_log"]
    return dst


class _FifoWatch:
    """Watches a FIFO while rins runs: opening it for writing without blocking succeeds
    only while a reader holds it open, so ``opened`` is True exactly when something
    opened the FIFO (and the reader is released, not left blocked)."""

    def __init__(self, fifo):
        self.fifo, self.opened, self.stop = fifo, False, threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self.stop.is_set():
            try:
                os.close(os.open(self.fifo, os.O_WRONLY | os.O_NONBLOCK))
                self.opened = True
            except OSError:              # ENXIO: no reader
                time.sleep(0.01)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join()


def _run(cmd, ds, out, capsys, fifo=None):
    """(status, stderr, stdout) of ``rins cmd ds -o out -q`` in this process, with a
    watch on ``fifo`` (None: no FIFO) that fails the test if anything opened it."""
    watch = _FifoWatch(fifo) if fifo is not None else None
    if watch:
        watch.__enter__()
    try:
        status = main([cmd, str(ds), "-o", str(out), "-q"])
    finally:
        if watch:
            watch.__exit__()
    captured = capsys.readouterr()
    assert not (watch and watch.opened), f"rins {cmd} opened the FIFO its dataset names"
    return status, captured.err, captured.out


def test_the_dataset_holds_the_log(logged):
    tmp, _, run = logged
    log = read_trajectory(tmp / "log.csv")
    with h5py.File(run) as f:
        g = f["trajectory_log"]
        for k in ("t", "dlat", "dlon", "h", "heading", "pitch", "roll", "v_n"):
            assert np.array_equal(g[k][()], getattr(log, k)), k
            assert g[k].attrs["units"] and g[k].attrs["description"]
        assert g.attrs["path"] == str(tmp / "log.csv") and g.attrs["frame"] == "enu"
        assert (g.attrs["t0"], g.attrs["lat0"], g.attrs["lon0"]) == (log.t0, log.lat0,
                                                                     log.lon0)


def test_navigation_is_the_same_bits_from_the_file_and_from_the_copy(logged, tmp_path):
    from rins.dataset import open_dataset, stored_scenario
    tmp, scen, run = logged
    # the truth's increments: the scenario read with its file, and the dataset's copy
    from_file, _ = build_truth(load_scenario(scen))
    with open_dataset(run) as h:
        sc = stored_scenario(h)
    from_copy, _ = build_truth(sc)
    n = 3000
    a, b = [(np.empty((n, 3)), np.empty((n, 3))) for _ in range(2)]
    from_file.increments(0, *a)
    from_copy.increments(0, *b)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    # the run navigated the file's log, mechanize the copy: the same /nav, bit for bit
    assert main(["mechanize", str(run), "-o", str(tmp_path / "m.h5"), "-q"]) == 0
    _same(_groups(run), _groups(tmp_path / "m.h5"))


def test_an_edited_or_removed_log_changes_nothing(logged, tmp_path):
    tmp, _, run = logged
    shutil.copyfile(tmp / "log.csv", tmp_path / "log.csv")
    ds = _retarget(run, tmp_path / "run.h5", tmp_path / "log.csv")

    def results(tag):
        assert main(["mechanize", str(ds), "-o", str(tmp_path / f"m{tag}.h5"), "-q"]) == 0
        assert main(["filter", str(ds), "-o", str(tmp_path / f"f{tag}.h5"), "-q"]) == 0
        return _groups(tmp_path / f"m{tag}.h5"), _groups(tmp_path / f"f{tag}.h5")
    m0, f0 = results(0)
    # the log edited after the run: a row moved by 1e-7 deg (1 cm: within its checks)
    lines = (tmp_path / "log.csv").read_text().splitlines()
    cells = lines[300].split(",")
    cells[1] = repr(float(cells[1]) + 1e-7)
    lines[300] = ",".join(cells)
    (tmp_path / "log.csv").write_text("\n".join(lines) + "\n")
    m1, f1 = results(1)
    _same(m0, m1)             # (rins before the copy: the truth of the edited log, silently)
    _same(f0, f1)
    (tmp_path / "log.csv").unlink()
    m2, f2 = results(2)
    _same(m0, m2)
    _same(f0, f2)


@pytest.mark.parametrize("target", ["fifo", "/etc/passwd"])
def test_a_path_the_dataset_names_is_never_opened(logged, tmp_path, capsys, target):
    tmp, _, run = logged
    fifo = None
    if target == "fifo":
        target = fifo = tmp_path / "log.csv"
        os.mkfifo(target)
    ds = _retarget(run, tmp_path / "run.h5", target)
    before = digest(ds)
    for cmd in ("mechanize", "filter"):
        status, err, out = _run(cmd, ds, tmp_path / f"{cmd}.h5", capsys, fifo)
        assert status == 0, err
        assert "root:" not in err + out
    assert digest(ds) == before
    _same(_groups(tmp_path / "mechanize.h5"), _groups(run))


def test_a_dataset_without_the_copy_is_refused(logged, tmp_path, capsys):
    tmp, _, run = logged
    fifo = tmp_path / "log.csv"
    os.mkfifo(fifo)
    ds = _retarget(run, tmp_path / "old.h5", fifo, keep_log=False)
    before = digest(ds)
    for cmd in ("mechanize", "filter"):
        status, err, _ = _run(cmd, ds, tmp_path / f"{cmd}.h5", capsys, fifo)
        assert status == 2, err
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("rins: error: "), err
        assert "/trajectory_log" in lines[0] and "Traceback" not in err
        assert not (tmp_path / f"{cmd}.h5").exists()
    assert digest(ds) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv", "old.h5"]


def test_a_run_without_a_log_stores_none(tmp_path):
    sc = load_scenario(SCENARIOS / "paper-3.1-static.yaml", ["duration=10 s"])
    assert sc.trajectory.log is None
    assert main(["run", str(SCENARIOS / "paper-3.1-static.yaml"), "--set", "duration=10 s",
                 "-o", str(tmp_path / "r.h5"), "-q"]) == 0
    with h5py.File(tmp_path / "r.h5") as f:
        assert "trajectory_log" not in f


def test_with_overrides_keeps_the_log_it_holds(logged):
    from rins.config import with_overrides
    _, scen, _ = logged
    sc = load_scenario(scen)
    assert with_overrides(sc, ["seed=5"]).trajectory.log is sc.trajectory.log
    assert with_overrides(sc, ["trajectory.smoothing=0 s"]).trajectory.log is not \
        sc.trajectory.log              # a trajectory key changed: the file read again
