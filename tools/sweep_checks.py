"""The figure of the Monte Carlo sweep (docs/sweep.md): the spread over the runs against
the linear covariance, written to results/sweep_checks.txt and printed.

    .venv/bin/python -m tools.sweep_checks [--runs 200] [--hours 6] [--rate 100] [--workers 2]

A navigation-grade IMU (``imu.preset: navigation``: ARW 0.002 deg/sqrt(h), flicker bias
instability 0.005 deg/h with T = 1 h, VRW 5 ug/sqrt(Hz), 20 ug) with its turn-on biases
set to zero (a random constant the covariance model does not carry), static at 30 deg on a
continuous 6 deg/s table and without rotation, ``--runs`` seeds each through ``rins
sweep`` (the command line, local processes). The sample standard deviation of dL and
phi_U at the end (``/stats``) against the 1-sigma of ``rins.theory.stochastic``
(``/stats/linear``); acceptance band [0.85, 1.15]. The standard error of a sample
standard deviation of n Gaussian draws is about 1/sqrt(2 (n - 1)): 5 % at 200 runs.
"""
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rins.constants import ARCSEC_RAD
from rins.sweep.output import read

SCENARIO = """
name: sweep-check-{scheme}
duration: {hours} h
imu_rate: {rate} Hz
site: {{latitude: 30 deg, longitude: 108 deg, height: 0 m}}
turntable: {{scheme: {scheme}, rate: 6 deg/s}}
imu: {{preset: navigation, gyro: {{turn_on_bias: 0 deg/h}}, accel: {{turn_on_bias: 0 ug}}}}
output: {{rate: 0.01 Hz}}
seed: 2026
sweep: {{runs: {runs}}}
"""
BAND = (0.85, 1.15)


def check(scheme, runs, hours, rate, workers, folder):
    """(lines of the report, passed) of one table scheme."""
    path = Path(folder) / f"{scheme}.yaml"
    path.write_text(SCENARIO.format(scheme=scheme, hours=hours, rate=rate, runs=runs))
    out = Path(folder) / f"{scheme}.h5"
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "rins.cli", "sweep", str(path), "-o", str(out),
                    "--workers", str(workers), "-q"], check=True)
    seconds = time.perf_counter() - t0
    d = read(out)
    st, lin = d["stats"], d["linear"]
    rows, ok = [], True
    for label, col, comp in (("dL", "final_dlat", None), ("phi_U", "final_phi", 2)):
        mc = st[col]["std"][0] if comp is None else st[col]["std"][0][comp]
        sig = lin[col][0] if comp is None else lin[col][0][comp]
        ratio = mc / sig
        ok &= BAND[0] <= ratio <= BAND[1]
        rows.append(f"  {scheme:<11}{label:<7}{mc / ARCSEC_RAD:>10.3f}{sig / ARCSEC_RAD:>10.3f}"
                    f"{ratio:>9.3f}  {'ok' if BAND[0] <= ratio <= BAND[1] else 'OUT'}")
    rows.append(f"  ({int(st['n'][0])} runs succeeded, {seconds:.0f} s with {workers} "
                "worker(s))")
    return rows, ok


def throughput(runs=20, hours=48.0, workers=(1, 2)):
    """Wall time of ``rins sweep`` of ``runs`` runs (the paper's static rotating case with
    the navigation preset, ``hours`` at 100 Hz each) per worker count, whole commands
    (start-up, workers' start, assembly included): {workers: seconds}. Printed by
    ``python -m tools.bench`` (section sweep) as the ratio to one worker."""
    out = {}
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "tp.yaml"
        path.write_text(SCENARIO.format(scheme="continuous", hours=hours, rate=100, runs=runs))
        for w in workers:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "rins.cli", "sweep", str(path), "-o",
                            str(Path(folder) / f"tp{w}.h5"), "--workers", str(w), "-q"],
                           check=True)
            out[w] = time.perf_counter() - t0
    return out


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m tools.sweep_checks")
    p.add_argument("--runs", type=int, default=200)
    p.add_argument("--hours", type=float, default=6.0)
    p.add_argument("--rate", type=int, default=100, help="IMU rate [Hz]")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", default="results/sweep_checks.txt")
    a = p.parse_args(argv)
    lines = [f"Monte Carlo ({a.runs} runs, {a.hours:g} h at {a.rate} Hz, navigation preset "
             "without turn-on bias: ARW, VRW, flicker bias instability) vs the linear "
             "covariance (rins.theory.stochastic)",
             f"std of the final error over the runs [arcsec] against the linear 1-sigma; "
             f"band {BAND}; the std's standard error ~ {1 / np.sqrt(2 * (a.runs - 1)):.1%}",
             f"  {'table':<11}{'':<7}{'MC std':>10}{'linear':>10}{'MC/lin':>9}"]
    passed = True
    with tempfile.TemporaryDirectory() as folder:
        for scheme in ("continuous", "none"):
            rows, ok = check(scheme, a.runs, a.hours, a.rate, a.workers, folder)
            lines += rows
            passed &= ok
    lines.append(f"verdict: {'pass' if passed else 'FAIL'}")
    text = "\n".join(lines)
    print(text)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(text + "\n")
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
