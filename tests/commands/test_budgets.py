"""The estimates every command makes before its work (``rins.commands.resources``) and the
limits it holds them to: a command beyond ``--max-memory``, ``--max-disk`` or
``--max-time`` is one line and exit 2 at once, with nothing written. (The estimates
against measured runs: ``python -m tools.estimates``.)"""

import pytest

from rins.cli import main
from rins.commands import resources as R
from rins.config import load_scenario
from tests.helpers import SCENARIOS
from tests.helpers import refused as _refused

ROTATING = SCENARIOS / "paper-3.1-rotating.yaml"


@pytest.mark.parametrize("args, phrases", [
    # before, each of these ran silently: for hours, or into gigabytes
    # (rins allan holds one channel of the whole record: memory is passed to reach time)
    (["allan", ROTATING, "--duration", "1e7 h", "--max-memory", "1e6 TiB"],
     ("would take about", "--max-time")),
    (["allan", ROTATING, "--duration", "1e7 h"], ("of memory", "--max-memory")),
    (["validate", ROTATING, "--set", "duration=1000 h", "--set", "output.rate=10 Hz"],
     ("of memory", "--max-memory")),
    (["run", ROTATING, "--set", "duration=1000 h", "-o", "o.h5", "--max-time", "10 s"],
     ("would take about", "--max-time 10 s")),
    (["sweep", "SWEEP", "-o", "s.h5", "--max-memory", "100 MB"], ("processes", "--max-memory")),
    (["sweep", "SWEEP", "-o", "s.h5", "--series", "--max-disk", "1 MB"], ("--max-disk",)),
    (["run", ROTATING, "-o", "o.h5", "--max-time", "soon"], ("--max-time", "soon")),
])
def test_a_command_beyond_its_limits_is_refused_before_any_work(args, phrases, tmp_path,
                                                                monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(ROTATING.read_text() + "\nsweep: {runs: 50}\n")
    args = [sweep if a == "SWEEP" else a for a in args]
    assert _refused(args, capsys, *phrases) < 30          # a bound against a hang
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.yaml"]


def test_filter_mechanize_and_plot_hold_their_estimates_to_the_limits(tmp_path, monkeypatch,
                                                                      capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(SCENARIOS / "filter-static.yaml"), "--set", "duration=2 min",
                 "--imu", "-o", "d.h5", "-q"]) == 0
    before = (tmp_path / "d.h5").read_bytes()
    for command in (["filter", "d.h5", "-o", "e.h5"], ["mechanize", "d.h5", "-o", "m.h5"],
                    ["plot", "d.h5", "-o", "p.png"]):
        _refused(command + ["--max-memory", "50 MB"], capsys, "--max-memory 50 MB")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.h5"]
    assert (tmp_path / "d.h5").read_bytes() == before


def test_estimates_grow_with_what_the_command_handles():
    # the model's structure, independent of its constants: a longer run needs more time
    # and disk, a run held whole more memory, more workers more memory in all
    short, long = (load_scenario(ROTATING, [f"duration={d}"]) for d in ("1 h", "100 h"))
    a, b = R.estimate_run(short), R.estimate_run(long)
    assert b.seconds > a.seconds and b.disk > a.disk and b.memory == a.memory   # streamed
    assert R.estimate_run(long, streaming=False).memory > b.memory
    assert R.estimate_run(short, store_imu=True).disk > a.disk + short.n_steps * 12 * 8
    assert R.estimate_allan(short, 3600.0 * 100).seconds > R.estimate_allan(short, 3600.0).seconds
    s1, s2 = R.estimate_sweep(short, 8, False, 1), R.estimate_sweep(short, 8, False, 2)
    assert s2.total_memory > s1.total_memory and s2.seconds < s1.seconds
    assert R.estimate_sweep(short, 8, True, 2).disk > s2.disk
    assert R.estimate_filter(long, 6.0).seconds > R.estimate_filter(short, 6.0).seconds


def test_a_long_command_says_so_first(tmp_path, monkeypatch, capsys):
    # above NOTE_SECONDS the command prints its estimate (on stderr) before the work
    from rins.commands import base
    monkeypatch.setattr(base, "NOTE_SECONDS", 0.0)
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(ROTATING), "--set", "duration=60 s", "-o", "o.h5"]) == 0
    err = capsys.readouterr().err
    assert "rins: note: the command will take about" in err


def test_the_api_refuses_a_result_it_could_not_hold(tmp_path):
    # rins.simulate and simulate_batch passed 3 GB unchecked: now the estimate, before
    # any work (the refusal comes at once, nothing is simulated)
    from rins import simulate
    from rins.dataset import DatasetWriter
    from rins.exceptions import ResourceLimit
    from rins.montecarlo import simulate_batch
    from rins.simulation import RESULT_ROW_BYTES
    assert RESULT_ROW_BYTES == R.ROW_MEMORY                 # the command's figure is the API's
    sc = load_scenario(ROTATING, ["duration=1000 h", "output.rate=10 Hz"])
    # 36 000 001 rows of 640 B (with /truth/imu_errors): 21.5 GiB
    with pytest.raises(ResourceLimit, match="simulate would hold about 21.5 GiB"):
        simulate(sc, max_memory=2**30)
    with pytest.raises(ResourceLimit, match="pass a sink"):
        simulate(load_scenario(ROTATING, ["duration=100000 h"]))
    static = load_scenario(SCENARIOS / "paper-3.1-static.yaml", ["duration=1000 h"])
    with pytest.raises(ResourceLimit, match="simulate_batch would hold"):
        simulate_batch(static, 100_000)
    # a sink streams the rows: no limit on them
    short = load_scenario(ROTATING, ["duration=60 s"])
    with DatasetWriter(tmp_path / "o.h5", short) as w:
        simulate(short, sink=w.sink, max_memory=1)
