"""The acceptance figures of ``rins design`` (docs/design.md, "Acceptance"): for each of
the four budgets ``scenarios/design-*.yaml``,

* the design (``rins design BUDGET --json``) with ``--runs`` runs per finalist and
  ``--finalists`` finalists, its wall time;
* every shipped preset at its default parameters (rate 10 deg/s, accel 10 deg/s^2, dwell
  10 s; the dual-axis presets on a two-axis table) through ``rins sweep`` on the same
  seeds, and whether the winner's Monte Carlo metric is no worse than each within its
  95 % interval (winner's lower bound <= the preset's mean);
* each finalist's predicted metric against its Monte Carlo metric (within 20 %, or the
  designer's note saying why not);
* with ``--speed``, the time of the search of each family alone (in-process);
* the time of a design of ``--time-budget`` with 5 finalists x 50 runs on 2 local
  processes and on a Dask cluster of 2 local workers, and whether the two results are
  the same bit for bit (``--timing``).

    python -m tools.design_checks [--runs 10] [--finalists 3] [--budgets NAME ...] [--timing]
                                  [--timing-runs 50] [--dask-runs 50] [--speed]

Prints the figures and writes them to results/design_checks.txt. Run from the repository
root with NUMBA_CACHE_DIR set (the runs share the numba cache).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
BUDGETS = ("z-scale-factor", "asymmetry", "bias-instability", "dual-axis")
SINGLE = ("none", "continuous", "reversing", "four_position", "eight_position")
DUAL = ("dual_axis_16", "dual_axis_16_psins")
LINES = []


def say(text=""):
    print(text, flush=True)
    LINES.append(text)


def rins(*args):
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "rins.cli", *map(str, args)], cwd=ROOT,
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"rins {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
    return p.stdout, time.monotonic() - t0


def preset_mean(budget, scheme, runs, tmp):
    """(mean, 95 % half width) of the final horizontal error [m] of preset ``scheme`` at
    its defaults by ``rins sweep`` on the budget's seeds."""
    from scipy import stats
    raw = yaml.safe_load((ROOT / budget).read_text())
    raw.pop("design")
    tt = {"scheme": scheme}
    if scheme == "continuous":
        tt["rate"] = "10 deg/s"            # the presets' default rate (continuous has none)
    raw["turntable"] = tt
    raw["sweep"] = {"runs": runs}
    f = Path(tmp) / f"{raw['name']}-{scheme}.yaml"
    f.write_text(yaml.safe_dump(raw, sort_keys=False))
    out = Path(tmp) / f"{raw['name']}-{scheme}.h5"
    _, secs = rins("sweep", f, "-o", out, "--force", "-q", "--workers", "2")
    with h5py.File(out) as h:
        v = h["summary/final_horizontal"][()]
    half = stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / np.sqrt(v.size) if v.size > 1 else 0
    return float(v.mean()), float(half), secs


def check_budget(name, runs, finalists, tmp):
    budget = f"scenarios/design-{name}.yaml"
    say(f"== {budget}: {finalists} finalists x {runs} runs")
    out = Path(tmp) / f"{name}.h5"
    text, secs = rins("design", budget, "-o", out, "--force", "--json", "--workers", "2",
                      "--set", f"design.confirm.runs={runs}", "--set",
                      f"design.finalists={finalists}")
    obj = json.loads(text)
    say(f"design wall time {secs:.1f} s")
    with h5py.File(out) as h:
        notes = [n.decode() if isinstance(n, bytes) else n for n in h["finalists/note"][()]]
    for i, r in enumerate(obj["ranking"]):
        ratio = r["predicted"] / r["monte_carlo"] if r["monte_carlo"] else float("nan")
        ok = abs(ratio - 1) <= 0.2
        say(f"  {i + 1}. {json.dumps(r['turntable'])}")
        say(f"     predicted {r['predicted']:.4g} +- {r['predicted_sigma']:.3g} m, Monte Carlo "
            f"{r['monte_carlo']:.4g} m [{r['monte_carlo_interval'][0]:.4g}, "
            f"{r['monte_carlo_interval'][1]:.4g}], ratio {ratio:.3f} "
            f"{'(within 20 %)' if ok else '(NOT within 20 %: ' + (notes[i] or 'no note') + ')'}")
        say(f"     dominated by {r['dominant']}")
    win = obj["ranking"][0]
    lo = win["monte_carlo_interval"][0]
    axes = yaml.safe_load((ROOT / budget).read_text())["design"]["table"]["axes"]
    say(f"  winner's Monte Carlo {win['monte_carlo']:.4g} m (95 % lower bound {lo:.4g} m) "
        f"against the shipped presets at their defaults, rins sweep, the same {runs} seeds:")
    for scheme in SINGLE + (DUAL if axes == 2 else ()):
        mean, half, s = preset_mean(budget, scheme, runs, tmp)
        verdict = "winner no worse" if lo <= mean else "PRESET BETTER"
        say(f"    {scheme:<20} {mean:>12.4g} m +- {half:.3g}  ({verdict}; {s:.0f} s)")
    return obj


