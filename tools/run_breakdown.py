"""Where the time of one ``rins run`` goes: start-up, imports, scenario, numba, kernel, errors,
output, compression, exit.

    .venv/bin/python -m tools.run_breakdown                  # the 60 h paper run, warm cache
    .venv/bin/python -m tools.run_breakdown SCENARIO --set duration="2 h" --repeat 3
    .venv/bin/python -m tools.run_breakdown --baseline DIR   # another checkout, alternating

Runs the ``rins`` command (``rins.cli.console``, as the installed program runs it) in a
child process, with timers wrapped around the library calls it makes; the child imports
the command's modules first, one group at a time, so that their import is measured
apart (the command then finds them imported). The stages, in the order of the run:

* interpreter: from the start of the child process to its first line of Python;
* imports: pint (dask hidden, as the command imports it; none where the scenario's
  units are all in the unit memo, ``rins.config.units``), ``rins.config`` (numpy, numba,
  the units), ``rins.dataset`` (h5py), ``rins.simulation``, the command's module;
* scenario: ``load_scenario`` (YAML, units, checks); output open: ``DatasetWriter``'s
  temporary file and layout;
* numba start-up: the target's registries (``BaseContext.refresh``, the first call of a
  kernel; it imports numba's implementations, scipy's BLAS among them) and the cached
  kernels loaded from ``NUMBA_CACHE_DIR`` (or compiled, on a cold cache);
* the rest of ``simulate``'s set-up; the kernels (the full-rate loop, ``timing
  ["full_rate"]``: with threads, the time the command's thread waited for them, their
  own seconds printed beside); the error series (``timing["errors"]``: truth states,
  navigation and errors per output block); the blocks handed to the writer (``timing
  ["output"]``);
* the writer's finish (the last chunks deflated, waiting for its threads) and the
  rename; whatever else the command does (summary, checks); the exit (from the command's
  return to the end of the process, as the parent sees it).

Beside them: the CPU seconds the encoder threads spent deflating (``encode_chunk``: they
run beside the kernel, on the other core) and the process's user + system CPU. The
stages add up to the wall time the parent measured (the last line says how closely).
``tools.bench`` section 2 prints this breakdown beside the C reference.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = "scenarios/paper-3.1-rotating.yaml"


def _child(report, argv):
    """In the child: the command's imports by group, then the command with timers."""
    t_first = time.monotonic()
    marks = {"first_line": t_first}
    acc = {}

    depth = {}
    events = {}                 # key: [(start, seconds)] of the outermost calls

    def timed(owner, name, key):
        """Wrap owner.name to add its seconds to acc[key] (outermost calls only: numba's
        refresh calls itself)."""
        inner = getattr(owner, name)

        def wrapper(*a, **kw):
            t0 = time.monotonic()
            depth[key] = depth.get(key, 0) + 1
            try:
                return inner(*a, **kw)
            finally:
                depth[key] -= 1
                if not depth[key]:
                    acc[key] = acc.get(key, 0.0) + time.monotonic() - t0
                    events.setdefault(key, []).append((t0, time.monotonic() - t0))
        setattr(owner, name, wrapper)

    t0 = time.monotonic()
    import rins
    units = (Path(rins.__file__).parent / "config" / "units.py").read_text()
    if "def import_pint(" not in units:
        # a checkout whose command imports pint at its start (rins.cli), dask hidden
        sys.modules.setdefault("dask", None)
        hidden = sys.modules.get("dask") is None
        import pint  # noqa: F401
        if hidden:
            del sys.modules["dask"]
    # else pint is imported only for a unit the unit memo does not hold
    marks["import pint"] = time.monotonic() - t0
    t0 = time.monotonic()
    import rins.config.scenario
    marks["import rins.config (numpy, numba, units)"] = time.monotonic() - t0
    t0 = time.monotonic()
    import rins.dataset
    marks["import rins.dataset (h5py)"] = time.monotonic() - t0
    t0 = time.monotonic()
    import rins.simulation
    marks["import rins.simulation"] = time.monotonic() - t0

    from numba.core import base, caching
    timed(base.BaseContext, "refresh", "refresh")
    inner_load = caching.Cache.load_overload

    def load_overload(self, *a, **kw):
        # a cached kernel loaded, without the target's refresh that numba does first
        t0, r0 = time.monotonic(), acc.get("refresh", 0.0)
        try:
            return inner_load(self, *a, **kw)
        finally:
            own = time.monotonic() - t0 - (acc.get("refresh", 0.0) - r0)
            acc["cache"] = acc.get("cache", 0.0) + own
            events.setdefault("cache", []).append((t0, own))
    caching.Cache.load_overload = load_overload
    timed(rins.config, "load_scenario", "scenario")
    timed(rins.dataset.DatasetWriter, "__enter__", "open")
    timed(rins.dataset.DatasetWriter, "finish", "finish")
    timed(rins.dataset.DatasetWriter, "__exit__", "exit_writer")
    timed(rins.dataset, "encode_chunk", "encode_cpu_wall")
    encode_cpu = [0.0]
    inner_encode = rins.dataset.encode_chunk

    def encode(*a, **kw):
        c0 = time.thread_time()
        try:
            return inner_encode(*a, **kw)
        finally:
            encode_cpu[0] += time.thread_time() - c0
    rins.dataset.encode_chunk = encode
    timings = {}
    inner_simulate = rins.simulation.simulate

    def simulate(*a, **kw):
        t0 = time.monotonic()
        res = inner_simulate(*a, **kw)
        timings.update(res.timing)
        timings["simulate"] = time.monotonic() - t0
        # numba's start within simulate's set-up, and within its full-rate loop (a kernel
        # first called there: the mechanization, in a threaded run's own thread)
        end_setup = t0 + res.timing["setup"]
        for k in ("refresh", "cache"):
            timings[k + "_in_setup"] = sum(d for t, d in events.get(k, []) if t0 <= t < end_setup)
            timings[k + "_in_loop"] = sum(d for t, d in events.get(k, []) if t >= end_setup)
        return res
    rins.simulation.simulate = simulate

    t0 = time.monotonic()
    from rins import cli
    marks["import the command (rins.cli)"] = time.monotonic() - t0
    t0 = time.monotonic()
    status = cli.console(argv)
    marks["command"] = time.monotonic() - t0
    marks["returned"] = time.monotonic()
    Path(report).write_text(json.dumps({"status": status, "marks": marks, "acc": acc,
                                        "timing": timings, "encode_cpu": encode_cpu[0]}))


