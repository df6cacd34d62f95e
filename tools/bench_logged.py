"""Section 11 of tools.bench (``logged``): what a logged trajectory and ``rins mechanize``
cost.

* truth generation (exact increments, ChebyshevTruth) of the 1 h ship voyage on its
  dual-axis table from the analytic vehicle and from its truth logged at 10 Hz and read
  back as ``trajectory.file`` (a quintic spline with a knot every 0.1 s: every knot a
  breakpoint of the integrator), samples/s and rate evaluations per second of motion;
* ``rins mechanize`` on a 10 min dataset's own /imu (reading the HDF5 chunks, rebuilding
  the truth for the output rows) against the run that wrote it.

    python -m tools.bench_logged          # or: python -m tools.bench --skip ... (all but logged)
"""
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from rins.config import load_scenario, parse_scenario
from rins.dataset import DatasetWriter
from rins.io.trajectory_file import write_csv
from rins.mechanize import mechanize_record
from rins.rotations import euler_from_quat
from rins.simulation import build_truth, simulate

SHIP = Path(__file__).resolve().parents[1] / "scenarios" / "ship-dual-axis.yaml"


def _generate(sc, chunk=65536):
    """Seconds to generate every increment of ``sc`` and the integrator's evaluations."""
    truth, _ = build_truth(sc)
    truth.configure(threads=2, read_ahead=False)
    th, dv = np.empty((chunk, 3)), np.empty((chunk, 3))
    t0 = time.perf_counter()
    k = 0
    while k <= sc.n_steps:
        c = min(chunk, sc.n_steps + 1 - k)
        truth.increments(k, th[:c], dv[:c])
        k += c
    return time.perf_counter() - t0, truth.integrator.stats["evaluations"]


def section_logged():
    print("\n11. logged trajectory and rins mechanize")
    with tempfile.TemporaryDirectory() as d:
        sc0 = load_scenario(SHIP)
        truth, _ = build_truth(sc0)
        t = np.arange(int(sc0.duration * 10) + 1) / 10.0
        st = truth.vehicle.navigation_states(t)
        write_csv(Path(d) / "log.csv", t, st["lat"], st["lon"], st["h"],
                  np.stack(euler_from_quat(st["q_b_n"]), -1), st["v_n"])
        raw = yaml.safe_load(sc0.text)
        raw.pop("site")
        raw.pop("attitude")
        raw["trajectory"] = {"file": str(Path(d) / "log.csv")}
        t0 = time.perf_counter()
        sc = parse_scenario(yaml.safe_dump(raw))
        parse = time.perf_counter() - t0
        n = sc0.n_steps + 1
        for name, s in (("analytic", sc0), ("logged at 10 Hz", sc)):
            sec, ev = _generate(s)
            print(f"   generation, 1 h voyage, {name}: {n / sec / 1e6:.2f} M samples/s "
                  f"({sec:.2f} s), {ev / s.duration:.1f} rate evaluations per second")
        print(f"   reading and smoothing the 36001-row log (scenario parse): {parse:.2f} s")
        sc = load_scenario(SHIP, ["duration=10 min", "output.imu=true"])
        path = Path(d) / "run.h5"
        t0 = time.perf_counter()
        with DatasetWriter(path, sc, imu=True) as w:
            simulate(sc, sink=w.sink, imu_sink=w.imu_sink)
        run = time.perf_counter() - t0
        t0 = time.perf_counter()
        with DatasetWriter(Path(d) / "m.h5", sc) as w:
            mechanize_record(path, sink=w.sink)
        mech = time.perf_counter() - t0
        print(f"   rins mechanize on a 10 min dataset's /imu: {mech:.2f} s "
              f"({sc.n_steps / mech / 1e6:.2f} M samples/s), the run that wrote it "
              f"{run:.2f} s")


if __name__ == "__main__":
    section_logged()