FOUR = "design.families=[continuous, reversing, four_position, eight_position]"


def timing(name, tmp, runs, dask_runs):
    """The 5 x ``runs`` design on 2 local processes; the 5 x ``dask_runs`` design on 2
    local processes and on a 2-worker local Dask cluster, compared bit for bit."""
    budget = f"scenarios/design-{name}.yaml"
    say(f"== timing: {budget}, 4 families, 5 finalists x {runs} runs of 24 h, 2 local processes")
    _, s1 = rins("design", budget, "-o", Path(tmp) / "t-local.h5", "--force", "--json",
                 "--workers", "2", "--set", f"design.confirm.runs={runs}", "--set", FOUR)
    say(f"  2 local processes: {s1:.0f} s (load average now {os.getloadavg()[0]:.1f})")
    say(f"== the same design with {dask_runs} runs per finalist: local and on Dask")
    t1, s1 = rins("design", budget, "-o", Path(tmp) / "t-local2.h5", "--force", "--json",
                  "--workers", "2", "--set", f"design.confirm.runs={dask_runs}", "--set", FOUR)
    say(f"  2 local processes: {s1:.0f} s")
    from dask.distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        t2, s2 = rins("design", budget, "-o", Path(tmp) / "t-dask.h5", "--force", "--json",
                      "--scheduler", cluster.scheduler_address, "--set",
                      f"design.confirm.runs={dask_runs}", "--set", FOUR)
    say(f"  Dask, 2 local workers: {s2:.0f} s (load average now {os.getloadavg()[0]:.1f})")
    with h5py.File(Path(tmp) / "t-local2.h5") as a, h5py.File(Path(tmp) / "t-dask.h5") as b:
        same = all(np.array_equal(a[f"finalists/runs/{i}/final_horizontal"][()],
                                  b[f"finalists/runs/{i}/final_horizontal"][()])
                   for i in range(len(a["finalists/label"])))
    say(f"  the same --json: {t1 == t2}; the same runs bit for bit: {same}")


def speed(name):
    """The deterministic-and-stochastic search of each family of a budget, in-process."""
    import dataclasses
    from rins.config import load_scenario
    from rins.config.design import read_design
    from rins.design.search import search
    budget = ROOT / f"scenarios/design-{name}.yaml"
    sc = load_scenario(budget)
    design = read_design(yaml.safe_load(budget.read_text()))
    say(f"== search speed: {budget.name} (24 h), each family alone, in this process")
    search(sc, dataclasses.replace(design, families=(design.families[0],)))   # imports, caches
    for fam in design.families:
        t0 = time.monotonic()
        ranked = search(sc, dataclasses.replace(design, families=(fam,)))
        say(f"  {fam:<16} {len(ranked):>3} candidates in {time.monotonic() - t0:.1f} s "
            f"(best predicted: {ranked[0].candidate.label}, {ranked[0].predicted:.4g} m)")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--runs", type=int, default=10)
    p.add_argument("--finalists", type=int, default=3)
    p.add_argument("--budgets", nargs="*", default=list(BUDGETS))
    p.add_argument("--timing", action="store_true")
    p.add_argument("--timing-runs", type=int, default=50)
    p.add_argument("--dask-runs", type=int, default=50)
    p.add_argument("--time-budget", default="bias-instability")
    p.add_argument("--speed", action="store_true", help="the search of each family, timed")
    a = p.parse_args()
    say(f"load average at start: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    if a.speed:
        for name in ("bias-instability", "dual-axis"):
            speed(name)
    with tempfile.TemporaryDirectory() as tmp:
        for name in a.budgets:
            check_budget(name, a.runs, a.finalists, tmp)
        if a.timing:
            timing(a.time_budget, tmp, a.timing_runs, a.dask_runs)
    (ROOT / "results").mkdir(exist_ok=True)
    name = "design_checks.txt" if a.budgets else \
        "design_checks_timing.txt" if a.timing else "design_checks_speed.txt"
    (ROOT / "results" / name).write_text("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()
