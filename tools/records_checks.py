"""The figures of rotating-IMU records and layout files in ``rins mechanize`` (issue 22,
sections 1 and 2):

1. ``--case angles``: a run of the ship on a continuous 6 deg/s table and on dual_axis_16,
   each with 2 arcsec of white encoder noise, its /imu written as the bracketed CSV with
   outer/inner columns and mechanized from the run's state at t = 0: the largest
   difference of /nav from the run's (position, velocity, body attitude);
2. ``--case layout``: the dual-axis run's IMU point rates as a user's log (time,
   gyro_x ... acc_z in deg/s and m/s^2, forward-right-down) through a layout file: the
   differences beside the trapezoid's bound dt^2/12 max |d omega/dt| (attitude) and
   g T^2/2 of it (position);
3. ``--case big``: a ``--hours`` (24) h record at ``--rate`` (200) Hz written as a CSV
   through a layout file (a static IMU on a continuous table, its angles in a column),
   then mechanized in a fresh process: the wall time and the peak RSS of that process
   (``resource.getrusage`` of the child), and the file's size; ``--case big-csv`` the same
   record in the rins CSV layout (t [s], wx [deg/h] ..., outer [deg]), its layout detected;
4. ``--case imu-cost``: the time /imu/turntable_angles adds to a run with /imu.

    python -m tools.records_checks [--case angles|layout|big|big-csv|imu-cost|all] [--hours 24]
                                   [--rate 200]
"""
import argparse
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def angles_case(folder):
    from tests.test_mechanize_records import (CONTINUOUS, DUAL, NOISE, NOISE_1, SHIP, _args,
                                              _init_items, _read, _run, write_imu_csv)
    from rins.cli import main
    for name, over in (("continuous 6 deg/s", CONTINUOUS + [NOISE_1]),
                       ("dual_axis_16", DUAL + [NOISE])):
        sc, path = _run(folder, SHIP, over + ["duration=10 min", "output.imu=true"],
                        name.split()[0] + ".h5")
        d = _read(path)
        csv = write_imu_csv(folder / "imu.csv", d["imu"], "dual" in name)
        (folder / "s.yaml").write_text(sc.text)
        out = folder / "m.h5"
        assert main(["mechanize", str(csv), "-o", str(out), "-q", "--force", "--scenario",
                     str(folder / "s.yaml"), *_args(_init_items(d["truth"], d["nav"]))]) == 0
        n, r = _read(out)["nav"], d["nav"]
        R = 6.378e6
        pos = max(np.abs(n["lat"] - r["lat"]).max(), np.abs(n["lon"] - r["lon"]).max())
        dv = np.abs(n["v_n"] - r["v_n"]).max()
        de = np.abs(np.angle(np.exp(1j * (n["euler"] - r["euler"])))).max()
        print(f"{name}, 10 min, 100 Hz: position {pos:.3g} rad ({pos * R:.3g} m, "
              f"{pos:.3g} of the Earth's radius), height {np.abs(n['h'] - r['h']).max():.3g} m, "
              f"velocity {dv:.3g} m/s ({dv / np.abs(r['v_n']).max():.3g} of the speed), "
              f"attitude {de:.3g} rad")


