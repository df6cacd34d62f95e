"""Determinism, chunk independence, threads, dataset layout and the command line."""
import hashlib
import threading
import time

import h5py
import numpy as np
import pytest

from rins.dataset import read_dataset
from rins.config.scenario import load_scenario
from rins.simulation import simulate
from rins.stages import FullRate

from tests.helpers import SCENARIOS

NOISY = ["duration=20 min", "imu.gyro.arw=0.002 deg/sqrt(h)", "imu.accel.vrw=0.01 m/s/sqrt(h)",
         "imu.gyro.scale_factor=[10 ppm, -5 ppm, 30 ppm]", "imu.accel.bias=[30 ug, -20 ug, 50 ug]",
         "imu.gyro.misalignment=[2 arcsec, -3 arcsec, 1 arcsec, 4 arcsec, -2 arcsec, 5 arcsec]",
         "attitude.pitch=2 deg", "seed=42"]


def _sha(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def test_same_scenario_and_seed_give_identical_files(run_cli, tmp_path):
    sc = SCENARIOS / "paper-3.1-rotating.yaml"
    sets = sum((["--set", s] for s in NOISY), [])
    for name in ("a.h5", "b.h5"):
        r = run_cli("run", sc, "-o", name, "-q", "--imu", *sets)
        assert r.returncode == 0, r.stderr
    assert _sha(tmp_path / "a.h5") == _sha(tmp_path / "b.h5")
    r = run_cli("run", sc, "-o", "c.h5", "-q", "--imu", *sets[:-2], "--set", "seed=43")
    assert r.returncode == 0, r.stderr
    assert _sha(tmp_path / "a.h5") != _sha(tmp_path / "c.h5")


def test_results_do_not_depend_on_chunk_size_or_path():
    sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", NOISY)
    ref = simulate(sc, chunk_size=65536)
    sink_rows = []
    for chunk, sink in ((777, None), (5000, lambda k, *a: sink_rows.append(k)), (1, None)):
        if chunk == 1:
            sc1 = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", NOISY + ["duration=2 min"])
            a, b = simulate(sc1, chunk_size=1), simulate(sc1, chunk_size=4096)
            assert np.array_equal(a.error["phi"], b.error["phi"])
            continue
        res = simulate(sc, chunk_size=chunk, imu_sink=sink)
        for g in ("phi", "dv", "dlat", "dlon", "euler"):
            assert np.array_equal(res.error[g], ref.error[g]), (chunk, g)
    assert sink_rows[0] == 0 and sink_rows[1] == 1


def test_moving_run_does_not_depend_on_threads_or_read_ahead():
    sc = load_scenario(SCENARIOS / "ship-dual-axis.yaml", ["duration=15 min"])
    ref = simulate(sc, chunk_size=20000)              # blocks of 13 chunks, read ahead
    one = simulate(sc, chunk_size=20000, threads=1, read_ahead=False)
    for g in ("phi", "dv", "dlat", "dlon", "dh"):
        scale = np.abs(ref.error[g]).max()
        assert scale > 0, g
        assert np.abs(one.error[g] - ref.error[g]).max() <= 1e-9 * scale, g


def test_a_threaded_run_gives_the_bits_of_a_run_in_one_thread():
    # threads=2: the chunks measured and navigated in threads of their own beside the
    # output (rins.stages.FullRate); threads=1: one after the other. The closed
    # form does not use the threads itself, so the two must agree bit for bit, with
    # every stochastic term on
    sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", NOISY + [
        "duration=5 min", "imu.gyro.bias_instability=0.01 deg/h",
        "imu.accel.bias_random_walk=10 ug/sqrt(h)", "imu.gyro.quantization=1e-7 rad"])
    runs = []
    for threads in (1, 2):
        got = []
        res = simulate(sc, chunk_size=4000, threads=threads, read_ahead=False,
                       imu_sink=lambda k, *a: got.append([k] + [x.copy() for x in a]))
        runs.append((res, got))
    (a, ga), (b, gb) = runs
    for g in ("phi", "dv", "dlat", "dlon", "dh", "euler", "horizontal"):
        assert a.error[g].tobytes() == b.error[g].tobytes(), g
    assert a.nav["q_s_n"].tobytes() == b.nav["q_s_n"].tobytes()
    assert [x[0] for x in ga] == [x[0] for x in gb] == [0] + list(range(1, 30001, 4000))
    for x, y in zip(ga, gb):
        assert all(np.array_equal(p, q) for p, q in zip(x[1:], y[1:]))


