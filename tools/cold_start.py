"""Cold and warm start of ``rins run``: which kernels compile, for how long, and the total.

    .venv/bin/python -m tools.cold_start                       # the ship voyage, 60 s
    .venv/bin/python -m tools.cold_start scenarios/paper-3.1-rotating.yaml --set duration="60 s"
    .venv/bin/python -m tools.cold_start --no-helper     # all compiling in the run's process
    .venv/bin/python -m tools.cold_start --baseline DIR  # against another checkout, alternating

Runs ``rins run SCENARIO -o TMP.h5 -q --set ...`` in child processes, each cold run on a
fresh, empty ``NUMBA_CACHE_DIR``: first as the plain command (``python -m rins.cli``),
cold (``--repeat`` times, each on an empty cache) then warm on the last one's cache: these
are the start times a user sees. Then once more cold with numba's ``numba:compile``
events recorded (one per specialisation compiled, nested when a kernel compiles its callees
while being typed), which prints per kernel: the number of specialisations, the seconds
inside its own compile less those of the callees compiled meanwhile (self), and with them
(total), and the timeline of the top-level compiles of the run and of its helper (the
forked helper inherits the event listener), with the moment the helper is started.
``--baseline DIR`` instead alternates cold runs of another checkout and of this one. Targets:
the ship scenario cold in <= 10 s and the static scenario of ``make run`` in <= 5 s on a
2-core machine.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ("scenarios/ship-dual-axis.yaml", ["duration=60 s"])


def _child(scenario, sets, report, helper=True):
    """Run ``rins run`` in this process with a compile-event listener; write the report.
    helper=False: without rins.commands.warmup's helper (the whole compile in one process)."""
    t0 = time.perf_counter()
    from rins.commands import warmup
    if not helper:
        warmup.start = lambda sc: None
    from numba.core import event as ev

    # the timeline of both processes: the forked helper inherits this listener and the
    # file (line-buffered appends of whole lines), and tells its pid by its lines
    log = open(report + ".timeline", "a", buffering=1)
    pid = os.getpid()

    class Recorder(ev.Listener):
        def __init__(self):
            self.stack = []
            self.kernels = defaultdict(lambda: [0, 0.0, 0.0])   # count, self s, total s

        def on_start(self, event):
            self.stack.append([event.data["dispatcher"], time.perf_counter(), 0.0])

        def on_end(self, event):
            disp, start, inner = self.stack.pop()
            now = time.perf_counter()
            total = now - start
            name = f"{disp.py_func.__module__}.{disp.py_func.__qualname__}"
            if not self.stack:
                log.write(json.dumps(["run" if os.getpid() == pid else "helper",
                                      start - t0, now - t0, name]) + "\n")
            if os.getpid() != pid:
                return
            k = self.kernels[name]
            k[0] += 1
            k[1] += total - inner
            k[2] += total
            if self.stack:
                self.stack[-1][2] += total

    rec = Recorder()
    ev.register("numba:compile", rec)
    start = warmup.start

    def timed_start(sc):
        now = time.perf_counter() - t0
        log.write(json.dumps(["run", now, now, "(helper started)"]) + "\n")
        return start(sc)

    warmup.start = timed_start
    from rins.cli import console
    with tempfile.TemporaryDirectory() as tmp:
        argv = ["run", scenario, "-o", str(Path(tmp) / "out.h5"), "-q"]
        for s in sets:
            argv += ["--set", s]
        status = console(argv)
    Path(report).write_text(json.dumps({"status": status, "kernels": rec.kernels,
                                        "in_process": time.perf_counter() - t0}))
    log.write(json.dumps(["run", time.perf_counter() - t0, time.perf_counter() - t0,
                          "(end)"]) + "\n")


def measure(scenario, sets, cache, helper=True):
    """(wall seconds of the child, its report) for one run with NUMBA_CACHE_DIR=cache."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    with tempfile.NamedTemporaryFile("r", suffix=".json") as rep:
        cmd = [sys.executable, "-m", "tools.cold_start", "--child", rep.name, scenario]
        if not helper:
            cmd.append("--no-helper")
        for s in sets:
            cmd += ["--set", s]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        out = json.loads(Path(rep.name).read_text())
        time.sleep(0.5)                 # a helper still running writes its last lines
        tl = Path(rep.name + ".timeline")
        out["timeline"] = [json.loads(line) for line in tl.read_text().splitlines()]
        tl.unlink()
        return wall, out


def plain(scenario, sets, cache, helper=True, root=ROOT):
    """Wall seconds of ``python -m rins.cli run SCENARIO ...`` with NUMBA_CACHE_DIR=cache
    (helper=False: through this tool's child, without the helper, uninstrumented); root:
    the checkout whose rins runs (another one first on PYTHONPATH, before the installed)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    if root != ROOT:
        env["PYTHONPATH"] = str(root)
    with tempfile.TemporaryDirectory() as tmp:
        if helper:
            cmd = [sys.executable, "-m", "rins.cli", "run", scenario, "-o",
                   str(Path(tmp) / "out.h5"), "-q"]
        else:
            # the helper's module where this checkout or the baseline keeps it
            cmd = [sys.executable, "-c", "import sys\ntry:\n from rins.commands import warmup\n"
                   "except ImportError:\n from rins import warmup\nfrom rins import cli\n"
                   "warmup.start = lambda sc: None\nsys.exit(cli.console(sys.argv[1:]))",
                   "run", scenario, "-o", str(Path(tmp) / "out.h5"), "-q"]
        for s in sets:
            cmd += ["--set", s]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=root, env=env, stdout=subprocess.DEVNULL)
        return time.perf_counter() - t0


