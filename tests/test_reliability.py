"""What a careless or hostile user does to ``rins``: each class of bad input, output path,
signal, full disk, concurrent writer, oversized run and non-finite result ends with one
``rins:`` line on stderr, a documented exit status, no traceback, no file or folder left
behind, and any existing output byte-identical."""
import hashlib
import os
import resource
import signal
import subprocess
import sys
import time

import pytest

from tests.helpers import SCENARIOS

ROTATING = SCENARIOS / "paper-3.1-rotating.yaml"
SHORT = ["--set", "duration=60 s"]


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _one_line(r, status, *phrases):
    assert r.returncode == status, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and "Exception ignored" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rins: "), r.stderr
    for p in phrases:
        assert p in lines[0], lines[0]
    return lines[0]


def _no_leftovers(folder, keep=()):
    left = sorted(p.name for p in folder.iterdir() if p.name not in keep)
    assert left == [], left


@pytest.fixture
def existing(tmp_path):
    """An output file the user means to keep."""
    p = tmp_path / "keep.h5"
    p.write_bytes(b"precious results" * 100)
    return p


# ------------------------------------------------------------------ files and values
def test_duplicate_keys_are_refused(run_cli, tmp_path):
    s = tmp_path / "dup.yaml"
    s.write_text("name: x\nduration: 60 s\nimu:\n  gyro: {bias: 1 deg/h}\n"
                 "imu:\n  accel: {bias: 1 ug}\n")
    _one_line(run_cli("run", s, "-o", "o.h5"), 2, "duplicate key 'imu'", "line 5")
    _no_leftovers(tmp_path, keep={"dup.yaml"})


