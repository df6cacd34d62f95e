"""The batch section of ``python -m tools.bench``: the batched Monte Carlo kernel
(``rins.montecarlo.simulate_batch``) beside the single-trajectory kernels.

    .venv/bin/python -m tools.bench --skip kernel,e2e,peer,generation,run,dataset,sensors,checks
    .venv/bin/python -m tools.bench_batch            # this section alone

ns per trajectory-step of the full-rate loop (increments, sensor errors, mechanization;
without the output-rate error post-processing), 10 min of the static rotating paper
scenario at 100 Hz, K = 256 trajectories, best of 3; the single-trajectory figure is
``simulate``'s static path on one thread (``timing['full_rate']``).
Targets: below 10 ns without noise and below 20 ns with noise on 2 cores. The section
prints its figures and ratios; docs/performance.md keeps the last output.
A quicker look (2 min, cases and threads to choose): ``python -m tools.batch_quick``.
"""
import os
import time
from pathlib import Path

from rins.config import load_scenario
from rins.montecarlo import simulate_batch
from rins.simulation import simulate

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

CASES = (
    ("no noise (Eq. (10) bias only)", []),
    ("white noise (ARW + VRW)", ["imu.gyro.arw=0.002 deg/sqrt(h)",
                                 "imu.accel.vrw=5 ug/sqrt(Hz)"]),
    ("white noise + Gauss-Markov bias", ["imu.gyro.arw=0.002 deg/sqrt(h)",
                                         "imu.accel.vrw=5 ug/sqrt(Hz)",
                                         "imu.gyro.bias_instability=0.005 deg/h",
                                         "imu.accel.bias_instability=20 ug",
                                         "imu.gyro.bias_model=gauss_markov",
                                         "imu.accel.bias_model=gauss_markov"]),
    ("navigation preset (flicker: 3 GM states)", ["imu.preset=navigation"]),
)


def _best(f, repeats):
    return min(f() for _ in range(repeats))


def section_batch(K=256, minutes=10.0, repeats=3):
    print(f"\n10. batched Monte Carlo kernel (rins.montecarlo.simulate_batch), {minutes:g} min "
          f"static rotating at 100 Hz, K = {K}, best of {repeats}; wall ns per "
          f"trajectory-step of the full-rate loop (load average {os.getloadavg()[0]:.1f})")
    print(f"   {'case':<42}{'single':>8}{'batch 1 thr':>12}{'batch 2 thr':>12}{'speed-up':>10}")
    for label, sets in CASES:
        sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", [f"duration={minutes:g} min",
                                                                    *sets])
        n = sc.n_steps
        simulate_batch(sc, 2, series=False)                     # compile / load the cache
        simulate(sc, threads=1, read_ahead=False)
        single = _best(lambda: simulate(sc, threads=1, read_ahead=False)
                       .timing["full_rate"] / n * 1e9, repeats)
        batch = {th: _best(lambda: simulate_batch(sc, K, threads=th, series=False)
                           .timing["full_rate"] / (n * K) * 1e9, repeats) for th in (1, 2)}
        print(f"   {label:<42}{single:8.1f}{batch[1]:12.1f}{batch[2]:12.1f}"
              f"{single / batch[2]:9.1f}x")
    print("   (targets on 2 cores: below 10 without noise, below 20 with noise; two Python "
          "threads, one per core, each on its own trajectories; a loaded machine inflates "
          "every column)")


if __name__ == "__main__":
    t0 = time.perf_counter()
    section_batch()
    print(f"   ({time.perf_counter() - t0:.0f} s)")
