"""Speed and memory of ``rins export`` on the 60 h paper run
(scenarios/paper-3.1-rotating.yaml, 100 Hz, 1 Hz output), run with ``--imu``: the
dataset is made once (``rins run``), then each export runs as its own ``rins export``
process, measured by its wall time and its peak RSS (``os.wait4``: the child's own
``ru_maxrss``), beside the command's own estimate (``resources.estimate_export``).

    python -m tools.export_bench [--duration "60 h"] [--keep DIR]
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


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", default="60 h")
    p.add_argument("--keep", default=None, help="a folder to keep the dataset and the CSVs in")
    a = p.parse_args()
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
