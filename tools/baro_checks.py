"""The baro-aided vertical channel (``navigation.vertical: baro``, docs/motion.md) on the shipped
voyage extended to 24 h with a navigation-grade IMU: the free, fixed and baro channels
side by side. Printed (and written to results/baro-checks.md): the largest height error
after the first hour against 3 x the baro noise plus its bias, and the horizontal error
(final and peak) against the fixed channel's.

    python -m tools.baro_checks [--duration "24 h"] [--seeds 3 4]
"""
import argparse
import os
import time
from pathlib import Path

import numpy as np

from rins.config import load_scenario
from rins.simulation import simulate

ROOT = Path(__file__).resolve().parent.parent
NOISE, BIAS = 0.5, 2.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", default="24 h")
    ap.add_argument("--seeds", type=int, nargs="+", default=[3, 4])
    ap.add_argument("--out", default=str(ROOT / "results" / "baro-checks.md"))
    args = ap.parse_args(argv)
    bound = 3 * NOISE + BIAS
    lines = [f"Shipped voyage (scenarios/ship-dual-axis.yaml) for {args.duration}, imu.preset "
             f"navigation, baro 1 Hz with {NOISE} m noise and {BIAS} m bias; bound on |dh| "
             f"after 1 h: 3 x noise + bias = {bound} m.", "",
             "| seed | channel | max abs(dh) after 1 h [m] | final horizontal [m] | peak "
             "horizontal [m] | final / fixed | peak / fixed | run [s] |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for seed in args.seeds:
        res = {}
        for vertical in ("free", "fixed", "baro"):
            sc = load_scenario(ROOT / "scenarios" / "ship-dual-axis.yaml", [
                f"duration={args.duration}", "imu.preset=navigation",
                f"navigation.vertical={vertical}",
                f"aiding={{baro: {{rate: 1 Hz, noise: {NOISE} m, bias: {BIAS} m}}}}",
                f"seed={seed}"])
            t0 = time.perf_counter()
            e = simulate(sc).error
            res[vertical] = (np.abs(e["dh"][3600:]).max(), e["horizontal"][-1],
                             e["horizontal"].max(), time.perf_counter() - t0)
        for vertical, (dh, fin, peak, sec) in res.items():
            lines.append(f"| {seed} | {vertical} | {dh:.4g} | {fin:.1f} | {peak:.1f} | "
                         f"{fin / res['fixed'][1]:.4f} | {peak / res['fixed'][2]:.4f} | "
                         f"{sec:.1f} |")
    text = "\n".join(["# The baro-aided vertical channel", "", *lines, "",
                      f"Made by `python -m tools.baro_checks --duration '{args.duration}'`.", ""])
    print(text)
    out = Path(args.out)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(text)
    os.replace(tmp, out)


if __name__ == "__main__":
    main()