def against(baseline, scenario, sets, repeat):
    """Cold starts of another checkout (baseline) and of this one, alternating, each on an
    empty cache: like with like on a machine whose speed drifts from hour to hour."""
    base, this = [], []
    for _ in range(repeat):
        for root, out in ((Path(baseline).resolve(), base), (ROOT, this)):
            with tempfile.TemporaryDirectory(prefix="rins-numba-cache-") as cache:
                out.append(plain(scenario, sets, cache, True, root))
    med = [sorted(v)[len(v) // 2] for v in (base, this)]
    print(f"rins run {scenario} cold, alternating, load average {os.getloadavg()[0]:.1f}")
    print(f"   {baseline}: {' '.join(f'{c:.2f}' for c in base)} s (median {med[0]:.2f})")
    print(f"   this checkout: {' '.join(f'{c:.2f}' for c in this)} s (median {med[1]:.2f})")
    print(f"   ratio of the medians: {med[1] / med[0]:.3f}")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario", nargs="?", default=DEFAULT[0])
    p.add_argument("--set", action="append", default=None, dest="sets")
    p.add_argument("--child", metavar="REPORT", help=argparse.SUPPRESS)
    p.add_argument("--top", type=int, default=25, help="kernels listed (by self seconds)")
    p.add_argument("--repeat", type=int, default=3, help="plain cold runs (each on an "
                                                           "empty cache)")
    p.add_argument("--baseline", metavar="DIR",
                   help="another checkout (git worktree add DIR COMMIT): its cold starts "
                        "and this one's, alternating, --repeat of each")
    p.add_argument("--no-helper", action="store_true",
                   help="without rins.commands.warmup's helper process: the whole compile "
                        "in the run")
    a = p.parse_args(argv)
    sets = DEFAULT[1] if a.sets is None and a.scenario == DEFAULT[0] else (a.sets or [])
    if a.child:
        _child(a.scenario, sets, a.child, helper=not a.no_helper)
        return
    if a.baseline:
        against(a.baseline, a.scenario, sets, a.repeat)
        return
    helper = not a.no_helper
    cold = []
    for _ in range(a.repeat):
        with tempfile.TemporaryDirectory(prefix="rins-numba-cache-") as cache:
            cold.append(plain(a.scenario, sets, cache, helper))
            warm = plain(a.scenario, sets, cache, helper)
    with tempfile.TemporaryDirectory(prefix="rins-numba-cache-") as cache:
        wall, rep = measure(a.scenario, sets, cache, helper)
    print(f"rins run {a.scenario} {' '.join('--set ' + repr(s) for s in sets)}"
          f" on {os.cpu_count()} cores, {'with' if helper else 'without'} the helper, "
          f"load average {os.getloadavg()[0]:.1f}")
    kernels = rep["kernels"]
    rows = sorted(kernels.items(), key=lambda kv: -kv[1][1])
    print(f"   {'kernel (cold compile, in the run process)':<58}{'specs':>6}{'self s':>9}"
          f"{'total s':>9}")
    for name, (count, own, total) in rows[:a.top]:
        print(f"   {name:<58}{count:>6}{own:>9.2f}{total:>9.2f}")
    rest = rows[a.top:]
    if rest:
        print(f"   {'(%d more)' % len(rest):<58}{sum(r[1][0] for r in rest):>6}"
              f"{sum(r[1][1] for r in rest):>9.2f}")
    print("   timeline of the instrumented run (seconds from the start of its Python code; "
          "top-level compiles only, their callees inside):")
    for who, start, end, name in sorted(rep["timeline"], key=lambda r: (r[0] != "run", r[1])):
        print(f"     {who:<7}{start:7.2f} {end:7.2f}  {name}")
    n = sum(v[0] for v in kernels.values())
    compiled = sum(v[1] for v in kernels.values())
    print(f"   instrumented cold run: {wall:.2f} s wall, {n} specialisations compiled in the "
          f"run process, {compiled:.2f} s in numba's compiler")
    print(f"   cold start: {' '.join(f'{c:.2f}' for c in cold)} s wall (median "
          f"{sorted(cold)[len(cold) // 2]:.2f}); warm start: {warm:.2f} s; target: cold <= 10 s")

if __name__ == "__main__":
    main()
