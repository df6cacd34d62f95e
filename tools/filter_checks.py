"""The reference filter (``rins filter``) against what it must show (docs/filter.md).

1. Static navigation-grade IMU at 30 N, ZUPT + known position, 30 min
   (scenarios/filter-static.yaml) on three tables: none, continuous 5 deg/s and
   four_position. Printed: the heading error (phi_U) and its filter 1-sigma, the x/y
   gyro-bias sigma at the start and the end; without rotation the heading error beside
   eps_E / (omega_ie cos L) and the linear theory's constant phi_U.
2. The car (scenarios/filter-car.yaml: tactical MEMS, 1 Hz GNSS with a 60 s outage, 30
   min) over 20 seeds: the average NEES against its 95 % chi-square band, and the
   horizontal error during the outage against the filter's 3-sigma.

    python -m tools.filter_checks [--seeds 20] [--out results/filter-checks.md]

Writes the tables to results/filter-checks.md (atomically) and prints them.
"""
import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.stats import chi2

from rins.config import load_scenario, with_overrides
from rins.constants import DEG_H_RAD_S, DEG_RAD
from rins.dataset import DatasetWriter
from rins.earth import OMEGA_IE
from rins.filter import run_filter
from rins.simulation import simulate

ROOT = Path(__file__).resolve().parent.parent
ARCMIN = DEG_RAD / 60.0
TABLES = {"none": ["turntable.scheme=none"],
          "continuous 5 deg/s": ["turntable.scheme=continuous", "turntable.rate=5 deg/s"],
          "four_position": ["turntable.scheme=four_position", "turntable.dwell=5 min"]}


def dataset(sc, folder):
    """Run ``sc`` into a dataset with /imu and /aiding in ``folder``; its path."""
    path = Path(folder) / f"{sc.name}-{sc.seed}-{abs(hash(sc.text)) % 10**8}.h5"
    with DatasetWriter(path, sc, force=True, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink, aiding_sink=w.aiding_sink)
    return path