def test_alias_bomb_and_huge_files_are_refused_quickly(run_cli, tmp_path):
    s = tmp_path / "bomb.yaml"
    lines = ["name: x", "duration: 60 s", "a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    lines.append("seed: *a8")
    s.write_text("\n".join(lines) + "\n")
    t0 = time.perf_counter()
    _one_line(run_cli("run", s), 2, "aliases are expanded")
    assert time.perf_counter() - t0 < 20
    big = tmp_path / "big.yaml"
    big.write_text("name: x\n" + "# padding\n" * 200000)
    _one_line(run_cli("run", big), 2, "larger than 1 MiB")
    nul = tmp_path / "nul.yaml"
    nul.write_bytes(b"name: x\nduration: 60 s\x00\n")
    _one_line(run_cli("run", nul), 2, "NUL byte (line 2)")
    deep = tmp_path / "deep.yaml"
    deep.write_text("name: " + "[" * 5000 + "]" * 5000 + "\n")
    _one_line(run_cli("run", deep), 2, "nested deeper")


@pytest.mark.parametrize("override, key, phrase", [
    ("site.latitude=89.9999999 deg", "site.latitude", "89.99 deg"),
    ("imu.gyro.bias=1e300 deg/h", "imu.gyro.bias", "magnitude below 1e+15"),
    ("imu.gyro.arw=1e300 deg/sqrt(h)", "imu.gyro.arw", "magnitude below"),
    ("turntable.rate=18000 deg/s", "turntable.rate", "at most 573 deg/s"),
    ("imu_rate=1e300 Hz", "imu_rate", "magnitude below"),
    ("imu_rate=1e6 Hz", "imu_rate", "at most 100 kHz"),
    ("duration=1e20 s", "duration", "magnitude below"),
    ("earth.radius=1e-300 m", "earth.radius", "from 1 km"),
    ("seed=18446744073709551616", "seed", "below 2**63"),
    ("imu.gyro.scale_factor=" + "9" * 400, "imu.gyro.scale_factor", "finite number"),
])
def test_absurd_values_name_their_key_and_limit(run_cli, tmp_path, override, key, phrase):
    _one_line(run_cli("run", ROTATING, "-o", "o.h5", "--set", override), 2,
              f"scenario key '{key}'", phrase)
    _no_leftovers(tmp_path)


def test_set_on_a_section_merges():
    from rins.config import load_scenario
    sc = load_scenario(ROTATING, ["imu={accel: {bias: 5 ug}}"])
    assert sc.imu.gyro.bias[0] > 0          # the file's gyro bias survived
    assert sc.imu.accel.bias[0] == pytest.approx(5 * 9.80665e-6)


def test_control_characters_in_the_name_are_refused(run_cli, tmp_path):
    # the YAML escape "\0" gave a NUL, which no path and no HDF5 attribute can hold
    for escape in ("\\0", "\\n", "\\t"):
        scen = tmp_path / "n.yaml"
        scen.write_text(f'name: "a{escape}b"\nduration: 10 s\n')
        _one_line(run_cli("run", scen), 2, "scenario key 'name'", "control characters")
    _no_leftovers(tmp_path, keep={"n.yaml"})


def test_argparse_errors_are_one_line(run_cli):
    _one_line(run_cli("run"), 2, "rins: error:", "scenario")
    _one_line(run_cli("frobnicate"), 2, "invalid choice")


# ------------------------------------------------------------------------ output paths
def test_output_paths_are_checked_before_the_run(run_cli, tmp_path, existing):
    scen = tmp_path / "s.yaml"
    scen.write_text(ROTATING.read_text())
    before = _digest(scen)
    _one_line(run_cli("run", scen, "-o", scen, "--force", *SHORT), 2, "scenario file itself")
    assert _digest(scen) == before
    _one_line(run_cli("run", scen, "-o", "", *SHORT), 2, "--output")
    _one_line(run_cli("run", scen, "-o", "newdir/", *SHORT), 2, "not a folder")
    (tmp_path / "adir").mkdir()
    _one_line(run_cli("run", scen, "-o", "adir", *SHORT), 2, "is a folder")
    (tmp_path / "afile").write_text("x")
    _one_line(run_cli("run", scen, "-o", "afile/x.h5", *SHORT), 2, "is a file, not a folder")
    _one_line(run_cli("run", scen, "--set", "name=../escape", *SHORT), 2, "scenario key 'name'",
              "plain file name")
    _one_line(run_cli("run", scen, "-o", existing, *SHORT), 2, "exists; pass --force")
    assert existing.read_bytes() == b"precious results" * 100
    if os.geteuid() != 0:                    # root writes anywhere
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        _one_line(run_cli("run", scen, "-o", ro / "x.h5", *SHORT), 2, "not writable")
    _no_leftovers(tmp_path, keep={"s.yaml", "adir", "afile", "keep.h5", "ro"})


def test_new_folders_appear_only_with_a_result_and_the_umask_is_honoured(run_cli, tmp_path):
    r = run_cli("run", ROTATING, "-o", "a/b/out.h5", "-q", "--set", "site.latitude=95 deg")
    _one_line(r, 2, "site.latitude")
    assert not (tmp_path / "a").exists()
    old = os.umask(0o027)
    try:
        r = run_cli("run", ROTATING, "-o", "a/b/out.h5", "-q", *SHORT)
    finally:
        os.umask(old)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "a/b/out.h5").stat().st_mode & 0o777 == 0o640


def test_a_run_that_cannot_fit_is_refused_before_it_starts(run_cli, tmp_path):
    t0 = time.perf_counter()
    _one_line(run_cli("run", ROTATING, "-o", "o.h5", "--set", "duration=1000 h", "--set",
                      "output.rate=100 Hz", "--max-disk", "1 GiB"), 2, "writes up to", "--max-disk")
    _one_line(run_cli("run", ROTATING, "-o", "o.h5", "--max-memory", "100 MB", *SHORT), 2,
              "memory", "--max-memory")
    _one_line(run_cli("run", ROTATING, "-o", "o.h5", "--imu", "--max-disk", "10 MB", "--set",
                      "duration=2 h"), 2, "--max-disk")
    _one_line(run_cli("run", ROTATING, "-o", "o.h5", "--max-memory", "lots", *SHORT), 2,
              "--max-memory", "'lots'")
    assert time.perf_counter() - t0 < 30
    _no_leftovers(tmp_path)


# ------------------------------------------------------------------------ the run itself
def test_a_non_finite_result_is_named_by_time_and_quantity():
    """The output check ``rins run`` makes before the rename (it then exits 2, nothing
    written): the first non-finite value, by group, quantity and time."""
    from rins import report
    from rins.config import load_scenario
    from rins.exceptions import NonFiniteResult
    from rins.simulation import simulate
    res = simulate(load_scenario(ROTATING, ["duration=60 s"]))
    res.error["dv"][17, 1] = float("nan")
    with pytest.raises(NonFiniteResult, match=r"/error/dv at t = 17 s"):
        report.check_result(res)


