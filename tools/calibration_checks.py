"""The figures of `rins calibrate` (docs/calibration.md), printed:

1. ten seeds of a navigation-grade IMU with every error the calibration estimates (biases,
   scale factors, 9 + 9 misalignments, asymmetries, g-sensitivity, quadratic term, inner
   lever arms), turn-on biases and the preset's noise, on calibration_19 for 1 h at
   100 Hz: the share of (parameter, seed) pairs of the observable parameters (sigma /
   prior below 0.5) with |estimate - truth| / sigma within 3, and the gyro-bias sigma;
2. the same IMU navigating 24 h at rest (level, no table, 20 Hz) with and without
   navigation.compensation: CAL.yaml, the ratios of the peak horizontal velocity and
   position errors, per seed;
3. the gyro-bias sigma of seed 1's run from the covariance alone, with and without the
   preset's bias instability, 21 and 48 parameters;
4. speed: `rins calibrate` of one 1 h run at 100 Hz (21 parameters and all 48), wall
   time and peak RSS of the process.

    python -m tools.calibration_checks [--seeds 10] [--folder /tmp/rins-cal]
                                       [--skip seeds,nav,sigma,speed]
"""
import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

# a navigation-grade IMU before its calibration: the preset's noise, bias instability and
# turn-on biases, with deterministic errors of an uncalibrated unit
IMU = {
    "preset": "navigation",
    "gyro": {"bias": ["0.05 deg/h", "-0.08 deg/h", "0.06 deg/h"],
             "scale_factor": ["50 ppm", "-80 ppm", "60 ppm"],
             "misalignment": ["30 arcsec", "-20 arcsec", "25 arcsec", "-35 arcsec", "15 arcsec",
                              "20 arcsec"],
             "scale_factor_asymmetry": ["5 ppm", "-8 ppm", "4 ppm"],
             "g_sensitivity": ["0.005 deg/h/g", "-0.004 deg/h/g", "0.006 deg/h/g"]},
    "accel": {"bias": ["200 ug", "-300 ug", "150 ug"],
              "scale_factor": ["80 ppm", "-100 ppm", "120 ppm"],
              "misalignment": ["20 arcsec", "-25 arcsec", "30 arcsec", "15 arcsec", "-20 arcsec",
                               "25 arcsec"],
              "scale_factor_asymmetry": ["20 ppm", "-15 ppm", "25 ppm"],
              "quadratic": ["30 ug/g^2", "-20 ug/g^2", "40 ug/g^2"],
              "inner_lever_arm": [["2 cm", "1 cm", "0 cm"], ["0.5 cm", "-1.5 cm", "0 cm"],
                                  ["0 cm", "1 cm", "3 cm"]]},
}


def scenario(name, seed, **over):
    sc = {"name": name, "duration": "1 h", "imu_rate": "100 Hz",
          "site": {"latitude": "34 deg", "longitude": "108 deg"},
          "attitude": {"heading": "91 deg", "pitch": "1 deg", "roll": "-91 deg"},
          "turntable": {"scheme": "calibration_19", "axis": "y", "inner_axis": "z",
                        "dwell": "20 s"},
          "imu": IMU, "output": {"rate": "1 Hz", "imu": True}, "seed": seed}
    sc.update(over)
    return yaml.safe_dump(sc, sort_keys=False)


def rins(*args):
    r = subprocess.run([sys.executable, "-m", "rins.cli", *map(str, args)],
                       capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"rins {' '.join(map(str, args))}: {r.stderr.strip()}")
    return r.stdout


