"""Speed and memory of ``rins export`` on the 60 h paper run
(scenarios/paper-3.1-rotating.yaml, 100 Hz, 1 Hz output), run with ``--imu``: the
dataset is made once (``rins run``), then each export runs as its own ``rins export``
process, measured by its wall time and its peak RSS (``os.wait4``: the child's own
``ru_maxrss``), beside the command's own estimate (``resources.estimate_export``).

    python -m tools.export_bench [--duration "60 h"] [--keep DIR]
    python -m tools.export_bench --round-trip

``--round-trip`` prints instead the two round trips of docs/export.md: 5 min of the ship
voyage's /truth at 10 Hz exported and navigated as ``trajectory.file`` (its closure), and
2 min of the ship without turntable (tactical FOG errors) whose imu.csv ``rins mechanize``
navigates with the exported scenario.yaml and ``--init`` from the run's /truth at t = 0,
against the run's /nav.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper-3.1-rotating.yaml"


def rins(*args):
    """Run ``rins ARGS`` in a fresh process: (wall seconds, its peak RSS [B], stdout); the
    child's own resource usage from ``os.wait4`` (not the largest of all children's)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "rins.cli", *map(str, args)], cwd=ROOT,
                                env=env, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        if proc.returncode != 0:
            sys.exit(f"rins {' '.join(map(str, args))} failed: {err.read().strip()}")
        return wall, usage.ru_maxrss * 1024, out.read()


def folder_size(folder):
    return sum(p.stat().st_size for p in Path(folder).iterdir())


