"""The manoeuvre segments' figures (docs/motion.md), read from written datasets.

    .venv/bin/python -m tools.manoeuvres

Prints (1) the roll in /truth/euler of a car at 20 m/s in a 90 deg turn at 10 deg/s,
flat and coordinated, beside atan(v omega / g); (2) from scenarios/car-manoeuvres.yaml:
the pitch and roll after its attitude segment against the commanded 2 deg and -3 deg,
the heading and height changes of its turn with a climb against 270 deg and 8 m, and the
error-free navigation's peak errors; (3) a turn's length and the breakpoints of its join
with the trajectory's transition (2 s) and its own (0.5 s). Every run is written to a
temporary HDF5 file and read back, as a user would see it.
"""
import math
import tempfile
from pathlib import Path

import h5py
import numpy as np

from rins import earth, load_scenario, parse_scenario, simulate, write_dataset
from rins.constants import ARCSEC_RAD as ARCSEC, DEG_RAD as DEG
from rins.simulation import build_truth

ROOT = Path(__file__).resolve().parents[1]
CAR = ROOT / "scenarios/car-manoeuvres.yaml"

TURN = """
name: car-turn
duration: 20 s
output: {rate: 10 Hz}
trajectory:
  speed: 20 m/s
  segments:
    - {type: cruise, duration: 2 s}
    - {type: turn, angle: 90 deg, rate: 10 deg/s, bank: BANK}
    - {type: cruise, duration: 5 s}
navigation: {vertical: free}
"""


def _truth(sc, folder, tag=""):
    """(t, /truth group as a dict, /error group as a dict) of a run written to disk."""
    path = Path(folder) / f"{sc.name}{tag}.h5"
    write_dataset(path, simulate(sc))
    with h5py.File(path, "r") as f:
        return (f["truth/t"][()], {k: f["truth"][k][()] for k in f["truth"]
                                    if isinstance(f["truth"][k], h5py.Dataset)},
                {k: f["error"][k][()] for k in f["error"]})


def main():
    with tempfile.TemporaryDirectory() as tmp:
        print("1. car, 20 m/s, 90 deg turn at 10 deg/s: roll in /truth/euler [deg]")
        g = earth.gravity(earth.wgs84(), math.sin(30 * DEG), 0.0)
        for bank in ("flat", "coordinated"):
            _, tr, _ = _truth(parse_scenario(TURN.replace("BANK", bank)), tmp, bank)
            roll = tr["euler"][:, 2] / DEG
            print(f"  {bank:<12} max |roll| {np.abs(roll).max():.6g}   "
                  f"(atan(v omega / g) = {math.atan(20 * 10 * DEG / g) / DEG:.6g})")

        sc = load_scenario(CAR)
        t, tr, er = _truth(sc, tmp)
        segs = build_truth(sc)[0].vehicle.segments
        at = lambda x: int(np.searchsorted(t, x))
        i = at(segs[5]["t1"] + 10.0)
        print("2. scenarios/car-manoeuvres.yaml")
        print(f"  after the attitude segment (t = {t[i]:g} s): pitch "
              f"{tr['euler'][i, 1] / DEG:.15g} deg, roll {tr['euler'][i, 2] / DEG:.15g} deg "
              f"(commanded 2, -3)")
        a, b = at(math.floor(segs[10]["t0"])), at(math.ceil(segs[10]["t1"]))
        dpsi = ((tr["euler"][b, 0] - tr["euler"][a, 0]) / DEG) % 360.0
        print(f"  turn with climb (t = {t[a]:g} .. {t[b]:g} s): heading change {dpsi:.12g} "
              f"deg, height change {tr['h'][b] - tr['h'][a]:.12g} m (commanded 270, 8)")
        print(f"  max |roll| over the drive {np.abs(tr['euler'][:, 2]).max() / DEG:.12g} deg "
              f"(flat turns: only the attitude segment's -3)")
        print(f"  error-free navigation, peak: horizontal {er['horizontal'].max():.3g} m, "
              f"attitude {np.abs(er['phi']).max() / ARCSEC:.3g} arcsec, "
              f"height {np.abs(er['dh']).max():.3g} m")

    print("3. a 90 deg turn at 10 deg/s: length and ramp breakpoints")
    for tau in (None, "0.5 s"):
        seg = "{type: turn, angle: 90 deg, rate: 10 deg/s" + (f", transition: {tau}}}" if tau
                                                               else "}")
        sc = parse_scenario(f"name: t\nduration: 20 s\ntrajectory: {{speed: 10 m/s, "
                            f"segments: [{seg}]}}\nnavigation: {{vertical: free}}\n")
        v = build_truth(sc)[0].vehicle
        s = v.segments[0]
        print(f"  transition {tau or '2 s (trajectory)':<18} lasts {s['t1'] - s['t0']:.6g} s, "
              f"breakpoints {', '.join(f'{x:.6g}' for x in v.breakpoints)} s")


if __name__ == "__main__":
    main()
