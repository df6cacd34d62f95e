"""``rins export``: the command as a user runs it, its one-line refusals (exit 2, nothing
written, an existing folder byte for byte as it was), --force, the budget check."""
import h5py
import numpy as np
import pytest

from rins.config import load_scenario
from rins.dataset import DatasetWriter
from rins.simulation import simulate
from tests.helpers import ROOT, SCENARIOS, refused

SHIP = SCENARIOS / "ship-dual-axis.yaml"


@pytest.fixture(scope="module")
def datasets(tmp_path_factory):
    """A 20 s ship run with /imu and one without."""
    d = tmp_path_factory.mktemp("data")
    for name, imu in (("imu.h5", True), ("plain.h5", False)):
        sc = load_scenario(SHIP, ["duration=20 s"] + (["output.imu=true"] if imu else []))
        with DatasetWriter(d / name, sc, imu=imu) as w:
            simulate(sc, sink=w.sink, imu_sink=w.imu_sink if imu else None)
    return d


def snapshot(folder):
    """{name: bytes (None for a folder)} of everything below ``folder``."""
    return {str(p.relative_to(folder)): None if p.is_dir() else p.read_bytes()
            for p in sorted(folder.rglob("*"))}


def run_rins(cwd, *args):
    """``rins`` in a subprocess from this checkout (PYTHONPATH: also from a git worktree,
    whose rins an editable install of the main checkout would hide)."""
    import os
    import subprocess
    import sys
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "rins.cli", *map(str, args)], cwd=cwd,
                          check=False, capture_output=True, text=True, env=env)


def test_the_command_writes_the_folder(datasets, tmp_path):
    r = run_rins(tmp_path, "export", datasets / "imu.h5", "-o", tmp_path / "out" / "csv")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    names = sorted(p.name for p in (tmp_path / "out" / "csv").iterdir())
    assert names == ["error.csv", "imu.csv", "nav-table.csv", "nav.csv", "scenario.yaml",
                     "truth-imu_errors.csv", "truth-table.csv", "truth.csv"]
    assert "imu.csv" in r.stdout
    with h5py.File(datasets / "imu.h5") as f:
        n = f["imu/t"].shape[0]
    assert len((tmp_path / "out" / "csv" / "imu.csv").read_text().splitlines()) == n + 1
    # no temporary folder left beside it
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["csv"]


@pytest.mark.parametrize("make, args, phrases", [
    (lambda d, t: t.joinpath("x.csv").write_text("t [s]\n0\n"),
     lambda d, t: [t / "x.csv", "-o", t / "out"], ["x.csv", "HDF5"]),
    (lambda d, t: h5py.File(t / "x.h5", "w").close(),
     lambda d, t: [t / "x.h5", "-o", t / "out"], ["not a rins dataset"]),
    (None, lambda d, t: [d / "imu.h5", "-o", t / "out", "--groups", "truth,navv"],
     ["--groups", "'navv'", "truth, nav, error, imu, aiding"]),
    (None, lambda d, t: [d / "plain.h5", "-o", t / "out", "--groups", "imu"],
     ["no group /imu", "rins run --imu"]),
    (None, lambda d, t: [d / "imu.h5", "-o", t / "out", "--groups", "aiding"],
     ["no group /aiding"]),
    (None, lambda d, t: [d / "imu.h5", "-o", t / "out", "--layout", "psins"],
     ["--layout", "'psins'", "rins, gnss-ins-sim"]),
    (None, lambda d, t: [d / "imu.h5", "-o", t / "out", "--layout", "gnss-ins-sim"],
     ["one time base", "/imu"]),
    (lambda d, t: t.joinpath("out").write_text("a file"),
     lambda d, t: [d / "imu.h5", "-o", t / "out", "--force"], ["is a file", "a folder"]),
    (None, lambda d, t: [d / "imu.h5", "-o", d / "imu.h5", "--force"], ["the dataset itself"]),
    (lambda d, t: (t / "out" / "nav.csv").mkdir(parents=True),
     lambda d, t: [d / "imu.h5", "-o", t / "out", "--force"], ["nav.csv", "not a regular file"]),
    (None, lambda d, t: [d / "imu.h5", "-o", t / "out", "--max-disk", "1 KB"],
     ["--max-disk 1 KB"]),
    (None, lambda d, t: [t / "missing.h5", "-o", t / "out"], ["missing.h5", "no such file"]),
])
def test_bad_input_is_one_line_and_nothing_is_written(datasets, tmp_path, capsys, make, args,
                                                       phrases):
    work = tmp_path / "work"
    work.mkdir()
    if make is not None:
        make(datasets, work)
    before = snapshot(work)
    data_before = snapshot(datasets)
    refused(["export"] + args(datasets, work), capsys, *phrases)
    assert snapshot(work) == before
    assert snapshot(datasets) == data_before


def test_an_existing_folder_needs_force(datasets, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "truth.csv").write_text("old")
    before = snapshot(out)
    refused(["export", datasets / "imu.h5", "-o", out], capsys, "not empty", "--force")
    assert snapshot(out) == before
    from rins.cli import main
    assert main(["export", str(datasets / "imu.h5"), "-o", str(out), "--force", "-q",
                 "--groups", "truth"]) == 0
    after = snapshot(out)
    assert after["notes.txt"] == b"mine"                    # not ours: left
    assert after["truth.csv"].startswith(b"t [s],lat [deg]")   # ours: replaced
    assert sorted(after) == ["notes.txt", "scenario.yaml", "truth-imu_errors.csv",
                             "truth-table.csv", "truth.csv"]
    # an empty folder is a new one
    (tmp_path / "empty").mkdir()
    assert main(["export", str(datasets / "imu.h5"), "-o", str(tmp_path / "empty"), "-q",
                 "--groups", "nav"]) == 0
    assert (tmp_path / "empty" / "nav.csv").exists()


def test_the_estimate_grows_with_the_values():
    from rins.commands.resources import EXPORT_CELL_DISK, estimate_export
    a, b = estimate_export(1000, 3), estimate_export(10**8, 3)
    assert b.disk == 10**8 * EXPORT_CELL_DISK and a.disk < b.disk
    assert b.seconds > a.seconds and b.memory == a.memory       # streamed: memory is flat
    # the disk bound holds the widest value '%.17g' writes, and its comma
    assert len("%.17g," % -np.nextafter(0, 1)) <= EXPORT_CELL_DISK
    assert len("%.17g," % -1.2345678901234567e-300) <= EXPORT_CELL_DISK


def test_a_signal_mid_export_leaves_nothing(tmp_path):
    """SIGINT while the files are written (the temporary folder seen): exit 130, one line,
    no folder and no temporary folder left."""
    import os
    import signal
    import subprocess
    import sys
    import time
    sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", ["duration=1 h",
                                                                "output.imu=true"])
    with DatasetWriter(tmp_path / "big.h5", sc, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink)
    work = tmp_path / "work"
    work.mkdir()
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "rins.cli", "export", str(tmp_path / "big.h5"),
                             "-o", str(work / "out"), "--groups", "imu"], cwd=tmp_path, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not list(work.glob(".out.*.tmp/imu.csv")) and time.monotonic() < deadline \
            and proc.poll() is None:
        time.sleep(0.01)
    assert proc.poll() is None, "the export ended before the signal: make the dataset longer"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == ["rins: interrupted (SIGINT); no output written"]
    assert list(work.iterdir()) == []