def measure(scenario, sets, out, tree=ROOT):
    """(wall [s], CPU [s], report) of one child run of ``rins run scenario`` with the rins
    of checkout ``tree`` (this one by default; another first on PYTHONPATH)."""
    env = dict(os.environ)
    if Path(tree).resolve() != ROOT:
        env["PYTHONPATH"] = str(Path(tree).resolve())
    with tempfile.NamedTemporaryFile("r", suffix=".json") as rep:
        # the file, not -m: the child's sys.path[0] is then tools/, and PYTHONPATH's rins
        # comes before the installed one
        cmd = [sys.executable, str(Path(__file__).resolve()), "--child", rep.name, scenario,
               "-o", str(out)]
        for s in sets:
            cmd += ["--set", s]
        t0 = time.monotonic()
        proc = subprocess.Popen(cmd, cwd=tree, env=env, stdout=subprocess.DEVNULL)
        _, status, usage = os.wait4(proc.pid, 0)
        t1 = time.monotonic()
        if os.waitstatus_to_exitcode(status):
            raise SystemExit(f"{' '.join(cmd)} failed")
        report = json.loads(Path(rep.name).read_text())
    report["launch"], report["end"] = t0, t1
    return t1 - t0, usage.ru_utime + usage.ru_stime, report


def stages(wall, report):
    """[(stage, seconds)] of one measured run, adding up to ``wall`` (but for the
    parent's own overhead of starting and reaping the child)."""
    m, acc, tm = report["marks"], report["acc"], report["timing"]
    refresh, loads = tm["refresh_in_setup"], tm["cache_in_setup"]
    in_loop = tm["refresh_in_loop"] + tm["cache_in_loop"]
    # the target loaded before simulate (the command's compile helper loads it first)
    before = acc.get("refresh", 0.0) - refresh - tm["refresh_in_loop"]
    imports = [(k, v) for k, v in m.items() if k.startswith("import")]
    scenario, opened = acc.get("scenario", 0.0), acc.get("open", 0.0)
    finish, closing = acc.get("finish", 0.0), acc.get("exit_writer", 0.0)
    in_sim = (tm["setup"] + tm["full_rate"] + tm["errors"] + tm.get("output", 0.0)
              + tm.get("aiding", 0.0))
    rest = m["command"] - scenario - opened - tm["simulate"] - finish - closing - before
    return [("interpreter start", m["first_line"] - report["launch"])] + imports + [
        ("scenario (load_scenario)", scenario),
        ("output file opened (DatasetWriter)", opened),
        ("numba start-up: target, before simulate", before),
        ("numba start-up: target, in simulate", refresh),
        ("numba start-up: cached kernels loaded", loads),
        ("simulate set-up, the rest", tm["setup"] - refresh - loads),
        ("numba: kernels loaded in the loop", in_loop),
        ("kernels (the full-rate loop, waited for)", tm["full_rate"] - in_loop),
        ("error series (output blocks)", tm["errors"]),
        ("blocks to the writer", tm.get("output", 0.0)),
        ("simulate, the rest (aiding, result)", tm["simulate"] - in_sim),
        ("writer finish (last chunks, threads)", finish),
        ("writer close and rename", closing),
        ("command, the rest (checks, summary)", rest),
        ("exit (after the command returned)", report["end"] - m["returned"]),
    ]


