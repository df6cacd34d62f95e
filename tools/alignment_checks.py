"""``rins filter --align`` against what it must show (docs/filter.md, "Alignment").

1. Static, navigation grade, 30 N, 10 min (scenarios/filter-static.yaml), coarse
   alignment over 60 s then the filter with ZUPT + known position, on the dataset with
   its /truth group removed; the truth kept aside scores it. Two tables: none, and
   four_position with 2 min dwells. Printed per seed: the coarse heading error beside its
   prior 1-sigma and the closed-form bound, the final heading error (the computed body
   attitude against the truth's, phi_U of C_b^{n'} C_n^b, computed here) and the filter's
   sigma; without a table the gyrocompass limit -eps_E / (omega_ie cos L); with one the
   limit sigma_eps_E / (omega_ie cos L) of the fine-aligned east gyro-bias sigma (the
   IMU-frame sigmas taken to East through the final C_s^n).
2. The car (scenarios/filter-car.yaml) with ``--align gnss`` on the dataset without
   /truth: the start's heading error against its prior sigma, the final heading error
   against the filter's sigma, the mean NEES from the start.
3. The coarse alignment alone over 20 seeds of a 70 s standstill, no table and a table
   turning at 5 deg/s: the rms of its error over the prior's sigma per axis.

    python -m tools.alignment_checks [--seeds 3] [--coarse-seeds 20] [--out results/alignment-checks.md]

Writes the tables to results/alignment-checks.md (atomically) and prints them.
"""
import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from rins.config import load_scenario, with_overrides
from rins.constants import DEG_RAD
from rins.dataset import DatasetWriter
from rins.earth import OMEGA_IE
from rins.filter import FilterOptions, run_filter
from rins.rotations import dcm_from_euler, dcm_from_quat

ROOT = Path(__file__).resolve().parent.parent
ARCMIN = DEG_RAD / 60.0
TABLES = {"none": ["turntable.scheme=none"],
          "four_position": ["turntable.scheme=four_position", "turntable.dwell=2 min"]}


def datasets(sc, folder):
    """(the dataset with /truth, a copy without it) of ``sc`` in ``folder``."""
    from rins.simulation import simulate
    path = Path(folder) / f"{sc.name}-{sc.seed}-{abs(hash(sc.text)) % 10**8}.h5"
    with DatasetWriter(path, sc, force=True, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink, aiding_sink=w.aiding_sink)
    bare = path.with_name(path.stem + "-no-truth.h5")
    shutil.copy(path, bare)
    with h5py.File(bare, "a") as f:
        del f["truth"]
    return path, bare


def heading_error(result, path, j):
    """phi_U [rad] of the filter's body attitude at row j against the truth's, from the
    quaternion and Euler angles of the two files (not the filter's own error code)."""
    with h5py.File(path) as f:
        euler = f["truth/euler"][j]
    C_true = dcm_from_euler(*euler)
    q_b_n = result.nav["q_s_n"][j]
    C_s_n = dcm_from_quat(q_b_n)
    with h5py.File(path) as f:
        C_s_b = dcm_from_quat(_q_s_b(f, j))
    C_nav = C_s_n @ C_s_b.T
    A = C_nav @ C_true.T
    return -0.5 * (A[1, 0] - A[0, 1])


def _q_s_b(f, j):
    """The truth's C_s^b at row j as a quaternion: q_b_n^-1 q_s_n."""
    from rins.rotations import quat_conj, quat_from_dcm, quat_multiply
    q_b_n = quat_from_dcm(dcm_from_euler(*f["truth/euler"][j]))
    return quat_multiply(quat_conj(q_b_n), f["truth/q_s_n"][j])


