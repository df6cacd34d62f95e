"""The figures of ``rins mechanize`` (docs/motion.md):

1. a dataset's own /imu navigated again: /nav, /truth, /error compared bit for bit
   (a static run on the paper's table and the moving ship voyage);
2. the ship's motion (no turntable) exported in gnss-ins-sim's layout as point rates at
   100 and 200 Hz: the errors against the record's reference, beside the estimate of the
   trapezoid's own error dt^2/12 max |d omega/dt| for the attitude;
3. the same motion's exact increments in PSINS's layout.

    python -m tools.mechanize_checks [--minutes 2]
"""
import argparse
import tempfile
from pathlib import Path

import h5py
import numpy as np

from rins.config import load_scenario
from rins.dataset import DatasetWriter
from rins.io.imu_record import write_gnss_ins_sim, write_psins
from rins.mechanize import mechanize_record
from rins.rotations import dcm_from_quat, euler_from_quat
from rins.simulation import build_truth, simulate


def bit_for_bit(scenario, overrides, folder):
    sc = load_scenario(scenario, overrides + ["output.imu=true"])
    path = Path(folder) / f"{sc.name}.h5"
    with DatasetWriter(path, sc, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink)
    out = Path(folder) / f"{sc.name}-mechanized.h5"
    with DatasetWriter(out, sc) as w:
        mechanize_record(path, sink=w.sink)
    same, total = 0, 0
    with h5py.File(path) as a, h5py.File(out) as b:
        for g in ("nav", "truth", "error"):
            for k in a[g]:
                if a[g][k].dtype.kind == "f":
                    total += 1
                    same += np.array_equal(a[g][k][()], b[g][k][()])
    print(f"{sc.name} ({', '.join(overrides)}; {sc.navigation.algorithm}): "
          f"{same} of {total} datasets of /nav, /truth, /error identical")


def gnss_ins_sim(minutes, rate, folder):
    sc = load_scenario("scenarios/ship-dual-axis.yaml", [f"duration={minutes} min",
                                                         "turntable.scheme=none",
                                                         f"imu_rate={rate} Hz"])
    truth, _ = build_truth(sc)
    v = truth.vehicle
    t = np.arange(sc.n_steps + 1) * sc.dt
    w = np.empty((t.shape[0], 6))
    v.body_rates(t, w)
    st = v.navigation_states(t)
    d = Path(folder) / f"sim{rate}"
    write_gnss_ins_sim(d, t, w[:, :3], w[:, 3:], st["lat"], st["lon"], st["h"],
                       np.stack(euler_from_quat(st["q_b_n"]), -1), st["v_n"])
    res, _ = mechanize_record(d)
    e = res.error
    dt = sc.dt
    wdot = np.abs(np.gradient(w[:, :3], dt, axis=0)).max()
    # the trapezoid's attitude offset at the start, dt^2/12 C_b^n d omega/dt (0): a tilt
    # whose g t^2 / 2 is the position error
    wdot0 = (-3 * w[0, :3] + 4 * w[1, :3] - w[2, :3]) / (2 * dt)
    tilt = dt ** 2 / 12 * np.linalg.norm((dcm_from_quat(st["q_b_n"][:1])[0] @ wdot0)[:2])
    est = 0.5 * 9.79 * tilt * sc.duration ** 2
    print(f"gnss-ins-sim layout, point rates at {rate} Hz, {minutes:g} min: phi max "
          f"{np.abs(e['phi']).max():.3g} rad (estimate dt^2/12 max|d omega/dt| "
          f"{dt ** 2 / 12 * wdot:.3g}), dv max {np.abs(e['dv']).max():.3g} m/s, "
          f"horizontal final {e['horizontal'][-1]:.3g} m (estimate g t^2/2 dt^2/12 "
          f"|C d omega/dt (0)|_h = {est:.3g} m), dh final {e['dh'][-1]:.3g} m")
    return sc


def psins(minutes, folder):
    sc = load_scenario("scenarios/ship-dual-axis.yaml", [f"duration={minutes} min",
                                                         "turntable.scheme=none",
                                                         "output.imu=true"])
    path = Path(folder) / "psins-run.h5"
    with DatasetWriter(path, sc, imu=True) as w:
        r0 = simulate(sc, sink=w.sink, imu_sink=w.imu_sink)
    with h5py.File(path) as f:
        th, dv, t = f["imu/dtheta"][()], f["imu/dv"][()], f["imu/t"][()]
        tr = {k: f["truth"][k][()] for k in f["truth"] if isinstance(f["truth"][k], h5py.Dataset)}
    d = Path(folder) / "psins"
    write_psins(d, t, th, dv, tr["t"], tr["lat"], tr["lon"], tr["h"], tr["euler"], tr["v_n"])
    res, _ = mechanize_record(d)
    print(f"PSINS layout, exact increments, {minutes} min: horizontal final "
          f"{res.error['horizontal'][-1]:.3g} m (the run itself: "
          f"{r0.error['horizontal'][-1]:.3g} m), dh final {res.error['dh'][-1]:.3g} m")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=2.0)
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as d:
        bit_for_bit("scenarios/paper-3.1-rotating.yaml",
                    ["duration=10 min", "imu.gyro.bias=0.01 deg/h"], d)
        bit_for_bit("scenarios/ship-dual-axis.yaml",
                    [f"duration={a.minutes:g} min", "imu.accel.bias=20 ug"], d)
        for rate in (100, 200):
            gnss_ins_sim(a.minutes, rate, d)
        psins(a.minutes, d)


if __name__ == "__main__":
    main()
