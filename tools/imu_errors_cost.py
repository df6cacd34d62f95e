"""What ``/truth/imu_errors`` costs a run: wall time, peak RSS and file size with the true
sensor errors stored and without them (the second pass of the Markov kernel and the
group left out: the run as before the group existed).

    .venv/bin/python -m tools.imu_errors_cost [--repeat 3]

Each case runs in a child process of its own (``--child``), streamed into a dataset as
``rins run`` writes it (warm numba cache, two threads); "without" replaces
``rins.simulation.ImuErrorTruth`` by the bare ``SensorModel.corrupt`` and gives the
writer blocks without biases (the group is then not written). Prints per case the best
wall and CPU time of ``--repeat`` alternating runs, the peak RSS (``resource.getrusage``), the
file sizes and the stored bytes of the group, and checks that every other dataset is the
same bits in both files; then the numpy memory (tracemalloc's peak) of the paper run
at 100 Hz output for 12 and 36 min with and without the group.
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
CASES = [
    ("paper 60 h, 1 Hz, constant biases", "scenarios/paper-3.1-rotating.yaml", []),
    ("paper 60 h, 1 Hz, navigation preset", "scenarios/paper-3.1-rotating.yaml",
     ["imu.preset=navigation"]),
    ("paper 60 h, 10 Hz, navigation preset", "scenarios/paper-3.1-rotating.yaml",
     ["imu.preset=navigation", "output.rate=10 Hz"]),
    ("car 30 min, 100 Hz output, tactical_mems", "scenarios/filter-car.yaml",
     ["output.rate=100 Hz", "output.imu=false"]),
]


def child(mode, scenario, out, sets, traced=False):
    """One run into ``out``; prints {"wall": s, "cpu": s, "rss": bytes} as JSON (cpu: the
    process's user + system time, what a loaded machine moves least); traced: the peak
    of the memory tracemalloc sees (numpy's buffers), "traced" [B], instead."""
    import resource
    import tracemalloc

    import numpy as np

    import rins.simulation as S
    from rins.config import load_scenario
    from rins.dataset import DatasetWriter
    sc = load_scenario(ROOT / scenario, sets)

    class Bare:
        """The sensor stage as without the group: the model alone, no biases."""

        def __init__(self, model, every):
            self.model = model

        def corrupt(self, k, th, dv, mth, mdv, out=None):
            self.model.corrupt(th, dv, mth, mdv)
            return out[:0] if out is not None else np.empty((0, 6))

    if traced:
        tracemalloc.start()
    t0 = time.perf_counter()
    with DatasetWriter(out, sc, force=True, imu=sc.output.imu) as w:
        sink = w.sink
        if mode == "without":
            S.ImuErrorTruth = Bare

            def sink(block):
                w.sink(S.OutputBlock(block.start, block.t, block.truth, block.nav,
                                     block.error))
            # no bias rows: neither the slots' nor the output rows' bias buffers are made
            full_rate = S.FullRate
            S.FullRate = lambda m, rows, threaded, row_width=0: full_rate(m, rows, threaded)
            orig = S._OutputRows.reserve

            def reserve(self, rows_per_chunk):
                self.imu_error_attrs = None
                orig(self, rows_per_chunk)
            S._OutputRows.reserve = reserve
        S.simulate(sc, sink=sink, imu_sink=w.imu_sink if sc.output.imu else None,
                   aiding_sink=w.aiding_sink if sc.aiding is not None else None)
    wall = time.perf_counter() - t0
    use = resource.getrusage(resource.RUSAGE_SELF)
    print(json.dumps({"wall": wall, "cpu": use.ru_utime + use.ru_stime,
                      "rss": use.ru_maxrss * 1024,
                      "traced": tracemalloc.get_traced_memory()[1] if traced else None}))


def _run(mode, scenario, out, sets, traced=False):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-m", "tools.imu_errors_cost",
                        "--traced-child" if traced else "--child", mode,
                        scenario, str(out), *sets], cwd=ROOT, env=env, capture_output=True,
                       text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def _same_other_bits(a, b):
    import h5py
    n = 0
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        for g in ("truth", "nav", "error", "imu"):
            if g not in fb:
                continue
            for k in fb[g]:
                if isinstance(fb[g][k], h5py.Dataset) and fb[g][k].dtype.kind == "f":
                    if fa[g][k][()].tobytes() != fb[g][k][()].tobytes():
                        return False, n
                    n += 1
        stored = sum(fa["truth/imu_errors"][k].id.get_storage_size()
                     for k in ("gyro_bias", "accel_bias"))
    return True, n, stored


def section(repeat=3):
    """Prints the table (``tools.bench`` section 12)."""
    print("\n12. /truth/imu_errors: a run with the true sensor errors stored against one "
          f"without (best of {repeat}, alternating; child processes, warm cache)")
    print(f"   {'case':<42}{'wall with':>10}{'without':>9}{'cost':>8}{'CPU with':>10}"
          f"{'without':>9}{'cost':>8}{'RSS with':>10}{'without':>9}{'file with':>11}"
          f"{'without':>9}{'group':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for label, scenario, sets in CASES:
            a, b = Path(tmp) / "with.h5", Path(tmp) / "without.h5"
            _run("with", scenario, a, sets)                  # warm the cache
            walls = {"with": [], "without": []}
            cpus = {"with": [], "without": []}
            rss = {}
            for _ in range(repeat):
                for mode, out in (("with", a), ("without", b)):
                    r = _run(mode, scenario, out, sets)
                    walls[mode].append(r["wall"])
                    cpus[mode].append(r["cpu"])
                    rss[mode] = max(rss.get(mode, 0), r["rss"])
            same, n, stored = _same_other_bits(a, b)
            w1, w0 = min(walls["with"]), min(walls["without"])
            c1, c0 = min(cpus["with"]), min(cpus["without"])
            mib = 2 ** 20
            print(f"   {label:<42}{w1:>9.2f}s{w0:>8.2f}s{(w1 - w0) / w0:>+8.1%}"
                  f"{c1:>9.2f}s{c0:>8.2f}s{(c1 - c0) / c0:>+8.1%}"
                  f"{rss['with'] / 1e6:>8.0f}MB{rss['without'] / 1e6:>7.0f}MB"
                  f"{a.stat().st_size / mib:>9.2f}Mi{b.stat().st_size / mib:>7.2f}Mi"
                  f"{stored / mib:>6.2f}Mi   other {n} datasets "
                  f"{'the same bits' if same else 'DIFFER'}")


def traced_section():
    """The numpy memory (tracemalloc's peak) of the paper run at 100 Hz output, 12 and 36
    min, with and without the group: the buffers of the biases in flight, and that they
    do not grow with the run."""
    print("   numpy memory at 100 Hz output (tracemalloc peak), paper run:")
    with tempfile.TemporaryDirectory() as tmp:
        for minutes in (12, 36):
            sets = [f"duration={minutes} min", "output.rate=100 Hz"]
            got = {mode: _run(mode, "scenarios/paper-3.1-rotating.yaml", Path(tmp) / "m.h5",
                              sets, traced=True)["traced"] for mode in ("with", "without")}
            print(f"   {minutes:>3} min: with {got['with'] / 1e6:.1f} MB, without "
                  f"{got['without'] / 1e6:.1f} MB")


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in ("--child", "--traced-child"):
        child(argv[1], argv[2], argv[3], argv[4:], traced=argv[0] == "--traced-child")
        return 0
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3)
    section(p.parse_args(argv).repeat)
    traced_section()
    return 0


if __name__ == "__main__":
    sys.exit(main())
