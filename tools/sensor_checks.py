"""The figures of the stochastic IMU model (docs/sensors.md), printed.

    .venv/bin/python -m tools.sensor_checks [--skip allan,turn_on,rate_terms,rotation]

1. allan: Allan fits of simulated stationary output (``rins.sensors.allan``), each term
   alone and all together, tactical and navigation grade, at 100 Hz and 400 Hz: the
   fitted ARW/VRW (the white line at tau = 1 s), bias instability (the fitted floor
   / 0.664), random walk (its +1/2 line) and LSB (its -1 line) against the asked values.
   Quantization "alone" carries a white dither of half an LSB per sample: on a constant
   input without noise the quantizer's residual is a deterministic sawtooth, not noise.
2. turn_on: 200 seeds, sample standard deviation of the drawn turn-on bias per axis.
3. rate_terms: g-sensitivity and scale-factor asymmetry on a continuous 6 deg/s table,
   constant latitude and heading errors fitted to the simulation against the linear
   theory of the equivalent bias; reversing keeps the asymmetry term.
4. rotation: a navigation-grade IMU with bias instability on a continuous 6 deg/s table
   and without rotation, latitude and heading error spread over 50 seeds at 24 h beside
   the linear covariance of the same model (``rins.theory.stochastic``).
"""
import argparse
import time

import numpy as np

import rins
from rins.constants import ARCSEC_RAD, DEG_H_RAD_S
from rins.sensors import SensorModel, allan

BASE = """
name: sensor-check
duration: 1 h
imu_rate: {rate} Hz
earth: {{model: spherical, radius: 6378137 m, gravity: 9.80665 m/s^2}}
site: {{latitude: 30 deg, longitude: 108 deg, height: 0 m}}
seed: 7
"""

# grade -> per sensor: (white, bias instability, correlation time, random walk, LSB)
GRADES = {
    "tactical": {"gyro": ("0.26 deg/sqrt(h)", "5.1 deg/h", "300 s", "30 deg/h/sqrt(h)",
                          "7e-6 rad"),
                 "accel": ("0.029 m/s/sqrt(h)", "100 ug", "300 s", "300 ug/sqrt(h)",
                           "4.8e-5 m/s")},
    "navigation": {"gyro": ("0.002 deg/sqrt(h)", "0.005 deg/h", "4 h", "0.003 deg/h/sqrt(h)",
                            "5.8e-8 rad"),
                   "accel": ("5 ug/sqrt(Hz)", "20 ug", "1 h", "20 ug/sqrt(h)", "4.9e-6 m/s")},
}
KEYS = {"gyro": ("arw", "rrw"), "accel": ("vrw", "rw")}
# The LSBs are at most twice the white noise per sample at 400 Hz: a coarser quantizer on
# a quiet signal leaves a correlated residual (a sawtooth riding on the bias drift), which
# is not the quantization noise of IEEE Std 952 and not what an IMU's LSB does.
# Each term of "all" dominates a stretch of the curve: the flat floor (up to 2 T) between
# the white line and the random walk's, which crosses it later.
# Navigation grade: its white noise hides the floor until ~20 min, so the random walk is
# resolved beside the floor only from ~1000 h at rest (100 h: 20-40 %).
# record length [h] per case and grade
HOURS = {"white": (2, 2), "bias": (30, 60), "rw": (10, 10), "quant": (0.5, 0.5),
         "all": (60, 1000)}


def _imu(grade, case, rate):
    lines = []
    for s in ("gyro", "accel"):
        white, B, T, K, q = GRADES[grade][s]
        w = {"gyro": "arw", "accel": "vrw"}[s]
        kv = {}
        if case in ("white", "all"):
            kv[w] = white
        if case in ("bias", "all"):
            kv.update(bias_instability=B, bias_correlation_time=T)
        if case in ("rw", "all"):
            kv["bias_random_walk"] = K
        if case in ("quant", "all"):
            kv["quantization"] = q
        if case == "quant":                     # dither: half an LSB per sample
            val = q.split()[0]
            d = 0.5 * float(val) * np.sqrt(rate)    # per-sample sigma q/2 -> density
            kv[w] = f"{d} rad/sqrt(s)" if s == "gyro" else f"{d} m/s/sqrt(s)"
        lines.append(f"  {s}: {{{', '.join(f'{k}: {v}' for k, v in kv.items())}}}")
    return "imu:\n" + "\n".join(lines) + "\n"