def static_table(folder, seeds):
    base = load_scenario(ROOT / "scenarios" / "filter-static.yaml")
    base = with_overrides(base, ["duration=10 min"])
    lat = base.site.latitude
    wc = OMEGA_IE * np.cos(lat)
    lines = ["| table | seed | coarse heading error [arcmin] | prior 1-sigma | closed-form "
             "bound | final heading error [arcmin] | filter 1-sigma | error / sigma | limit "
             "[arcmin] | sigma / limit | seconds |", "| --- " * 11 + "|"]
    rows = []
    for name, over in TABLES.items():
        for seed in range(1, seeds + 1):
            sc = with_overrides(base, over + [f"seed={seed}"])
            full, bare = datasets(sc, folder)
            t0 = time.perf_counter()
            r = run_filter(bare, options=FilterOptions(alignment="static"))
            sec = time.perf_counter() - t0
            al = r.alignment
            j0 = int(round(al["t"] / (r.t[1] - r.t[0])))
            e0 = heading_error(r, full, j0)
            e1 = heading_error(r, full, -1)
            s1 = r.sigma["phi"][-1, 2]
            if name == "none":
                # heading 0, no table: the IMU's x axis points East
                limit = -sc.imu.gyro.bias[0] / wc
            else:
                C = dcm_from_quat(r.nav["q_s_n"][-1])
                sg = r.sigma["gyro_bias"][-1]
                limit = np.sqrt(np.sum((C[0] * sg) ** 2)) / wc
            ratio = s1 / abs(limit)
            rows.append((name, seed, e0, al["sigma"][2], e1, s1, limit))
            lines.append(f"| {name} | {seed} | {e0 / ARCMIN:+.3f} | {al['sigma'][2] / ARCMIN:.3f} "
                         f"| {al['bound'][2] / ARCMIN:.3f} | {e1 / ARCMIN:+.3f} | "
                         f"{s1 / ARCMIN:.3f} | {e1 / s1:+.2f} | {limit / ARCMIN:+.3f} | "
                         f"{ratio:.3f} | {sec:.1f} |")
    return lines, rows


def car_table(folder):
    sc = load_scenario(ROOT / "scenarios" / "filter-car.yaml")
    full, bare = datasets(sc, folder)
    t0 = time.perf_counter()
    r = run_filter(bare, options=FilterOptions(alignment="gnss"))
    sec = time.perf_counter() - t0
    ref = run_filter(full, options=FilterOptions(alignment="gnss"))
    al = r.alignment
    j0 = int(round(al["t"] / (r.t[1] - r.t[0])))
    e0, e1 = heading_error(r, full, j0), heading_error(r, full, -1)
    nees = ref.nees[j0 + 1:].mean()
    return [f"Car, --align gnss on the dataset without /truth: the filter from t = {al['t']:g} s;"
            f" heading error at the start {e0 / ARCMIN:+.1f} arcmin (prior 1-sigma "
            f"{al['sigma'][2] / ARCMIN:.1f}, closed-form {al['bound'][2] / ARCMIN:.1f}); final "
            f"{e1 / ARCMIN:+.1f} arcmin (filter 1-sigma {r.sigma['phi'][-1, 2] / ARCMIN:.1f}); "
            f"mean NEES of the 9 navigation states from the start {nees:.2f} (the same run "
            f"with /truth); {sec:.1f} s."]


def coarse_seeds(folder, seeds):
    """The coarse alignment alone over ``seeds`` seeds of a 70 s standstill (the 60 s
    window): the rms over the seeds of its error (the filter's error at the start row,
    against the dataset's truth) over the prior's 1-sigma, per E, N, U; no table and a
    table turning at 5 deg/s."""
    base = load_scenario(ROOT / "scenarios" / "filter-static.yaml")
    lines = [f"Coarse alignment over {seeds} seeds (70 s, window 60 s): rms of error / prior "
             "sigma, E, N, U"]
    for name, over in (("none", ["turntable.scheme=none"]),
                       ("continuous 5 deg/s", ["turntable.scheme=continuous",
                                               "turntable.rate=5 deg/s"])):
        z = []
        for seed in range(1, seeds + 1):
            sc = with_overrides(base, ["duration=70 s", f"seed={seed}"] + over)
            full, _ = datasets(sc, folder)
            rep = run_filter(full, options=FilterOptions(alignment="static")).alignment
            z.append(rep["error"] / rep["sigma"])
        rms = np.sqrt(np.mean(np.square(z), axis=0))
        lines.append(f"- {name}: {rms[0]:.2f}, {rms[1]:.2f}, {rms[2]:.2f}")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--coarse-seeds", type=int, default=20)
    ap.add_argument("--out", default=str(ROOT / "results" / "alignment-checks.md"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        lines, _ = static_table(folder, args.seeds)
        lines += [""] + car_table(folder)
        lines += [""] + coarse_seeds(folder, args.coarse_seeds)
    text = "# rins filter --align\n\n`python -m tools.alignment_checks`\n\n" + \
        "\n".join(lines) + "\n"
    print(text)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, out)


if __name__ == "__main__":
    main()