def peak_errors(path):
    from rins import read_dataset
    d = read_dataset(path, groups=["error"])["error"]
    v = np.hypot(d["dv"][:, 0], d["dv"][:, 1])
    return float(v.max()), float(np.max(d["horizontal"]))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--folder", default="/tmp/rins-cal")
    ap.add_argument("--skip", default="", help="comma-separated: seeds, nav, sigma, speed")
    args = ap.parse_args(argv)
    skip = set(args.skip.split(","))
    d = Path(args.folder)
    d.mkdir(parents=True, exist_ok=True)
    from rins import calibration as C
    if "seeds" not in skip or "nav" not in skip:
        pairs, inside, gb_sigma, ratios = 0, 0, [], []
        for seed in range(1, args.seeds + 1):
            sc = d / f"cal{seed}.yaml"
            sc.write_text(scenario("cal", seed))
            h5 = d / f"cal{seed}.h5"
            if not h5.exists():
                rins("run", sc, "-o", h5, "-q", "--force")
            cal_yaml = d / f"cal{seed}-cal.yaml"
            groups = C.parse_states(["all"])
            rec = C.read_record(h5, groups)
            truth = C.truth_values(rec.imu, rec.dt, rec.scenario.seed, groups)
            cal = C.calibrate(rec, groups, truth=truth)
            cal_yaml.write_text(C.cal_yaml(cal, h5.name))
            obs = cal.ratio < C.OBSERVABLE_RATIO
            z = np.array([r["z"] for r in cal.rows()])
            pairs += int(obs.sum())
            inside += int((np.abs(z[obs]) <= 3.0).sum())
            worst = np.argmax(np.abs(z) * obs)
            gb = [r["sigma"] for r in cal.rows() if r["name"].startswith("gyro.bias.")]
            gb_sigma.append(gb)
            print(f"seed {seed}: {int(obs.sum())} observable of {len(z)}, "
                  f"{int((np.abs(z[obs]) <= 3).sum())} within 3 sigma, worst "
                  f"{cal.names[worst]} {z[worst]:+.2f}; gyro-bias sigma "
                  f"{', '.join(f'{s:.4f}' for s in gb)} deg/h", flush=True)
            if "nav" not in skip:
                peaks = {}
                for kind in ("unc", "comp"):
                    nav = {"name": "nav", "duration": "24 h", "imu_rate": "20 Hz",
                           "site": {"latitude": "34 deg", "longitude": "108 deg"},
                           "turntable": {"scheme": "none"}, "imu": IMU,
                           "output": {"rate": "0.1 Hz"}, "seed": seed}
                    if kind == "comp":
                        nav["navigation"] = {"compensation": str(cal_yaml)}
                    f = d / f"nav{seed}-{kind}.yaml"
                    f.write_text(yaml.safe_dump(nav, sort_keys=False))
                    out = d / f"nav{seed}-{kind}.h5"
                    rins("run", f, "-o", out, "-q", "--force")
                    peaks[kind] = peak_errors(out)
                rv = peaks["comp"][0] / peaks["unc"][0]
                rp = peaks["comp"][1] / peaks["unc"][1]
                ratios.append((rv, rp))
                print(f"  24 h at rest: peak velocity {peaks['unc'][0]:.3g} -> "
                      f"{peaks['comp'][0]:.3g} m/s (ratio {rv:.3f}), peak position "
                      f"{peaks['unc'][1]:.4g} -> {peaks['comp'][1]:.4g} m (ratio {rp:.3f})",
                      flush=True)
        print(f"observable (parameter, seed) pairs within 3 sigma: {inside} of {pairs} "
              f"({100.0 * inside / max(pairs, 1):.1f} %)")
        gb = np.array(gb_sigma)
        print(f"gyro-bias sigma over the seeds: mean {gb.mean():.4f} deg/h (x, y, z "
              f"{', '.join(f'{v:.4f}' for v in gb.mean(axis=0))}); published: 0.004 deg/h "
              "for 0.01 deg/h sensors")
        if ratios:
            r = np.array(ratios)
            print(f"24 h compensated / uncompensated: peak velocity ratio median "
                  f"{np.median(r[:, 0]):.3f} (range {r[:, 0].min():.3f}-{r[:, 0].max():.3f}), "
                  f"peak position ratio median {np.median(r[:, 1]):.3f} (range "
                  f"{r[:, 1].min():.3f}-{r[:, 1].max():.3f})")
    if "sigma" not in skip:
        # the gyro-bias sigma of run 1's sequence from the covariance alone, with and
        # without the preset's bias instability in the estimator's (and so the run's) model
        import dataclasses
        rec = C.read_record(d / "cal1.h5")
        z3 = np.zeros(3)
        for label, ga, aa in (("the preset's bias instability", None, None),
                              ("no accelerometer bias instability", None, z3),
                              ("no gyro bias instability", z3, None),
                              ("no bias instability", z3, z3)):
            imu = rec.imu
            g = imu.gyro if ga is None else dataclasses.replace(imu.gyro, bias_instability=ga)
            a = imu.accel if aa is None else dataclasses.replace(imu.accel, bias_instability=aa)
            r2 = dataclasses.replace(rec, imu=dataclasses.replace(imu, gyro=g, accel=a))
            for groups in (C.BASE_STATES, C.parse_states(["all"])):
                cal = C.calibrate(r2, groups, observability_only=True)
                sg = [cal.sigma[cal.names.index(f"gyro.bias.{x}")] /
                      cal.scale[cal.names.index(f"gyro.bias.{x}")] for x in "xyz"]
                print(f"gyro-bias sigma, {len(cal.names)} parameters, {label}: "
                      f"{', '.join(f'{v:.4f}' for v in sg)} deg/h", flush=True)
    if "speed" not in skip:
        h5 = d / "cal1.h5"
        if not h5.exists():
            (d / "cal1.yaml").write_text(scenario("cal", 1))
            rins("run", d / "cal1.yaml", "-o", h5, "-q", "--force")
        for states in ("", "all"):
            # peak RSS of the command's own process (its getrusage at exit)
            code = ("import resource, sys; from rins.cli import main; "
                    f"s = main({[str(x) for x in ['calibrate', h5, '-o', d / 'speed-cal.yaml', '--force', '-q'] + (['--states', states] if states else [])]!r}); "
                    "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss); sys.exit(s)")
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
            wall = time.perf_counter() - t0
            if r.returncode:
                raise SystemExit(r.stderr)
            rss = int(r.stdout.split()[-1])
            print(f"rins calibrate of a 1 h run at 100 Hz ({states or 'default'} states): "
                  f"{wall:.1f} s wall (interpreter start included), peak RSS {rss / 1024:.0f} "
                  f"MiB (load {os.getloadavg()[0]:.1f})")

if __name__ == "__main__":
    main()
