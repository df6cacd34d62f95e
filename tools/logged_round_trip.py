"""Round trip of a logged trajectory (docs/motion.md): the truth of a rins scenario
exported to CSV at a log rate, read back as ``trajectory.file``, and the error-free
navigation of the logged vehicle run on the same turntable.

Prints: the residual of the smoothed path at the log's rows; the smoothed path against
the original truth between the rows (at every IMU sample time); the run's navigation
error against its own truth (the smoothed path) and against the original truth.

    python -m tools.logged_round_trip [--scenario scenarios/ship-dual-axis.yaml]
                                      [--duration "1 h"] [--log-rate "10 Hz"]
"""
import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from rins import earth as _earth
from rins.config import load_scenario, with_overrides
from rins.config.units import parse_quantity
from rins.io.trajectory_file import write_csv
from rins.rotations import euler_from_quat
from rins.simulation import build_truth, simulate


def export_truth(sc, path, log_rate):
    """Write the truth of scenario ``sc`` at ``log_rate`` [Hz] to a CSV log (the values
    of its /truth group: the same ``Truth.states``)."""
    truth, _ = build_truth(sc)
    n = int(round(sc.duration * log_rate))
    t = np.arange(n + 1) / log_rate
    st = truth.vehicle.navigation_states(t)
    euler = np.stack(euler_from_quat(st["q_b_n"]), -1)
    write_csv(path, t, st["lat"], st["lon"], st["h"], euler, st["v_n"])
    return truth


def horizontal(earth, lat, dlat, dlon, h):
    """Metres on the ground of latitude, longitude differences [rad] at lat, h."""
    r_m, r_n = _earth.radii_array(earth, np.sin(lat))
    return np.hypot(dlat * (r_m + h), dlon * (r_n + h) * np.cos(lat))


def round_trip(scenario, duration, log_rate, folder):
    sc0 = load_scenario(scenario, [f"duration={duration}"])
    csv_path = Path(folder) / "log.csv"
    t0 = time.perf_counter()
    truth0 = export_truth(sc0, csv_path, log_rate)
    veh0 = truth0.vehicle
    earth = _earth.from_scenario(sc0.earth)
    text = sc0.text
    # the same scenario with the file for its motion (no site, attitude, speed, segments
    # or ship motion)
    import yaml
    raw = yaml.safe_load(text)
    raw.pop("site", None)
    raw.pop("attitude", None)
    raw["trajectory"] = {"file": str(csv_path)}
    raw["name"] = sc0.name + "-logged"
    from rins.config import parse_scenario
    sc = parse_scenario(yaml.safe_dump(raw, sort_keys=False))
    res = dict(sc.trajectory.residual)
    print(f"log: {res['rows']} rows at {log_rate:g} Hz over {res['span']:.0f} s "
          f"(written in {time.perf_counter() - t0:.1f} s)")
    print(f"residual at the log's rows: horizontal {res['horizontal']:.3g} m, height "
          f"{res['height']:.3g} m, attitude {math.degrees(res['attitude']) * 3600:.3g} arcsec, "
          f"velocity {res.get('velocity', float('nan')):.3g} m/s")
    truth, _ = build_truth(sc)
    veh = truth.vehicle
    # between the rows: every IMU sample time
    ts = np.arange(sc.n_steps + 1) * sc.dt
    a, b = veh.navigation_states(ts), veh0.navigation_states(ts)
    hor = horizontal(earth, b["lat"], a["dlat"] - (b["lat"] - veh.lat0), a["lon"] - b["lon"],
                     b["h"])
    ea = np.stack(euler_from_quat(a["q_b_n"]), -1)
    eb = np.stack(euler_from_quat(b["q_b_n"]), -1)
    de = np.abs((ea - eb + np.pi) % (2 * np.pi) - np.pi).max()
    print(f"smoothed path against the original truth at {ts.shape[0]} sample times: "
          f"horizontal {hor.max():.3g} m, height {np.abs(a['h'] - b['h']).max():.3g} m, "
          f"attitude {math.degrees(de) * 3600:.3g} arcsec, velocity "
          f"{np.abs(a['v_n'] - b['v_n']).max():.3g} m/s")
    t1 = time.perf_counter()
    r = simulate(sc)
    wall = time.perf_counter() - t1
    e = r.error
    print(f"navigation ({sc.navigation.algorithm}, {sc.turntable.scheme}) over "
          f"{sc.duration:.0f} s in {wall:.1f} s: horizontal error against the smoothed "
          f"path final {e['horizontal'][-1]:.3g} m, peak {e['horizontal'].max():.3g} m; "
          f"height final {e['dh'][-1]:.3g} m")
    b = veh0.navigation_states(r.t)
    hor = horizontal(earth, b["lat"], r.nav["lat"] - b["lat"], r.nav["lon"] - b["lon"], b["h"])
    print(f"against the original truth: horizontal final {hor[-1]:.3g} m, peak "
          f"{hor.max():.3g} m")
    r0 = simulate(sc0)
    print(f"the original run on its own truth: horizontal final "
          f"{r0.error['horizontal'][-1]:.3g} m, peak {r0.error['horizontal'].max():.3g} m")
    return r


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default="scenarios/ship-dual-axis.yaml")
    p.add_argument("--duration", default="1 h")
    p.add_argument("--log-rate", default="10 Hz")
    a = p.parse_args()
    rate = parse_quantity(a.log_rate, "frequency", "--log-rate")
    with tempfile.TemporaryDirectory() as d:
        round_trip(a.scenario, a.duration, rate, d)


if __name__ == "__main__":
    main()
