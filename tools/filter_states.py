"""The filter's further error states and its cost (docs/filter.md).

1. ``scale``: the z gyro's scale factor (100 ppm) on the four-position static run
   (scenarios/filter-static.yaml on ``four_position`` with 5 min dwells, 30 min), estimated
   with ``--states scale_factor`` over ``--seeds`` seeds: per seed the estimate, its
   1-sigma and (estimate - truth) / sigma; the share within 3 sigma.
2. ``speed``: the filter's wall time per stop on the 30 min car (scenarios/filter-car.yaml,
   1 Hz GNSS) and on a 24 h car (its drive repeated, 1 Hz GNSS), each in a fresh process
   with its peak RSS (``ru_maxrss``); the 24 h dataset is written first (not timed).

    python -m tools.filter_states [--seeds 10] [--skip scale,speed] [--hours 24]
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parent.parent
TRUTH_SF = 100e-6


def _dataset(sc, path):
    from rins.dataset import DatasetWriter
    from rins.simulation import simulate
    with DatasetWriter(path, sc, force=True, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink, aiding_sink=w.aiding_sink)
    return path


def scale(seeds, folder):
    from rins.config import load_scenario
    from rins.filter.kalman import FilterOptions, run_filter
    print("1. z gyro scale factor 100 ppm, four_position (5 min dwells), 30 min, "
          "--states scale_factor")
    print("| seed | estimate [ppm] | 1-sigma [ppm] | (estimate - truth) / sigma | NEES |")
    print("| --- | --- | --- | --- | --- |")
    z = []
    for seed in range(1, seeds + 1):
        sc = load_scenario(ROOT / "scenarios" / "filter-static.yaml", [
            "turntable.scheme=four_position", "turntable.dwell=5 min",
            "imu.gyro.scale_factor=[0 ppm, 0 ppm, 100 ppm]", f"seed={seed}"])
        path = _dataset(sc, Path(folder) / f"sf-{seed}.h5")
        r = run_filter(path, options=FilterOptions(states=("scale_factor",)))
        est, sig = r.estimate["gyro_scale_factor"][-1, 2], r.sigma["gyro_scale_factor"][-1, 2]
        z.append((est - TRUTH_SF) / sig)
        print(f"| {seed} | {est * 1e6:.2f} | {sig * 1e6:.2f} | {z[-1]:+.2f} | "
              f"{np.mean(r.nees[1:]):.2f} |")
        path.unlink()
    z = np.array(z)
    print(f"within 3 sigma: {np.sum(np.abs(z) < 3)} of {len(z)}; mean {z.mean():+.2f}, "
          f"sd {z.std(ddof=1):.2f} (1 for a consistent sigma)")


def _car_text(hours):
    """The car scenario with its drive (everything after the first standstill, which
    ends at rest) repeated to fill ``hours`` and the duration set to it."""
    doc = yaml.safe_load((ROOT / "scenarios" / "filter-car.yaml").read_text())
    segs = doc["trajectory"]["segments"]
    drive = segs[1:]
    # at least the drive's length: its segments' durations and turns (angle / rate)
    drive_s = sum(float(str(s.get("duration", "0 s")).split()[0]) if "duration" in s else
                  abs(float(str(s["angle"]).split()[0]) / float(str(s["rate"]).split()[0]))
                  for s in drive)
    reps = int(np.ceil(hours * 3600.0 / drive_s))
    doc["trajectory"]["segments"] = segs[:1] + drive * reps
    doc["duration"] = f"{hours} h"
    doc["name"] = f"filter-car-{hours}h"
    return yaml.safe_dump(doc, sort_keys=False)


def _measure(path):
    """Run the filter on ``path`` in this process; print one JSON line."""
    from rins.filter.kalman import run_filter
    t0 = time.perf_counter()
    r = run_filter(Path(path))
    wall = time.perf_counter() - t0
    stops = int(r.t.shape[0])
    print(json.dumps({"wall_s": wall, "rows": stops,
                      "updates": int(sum(r.updates.values())),
                      "mean_nees": float(np.mean(r.nees[1:])),
                      "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))


def speed(hours, folder):
    from rins.config import load_scenario, parse_scenario
    print(f"2. filter cost, 1 Hz GNSS (load {os.getloadavg()[0]:.1f})")
    cases = {"car, 30 min": load_scenario(ROOT / "scenarios" / "filter-car.yaml"),
             f"car, {hours} h": parse_scenario(_car_text(hours))}
    print("| case | output rows | scalar updates | wall time [s] | per row [ms] | "
          "peak RSS [MiB] | mean NEES |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for name, sc in cases.items():
        path = _dataset(sc, Path(folder) / "car.h5")
        out = subprocess.run([sys.executable, "-m", "tools.filter_states", "--measure",
                              str(path)], cwd=ROOT, capture_output=True, text=True, check=True)
        m = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"| {name} | {m['rows']} | {m['updates']} | {m['wall_s']:.1f} | "
              f"{1e3 * m['wall_s'] / m['rows']:.2f} | {m['peak_rss_mib']:.0f} | "
              f"{m['mean_nees']:.2f} |", flush=True)
        path.unlink()


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--hours", type=int, default=24)
    p.add_argument("--skip", default="")
    p.add_argument("--measure", default=None, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.measure:
        return _measure(a.measure)
    skip = set(a.skip.split(","))
    with tempfile.TemporaryDirectory() as folder:
        if "scale" not in skip:
            scale(a.seeds, folder)
        if "speed" not in skip:
            speed(a.hours, folder)


if __name__ == "__main__":
    main()
