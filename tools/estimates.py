"""Every command's estimate (``rins.commands.resources``) against what it measures.

    .venv/bin/python -m tools.estimates [--only run,filter,...]

Runs each command at three sizes in a child process under GNU time (peak resident
memory, wall time; a warm numba cache: each case is run once first), computes the
estimate the command makes of itself just before (same arguments, this machine's speed
probed by a fresh process, as the command's own), and prints per case (memory: of its largest process, which is what
GNU time reports; a sweep's estimate of all its processes is that times their number) the estimate, the measurement and their ratio
for memory and time, and the disk estimate against the file written. The estimates are
upper bounds of a cost model: the check is that each ratio lies within [1/2, 2] (the
the band the estimates are held to) and memory and disk are not below what was measured. Exits 1
otherwise. The machine's speed drifts: read the ratios, not the seconds.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SC = ROOT / "scenarios"
GNU_TIME = "/usr/bin/time"
SWEEP = """name: est
duration: {duration}
imu_rate: 10 Hz
turntable: {{scheme: continuous, rate: 6 deg/s}}
imu: {{preset: navigation}}
output: {{rate: 0.1 Hz}}
seed: 1
sweep: {{runs: {runs}}}
"""


def _measure(cmd, cwd):
    """(wall s, peak RSS B) of ``cmd`` in a child under GNU time (``rins validate`` exits
    1 for a term outside its tolerance: a measurement all the same)."""
    with tempfile.NamedTemporaryFile("r", suffix=".time") as f:
        t0 = time.perf_counter()
        r = subprocess.run([GNU_TIME, "-f", "%M", "-o", f.name, *cmd], cwd=cwd,
                           capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if r.returncode not in ((0, 1) if "validate" in cmd else (0,)):
            raise SystemExit(f"{' '.join(map(str, cmd))}: exit {r.returncode}: {r.stderr[-300:]}")
        return wall, float(f.read().split()[-1]) * 1024


def _rins(*args):
    return [sys.executable, "-m", "rins.cli", *map(str, args)]


def cases(folder):
    """(command, label, argument list, estimate thunk, output file or None) per case."""
    from rins.commands import resources as R
    from rins.commands.filter import _estimate as filter_estimate
    from rins.config import load_scenario, parse_scenario
    rot, ship, fs = SC / "paper-3.1-rotating.yaml", SC / "ship-dual-axis.yaml", \
        SC / "filter-static.yaml"
    out = []
    for d in ("2 h", "8 h", "24 h"):
        o = folder / f"run-{d.replace(' ', '')}.h5"
        out.append(("run", f"static {d}", ["run", rot, "--set", f"duration={d}", "-o", o,
                                            "--force", "-q"],
                    lambda d=d: R.estimate_run(load_scenario(rot, [f"duration={d}"])), o))
    for d in ("5 min", "15 min", "30 min"):
        o = folder / f"ship-{d.replace(' ', '')}.h5"
        out.append(("run", f"ship {d}", ["run", ship, "--set", f"duration={d}", "-o", o,
                                          "--force", "-q"],
                    lambda d=d: R.estimate_run(load_scenario(ship, [f"duration={d}"])), o))
    for d in ("48 h", "96 h", "200 h"):          # two sidereal days at least
        out.append(("validate", d, ["validate", rot, "--set", f"duration={d}"],
                    lambda d=d: R.estimate_validate(load_scenario(rot, [f"duration={d}"])),
                    None))
    for d in ("1 h", "4 h", "12 h"):
        out.append(("allan", d, ["allan", rot, "--duration", d],
                    lambda d=d: R.estimate_allan(load_scenario(rot), _seconds(d)), None))
    for d in ("5 min", "15 min", "30 min"):
        data = folder / f"fs-{d.replace(' ', '')}.h5"
        o = folder / f"fs-{d.replace(' ', '')}-filter.h5"
        out.append(("filter", d, ["filter", data, "-o", o, "--force", "-q"],
                    lambda data=data: filter_estimate(data), o))
        m = folder / f"fs-{d.replace(' ', '')}-mech.h5"
        out.append(("mechanize", d, ["mechanize", data, "-o", m, "--force", "-q"],
                    lambda d=d: R.estimate_mechanize(load_scenario(fs, [f"duration={d}"])), m))
    for d in ("2h", "8h", "24h"):
        data, o = folder / f"run-{d}.h5", folder / f"run-{d}.png"
        out.append(("plot", d, ["plot", data, "-o", o, "--force"],
                    lambda d=d: R.estimate_plot(load_scenario(rot, [f"duration={d[:-1]} h"]).n_out),
                    o))
    for runs in (2, 4, 8):
        text = SWEEP.format(duration="30 min", runs=runs)
        p = folder / f"sweep-{runs}.yaml"
        p.write_text(text)
        o = folder / f"sweep-{runs}.h5"
        out.append(("sweep", f"{runs} runs", ["sweep", p, "-o", o, "--workers", "2",
                                              "--force", "-q"],
                    lambda text=text, runs=runs: R.estimate_sweep(parse_scenario(text), runs,
                                                                  False, 2), o))
    return out


def _probe_as_a_command_would():
    """This machine's speed factor as a fresh command process measures it (this process,
    after its own work, can probe differently), set for the estimates made here."""
    from rins.commands import resources as R
    out = subprocess.run([sys.executable, "-c", "from rins.commands.resources import "
                          "speed_factor; print(speed_factor())"], capture_output=True,
                         text=True, check=True).stdout
    R.speed_factor.__defaults__[0]["f"] = float(out)


def _seconds(text):
    from rins.config.units import parse_quantity
    return parse_quantity(text, "time", "--duration")


def inputs(folder):
    """The datasets the filter, mechanize and plot cases read."""
    for d in ("2 h", "8 h", "24 h"):
        subprocess.run(_rins("run", SC / "paper-3.1-rotating.yaml", "--set", f"duration={d}",
                             "-o", folder / f"run-{d.replace(' ', '')}.h5", "--force", "-q"),
                       check=True, capture_output=True)
    for d in ("5 min", "15 min", "30 min"):
        subprocess.run(_rins("run", SC / "filter-static.yaml", "--set", f"duration={d}",
                             "--imu", "-o", folder / f"fs-{d.replace(' ', '')}.h5", "--force",
                             "-q"), check=True, capture_output=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=None, help="comma-separated commands")
    a = ap.parse_args(argv)
    if not os.access(GNU_TIME, os.X_OK):
        raise SystemExit(f"needs GNU time at {GNU_TIME} (Debian's package time)")
    only = set(a.only.split(",")) if a.only else None
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        inputs(folder)
        print(f"load average {os.getloadavg()[0]:.2f}; estimate / measured (memory: peak RSS; "
              "time: wall; disk: the file written), each within [0.5, 2]")
        print(f"{'command':<10}{'case':<12}{'memory est':>11}{'meas':>9}{'ratio':>7}"
              f"{'time est':>10}{'meas':>8}{'ratio':>7}{'disk est':>10}{'file':>9}")
        for command, label, args, thunk, output in cases(folder):
            if only and command not in only:
                continue
            cmd = _rins(*args)
            _measure(cmd, folder)                       # the numba cache warm, the files made
            _probe_as_a_command_would()
            est = thunk()
            wall, rss = _measure(cmd, folder)
            size = output.stat().st_size if output is not None and output.exists() else 0
            rm, rt = est.memory / rss, est.seconds / wall
            ok = 0.5 <= rm <= 2 and 0.5 <= rt <= 2 and est.disk >= size and rm >= 1
            bad += not ok
            print(f"{command:<10}{label:<12}{est.memory / 2**20:>9.0f}MB{rss / 2**20:>7.0f}MB"
                  f"{rm:>7.2f}{est.seconds:>9.2f}s{wall:>7.2f}s{rt:>7.2f}"
                  f"{est.disk / 2**20:>8.1f}MB{size / 2**20:>7.1f}MB" + ("" if ok else "  <-"))
    print(f"{bad} case(s) outside")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
