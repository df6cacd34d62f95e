"""The same runs whatever executes them: this process, two local processes and a Dask
LocalCluster give the same bits; a sweep stopped half-way computes only its missing runs
when started again and ends with the same file."""
import os
import re
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from rins.cli import main
from tests.sweep.helpers import write

GRID = "{grid: {turntable.rate: [2 deg/s, 6 deg/s]}, runs: 3}"


def _contents(path):
    """{name: (bytes of the array, attrs)} of every dataset, and the root attrs."""
    out = {}
    with h5py.File(path, "r") as f:
        out["/"] = {k: str(v) for k, v in f.attrs.items()}
        f.visititems(lambda name, obj: out.__setitem__(
            name, (obj[()].tobytes() if obj.dtype.kind != "O" else repr(obj[()].tolist()),
                   {k: str(v) for k, v in obj.attrs.items()}))
            if isinstance(obj, h5py.Dataset) else None)
    return out


@pytest.fixture(scope="module")
def grid_sweeps(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("backends")
    sc = write(tmp, GRID)
    outs = {}
    for label, opts in (("one", ["--workers", "1"]), ("two", ["--workers", "2"])):
        outs[label] = tmp / f"{label}.h5"
        assert main(["sweep", str(sc), "-o", str(outs[label]), "--series", "-q", *opts]) == 0
    return sc, tmp, outs


def test_one_and_two_local_processes_give_the_same_bits(grid_sweeps):
    _, _, outs = grid_sweeps
    a, b = _contents(outs["one"]), _contents(outs["two"])
    assert a.keys() == b.keys() and a == b
    assert outs["one"].read_bytes() == outs["two"].read_bytes()
    with h5py.File(outs["one"], "r") as f:
        s = f["summary"]
        assert list(s["run"][()]) == list(range(6)) and list(s["point"][()]) == [0, 0, 0, 1, 1, 1]
        assert all(x == b"" for x in s["status"][()])
        # the k-th seed is shared by the grid points; the seeds of a point differ
        seeds = s["seed"][()]
        assert (seeds[:3] == seeds[3:]).all() and len(set(seeds[:3])) == 3
        np.testing.assert_allclose(s["turntable.rate"][()], np.repeat([2, 6], 3) * np.pi / 180)
        assert s["final_phi"].shape == (6, 3) and np.isfinite(s["final_phi"][()]).all()
        assert f["runs/5/error/phi"].shape == (61, 3)
        # each row is the end of its run's stored series
        for run in range(6):
            e = f[f"runs/{run}/error"]
            assert s["final_dlat"][run] == e["dlat"][-1]
            assert (s["final_dv"][run] == e["dv"][-1]).all()
            assert s["peak_horizontal"][run] == np.max(e["horizontal"][()])


def test_a_dask_local_cluster_gives_the_same_bits(grid_sweeps):
    distributed = pytest.importorskip("distributed")
    sc, tmp, outs = grid_sweeps
    out = tmp / "dask.h5"
    with distributed.LocalCluster(n_workers=2, processes=True, host="127.0.0.1",
                                  threads_per_worker=1, dashboard_address=None) as cluster:
        assert main(["sweep", str(sc), "-o", str(out), "--series", "-q", "--scheduler",
                     cluster.scheduler_address]) == 0
    assert _contents(out) == _contents(outs["one"])
    assert out.read_bytes() == outs["one"].read_bytes()


def test_a_cluster_without_a_live_worker_is_one_line(tmp_path, capsys, monkeypatch):
    # before, the sweep waited forever for a worker, with no word
    distributed = pytest.importorskip("distributed")
    from rins.sweep import runner
    from tests.helpers import refused
    from tests.sweep.helpers import write
    monkeypatch.setattr(runner, "WORKER_TIMEOUT", 2.0)
    sc = write(tmp_path, "{runs: 2}")
    with distributed.LocalCluster(n_workers=0, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        seconds = refused(["sweep", sc, "-o", tmp_path / "o.h5", "-q", "--scheduler",
                           cluster.scheduler_address], capsys, "no live worker within 2 s")
    assert seconds < 20                       # a bound against a hang, not a speed figure
    assert sorted(p.name for p in tmp_path.iterdir()) == [sc.name]


def _journal_runs(out):
    d = out.parent / (out.name + ".partial")
    return len(list(d.glob("run-*.npz"))) if d.exists() else 0


@pytest.fixture(scope="module")
def long_sweep(tmp_path_factory):
    """12 runs of 3 h at 100 Hz (~0.2 s each: long enough to be stopped in the middle) and
    the SWEEP.h5 of an uninterrupted sweep of them (in this process)."""
    tmp = tmp_path_factory.mktemp("resume")
    sc = write(tmp, "{runs: 12}", duration="3 h", out_rate="0.01 Hz")
    sc.write_text(sc.read_text().replace("imu_rate: 10 Hz", "imu_rate: 100 Hz"))
    ref = tmp / "ref.h5"
    assert main(["sweep", str(sc), "-o", str(ref), "--workers", "1", "-q"]) == 0
    return sc, ref


@pytest.mark.parametrize("sig, status, group", [(signal.SIGTERM, 143, False),
                                                (signal.SIGINT, 130, True)])
def test_a_stopped_sweep_resumes_with_only_its_missing_runs(tmp_path, long_sweep, sig, status,
                                                            group):
    sc, ref = long_sweep
    out = tmp_path / "out.h5"
    cmd = [sys.executable, "-m", "rins.cli", "sweep", str(sc), "--workers", "2", "-o", str(out)]
    p = subprocess.Popen(cmd + ["-q"], stderr=subprocess.PIPE, text=True,
                         start_new_session=group)
    t0 = time.monotonic()
    while _journal_runs(out) < 3 and p.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.02)
    # a terminal's Ctrl-C reaches the whole process group; `kill` the parent alone
    os.killpg(p.pid, sig) if group else p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == status, err
    kept = _journal_runs(out)
    assert 0 < kept < 12 and not out.exists()
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert f"{kept} of 12 runs kept" in err
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert re.search(rf"^{kept} of 12 runs already done, {12 - kept} to compute", again.stdout,
                     re.M), again.stdout
    assert not (tmp_path / "out.h5.partial").exists()
    # the same file as the uninterrupted sweep's (one process), byte for byte
    assert _contents(out) == _contents(ref)
    assert out.read_bytes() == ref.read_bytes()


def _pool(pid):
    """The pids of the processes below ``pid`` (its pool workers and fork server)."""
    out = subprocess.run(["ps", "-o", "pid=,ppid=", "-e"], capture_output=True, text=True).stdout
    parent = {int(a): int(b) for a, b in (line.split() for line in out.splitlines())}
    below, grew = set(), True
    while grew:
        new = {p for p, pp in parent.items() if (pp == pid or pp in below) and p not in below}
        grew = bool(new)
        below |= new
    return below


def test_a_killed_worker_keeps_the_finished_runs_and_leaves_no_process(tmp_path, long_sweep):
    # the fork server forks the workers: theirs are its children
    sc, ref = long_sweep
    out = tmp_path / "out.h5"
    cmd = [sys.executable, "-m", "rins.cli", "sweep", str(sc), "--workers", "2", "-o", str(out)]
    p = subprocess.Popen(cmd + ["-q"], stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while _journal_runs(out) < 2 and p.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.02)
    pool = _pool(p.pid)
    # the server is the parent's child; the workers it forks share its command line
    server = [q for q in pool if b"forkserver" in open(f"/proc/{q}/cmdline", "rb").read()
              and q not in set().union(*(_pool(r) for r in pool if r != q))]
    assert len(server) == 1, pool
    os.kill(min(_pool(server[0])), signal.SIGKILL)   # a worker: a child of the fork server
    _, err = p.communicate(timeout=60)
    assert p.returncode == 1, err
    kept = _journal_runs(out)
    assert err.count("\n") == 1 and "a worker process ended abruptly" in err, err
    assert f"{kept} of 12 runs kept" in err and not out.exists()
    time.sleep(0.5)
    alive = [q for q in pool if os.path.exists(f"/proc/{q}") and
             "zombie" not in open(f"/proc/{q}/status").read().lower()]
    assert alive == [], alive
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    with h5py.File(out, "r") as a, h5py.File(ref, "r") as b:
        assert np.array_equal(a["summary/final_dlat"][()], b["summary/final_dlat"][()])


def test_a_scheduler_that_dies_mid_sweep_is_one_line_and_the_runs_kept(tmp_path):
    # before: "a Dask worker failed" and 30 lines of the client's reconnection tracebacks
    pytest.importorskip("distributed")
    import socket
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    scheduler = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host",
                                  "127.0.0.1", "--port", str(port), "--no-dashboard"], **quiet)
    worker = None
    try:
        worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                                   "--nworkers", "1", "--nthreads", "1", "--no-dashboard"],
                                  **quiet)
        # runs of about a second each: the scheduler dies with most of them to do
        sc = write(tmp_path, "{runs: 30}", duration="6 h")
        sc.write_text(sc.read_text().replace("imu_rate: 10 Hz", "imu_rate: 100 Hz"))
        out = tmp_path / "o.h5"
        sweep = subprocess.Popen([sys.executable, "-m", "rins.cli", "sweep", str(sc), "-o",
                                  str(out), "-q", "--scheduler", address],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 120
        while _journal_runs(out) < 1 and sweep.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        scheduler.kill()
        _, err = sweep.communicate(timeout=120)
    finally:
        for p in (scheduler, worker):
            if p is not None:
                p.kill()
                p.wait()
    kept = _journal_runs(out)
    assert sweep.returncode == 1 and err.count("\n") == 1, err
    assert f"the Dask scheduler '{address}' was lost" in err and "Traceback" not in err, err
    assert 1 <= kept < 30 and f"{kept} of 30 runs kept" in err, err
    assert not out.exists()