def section_allan(cases=("white", "bias", "rw", "quant", "all"), grades=tuple(GRADES)):
    print("\n1. Allan fits of stationary output (fitted / asked - 1; limits 3 % ARW, "
          "10 % floor, RRW, LSB)")
    print(f"   {'grade':<11}{'rate':>6} {'case':<6} {'hours':>5}  " +
          "  ".join(f"{a:>28}" for a in ("gyro x,y,z", "accel x,y,z")))
    worst = {}
    for grade in grades:
        for rate in (100, 400):
            for case in cases:
                hours = HOURS[case][0 if grade == "tactical" else 1]
                sc = rins.parse_scenario(BASE.format(rate=rate) + _imu(grade, case, rate))
                t0 = time.perf_counter()
                res = allan.allan(sc, hours * 3600.0)
                fits = allan.fit(res)
                terms = {"white": ["white"], "bias": ["bias"], "rw": ["rw"], "quant": ["q"],
                         "all": ["white", "bias", "rw", "q"]}[case]
                cells = []
                for s in (0, 1):
                    parts = []
                    for t in terms:
                        errs = [fits[a]["bias_fit" if t == "bias" else t]
                                / res["requested"][a][t] - 1 for a in range(3 * s, 3 * s + 3)]
                        e = max(errs, key=abs)
                        worst[t] = max(worst.get(t, 0.0), abs(e))
                        parts.append(f"{t}{e:+.1%}")
                    cells.append(" ".join(parts))
                print(f"   {grade:<11}{rate:>4}Hz {case:<6} {hours:>5g}  "
                      + "  ".join(f"{c:>28}" for c in cells)
                      + f"   ({time.perf_counter() - t0:.0f} s)")
    print("   worst |fitted/asked - 1| over axes, grades, rates and cases: "
          + ", ".join(f"{t} {v:.1%}" for t, v in worst.items()))


def section_turn_on(seeds=200):
    sc = rins.parse_scenario(BASE.format(rate=100) + "imu:\n  gyro: {turn_on_bias: "
                             "[0.01 deg/h, 0.02 deg/h, 0.05 deg/h]}\n"
                             "  accel: {turn_on_bias: 50 ug}\n")
    g = np.array([SensorModel(sc.imu, sc.dt, s).turn_on["gyro"] for s in range(seeds)])
    a = np.array([SensorModel(sc.imu, sc.dt, s).turn_on["accel"] for s in range(seeds)])
    again = SensorModel(sc.imu, sc.dt, 5).turn_on["gyro"]
    print(f"\n2. turn-on bias over {seeds} seeds: sample std / asked 1-sigma - 1 (limit 10 %)")
    print("   gyro  " + "  ".join(f"{x:+.1%}" for x in g.std(axis=0, ddof=1)
                                  / (np.array([0.01, 0.02, 0.05]) * DEG_H_RAD_S) - 1))
    print("   accel " + "  ".join(f"{x:+.1%}" for x in a.std(axis=0, ddof=1)
                                  / (50e-6 * 9.80665) - 1))
    print(f"   seed 5 drawn twice: identical = {np.array_equal(again, g[5])}")


RATE_SC = BASE + """
turntable: {{scheme: {scheme}, rate: 6 deg/s}}
imu:
  gyro: {{{gyro}}}
navigation: {{vertical: fixed}}
output: {{rate: 0.1 Hz}}
"""


def _constants(sc):
    """Fitted constant dL and heading error [arcsec] of a run, and the theory's for the
    given equivalent s-frame gyro bias."""
    from rins import validate
    res = rins.simulate(sc)
    lat, R, g = sc.site.latitude, sc.earth.radius, sc.earth.gravity
    freqs = validate.fit_frequencies(lat, R, g, sc.turntable.rate)
    dL = validate.fit_terms(res.t, res.error["dlat"], freqs)[0]
    dpsi = validate.fit_terms(res.t, res.error["euler"][:, 0], freqs)[0]
    return dL / ARCSEC_RAD, dpsi / ARCSEC_RAD


def _theory(sc, eps_s):
    from rins.theory.predict import predict_static
    d = predict_static(sc.site.latitude, sc.earth.radius, sc.earth.gravity, 0.0, 0.0, 0.0,
                       sc.turntable.rate, eps_s=eps_s)
    return d["dL"] / ARCSEC_RAD, d["heading_error"] / ARCSEC_RAD