def test_errors_far_outside_the_small_error_regime_get_a_warning(run_cli, tmp_path):
    r = run_cli("run", ROTATING, "-o", "o.h5", "-q", "--set", "duration=10 min", "--set",
                "navigation.initial_errors.attitude=[10 deg, 0 deg, 0 deg]")
    assert r.returncode == 0
    _one_line(r, 0, "rins: warning:", "small-error regime")


def test_a_full_disk_ends_in_one_line_and_nothing_written(tmp_path, existing):
    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
    r = subprocess.run([sys.executable, "-m", "rins.cli", "run", str(ROTATING), "-o",
                        str(existing), "--force", "--imu", "-q", "--set", "duration=10 min"],
                       cwd=tmp_path, capture_output=True, text=True, preexec_fn=limit)
    _one_line(r, 1, "cannot write")
    assert existing.read_bytes() == b"precious results" * 100
    _no_leftovers(tmp_path, keep={"keep.h5"})


def test_the_second_of_two_concurrent_writers_does_not_replace_the_first(tmp_path):
    cmd = [sys.executable, "-m", "rins.cli", "run", str(ROTATING), "-o", "o.h5", "-q",
           "--set", "duration=2 h", "--imu"]
    a = subprocess.Popen(cmd, cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    b = subprocess.Popen(cmd, cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    ra, rb = a.wait(120), b.wait(120)
    errs = [a.stderr.read(), b.stderr.read()]
    assert sorted([ra, rb]) == [0, 1], (ra, rb, errs)
    loser = errs[[ra, rb].index(1)]
    assert loser.count("\n") == 1 and "appeared during the run" in loser, loser
    _no_leftovers(tmp_path, keep={"o.h5"})


# ------------------------------------------------------------------------------ signals
@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143),
                                         (signal.SIGHUP, 129)])
@pytest.mark.parametrize("delay", [0.3, 1.2, 2.5])
def test_a_signal_at_any_moment_leaves_the_existing_output(tmp_path, existing, sig, status, delay):
    """Start-up (0.3 s: loading numpy, numba, h5py and the kernels), integration and writing
    (later, in a 2 h --imu run). A signal in the interpreter's own first ~50 ms, before any
    rins code runs, takes its default action: nothing is written then either."""
    p = subprocess.Popen([sys.executable, "-m", "rins.cli", "run", str(ROTATING), "-o",
                          str(existing), "--force", "--imu", "-q", "--set", "duration=2 h",
                          "--set", "output.rate=10 Hz"],
                         cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    p.send_signal(sig)
    out, err = p.communicate(timeout=120)
    r = subprocess.CompletedProcess(p.args, p.returncode, out, err)
    if r.returncode == 0:                    # finished before the signal: a whole new file
        assert existing.read_bytes() != b"precious results" * 100
    else:
        _one_line(r, status, "interrupted", signal.Signals(sig).name)
        assert existing.read_bytes() == b"precious results" * 100
    _no_leftovers(tmp_path, keep={"keep.h5"})


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_standard_output_is_one_line(tmp_path):
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "rins.cli", "theory", str(ROTATING)],
                           cwd=tmp_path, stdout=full, stderr=subprocess.PIPE, text=True)
    r.stdout = ""
    _one_line(r, 1, "cannot write to standard output")


# ----------------------------------------------------------------------------- verdicts
def test_theory_refuses_what_it_cannot_average_and_lists_what_it_leaves_out(run_cli):
    _one_line(run_cli("theory", ROTATING, "--set", "turntable.axis=x"), 2,
              "turntable.axis", "turntable.scheme")
    r = run_cli("theory", ROTATING, "--set", "imu.gyro.arw=0.001 deg/sqrt(h)", "--set",
                "turntable.encoder.bias=[2 arcsec, 0 arcsec]", "--set", "navigation.vertical=free")
    assert r.returncode == 0, r.stderr
    last = r.stdout.strip().splitlines()[-1]
    assert last.startswith("not modelled") and "imu.gyro.arw" in last
    assert "turntable.encoder.bias" in last and "navigation.vertical: free" in last
    r = run_cli("theory", ROTATING, "--json")
    import json
    assert json.loads(r.stdout)["not_modelled"] == []
