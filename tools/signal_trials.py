"""SIGINT and SIGTERM at random moments of a command that overwrites a file the user keeps.

    .venv/bin/python -m tools.signal_trials [--command run|filter|sweep] [--trials 20] [--seed 1]

Each trial runs the command with ``--force -o keep.h5`` over an existing ``keep.h5``,
sends the signal at a moment drawn uniformly over the command's measured length
(start-up, work and writing alike) after the first ``EARLIEST`` seconds, and checks that
it either completed (exit 0, a whole new file) or ended with one ``rins: interrupted``
line and the conventional status (130, 143) with ``keep.h5`` byte-identical and no
temporary file left. The commands:

* ``run``: ``rins run scenarios/paper-3.1-rotating.yaml --set duration=2 h --set
  output.rate=10 Hz --imu``;
* ``filter``: ``rins filter`` of a 10 min ``scenarios/filter-static.yaml`` dataset (made
  once, with ``--imu``);
* ``sweep``: ``rins sweep`` of 6 runs of a 20 min static scenario on 2 workers. Its
  journal ``keep.h5.partial/`` is what an interrupted sweep leaves by design: the trial
  then gives the same command again, which must compute only the missing runs (it says
  how many were kept) and end with exit 0 and the same SWEEP.h5 statistics as an
  uninterrupted sweep, with no journal left.

Prints the counts; exits 1 on any bad trial. The signals come after the interpreter's
own start-up, before any rins code runs: ``EARLIEST`` = 0.15 s, or the time of ``python
-c "import rins.cli"`` measured at the start when longer (50 ms on a quiet machine, more
under load). A signal there takes the default action (SIGTERM ends the process, SIGINT
raises in Python's own imports: "Fatal Python error: init_import_site"), which writes
nothing either, but not with the one line this tool checks for.
"""
import argparse
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
EARLIEST = 0.15
KEPT = b"the results the user keeps\n" * 1000
SWEEP = """name: trials
duration: 20 min
imu_rate: 50 Hz
turntable: {scheme: continuous, rate: 6 deg/s}
imu: {preset: navigation}
output: {rate: 0.1 Hz}
seed: 3
sweep: {runs: 6}
"""


def _rins(*args):
    return [sys.executable, "-m", "rins.cli", *map(str, args)]


def setup(command, folder):
    """The command's argument list (writing ``keep.h5`` in ``folder``), made inputs."""
    if command == "run":
        return _rins("run", SCENARIOS / "paper-3.1-rotating.yaml", "-o", "keep.h5", "--set",
                     "duration=2 h", "--set", "output.rate=10 Hz", "--imu", "--force", "-q")
    if command == "filter":
        subprocess.run(_rins("run", SCENARIOS / "filter-static.yaml", "-o", "data.h5",
                             "--set", "duration=10 min", "--imu", "-q"),
                       cwd=folder, check=True, capture_output=True)
        return _rins("filter", "data.h5", "-o", "keep.h5", "--force", "-q")
    (folder / "sweep.yaml").write_text(SWEEP)
    return _rins("sweep", "sweep.yaml", "-o", "keep.h5", "--workers", "2", "--force", "-q")


def _summary(path):
    import h5py
    with h5py.File(path, "r") as f:
        return {k: f["summary"][k][()].tobytes() for k in f["summary"]}


def trial(folder, cmd, sig, delay, reference=None):
    """(outcome, detail) of one command signalled after ``delay`` seconds."""
    out = folder / "keep.h5"
    out.write_bytes(KEPT)
    p = subprocess.Popen(cmd, cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    time.sleep(delay)
    p.send_signal(sig)
    _, err = p.communicate(timeout=300)
    journal = folder / "keep.h5.partial"
    inputs = {"keep.h5", "data.h5", "sweep.yaml", "reference.h5"}
    left = sorted(x.name for x in folder.iterdir() if x.name not in inputs
                  and x != journal)
    if left:
        return "LEFTOVER", f"{left}"
    if p.returncode == 0:
        if out.read_bytes() == KEPT:
            return "BAD", "exit 0, file kept"
        if journal.exists():
            return "BAD", "exit 0 and a journal left"
        return "completed", ""
    lines = err.strip().splitlines()
    one_line = len(lines) == 1 and lines[0].startswith("rins: interrupted")
    if not (p.returncode == 128 + sig and one_line and out.read_bytes() == KEPT):
        return "BAD", (f"exit {p.returncode}, stderr {err.strip()[:200]!r}, kept "
                       f"{out.read_bytes() == KEPT}")
    if reference is None:
        return "interrupted", ""
    # the sweep: the same command again computes only the missing runs
    # (a signal before the journal was opened: "no output written", none kept)
    kept = re.search(r"(\d+) of \d+ runs kept", err)
    kept = int(kept.group(1)) if kept else 0
    again = subprocess.run(cmd[:-1], cwd=folder, capture_output=True, text=True,
                           timeout=600)             # without -q: it says what it resumes
    said = re.search(r"(\d+) of \d+ runs already done", again.stdout)
    if again.returncode != 0 or journal.exists() or not said or int(said.group(1)) != kept:
        return "BAD", (f"resume: exit {again.returncode}, kept {kept}, resumed "
                       f"{said and said.group(1)}, journal {journal.exists()}, "
                       f"stderr {again.stderr.strip()[:200]!r}")
    if _summary(out) != reference:
        return "BAD", "the resumed sweep differs from an uninterrupted one"
    return "interrupted", ""


def _start_up():
    """[s] the slowest of three ``python -c "import rins.cli"``: until then no rins code runs."""
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import rins.cli"], check=True)
        times.append(time.perf_counter() - t0)
    return max(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--command", choices=("run", "filter", "sweep"), default="run")
    ap.add_argument("--trials", type=int, default=20, help="trials per signal")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    rng = random.Random(a.seed)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cmd = setup(a.command, folder)
        earliest = max(EARLIEST, _start_up())
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=folder, check=True, capture_output=True)   # warms the cache
        length = time.perf_counter() - t0
        reference = None
        if a.command == "sweep":
            os.replace(folder / "keep.h5", folder / "reference.h5")
            reference = _summary(folder / "reference.h5")
        print(f"{a.command}: length {length:.2f} s; signals uniform over "
              f"[{earliest:.2f}, {length:.2f}] s")
        bad = 0
        for sig in (signal.SIGINT, signal.SIGTERM):
            counts = {}
            for _ in range(a.trials):
                outcome, detail = trial(folder, cmd, sig, rng.uniform(earliest, length),
                                        reference)
                counts[outcome] = counts.get(outcome, 0) + 1
                if outcome in ("BAD", "LEFTOVER"):
                    bad += 1
                    print(f"  {signal.Signals(sig).name}: {outcome} {detail}")
            print(f"{signal.Signals(sig).name}: {a.trials} trials: "
                  f"{counts.get('interrupted', 0)} interrupted with the existing file intact"
                  + (" and resumed to the same result" if reference is not None else "")
                  + f", {counts.get('completed', 0)} completed before the signal, "
                  f"{counts.get('BAD', 0)} bad, {counts.get('LEFTOVER', 0)} with a leftover "
                  "file")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