def print_breakdown(runs, labels, indent="   "):
    """The stages of each of ``runs`` [(wall, cpu, report)] in columns headed ``labels``."""
    tables = [stages(w, r) for w, _, r in runs]
    print(f"{indent}{'stage':<44}" + "".join(f"{lab:>12}" for lab in labels))
    for i, (name, _) in enumerate(tables[0]):
        print(f"{indent}{name:<44}" + "".join(f"{t[i][1]:>10.3f} s" for t in tables))
    print(f"{indent}{'sum of the stages':<44}"
          + "".join(f"{sum(s for _, s in t):>10.3f} s" for t in tables))
    print(f"{indent}{'wall, as the parent measured it':<44}" + "".join(f"{w:>10.3f} s" for w, _, _ in runs))
    for key, name in (("navigation", "mechanization's own seconds (its stage)"),
                      ("measurement", "increments + sensors' own seconds")):
        if all(key in r["timing"] for _, _, r in runs):
            print(f"{indent}{name:<44}"
                  + "".join(f"{r['timing'][key]:>10.3f} s" for _, _, r in runs))
    print(f"{indent}{'deflate CPU on the encoder threads':<44}"
          + "".join(f"{r['encode_cpu']:>10.3f} s" for _, _, r in runs))
    print(f"{indent}{'process CPU (user + system)':<44}" + "".join(f"{c:>10.3f} s" for _, c, _ in runs))


def fastest(runs):
    return min(runs, key=lambda r: r[0])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario", nargs="?", default=DEFAULT)
    p.add_argument("--set", action="append", default=[], dest="sets")
    p.add_argument("--repeat", type=int, default=3, help="runs (of each checkout); the "
                                                         "fastest is printed")
    p.add_argument("--baseline", metavar="DIR", help="another checkout (git worktree add DIR "
                   "COMMIT): its runs and this one's alternate, both printed")
    p.add_argument("--child", metavar="REPORT", help=argparse.SUPPRESS)
    p.add_argument("-o", dest="out", help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.child:
        cmd = ["run", a.scenario, "-o", a.out, "--force", "-q"]
        for s in a.sets:
            cmd += ["--set", s]
        _child(a.child, cmd)
        return
    trees = ([Path(a.baseline)] if a.baseline else []) + [ROOT]
    runs = {t: [] for t in trees}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.h5"
        for t in trees:
            measure(a.scenario, a.sets, out, t)           # warm the numba cache
        for _ in range(a.repeat):
            for t in trees:
                runs[t].append(measure(a.scenario, a.sets, out, t))
    print(f"rins run {a.scenario} {' '.join('--set ' + repr(s) for s in a.sets)}, warm cache, "
          f"fastest of {a.repeat}{', alternating' if a.baseline else ''}, load average "
          f"{os.getloadavg()[0]:.1f}")
    for t in trees:
        print(f"   {'this checkout' if t == ROOT else t}: wall "
              + " ".join(f"{w:.2f}" for w, _, _ in runs[t]) + " s")
    print_breakdown([fastest(runs[t]) for t in trees],
                    ["baseline" if t != ROOT else "this" for t in trees])


if __name__ == "__main__":
    main()
