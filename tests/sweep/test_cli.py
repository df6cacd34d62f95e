"""``rins sweep`` and ``rins plot SWEEP.h5`` through ``rins.cli.main``: the summary, the
figures (opened again), a failed run recorded beside the others, and the one-line
refusals of bad input, an unreachable scheduler among them."""
import base64
import socket
import time

import h5py
import numpy as np
import pytest

from rins.cli import main
from tests.sweep.helpers import write


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    """A grid sweep, a Monte Carlo with series, one without (run in this process)."""
    tmp = tmp_path_factory.mktemp("sweep_cli")
    out = {}
    for label, block, opts in (
            ("grid", "{grid: {turntable.rate: [2 deg/s, 4 deg/s, 6 deg/s]}, runs: 4}", []),
            ("series", "{runs: 8}", ["--series"]), ("mc", "{runs: 12}", [])):
        sc = write(tmp, block, name=label)
        out[label] = tmp / f"{label}.h5"
        assert main(["sweep", str(sc), "-o", str(out[label]), "--workers", "1", "-q",
                     *opts]) == 0
    return out


def test_summary_prints_the_statistics_beside_the_linear_covariance(sweeps, capsys):
    assert main(["sweep", str(sweeps["grid"]), "--summary"]) == 0
    text = capsys.readouterr().out
    assert "3 grid point(s) x 4 run(s)" in text
    for phrase in ("turntable.rate = 2 deg/s", "turntable.rate = 6 deg/s", "latitude error",
                   "phi_U", "horizontal error", "std/lin"):
        assert phrase in text
    with h5py.File(sweeps["grid"], "r") as f:
        assert f.attrs["format"] == "rins-sweep 1"
        std = f["stats/final_dlat/std"][()]
        vals = f["summary/final_dlat"][()].reshape(3, 4)
        # the stored statistics are numpy's over each point's runs
        np.testing.assert_array_equal(std, vals.std(axis=1, ddof=1))
        np.testing.assert_array_equal(f["stats/final_phi/p95"][()],
                                      np.percentile(f["summary/final_phi"][()].reshape(3, 4, 3),
                                                    95, axis=1))
        assert f["stats/linear/final_dlat"].shape == (3,)
        assert f["summary/turntable.rate"].attrs["units"] == "radian / second"


def test_series_statistics_are_over_the_runs_at_each_time(sweeps):
    with h5py.File(sweeps["series"], "r") as f:
        runs = np.stack([f[f"runs/{r}/error/phi"][()] for r in range(8)])
        g = f["stats/series/0"]
        np.testing.assert_array_equal(g["phi/mean"][()], runs.mean(axis=0))
        # median: the mean of the middle two; percentile: a + (b - a) / 2 (a rounding apart)
        np.testing.assert_allclose(g["phi/p50"][()], np.median(runs, axis=0), rtol=1e-13,
                                   atol=1e-25)
        assert g["t"].shape == (61,) and g["linear/dlat"].shape == (61,)
        assert f["runs/3/error/t"].attrs["units"] == "s"


@pytest.mark.parametrize("label", ["grid", "series", "mc"])
def test_plot_of_a_sweep_writes_png_and_html(sweeps, tmp_path, label, capsys):
    import matplotlib.image as mpimg
    png, html = tmp_path / f"{label}.png", tmp_path / f"{label}.html"
    assert main(["plot", str(sweeps[label]), "-o", str(png)]) == 0
    img = mpimg.imread(png)
    assert img.shape[0] > 500 and img.shape[1] > 500 and img.std() > 0.01
    assert main(["plot", str(sweeps[label]), "-o", str(html)]) == 0
    page = html.read_text()
    assert page.startswith("<!DOCTYPE html>") and "</html>" in page
    data = page.split("base64,")[1].split("'")[0]
    assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_failed_run_records_its_error_and_the_others_go_on(tmp_path, capsys, monkeypatch):
    # a run-time failure made up for the test: the 60 deg runs with an even seed raise
    sc = write(tmp_path, "{grid: {site.latitude: [30 deg, 60 deg]}, runs: 4}")
    from rins.sweep import runner
    real = runner.run_one

    def flaky(scenario, seed=None, series=False):
        if scenario.site.latitude > 1.0 and seed % 2 == 0:
            raise FloatingPointError("made up for the test")
        return real(scenario, seed, series)
    monkeypatch.setattr(runner, "run_one", flaky)
    out = tmp_path / "f.h5"
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"]) == 0
    err = capsys.readouterr().err
    with h5py.File(out, "r") as f:
        status = [s.decode() for s in f["summary/status"][()]]
        seeds = f["summary/seed"][()]
        bad = [i for i in range(8) if i >= 4 and seeds[i] % 2 == 0]
        assert bad, "the seeds of this test must include an even one"
        assert [i for i, s in enumerate(status) if s] == bad
        for i in bad:
            assert status[i] == "FloatingPointError: made up for the test"
            assert np.isnan(f["summary/final_dlat"][i])
        assert np.isfinite(f["summary/final_dlat"][[i for i in range(8) if i not in bad]]).all()
        assert f["stats/n"][()].tolist() == [4, 4 - len(bad)]
    assert f"{len(bad)} of 8 runs failed" in err