def _stage_threads():
    return [t for t in threading.enumerate() if t.name in ("rins-measuring", "rins-navigating")]


@pytest.mark.parametrize("threaded", [False, True])
def test_the_full_rate_stages_take_the_chunks_in_order(threaded):
    # each chunk in its own buffers while in flight: navigate sees what measure wrote
    # into the chunk's own buffers, output the rows navigate wrote, in the order of the
    # chunks, however far measure runs ahead (output is slow here)
    loop = FullRate(7, 2, threaded)
    seen = []

    def measure(k, c, th, dv, mth, mdv):
        mth[:] = k
        mdv[:] = c

    def navigate(mth, mdv, k, out):
        assert (mth == k).all() and mth.shape[0] == mdv[0, 0]
        out[0] = k
        return 1

    def output(slot):
        time.sleep(0.01)
        seen.append((slot.k, slot.c, slot.out[0, 0]))

    loop.run(30, measure, navigate, output)
    assert seen == [(1, 7, 1), (8, 7, 8), (15, 7, 15), (22, 7, 22), (29, 2, 29)]
    assert loop.seconds[0] > 0 and loop.seconds[1] > 0
    assert _stage_threads() == []


@pytest.mark.parametrize("where", ["measure", "navigate", "output"])
def test_an_exception_of_a_stage_is_raised_in_the_caller_and_the_stages_end(where):
    loop = FullRate(10, 2, threaded=True)
    done = []

    def fail_at(stage, k):
        if stage == where and k == 21:
            raise OSError(28, "No space left on device")

    def measure(k, c, *arrays):
        fail_at("measure", k)

    def navigate(mth, mdv, k, out):
        fail_at("navigate", k)
        return 0

    def output(slot):
        fail_at("output", slot.k)
        done.append(slot.k)

    with pytest.raises(OSError, match="No space"):
        loop.run(1000, measure, navigate, output)
    assert done == [1, 11]                      # nothing output after the failed chunk
    assert _stage_threads() == []


def test_noise_has_the_configured_density():
    sc = load_scenario(SCENARIOS / "exact-level.yaml", ["duration=10 min", "output.imu=true",
                                                         "imu.gyro.arw=0.1 deg/sqrt(h)",
                                                         "imu.accel.vrw=0.5 m/s/sqrt(h)"])
    got = {}
    simulate(sc, imu_sink=lambda k, th, dv, mth, mdv: got.setdefault(k, (mth - th, mdv - dv)))
    dth = np.concatenate([v[0] for v in got.values()])
    ddv = np.concatenate([v[1] for v in got.values()])
    n = dth.size
    sig_g = np.radians(0.1) / 60 * np.sqrt(0.01)
    sig_a = 0.5 / 60 * np.sqrt(0.01)
    # sample std within 4 standard errors of the configured one
    assert abs(dth.std() / sig_g - 1) < 4 / np.sqrt(2 * n)
    assert abs(ddv.std() / sig_a - 1) < 4 / np.sqrt(2 * n)
    assert abs(dth.mean()) < 4 * sig_g / np.sqrt(n)


def test_deterministic_errors_are_applied_as_documented():
    sc = load_scenario(SCENARIOS / "exact-level.yaml", ["duration=1 s",
                       "imu.gyro.bias=[1 deg/h, 2 deg/h, 3 deg/h]", "imu.gyro.scale_factor=100 ppm",
                       "imu.accel.bias=[10 ug, 0 ug, 0 ug]",
                       "imu.accel.misalignment=[0 arcsec, 0 arcsec, 0 arcsec, 0 arcsec, 0 arcsec, 60 arcsec]"])
    got = []
    simulate(sc, imu_sink=lambda k, th, dv, mth, mdv: got.append((th.copy(), dv.copy(), mth.copy(), mdv.copy())))
    th, dv, mth, mdv = (np.concatenate(x) for x in zip(*got))
    dt = 0.01
    eps = np.radians([1, 2, 3]) / 3600
    np.testing.assert_allclose(mth, th * 1.0001 + eps * dt, rtol=0, atol=1e-18)
    exp = dv.copy()
    exp[:, 0] += 10e-6 * 9.80665 * dt
    exp[:, 2] += np.radians(60 / 3600) * dv[:, 1]        # M[2, 1]: z senses y
    np.testing.assert_allclose(mdv, exp, rtol=0, atol=1e-16)