def layout_case(folder):
    import tests.test_mechanize_records as T
    from rins.cli import main
    from rins.simulation import build_truth
    sc, path = T._run(folder, T.SHIP, T.DUAL + [T.NOISE, "duration=10 min",
                                                "output.imu=true"], "dual.h5")
    d = T._read(path)
    truth, _ = build_truth(sc)
    t = d["imu"]["t"]
    w = np.empty((t.shape[0], 6))
    truth._point_rates(t, w)
    csv = folder / "log.csv"
    np.savetxt(csv, np.column_stack([t, np.degrees(w[:, :3] @ T.P_FRD), w[:, 3:] @ T.P_FRD,
                                     np.degrees(d["imu"]["turntable_angles"])]),
               delimiter=",", fmt="%.17g", comments="",
               header="time,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z,enc_outer,enc_inner")
    (folder / "s.yaml").write_text(sc.text)
    lay = folder / "layout.yaml"
    lay.write_text(T.LAYOUT.replace("FRAME", "frd"))
    out = folder / "l.h5"
    assert main(["mechanize", str(csv), "--layout", str(lay), "--scenario",
                 str(folder / "s.yaml"), "-o", str(out), "-q", "--force",
                 *T._args(T._init_items(d["truth"], d["nav"]))]) == 0
    n, r = T._read(out)["nav"], d["nav"]
    dt = sc.dt
    eps = dt ** 2 / 12 * np.linalg.norm(np.gradient(w[:, :3], dt, axis=0), axis=1).max()
    de = np.abs(np.angle(np.exp(1j * (n["euler"] - r["euler"])))).max()
    R = 6.378e6
    pos = np.hypot((n["lat"] - r["lat"]) * R,
                   (n["lon"] - r["lon"]) * R * np.cos(r["lat"])).max()
    print(f"layout file (frd, deg/s), dual_axis_16, 10 min, 100 Hz: attitude {de:.3g} rad "
          f"(bound 2 x {eps:.3g}), horizontal {pos:.3g} m (bound "
          f"{9.8 * eps * sc.duration ** 2 / 2:.3g} m)")


BIG_LAYOUT = """time: {column: t, unit: s}
gyro: {columns: [gx, gy, gz], unit: deg/h, kind: rate}
accel: {columns: [ax, ay, az], unit: m/s^2, kind: rate}
frame: frd
table: {columns: [alpha], unit: deg}
"""


def write_big(path, hours, rate, bracketed=False):
    """A static IMU at 30 deg N on a continuous 6 deg/s table about z, as point rates of
    the forward-right-down body (Earth rate and gravity turning with the table), in blocks
    (the writer holds one block); bracketed: as the rins CSV layout instead (t [s], wx
    [deg/h] ... of rins's right-forward-up body, outer [deg])."""
    n = int(round(hours * 3600 * rate)) + 1
    dt = 1.0 / rate
    lat, we, g = math.radians(30), 7.292115e-5, 9.7936
    w_n = np.array([0.0, we * math.cos(lat), we * math.sin(lat)])    # ENU
    f_n = np.array([0.0, 0.0, g])
    omega = math.radians(6.0)
    with open(path, "w") as f:
        f.write("t [s],wx [deg/h],wy [deg/h],wz [deg/h],ax [m/s^2],ay [m/s^2],az [m/s^2],"
                "outer [deg]\n" if bracketed else "t,gx,gy,gz,ax,ay,az,alpha\n")
        for a in range(0, n, 1 << 18):
            k = np.arange(a, min(n, a + (1 << 18)))
            t = k * dt
            al = omega * t
            c, s = np.cos(al), np.sin(al)
            # C_n^s for a level body heading north (b = ENU axes) on the table Rz(alpha)
            w_s = np.column_stack([c * w_n[0] + s * w_n[1], -s * w_n[0] + c * w_n[1],
                                   np.full(k.shape, w_n[2] + omega)])
            f_s = np.column_stack([c * f_n[0] + s * f_n[1], -s * f_n[0] + c * f_n[1],
                                   np.full(k.shape, f_n[2])])
            P = np.eye(3) if bracketed else \
                np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
            block = np.column_stack([t, np.degrees(w_s @ P) * 3600, f_s @ P,
                                     np.degrees(al)])
            np.savetxt(f, block, delimiter=",", fmt="%.12g")
    return n