def test_a_sweep_none_of_whose_runs_succeeds_exits_1(tmp_path, capsys, monkeypatch):
    sc = write(tmp_path, "{runs: 3}")
    from rins.sweep import runner

    def broken(scenario, seed=None, series=False):
        raise FloatingPointError("made up for the test")
    monkeypatch.setattr(runner, "run_one", broken)
    out = tmp_path / "f.h5"
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"]) == 1
    assert "3 of 3 runs failed" in capsys.readouterr().err
    with h5py.File(out, "r") as f:                   # the file still says why
        assert all(s.decode() for s in f["summary/status"][()])


def test_summary_of_a_scenario_is_refused_without_running_it(tmp_path, capsys):
    sc = write(tmp_path, "{runs: 3}")
    _refused(["sweep", str(sc), "--summary"], capsys, "not a SWEEP.h5")
    assert sorted(p.name for p in tmp_path.iterdir()) == [sc.name]


def test_a_grid_point_whose_values_do_not_go_together_fails_alone(tmp_path, capsys):
    # 5 Hz and 2 Hz are each valid beside the scenario's values, not together (2.5 IMU
    # samples per output interval)
    sc = write(tmp_path, "{grid: {imu_rate: [10 Hz, 5 Hz], output.rate: [0.1 Hz, 2 Hz]}}")
    out = tmp_path / "g.h5"
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"]) == 0
    with h5py.File(out, "r") as f:
        status = [s.decode() for s in f["summary/status"][()]]
        assert status[:3] == ["", "", ""] and "scenario key 'output.rate'" in status[3]
        assert f["stats/n"][()].tolist() == [1, 1, 1, 0]
        assert np.isnan(f["stats/linear/final_dlat"][3])
    assert "1 of 4 runs failed" in capsys.readouterr().err


def _refused(args, capsys, phrase):
    t0 = time.monotonic()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("rins: error: ") and phrase in err, err
    assert "Traceback" not in err
    return time.monotonic() - t0


@pytest.mark.parametrize("block, phrase", [
    ("{grid: {turntable.rat: [2 deg/s]}, runs: 2}", "'sweep.grid.turntable.rat'"),
    ("{grid: {turntable.rate: [2 deg/s, 5 m/s]}}", "got '5 m/s', expected an angular rate"),
    ("{runs: 0}", "'sweep.runs': got 0"),
])
def test_bad_sweep_blocks_are_one_line_at_the_command_line(tmp_path, capsys, block, phrase):
    sc = write(tmp_path, block)
    _refused(["sweep", str(sc), "-o", str(tmp_path / "o.h5")], capsys, phrase)
    assert not (tmp_path / "o.h5").exists() and not (tmp_path / "o.h5.partial").exists()