def round_trips(work):
    import h5py
    import numpy as np
    import yaml

    from rins import earth as _earth
    from rins.config import load_scenario, parse_scenario
    from rins.simulation import simulate
    ship = ROOT / "scenarios" / "ship-dual-axis.yaml"
    ds = work / "ship.h5"
    rins("run", ship, "--set", "duration=5 min", "--set", "output.rate=10 Hz", "--set",
         "imu.preset=none", "-o", ds, "-q")
    rins("export", ds, "-o", work / "truth", "--groups", "truth", "-q")
    sc0 = load_scenario(ship, ["duration=5 min", "output.rate=10 Hz", "imu.preset=none"])
    raw = yaml.safe_load(sc0.text)
    raw.pop("site")
    raw.pop("attitude")
    raw["trajectory"] = {"file": str(work / "truth" / "truth.csv")}
    r = simulate(parse_scenario(yaml.safe_dump(raw)))
    with h5py.File(ds) as f:
        lat = f["truth/lat"][()]
    print(f"/truth (5 min, 10 Hz) as trajectory.file, error-free: horizontal error on the "
          f"smoothed path max {r.error['horizontal'].max():.3g} m, height "
          f"{np.abs(r.error['dh']).max():.3g} m; latitude against the original truth "
          f"{np.abs(r.nav['lat'] - lat).max() * 6.371e6:.3g} m")
    ds = work / "fixed.h5"
    over = ["duration=2 min", "turntable.scheme=none", "imu.preset=tactical_fog",
            "navigation.algorithm=previous_sample", "navigation.midpoint=false"]
    rins("run", ship, *[x for o in over for x in ("--set", o)], "--imu", "-o", ds, "-q")
    rins("export", ds, "-o", work / "imu", "--groups", "imu", "-q")
    with h5py.File(ds) as f:
        tr = {k: f["truth"][k][()] for k in ("lat", "lon", "h", "euler", "v_n")}
        nav = {k: f["nav"][k][()] for k in ("lat", "lon", "h", "euler", "v_n")}
    init = {"lat": tr["lat"][0], "lon": tr["lon"][0], "h": tr["h"][0],
            "heading": tr["euler"][0, 0], "pitch": tr["euler"][0, 1],
            "roll": tr["euler"][0, 2], "vE": tr["v_n"][0, 0], "vN": tr["v_n"][0, 1],
            "vU": tr["v_n"][0, 2]}
    unit = {"lat": "rad", "lon": "rad", "h": "m", "heading": "rad", "pitch": "rad",
            "roll": "rad", "vE": "m/s", "vN": "m/s", "vU": "m/s"}
    args = [x for k, v in init.items() for x in ("--init", f"{k}={float(v)!r} {unit[k]}")]
    rins("mechanize", work / "imu" / "imu.csv", "--scenario", work / "imu" / "scenario.yaml",
         *args, "-o", work / "mech.h5", "-q")
    with h5py.File(work / "mech.h5") as f:
        mech = {k: f["nav"][k][()] for k in nav}
    earth = _earth.from_scenario(load_scenario(ship, over).earth)
    r_m, r_n = _earth.radii_array(earth, np.sin(nav["lat"]))
    ground = np.hypot((mech["lat"] - nav["lat"]) * r_m,
                      (mech["lon"] - nav["lon"]) * r_n * np.cos(nav["lat"])).max()
    covered = np.hypot((nav["lat"] - nav["lat"][0]) * r_m,
                       (nav["lon"] - nav["lon"][0]) * r_n * np.cos(nav["lat"])).max()
    de = np.abs((mech["euler"] - nav["euler"] + np.pi) % (2 * np.pi) - np.pi).max()
    print(f"/imu (2 min, 100 Hz, no turntable) as imu.csv through rins mechanize: /nav "
          f"against the run's: position {ground:.3g} m of {covered:.4g} m covered, height "
          f"{np.abs(mech['h'] - nav['h']).max():.3g} m (range {np.ptp(nav['h']):.3g} m), "
          f"velocity {np.abs(mech['v_n'] - nav['v_n']).max():.3g} m/s (largest "
          f"{np.abs(nav['v_n']).max():.3g}), attitude {de:.3g} rad")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", default="60 h")
    p.add_argument("--keep", default=None, help="a folder to keep the dataset and the CSVs in")
    p.add_argument("--round-trip", action="store_true", help="the round trips instead")
    a = p.parse_args()
    if a.round_trip:
        with tempfile.TemporaryDirectory() as d:
            round_trips(Path(d))
        return
    work = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="export-bench."))
    work.mkdir(parents=True, exist_ok=True)
    try:
        ds = work / "paper.h5"
        wall, rss, _ = rins("run", SCENARIO, "--set", f"duration={a.duration}", "--imu",
                               "-o", ds, "--force", "-q", "--max-time", "none")
        print(f"rins run {SCENARIO.name} --set duration={a.duration} --imu: {wall:.1f} s, "
              f"dataset {ds.stat().st_size / 2**20:.0f} MiB")
        from rins.commands.resources import estimate_export, format_bytes, speed_factor
        from rins.io.export import plan_export
        print(f"speed factor of this machine now: {speed_factor():.2f} "
              f"(load {os.getloadavg()[0]:.1f})")
        for groups in ("truth,nav,error", "imu"):
            out = work / f"csv-{groups.replace(',', '-')}"
            shutil.rmtree(out, ignore_errors=True)
            plan = plan_export(ds, groups)
            est = estimate_export(plan.cells, len(plan.names))
            wall, rss, _ = rins("export", ds, "-o", out, "--groups", groups, "-q",
                                      "--max-time", "none")
            size = folder_size(out)
            print(f"rins export --groups {groups}: {plan.cells} values in "
                  f"{len(plan.names)} files, {wall:.1f} s ({wall / plan.cells * 1e9:.0f} ns a "
                  f"value), peak RSS {rss / 2**20:.0f} MiB, "
                  f"{size / 2**20:.0f} MiB on disk ({size / plan.cells:.1f} B a value); "
                  f"estimate {format_bytes(est.memory)}, {format_bytes(est.disk)}, "
                  f"{est.seconds:.0f} s")
            if not a.keep:
                shutil.rmtree(out)
    finally:
        if not a.keep:
            shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