def section_rate_terms():
    print("\n3. rate-dependent terms, continuous 6 deg/s, 30 h at 10 Hz: constant dL and "
          "heading error [arcsec], simulation vs linear theory of the equivalent bias")
    from rins.earth import OMEGA_IE
    lat = np.radians(30.0)
    from rins.truth.turntable import from_config
    G = "[[0.01 deg/h/g, 0 deg/h/g, 0.01 deg/h/g], [0 deg/h/g, 0.01 deg/h/g, -0.01 deg/h/g], " \
        "[0 deg/h/g, 0 deg/h/g, 0.005 deg/h/g]]"
    cases = [("g_sensitivity diagonal", "continuous",
              "g_sensitivity: [0.01 deg/h/g, 0.01 deg/h/g, 0.005 deg/h/g]"),
             ("g_sensitivity 3x3", "continuous", f"g_sensitivity: {G}"),
             ("asymmetry z 0.2 ppm", "continuous", "scale_factor_asymmetry: [0 ppm, 0 ppm, 0.2 ppm]"),
             ("asymmetry z 0.2 ppm", "reversing", "scale_factor_asymmetry: [0 ppm, 0 ppm, 0.2 ppm]"),
             ("scale factor z 0.2 ppm", "continuous", "scale_factor: [0 ppm, 0 ppm, 0.2 ppm]"),
             ("scale factor z 0.2 ppm", "reversing", "scale_factor: [0 ppm, 0 ppm, 0.2 ppm]")]
    print("   equivalent z bias: g-sensitivity G f^s, asymmetry (A/2) mean|omega_z| over the "
          "table's period; a symmetric scale factor reversed cancels")
    print(f"   {'term':<24}{'table':<11}{'dL sim':>9}{'theory':>9}{'diff':>8}"
          f"{'heading sim':>13}{'theory':>9}")
    for name, scheme, gyro in cases:
        text = RATE_SC.format(rate=10, scheme=scheme, gyro=gyro).replace("1 h", "30 h", 1)
        sc = rins.parse_scenario(text)
        sim = _constants(sc)
        scheme_obj = from_config(sc.turntable.config()).scheme
        period = scheme_obj.modulation_period
        t = np.linspace(0.0, period, 200001)[:-1]
        w_z = np.asarray(scheme_obj.rates(t))[0] + OMEGA_IE * np.sin(lat)
        if name.startswith("g_"):
            eps = sc.imu.gyro.g_sensitivity @ np.array([0.0, 0.0, 9.80665])
        elif name.startswith("asym"):
            eps = np.array([0.0, 0.0, 0.5 * 0.2e-6 * np.abs(w_z).mean()])
        else:
            eps = np.array([0.0, 0.0, 0.2e-6 * w_z.mean()])
        th = _theory(sc, eps)
        d1 = f"{sim[0] / th[0] - 1:>8.2%}" if abs(th[0]) > 0.05 else f"{'':>8}"
        print(f"   {name:<24}{scheme:<11}{sim[0]:>9.3f}{th[0]:>9.3f}{d1}"
              f"{sim[1]:>13.4f}{th[1]:>9.4f}")


ROT_SC = """
name: rotation-mc
duration: 24 h
imu_rate: 10 Hz
earth: {{model: spherical, radius: 6378137 m, gravity: 9.80665 m/s^2}}
site: {{latitude: 30 deg, longitude: 108 deg, height: 0 m}}
turntable: {{scheme: {scheme}, rate: 6 deg/s}}
imu: {{preset: navigation, gyro: {{arw: 0 deg/sqrt(h), turn_on_bias: 0 deg/h,
                                   bias_correlation_time: 1 h, bias_model: flicker}},
       accel: {{vrw: 0 ug/sqrt(Hz), turn_on_bias: 0 ug, bias_correlation_time: 1 h,
               bias_model: flicker}}}}
output: {{rate: 0.1 Hz}}
"""


def section_rotation(seeds=50, more=200):
    """Latitude and heading error spread at 24 h over seeds, rotating vs not, beside the
    linear covariance of the same model (rins.theory.stochastic); the first ``seeds`` runs
    are the acceptance figure, all ``more`` show where it converges."""
    from rins.theory.stochastic import covariance_for_scenario
    print("\n4. rotation under stochastic bias: navigation preset, bias instability only "
          "(flicker, 0.005 deg/h, 20 ug, T = 1 h), 24 h at 10 Hz; std at 24 h [arcsec]")
    print(f"   {'table':<20}{'seeds':>6}{'dL MC':>9}{'linear':>9}{'MC/lin':>8}{'heading MC':>12}"
          f"{'linear':>9}{'MC/lin':>8}  std error of the std")
    for scheme, label in (("continuous", "continuous 6 deg/s"), ("none", "no rotation")):
        sc = rins.parse_scenario(ROT_SC.format(scheme=scheme))
        t0 = time.perf_counter()
        dl, hd = [], []
        for seed in range(more):
            res = rins.simulate(rins.with_overrides(sc, [f"seed={seed}"]), threads=1,
                                read_ahead=False)
            dl.append(res.error["dlat"][-1])
            hd.append(res.error["euler"][-1, 0])
        cov = covariance_for_scenario(sc, np.array([0.0, sc.duration]))
        lin = cov["dL"][-1] / ARCSEC_RAD, cov["heading"][-1] / ARCSEC_RAD
        for n in (seeds, more):
            mc = np.std(dl[:n], ddof=1) / ARCSEC_RAD, np.std(hd[:n], ddof=1) / ARCSEC_RAD
            print(f"   {label:<20}{n:>6}{mc[0]:>9.2f}{lin[0]:>9.2f}{mc[0] / lin[0]:>8.3f}"
                  f"{mc[1]:>12.2f}{lin[1]:>9.2f}{mc[1] / lin[1]:>8.3f}  "
                  f"{1 / np.sqrt(2 * (n - 1)):.0%}")
        print(f"   ({time.perf_counter() - t0:.0f} s)")


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m tools.sensor_checks")
    p.add_argument("--skip", default="", help="comma list of: allan, turn_on, rate_terms, "
                                              "rotation")
    skip = set(p.parse_args(argv).skip.split(","))
    if "turn_on" not in skip:
        section_turn_on()
    if "rate_terms" not in skip:
        section_rate_terms()
    if "rotation" not in skip:
        section_rotation()
    if "allan" not in skip:
        section_allan()


if __name__ == "__main__":
    main()