def test_options_and_outputs_are_checked_before_any_run(tmp_path, capsys, sweeps):
    sc = write(tmp_path, "{runs: 2}")
    plain = tmp_path / "plain.yaml"
    plain.write_text(sc.read_text().replace("sweep: {runs: 2}\n", ""))
    _refused(["sweep", str(plain), "-o", str(tmp_path / "o.h5")], capsys, "'sweep'")
    _refused(["sweep", str(sc), "-o", str(sweeps["mc"])], capsys, "pass --force")
    _refused(["sweep", str(sc), "--workers", "0", "-o", str(tmp_path / "o.h5")], capsys,
             "--workers")
    _refused(["sweep", str(sc), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
             capsys, "give one")
    _refused(["sweep", str(tmp_path / "none.h5"), "--summary"], capsys, "no such file")
    _refused(["sweep", str(sweeps["mc"])], capsys, "add --summary")
    _refused(["sweep", str(sc), "--summary", "-o", str(tmp_path / "o.h5"), "--workers", "0"],
             capsys, "--workers")


@pytest.mark.parametrize("silent", [False, True])
def test_an_unreachable_scheduler_is_one_line_within_10_s(tmp_path, capsys, silent):
    pytest.importorskip("distributed")
    sc = write(tmp_path, "{runs: 2}")
    with socket.socket() as s:
        # refused (nothing listens), or silent (accepts the connection, never answers)
        s.bind(("127.0.0.1", 0))
        if silent:
            s.listen(1)
        addr = f"tcp://127.0.0.1:{s.getsockname()[1]}"
        seconds = _refused(["sweep", str(sc), "-o", str(tmp_path / "o.h5"), "--scheduler",
                            addr], capsys, "cannot reach")
    # the acceptance bound against a hang (not a speed figure): connect timeout 4 s plus
    # importing distributed
    assert seconds < 10
    assert not (tmp_path / "o.h5").exists() and not (tmp_path / "o.h5.partial").exists()


def test_the_journal_of_another_sweep_is_refused_unless_forced(tmp_path, capsys):
    from rins.sweep.journal import Journal
    sc = write(tmp_path, "{runs: 2}")
    out = tmp_path / "j.h5"
    other = Journal(out, "name: another\n", False, 2)
    other.open()
    other.write(0, {"final_dlat": 1.0}, None, "")
    other.close()                            # that sweep has ended
    _refused(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"], capsys,
             "holds the runs of another sweep")
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q", "--force"]) == 0
    assert out.exists() and not other.path.exists()


def _journal_of(sc, out, runs=2):
    from rins.config import load_scenario
    from rins.sweep.journal import Journal
    return Journal(out, load_scenario(sc).text, False, runs)


def test_a_damaged_journal_is_recomputed_where_damaged_and_said_so(tmp_path, capsys,
                                                                   monkeypatch):
    sc = write(tmp_path, "{runs: 3}")
    out, whole = tmp_path / "j.h5", tmp_path / "whole.h5"
    assert main(["sweep", str(sc), "-o", str(whole), "--workers", "1", "-q"]) == 0
    # the journal of a sweep stopped after its three runs, then damaged: one run file
    # cut short (a full disk, a copy), its sweep.json garbled
    from rins.sweep import runner
    jr = _journal_of(sc, out, 3)
    jr.open()
    for run, row, series, status in runner.execute(_load(sc), range(3), False):
        jr.write(run, row, series, status)
    jr.close()
    (jr.path / "run-1.npz").write_bytes((jr.path / "run-1.npz").read_bytes()[:40])
    (jr.path / "sweep.json").write_text("{garbled")
    real, calls = runner.run_one, []

    def counted(scenario, seed=None, series=False):
        calls.append(seed)
        return real(scenario, seed, series)
    monkeypatch.setattr(runner, "run_one", counted)
    capsys.readouterr()
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"]) == 0
    err = capsys.readouterr().err
    assert "1 damaged run file(s)" in err and len(calls) == 1, (err, calls)
    with h5py.File(out, "r") as a, h5py.File(whole, "r") as b:
        assert np.array_equal(a["summary/final_dlat"][()], b["summary/final_dlat"][()])
    assert not jr.path.exists()


def _load(sc):
    from rins.config import load_scenario
    return load_scenario(sc)


def test_a_journal_path_that_is_a_file_or_in_use_is_one_line(tmp_path, capsys):
    sc = write(tmp_path, "{runs: 2}")
    out = tmp_path / "j.h5"
    (tmp_path / "j.h5.partial").write_text("not a folder")
    _refused(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"], capsys, "is a file")
    (tmp_path / "j.h5.partial").unlink()
    busy = _journal_of(sc, out)
    busy.open()                               # another sweep on this output, still running
    try:
        _refused(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q"], capsys,
                 "another rins sweep is writing")
    finally:
        busy.close()
    assert not out.exists()


def test_a_huge_grid_and_too_many_workers_are_refused_at_once(tmp_path, capsys):
    lon = "[" + ", ".join(f"{k * 0.1:.1f} deg" for k in range(1001)) + "]"
    h = "[" + ", ".join(f"{k} m" for k in range(1000)) + "]"
    sc = write(tmp_path, f"{{grid: {{site.longitude: {lon}, site.height: {h}}}}}")
    assert _refused(["sweep", str(sc), "-o", str(tmp_path / "o.h5")], capsys,
                    "at most 1000000 runs") < 30
    sc = write(tmp_path, "{runs: 2}", name="w")
    _refused(["sweep", str(sc), "-o", str(tmp_path / "o.h5"), "--workers", "64"], capsys,
             "--workers")


def test_sweep_figures_keep_legends_off_the_data_and_draw_the_theory_about_zero(sweeps,
                                                                               tmp_path):
    import matplotlib.pyplot as plt
    from rins.sweep.plot import figure
    for label in ("grid", "series", "mc"):
        fig = figure(sweeps[label])
        assert all(a.get_legend() is None for a in fig.axes) and len(fig.legends) == 1
        if label != "mc":
            for a in fig.axes:
                dotted = [ln.get_ydata() for ln in a.get_lines() if ln.get_linestyle() == ":"]
                for up, down in zip(dotted[::2], dotted[1::2]):
                    assert np.array_equal(np.asarray(up), -np.asarray(down))
        plt.close(fig)
    # a grid sweep with --series: its series drawn below the final values
    sc = write(tmp_path, "{grid: {turntable.rate: [2 deg/s, 6 deg/s]}, runs: 2}")
    out = tmp_path / "gs.h5"
    assert main(["sweep", str(sc), "-o", str(out), "--workers", "1", "-q", "--series"]) == 0
    fig = figure(out)
    over_time = [a for a in fig.axes if a.get_xlabel() == "time [h]"]
    assert len(fig.axes) == 8 and len(over_time) == 4
    assert all(len(a.get_lines()) == 2 + 1 for a in over_time)   # two points and the zero
    plt.close(fig)