def static_table(folder):
    base = load_scenario(ROOT / "scenarios" / "filter-static.yaml")
    lines = ["| table | heading error [arcmin] | filter 1-sigma [arcmin] | error / sigma | "
             "x, y gyro-bias sigma at start [deg/h] | at end [deg/h] | end / start |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    rows = {}
    for name, over in TABLES.items():
        sc = with_overrides(base, over)
        r = run_filter(dataset(sc, folder))
        err = r.error["phi"][-1, 2]
        sig = r.sigma["phi"][-1, 2]
        s0, s1 = r.sigma["gyro_bias"][0, :2], r.sigma["gyro_bias"][-1, :2]
        rows[name] = (err, sig, s0, s1)
        lines.append(f"| {name} | {err / ARCMIN:+.3f} | {sig / ARCMIN:.3f} | {err / sig:+.2f} | "
                     f"{s0[0] / DEG_H_RAD_S:.4f}, {s0[1] / DEG_H_RAD_S:.4f} | "
                     f"{s1[0] / DEG_H_RAD_S:.4f}, {s1[1] / DEG_H_RAD_S:.4f} | "
                     f"{s1[0] / s0[0]:.2f}, {s1[1] / s0[1]:.2f} |")
    lat = base.site.latitude
    eps_E = base.imu.gyro.bias[0]       # heading 0, no table angle: s = b = ENU, E = x
    expect = eps_E / (OMEGA_IE * np.cos(lat))
    err = rows["none"][0]
    lines += ["", f"Without rotation: eps_E / (omega_ie cos L) = {expect / ARCMIN:.3f} arcmin; "
                  f"the filter's heading error {err / ARCMIN:+.3f} arcmin, |error| / that = "
                  f"{abs(err) / expect:.3f}."]
    return lines, rows, expect


def gnss_statistics(path):
    """Sample 1-sigma of the car's GNSS errors over specified, per E, N, U: the positions
    against the truth's antenna (the truth at the 1 Hz output epochs moved by C_b^n l),
    the velocities on the straight stretches (where omega x l is nil)."""
    from rins.dataset import read_dataset
    from rins.earth import metres_per_radian, wgs84
    from rins.rotations import dcm_from_euler
    d = read_dataset(path, groups=("truth", "aiding"))
    g, tr = d["aiding"]["gnss"], d["truth"]
    i = np.rint(g["t"]).astype(int)             # output epochs at 1 Hz: row = t
    north_m, east_m = metres_per_radian(wgs84(), float(tr["lat"][0]), float(tr["h"][0]))
    C = dcm_from_euler(*tr["euler"][i].T)
    ant = np.einsum("nij,j->ni", C, g["attrs"]["lever_arm"])
    pos = np.column_stack([(g["lon"] - tr["lon"][i]) * east_m, (g["lat"] - tr["lat"][i])
                           * north_m, g["h"] - tr["h"][i]]) - ant
    rate = np.abs(np.gradient(np.unwrap(tr["euler"][:, 0])))[i]
    straight = rate < 1e-5
    vel = (g["v_n"] - tr["v_n"][i])[straight]
    return pos.std(axis=0) / g["attrs"]["position_noise"], \
        vel.std(axis=0) / g["attrs"]["velocity_noise"], pos.shape[0], vel.shape[0]


def car_table(folder, seeds):
    base = load_scenario(ROOT / "scenarios" / "filter-car.yaml")
    nees, inside, ratio = [], [], []
    outage = base.aiding.gnss.outages[0]
    stats = None
    for seed in range(seeds):
        sc = with_overrides(base, [f"seed={seed}"])
        path = dataset(sc, folder)
        if stats is None:
            stats = gnss_statistics(path)
        r = run_filter(path)
        os.unlink(path)
        nees.append(r.nees[1:])
        m = (r.t >= outage[0]) & (r.t <= outage[0] + outage[1])
        lat = r.truth["lat"][m]
        from rins.earth import metres_per_radian, wgs84
        north_m, east_m = metres_per_radian(wgs84(), float(lat[0]), float(r.truth["h"][m][0]))
        sig_h = np.hypot(r.sigma["dlat"][m] * north_m, r.sigma["dlon"][m] * east_m)
        inside.append(np.all(r.error["horizontal"][m] <= 3 * sig_h))
        ratio.append(np.max(r.error["horizontal"][m] / sig_h))
    nees = np.array(nees)
    avg = nees.mean(axis=0)                 # the average over the seeds, per epoch
    dof = 9
    lo, hi = chi2.ppf([0.025, 0.975], seeds * dof) / seeds
    frac = np.mean((avg >= lo) & (avg <= hi))
    lines = [f"| seeds | NEES dof | average NEES (all epochs) | 95 % band of a {seeds}-seed "
             "average | epochs inside the band | outage: runs within 3-sigma | outage: "
             "largest error / sigma |", "| --- | --- | --- | --- | --- | --- | --- |",
             f"| {seeds} | {dof} | {avg.mean():.3f} | [{lo:.3f}, {hi:.3f}] | {100 * frac:.1f} % "
             f"| {sum(inside)} of {seeds} | {max(ratio):.2f} |", "",
             f"GNSS stream of seed 0, sample 1-sigma / specified (E, N, U): position "
             f"{', '.join(f'{x:.3f}' for x in stats[0])} ({stats[2]} fixes), velocity "
             f"{', '.join(f'{x:.3f}' for x in stats[1])} ({stats[3]} fixes on the straight "
             "stretches)."]
    return lines, avg, (lo, hi), inside


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--out", default=str(ROOT / "results" / "filter-checks.md"))
    args = ap.parse_args(argv)
    t0 = time.time()
    with tempfile.TemporaryDirectory() as folder:
        s_lines, _, _ = static_table(folder)
        c_lines, _, _, _ = car_table(folder, args.seeds)
    text = "\n".join(["# rins filter: its checks (docs/filter.md)", "",
                      "Static navigation-grade IMU, 30 N, ZUPT + known position, 30 min "
                      "(scenarios/filter-static.yaml):", "", *s_lines, "",
                      "Car, tactical MEMS, 1 Hz GNSS with a 60 s outage, 30 min "
                      "(scenarios/filter-car.yaml):", "", *c_lines, "",
                      f"Made by `python -m tools.filter_checks --seeds {args.seeds}` in "
                      f"{time.time() - t0:.0f} s.", ""])
    print(text)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(text)
    os.replace(tmp, out)


if __name__ == "__main__":
    main()