def test_dataset_layout(run_cli, tmp_path):
    r = run_cli("run", SCENARIOS / "paper-3.1-rotating.yaml", "-o", "d.h5", "-q", "--imu",
                "--set", "duration=30 s")
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "d.h5") as f:
        for p in ("/error/t", "/error/phi", "/error/dv", "/error/dlat", "/error/dlon", "/error/dh",
                  "/truth/t", "/nav/t", "/imu/dtheta", "/imu/dv"):
            assert p in f, p
            assert "units" in f[p].attrs and "frame" in f[p].attrs
        assert f["/error/phi"].shape == (31, 3)
        assert f["/error/phi"].attrs["units"] == "rad"
        assert f["/imu/dtheta"].shape == (3001, 3)
        assert f.attrs["seed"] == 1
        text = f.attrs["scenario"]
    # the stored scenario reproduces the run, --imu included (output.imu: true)
    sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", ["duration=30 s", "output.imu=true"])
    from rins.config.scenario import parse_scenario
    assert parse_scenario(text) == sc
    d = read_dataset(tmp_path / "d.h5")
    np.testing.assert_array_equal(d["error"]["t"], np.arange(31.0))


def test_summary_is_printed(run_cli):
    r = run_cli("run", SCENARIOS / "paper-3.1-rotating.yaml", "-o", "s.h5", "--set", "duration=10 s")
    assert r.returncode == 0, r.stderr
    assert "heading error" in r.stdout and "arcsec" in r.stdout and "nmi" in r.stdout


BAD = [
    (["--set", "imu.gyro.bais=0.01 deg/h"], "imu.gyro.bais"),
    (["--set", "duration=60"], "duration"),
    (["--set", "imu.gyro.bias=0.01 m/s"], "imu.gyro.bias"),
    (["--set", "imu.accel.bias=nan ug"], "imu.accel.bias"),
    (["--set", "site.latitude=91 deg"], "site.latitude"),
    (["--set", "site.latitude=-90 deg"], "site.latitude"),
    (["--set", "duration=0 h"], "duration"),
    (["--set", "duration=-1 h"], "duration"),
    (["--set", "imu_rate=0 Hz"], "imu_rate"),
    (["--set", "output.rate=-1 Hz"], "output.rate"),
]


@pytest.mark.parametrize("args,key", BAD)
def test_bad_input_one_line_exit_2_nothing_written(run_cli, tmp_path, args, key):
    r = run_cli("run", SCENARIOS / "paper-3.1-rotating.yaml", "-o", "x.h5", *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("rins: error:") and key in lines[0]
    assert "Traceback" not in r.stderr
    assert not list(tmp_path.iterdir())


def test_unknown_key_in_file(run_cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((SCENARIOS / "paper-3.1-rotating.yaml").read_text() + "\nturntabel: {}\n")
    r = run_cli("run", bad, "-o", "x.h5")
    assert r.returncode == 2 and "turntabel" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.h5").exists()


def test_existing_output_is_kept(run_cli, tmp_path):
    out = tmp_path / "keep.h5"
    out.write_bytes(b"precious")
    r = run_cli("run", SCENARIOS / "paper-3.1-rotating.yaml", "-o", out, "--set", "duration=10 s")
    assert r.returncode == 2 and "exists" in r.stderr and "--force" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert out.read_bytes() == b"precious"
    r = run_cli("run", SCENARIOS / "paper-3.1-rotating.yaml", "-o", out, "-q", "--force",
                "--set", "duration=10 s")
    assert r.returncode == 0 and out.read_bytes()[:4] == b"\x89HDF"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.h5"]     # no temp files left