def big_case(folder, hours, rate, bracketed=False):
    csv, lay = folder / "big.csv", folder / "big.yaml"
    t0 = time.perf_counter()
    n = write_big(csv, hours, rate, bracketed)
    print(f"wrote {n} rows ({csv.stat().st_size / 2**30:.2f} GiB) in "
          f"{time.perf_counter() - t0:.0f} s")
    lay.write_text(BIG_LAYOUT)
    sc = folder / "s.yaml"
    sc.write_text("navigation: {vertical: fixed, algorithm: previous_sample, samples: 1, "
                  "midpoint: false}\nturntable: {scheme: continuous, rate: 6 deg/s}\n")
    cmd = [sys.executable, "-m", "rins.cli", "mechanize", str(csv),
           *([] if bracketed else ["--layout", str(lay)]), "--scenario", str(sc), "-o", str(folder / "big.h5"), "--force", "-q",
           "--init", "lat=30 deg", "--init", "lon=108 deg", "--init", "h=0 m",
           "--init", "heading=0 deg", "--init", "pitch=0 deg", "--init", "roll=0 deg",
           "--init", "at-rest", "--max-memory", "4 GiB"]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    wall = time.perf_counter() - t0
    rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    print(r.stderr.strip()[-500:])
    import h5py
    with h5py.File(folder / "big.h5") as f:
        lat = f["nav/lat"][()]
    print(f"mechanize of {n} rows ({hours} h at {rate} Hz, "
          f"{'the rins CSV layout' if bracketed else 'a layout file'}): exit {r.returncode}, "
          f"{wall:.1f} s wall, peak RSS {rss:.0f} MiB; latitude moved "
          f"{np.abs(lat - lat[0]).max() * 6.378e6:.3g} m (Schuler/Earth-rate terms of the "
          f"static start)")


def imu_cost_case(folder, minutes=30, repeat=3):
    """The time /imu/turntable_angles adds to a run with /imu: the ship on dual_axis_16
    with encoder noise, ``minutes`` long, written with and without the angles in turn
    (``rins.dataset.table_encoders`` replaced by one that returns None), ``repeat`` pairs."""
    import rins.dataset as ds
    from rins.config import load_scenario
    from rins.simulation import simulate
    sc = load_scenario(ROOT / "scenarios" / "ship-dual-axis.yaml",
                       [f"duration={minutes} min", "turntable.encoder.noise=[2 arcsec, 2 arcsec]",
                        "output.imu=true"])
    real = ds.table_encoders
    times = {"with": [], "without": []}
    for i in range(repeat + 1):
        for name in ("with", "without"):
            ds.table_encoders = real if name == "with" else (lambda sc: None)
            t0 = time.perf_counter()
            with ds.DatasetWriter(folder / f"{name}.h5", sc, imu=True, force=True) as w:
                simulate(sc, sink=w.sink, imu_sink=w.imu_sink)
            if i:                                  # the first pair compiles
                times[name].append(time.perf_counter() - t0)
    ds.table_encoders = real
    print(f"ship on dual_axis_16, {minutes} min at 100 Hz with /imu ({sc.n_steps + 1} samples): "
          f"with the angles {np.median(times['with']):.2f} s, without "
          f"{np.median(times['without']):.2f} s (medians of {repeat}; load "
          f"{os.getloadavg()[0]:.1f})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="all",
                    choices=("angles", "layout", "big", "big-csv", "imu-cost", "all"))
    ap.add_argument("--hours", type=float, default=24.0)
    ap.add_argument("--rate", type=float, default=200.0)
    ap.add_argument("--folder", default=None, help="work folder (default: a temporary one)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(dir=a.folder) as d:
        d = Path(d)
        if a.case in ("angles", "all"):
            angles_case(d)
        if a.case in ("layout", "all"):
            layout_case(d)
        if a.case in ("big", "all"):
            big_case(d, a.hours, a.rate)
        if a.case in ("big-csv", "all"):
            big_case(d, a.hours, a.rate, bracketed=True)
        if a.case in ("imu-cost", "all"):
            imu_cost_case(d)


if __name__ == "__main__":
    main()
