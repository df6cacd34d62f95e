"""The filter Monte Carlo through ``rins sweep`` (docs/sweep.md, "A filter sweep"): the
car of scenarios/filter-car.yaml with a ``--filter`` block (default ``{states:
[g_sensitivity]}``: the tactical MEMS gyros' 32.4 deg/h/g, which a filter without those
states folds into its z gyro bias), ``--seeds`` runs on
``--workers`` local processes, and its acceptance figures printed and written to
results/filter-sweep.md:

* the average NEES of the K runs (9 navigation states) against the two-sided 95 % band
  of a K-run average, chi2.ppf([0.025, 0.975], 9 K) / K (scipy.stats.chi2 here, beside
  the band the sweep stored), and the share of the rows after t = 0 inside it;
* the mean NIS per scalar update of each stream, averaged over the runs: within 10 % of 1;
* the runs whose horizontal error is within 3 sigma at every row of the GNSS outage;
* the bias estimate minus ``/truth/imu_errors`` within 3 sigma for >= 95 % of the rows
  after the first 5 min (n/a when the datasets have no ``/truth/imu_errors``);
* the wall time of the sweep and the load average before and after it (the machine's
  other work shares its cores), and the peak resident memory of the sweep's processes
  (the largest, and all together: /proc sampled every 0.2 s).

    python -m tools.filter_sweep [--seeds 20] [--workers 2] [--out results/filter-sweep.md]
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.stats import chi2

from rins.sweep.output import read

ROOT = Path(__file__).resolve().parent.parent


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "filter-car.yaml"))
    ap.add_argument("--filter", default="{states: [g_sensitivity]}",
                    help="the filter: block of the sweep (YAML flow)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="further overrides of the scenario (e.g. duration=10 min)")
    ap.add_argument("--out", default=str(ROOT / "results" / "filter-sweep.md"))
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "sweep.h5"
        load0 = os.getloadavg()
        t0 = time.perf_counter()
        cmd = [sys.executable, "-m", "rins.cli", "sweep", args.scenario, "-o", str(out),
               "--workers", str(args.workers), "-q", "--set", f"filter={args.filter}",
               "--set", f"sweep={{runs: {args.seeds}}}"]
        for s in args.set:
            cmd += ["--set", s]
        proc = subprocess.Popen(cmd)
        peak = _watch(proc)
        if proc.returncode != 0:
            raise SystemExit(f"rins sweep exited {proc.returncode}")
        seconds = time.perf_counter() - t0
        load1 = os.getloadavg()
        d = read(out)
    lines, passed = report(d)
    lines += ["", f"Wall time of `rins sweep` ({args.seeds} runs, {args.workers} workers): "
                  f"{seconds:.1f} s ({seconds * args.workers / args.seeds:.1f} s of a worker "
                  f"a run); load average before {load0[0]:.2f}, after {load1[0]:.2f} "
                  f"(1 min; {os.cpu_count()} cores); peak RSS of the largest process "
                  f"{peak[0]:.0f} MiB, of the command and its workers together "
                  f"{peak[1]:.0f} MiB (/proc sampled every 0.2 s).",
              "", f"Made by `python -m tools.filter_sweep --seeds {args.seeds} --workers "
                  f"{args.workers} --filter '{args.filter}'" + "".join(f" --set '{s}'" for s in args.set) + "`.", ""]
    text = "\n".join(["# The filter Monte Carlo through rins sweep (docs/sweep.md)", "",
                      *lines])
    print(text)
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return 0 if passed else 1


def _tree_rss(root):
    """(largest, total) resident memory [MiB] of process ``root`` and its descendants."""
    parent, rss = {}, {}
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/status") as f:
                fields = dict(line.split(":", 1) for line in f if ":" in line)
        except OSError:
            continue
        parent[int(pid)] = int(fields["PPid"])
        rss[int(pid)] = int(fields.get("VmRSS", "0 kB").split()[0]) / 1024
    tree, grew = {root}, True
    while grew:
        new = {p for p, pp in parent.items() if pp in tree and p not in tree}
        grew = bool(new)
        tree |= new
    vals = [rss.get(p, 0.0) for p in tree]
    return max(vals), sum(vals)


def _watch(proc):
    """Wait for ``proc``, sampling its process tree's memory: (peak largest, peak total)."""
    peak = [0.0, 0.0]
    while proc.poll() is None:
        big, total = _tree_rss(proc.pid)
        peak = [max(peak[0], big), max(peak[1], total)]
        time.sleep(0.2)
    return peak


def report(d):
    """(lines, every acceptance item passed) of a read filter SWEEP.h5 ``d``."""
    summ, fs = d["summary"], d["filter_stats"][0]
    ok = np.array([s == "" for s in summ["status"]])
    K, dof = fs["runs"], fs["dof"]
    lo, hi = chi2.ppf([0.025, 0.975], K * dof) / K
    avg = fs["nees"][1:]
    inside = (avg >= lo) & (avg <= hi)
    mean_in = lo <= avg.mean() <= hi
    lines = [f"{d['attrs']['name']}: {int(ok.sum())} of {len(ok)} runs succeeded.", "",
             "| item | figure | required | |", "| --- | --- | --- | --- |",
             f"| average NEES of {K} runs ({dof} states), mean over the rows after t = 0 | "
             f"{avg.mean():.3f} | in [{lo:.3f}, {hi:.3f}] (scipy.stats.chi2; stored "
             f"[{fs['band'][0]:.3f}, {fs['band'][1]:.3f}]) | {'ok' if mean_in else 'OUT'} |",
             f"| rows whose {K}-run average NEES is in that band | {100 * inside.mean():.1f} % "
             f"| (95 % for a consistent filter) | |"]
    passed = mean_in
    for sensor in d["attrs"]["filter_streams"]:
        v = float(np.mean(summ[f"nis_{sensor}"][ok]))
        good = abs(v - 1.0) <= 0.1
        passed &= good
        lines.append(f"| mean NIS per scalar update, {sensor} (average of the runs) | {v:.3f} "
                     f"| within 10 % of 1 | {'ok' if good else 'OUT'} |")
    o = summ["outage_inside"][ok]
    if np.isfinite(o).any():
        n_in = int(np.sum(o == 1.0))
        passed &= n_in == int(ok.sum())
        lines.append(f"| runs with the horizontal error within 3 sigma at every outage row | "
                     f"{n_in} of {int(ok.sum())} (largest error / sigma "
                     f"{np.max(summ['outage_peak_ratio'][ok]):.2f}) | all | "
                     f"{'ok' if n_in == int(ok.sum()) else 'OUT'} |")
    for k in ("gyro_bias", "accel_bias"):
        v = summ[f"{k}_inside"][ok]
        if v.size and np.isfinite(v).all():
            share = float(np.mean(v))
            passed &= share >= 0.95
            lines.append(f"| {k} estimate - truth within 3 sigma, rows after 5 min (all runs, "
                         f"axes x, y, z: {', '.join(f'{100 * x:.1f}' for x in v.mean(axis=0))}"
                         f" %) | {100 * share:.1f} % | >= 95 % | "
                         f"{'ok' if share >= 0.95 else 'OUT'} |")
        else:
            lines.append(f"| {k} estimate - truth within 3 sigma after 5 min | n/a (no "
                         "/truth/imu_errors in the datasets) | >= 95 % | |")
    return lines, bool(passed)


if __name__ == "__main__":
    sys.exit(main())
