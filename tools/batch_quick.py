"""Quick timing of the batched kernel (rins.montecarlo.simulate_batch): ns per
trajectory-step of the full-rate loop, best of R, for the cases of tools.bench_batch.

    .venv/bin/python -m tools.batch_quick [--minutes M] [--K K] [--repeats R] [--threads 1,2]
                                          [--cases 0,1,2,3] [--compile]

--compile: the seconds of the first call (run it with an empty NUMBA_CACHE_DIR).
"""
import argparse
import os
import time

from rins.config import load_scenario
from rins.montecarlo import simulate_batch
from tools.bench_batch import CASES, SCENARIOS


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=2.0)
    ap.add_argument("--K", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--cases", default="0,1,2,3")
    ap.add_argument("--compile", action="store_true")
    a = ap.parse_args()
    if a.compile:
        sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", ["duration=1 s", *CASES[2][1]])
        t0 = time.perf_counter()
        simulate_batch(sc, 2, series=False)
        print(f"first call {time.perf_counter() - t0:.2f} s")
        return
    print(f"load average {os.getloadavg()[0]:.2f}, K={a.K}, {a.minutes} min, best of {a.repeats}")
    for ci in map(int, a.cases.split(",")):
        label, sets = CASES[ci]
        sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", [f"duration={a.minutes:g} min",
                                                                    *sets])
        n = sc.n_steps
        simulate_batch(sc, 2, series=False)
        res = []
        for th in map(int, a.threads.split(",")):
            best = min(simulate_batch(sc, a.K, threads=th, series=False).timing["full_rate"]
                       / (n * a.K) * 1e9 for _ in range(a.repeats))
            res.append(f"{th} thr {best:6.2f}")
        print(f"  {label:<42} " + "  ".join(res))
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
