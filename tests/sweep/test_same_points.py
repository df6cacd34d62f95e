"""The sweep block's ergonomics at the command line: ``--set 'sweep={...}'`` replaces the
block (``sweep.runs=`` keeps the grid), a rate of 0 is the table at rest, grid points of
the same scenario are computed once (copied, the same bits as computing them), and a
fresh sweep does not say "0 of N runs already done"."""
import h5py
import numpy as np

from rins.cli import main
from rins.config import load_scenario
from tests.sweep.helpers import write

RATES = "{grid: {turntable.rate: [0 deg/s, 6 deg/s], turntable.scheme: [continuous, " \
        "four_position]}, runs: 2}"


def test_set_sweep_as_a_mapping_replaces_the_block_and_a_dotted_key_keeps_the_grid(tmp_path):
    path = write(tmp_path, "{grid: {turntable.rate: [2 deg/s, 4 deg/s, 6 deg/s]}, runs: 4}")
    assert load_scenario(path).sweep.n_runs == 12
    replaced = load_scenario(path, ["sweep={runs: 10}"]).sweep
    assert (replaced.n_runs, replaced.keys) == (10, ())
    kept = load_scenario(path, ["sweep.runs=10"]).sweep
    assert (kept.n_runs, kept.keys) == (30, ("turntable.rate",))
    # other sections still merge: the gyro keeps the preset's terms beside the bias
    imu = load_scenario(path, ["imu={gyro: {bias: 1 deg/h}}"]).imu
    assert imu.gyro.bias[0] > 0 and np.all(imu.gyro.bias_instability > 0)


def test_a_rate_of_0_is_the_table_at_rest_whatever_the_scheme(tmp_path):
    from rins.sweep.points import point_scenario
    sc = load_scenario(write(tmp_path, RATES))
    schemes = [point_scenario(sc, p).turntable.scheme for p in range(4)]
    assert schemes == ["none", "none", "continuous", "four_position"]
    # both points at rest are one scenario: the second is the first's runs
    assert sc.sweep.representatives(sc.turntable.scheme) == [0, 0, 2, 3]


def test_points_of_the_same_scenario_are_computed_once_with_the_same_bits(tmp_path, capsys):
    sc = write(tmp_path, RATES)
    out = tmp_path / "s.h5"
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "--series"]) == 0
    said = capsys.readouterr().out
    assert said.splitlines()[0] == ("6 to compute (1 local process(es)), 2 the same as "
                                    "another grid point's (copied)"), said
    assert "already done" not in said
    # the copied point's runs against the same runs computed as a sweep of their own
    # (a Monte Carlo of the table at rest, scheme none)
    alone = write(tmp_path, "{runs: 2}", name="alone")
    alone.write_text(alone.read_text().replace(
        "turntable: {scheme: continuous, rate: 6 deg/s}", "turntable: {scheme: none}"))
    out1 = tmp_path / "alone.h5"
    assert main(["sweep", str(alone), "-o", str(out1), "--workers", "1", "-q",
                 "--series"]) == 0
    with h5py.File(out, "r") as f, h5py.File(out1, "r") as g:
        # runs 2, 3 (point 1: four_position at rest) are copies of runs 0, 1 (point 0)
        for run, run1 in ((0, 0), (1, 1), (2, 0), (3, 1)):
            a, b = f[f"runs/{run}/error/horizontal"][()], g[f"runs/{run1}/error/horizontal"][()]
            assert a.tobytes() == b.tobytes()
        assert not np.array_equal(f["runs/4/error/horizontal"][()],
                                  f["runs/0/error/horizontal"][()])


def test_a_resumed_sweep_copies_from_the_journal(tmp_path, capsys, monkeypatch):
    from rins.sweep import runner
    sc = write(tmp_path, RATES)
    out = tmp_path / "s.h5"
    real = runner.execute
    stop_after = [1]

    def execute(sc_, runs, *a, **kw):
        for i, item in enumerate(real(sc_, runs, *a, **kw)):
            if i == stop_after[0]:
                raise KeyboardInterrupt
            yield item
    monkeypatch.setattr(runner, "execute", execute)
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"]) == 130
    # run 0 and its copy, run 2, were kept; a journal of run 0 alone (as a sweep that
    # did not copy) is resumed by copying run 0 from the journal
    journal = tmp_path / "s.h5.partial"
    assert sorted(p.name for p in journal.glob("run-*.npz")) == ["run-0.npz", "run-2.npz"]
    (journal / "run-2.npz").unlink()
    stop_after[0] = 10 ** 6
    capsys.readouterr()
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("1 of 8 runs already done, 5 to compute"), first
    assert "2 the same as another grid point's" in first, first
    with h5py.File(out, "r") as f:
        s = f["summary/final_horizontal"][()]
        assert s[2] == s[0] and s[3] == s[1] and (f["summary/status"][()] == b"").all()
