"""Allan analysis (``rins allan``): the overlapping Allan deviation per channel of a
scenario's IMU at rest, of a rins dataset's /imu or of a recorded IMU stream, its
confidence intervals and the fitted terms with their uncertainties (docs/sensors.md).

* sources, each giving one channel at a time as (n,) increments [rad, m/s per sample]:
  ``scenario_source(sc, duration)`` (the scenario's IMU at rest at its site and
  attitude, table held at its start angle, through ``SensorModel``, every term; the
  errors measured - true are written channel by channel to a temporary folder while
  they are made, so that memory holds one channel), ``dataset_source(path, channel)``
  (/imu/dtheta, /imu/dv: ``measured``; ``true``: /imu/dtheta_true, /imu/dv_true;
  ``error``: measured - true; read per channel from the HDF5 file) and
  ``record_source(rec)`` (a ``rins.io.imu_record.ImuRecord``).
* ``analyse(src)``: every averaging factor m of a log grid (~10 a decade, 1 to N / 4 of
  the N = n + 1 phase points) on the whole record, no subsampling: the phase and the
  sums of squared second differences are the kernels of ``rins.core.allan`` (O(N) per
  m), sigma^2(m h) = sum (x_{k+2m} - 2 x_{k+m} + x_k)^2 / (2 (m h)^2 (N - 2m)) (IEEE Std
  1139, the estimator of allantools' ``oadev``).
* ``fit(result)``: weighted non-negative least squares of the Allan variance on the
  terms' shapes (``rins.sensors.processes``): quantization 3 Q^2 / tau^2, white N^2 / tau,
  the bias-instability model at the asked correlation time (a flat floor 0.664^2 B^2 when
  none is asked), random walk K^2 tau / 3 and, for a record (nothing asked), a rate ramp
  R^2 tau^2 / 2. Each point's noise type is the local slope of the fitted curve
  (alpha = -mu - 1 for sigma^2 ~ tau^mu: white PM 2 (quantization), white FM 0, flicker
  FM -1, random-walk FM -2); its equivalent degrees of freedom Greenhall's
  (``allantools.edf_greenhall``, overlapping, d = 2) and its interval the chi-square one
  (``allantools.confidence_interval``, 68.3 %). The weights are 1 / the variance of each
  point, 2 sigma^4 / edf, with the fitted model's sigma (three passes). The uncertainty
  of each term: the fit's covariance with those variances, times the grid's points in a
  factor 4 of tau (neighbouring overlapping estimates share most of their data; counted
  as one independent point in a factor 4), propagated to the term (sd(c) / (2 sqrt(c)) of a
  variance coefficient c; a term fitted to zero gets sqrt(sd(c)), the value one
  standard deviation allows).
* the datasheet reading: the curve's minimum / 0.664 (IEEE Std 952), with the interval of
  that point.

One module of ~550 lines on purpose: the sources, the estimator, the fit, the report's
keys and the figure's lines are one analysis, changed together (the report and figure
read the fit's fields).
"""
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
from scipy.optimize import nnls

from ..constants import DEG_H_RAD_S, G0_M_S2
from ..exceptions import ScenarioError
from .processes import (ALLAN_FLOOR, avar_bias_instability, avar_quantization,
                        avar_random_walk, avar_rate_ramp, avar_white)

AXES = ("gyro x", "gyro y", "gyro z", "accel x", "accel y", "accel z")
# printing units: (factor from SI, unit) per term and sensor
UNITS = {
    "gyro": {"white": (math.radians(1) / 60, "deg/sqrt(h)"), "bias": (DEG_H_RAD_S, "deg/h"),
             "rw": (DEG_H_RAD_S / 60, "deg/h/sqrt(h)"), "q": (1.0, "rad"),
             "ramp": (DEG_H_RAD_S / 3600, "deg/h/h")},
    "accel": {"white": (1 / 60, "m/s/sqrt(h)"), "bias": (1e-6 * G0_M_S2, "ug"),
              "rw": (1e-6 * G0_M_S2 / 60, "ug/sqrt(h)"), "q": (1.0, "m/s"),
              "ramp": (1e-6 * G0_M_S2 / 3600, "ug/h")},
}
CHANNELS = ("measured", "true", "error")


class InputError(ScenarioError):
    """The input of ``rins allan`` (a file or folder) cannot be analysed: one line,
    ``input 'PATH': expected ...``."""

    def __init__(self, path, expected):
        super().__init__("INPUT", str(path), expected)

    def __str__(self):
        return f"input '{self.value}': expected {self.expected}"
CONFIDENCE = 0.6826894921370859     # one standard deviation of a normal: erf(1 / sqrt(2))
MIN_SAMPLES = 1000
READ_BLOCK = 1 << 20        # rows of the true increments subtracted at a time (--channel error)
PER_DECADE = 10
TERMS = ("q", "white", "bias", "rw", "ramp")


class Source:
    """One channel at a time of a record: n samples of dt [s]; ``read(c, out)`` writes
    the (n,) increments of channel c (0-2 gyro x, y, z [rad], 3-5 accel [m/s]) into the
    float64 array ``out``; ``requested``:
    the asked terms per axis (``requested(sc)``) or None; ``what``: a description."""

    def __init__(self, n, dt, read, requested=None, what="", close=None):
        self.n, self.dt, self.read, self.requested, self.what = n, dt, read, requested, what
        self._close = close

    def close(self):
        if self._close is not None:
            self._close()
            self._close = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def scenario_source(sc, duration=None, chunk=1 << 16):
    """The errors (measured - true increments) of the scenario's IMU at rest, made in
    chunks and kept per channel in a temporary folder (48 bytes a sample on disk)."""
    from ..truth.closed_form import StaticRotatingIMU
    from ..truth.vehicle import StaticVehicle
    from .model import SensorModel
    dt = sc.dt
    n = int(round((sc.duration if duration is None else duration) / dt))
    imu = StaticRotatingIMU(StaticVehicle.from_scenario(sc), sc.turntable.start_angle, 0.0, dt)
    model = SensorModel(sc.imu, dt, sc.seed)
    folder = tempfile.mkdtemp(prefix="rins-allan-")
    paths = [os.path.join(folder, f"c{c}.f8") for c in range(6)]
    try:
        files = [open(p, "wb") for p in paths]
        try:
            th, dv = np.empty((chunk, 3)), np.empty((chunk, 3))
            mth, mdv = np.empty((chunk, 3)), np.empty((chunk, 3))
            imu.increments(0, th[:1], dv[:1])   # sample 0, (-dt, 0]: the model's start,
            model.corrupt(th[:1], dv[:1], mth[:1], mdv[:1])     # left out as in a record
            k = 1
            while k <= n:
                c = min(chunk, n + 1 - k)
                imu.increments(k, th[:c], dv[:c])
                model.corrupt(th[:c], dv[:c], mth[:c], mdv[:c])
                for j in range(3):
                    files[j].write(np.ascontiguousarray(mth[:c, j] - th[:c, j]).tobytes())
                    files[3 + j].write(np.ascontiguousarray(mdv[:c, j] - dv[:c, j]).tobytes())
                k += c
        finally:
            for f in files:
                f.close()
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    def read(c, out):
        with open(paths[c], "rb") as f:
            got = f.readinto(memoryview(out).cast("B"))
        if got != out.nbytes:
            raise OSError(f"{paths[c]}: {got} of {out.nbytes} bytes")
    return Source(n, dt, read,
                  requested(sc), f"the IMU of '{sc.name}' at rest",
                  close=lambda: shutil.rmtree(folder, ignore_errors=True))


def dataset_source(path, channel="measured"):
    """/imu of the rins dataset ``path``, read one column at a time through the guarded
    reader; the asked terms from its stored scenario (none for ``true``). ScenarioError
    (one line) for a file without /imu, rows of another shape, or a record too short."""
    from ..dataset import DatasetFormatError, open_dataset, stored_scenario
    from ..exceptions import short_repr
    if channel not in CHANNELS:
        raise ValueError(f"channel {channel!r}: expected one of {CHANNELS}")
    names = {"measured": ("dtheta", "dv"), "true": ("dtheta_true", "dv_true"),
             "error": ("dtheta", "dv", "dtheta_true", "dv_true")}[channel]
    try:
        with open_dataset(path) as h:
            if not h.has("/imu"):
                raise InputError(path, "a rins dataset with /imu (written by rins run "
                                       "--imu or output.imu: true); it has none")
            for k in names:
                if not h.has(f"/imu/{k}"):
                    raise InputError(path, f"a dataset with /imu/{k} for --channel "
                                           f"{channel}")
            t = h.dataset("/imu/t", "f8", (None,))
            rows = t.shape[0]
            for k in names:
                h.dataset(f"/imu/{k}", "f8", (rows, 3))
            n = rows - 1                        # row 0, the priming sample, left out
            if n < MIN_SAMPLES:
                raise InputError(path, f"a record of at least {MIN_SAMPLES} samples; /imu "
                                       f"has {n}")
            t01 = h.read(t, sel=np.s_[0:2])
            dt = float(t01[1] - t01[0])
            t_end = float(h.read(t, sel=rows - 1))
            if not (dt > 0 and abs(t_end - t01[0] - n * dt) <= 1e-6 * n * dt):
                raise InputError(path, f"/imu/t at a constant interval; it goes from "
                                       f"{short_repr(float(t01[0]))} to "
                                       f"{short_repr(t_end)} s in {rows} samples of "
                                       f"{short_repr(dt)} s")
            req = None
            if channel != "true":
                try:
                    req = requested(stored_scenario(h))
                except Exception:       # noqa: BLE001 - an unreadable scenario: no asked lines
                    req = None
    except DatasetFormatError as e:
        raise InputError(path, f"a readable rins dataset ({e})") from None

    def read(c, out):
        sensor, j = divmod(c, 3)
        with open_dataset(path) as h:
            ds = h.dataset(f"/imu/{names[sensor]}", "f8", (rows, 3))
            try:
                ds.read_direct(out, source_sel=np.s_[1:, j])
            except Exception as e:      # noqa: BLE001 - h5py: OSError, ValueError, ...
                h.fail(ds.name, f"readable data ({e})")
            if channel == "error":      # in blocks: no second channel in memory
                true = f"/imu/{names[2 + sensor]}"
                h.dataset(true, "f8", (rows, 3))
                for k in range(1, rows, READ_BLOCK):
                    b = min(READ_BLOCK, rows - k)
                    out[k - 1:k - 1 + b] -= h.read(true, "f8", (rows, 3),
                                                   sel=np.s_[k:k + b, j])
    return Source(n, dt, read, req, f"/imu ({channel}) of '{Path(path).name}'")


def record_source(rec):
    """A ``rins.io.imu_record.ImuRecord`` (increments of rins's body, SI)."""
    n = rec.dtheta.shape[0] - 1                 # sample 0 only primes a navigation
    if n < MIN_SAMPLES:
        raise InputError(rec.path, f"a record of at least {MIN_SAMPLES} samples; it "
                                   f"has {n}")

    def read(c, out):
        out[:] = (rec.dtheta if c < 3 else rec.dv)[1:, c % 3]
    return Source(n, rec.dt, read, None,
        f"the {rec.layout} record '{Path(rec.path).name}'")


def overlapping_adev(x, tau0, ms):
    """Overlapping Allan deviation of phase x (n,) or (n, k) [rad, m/s] at taus m tau0."""
    from ..core.allan import second_difference_sums
    x = np.asarray(x, dtype=float)
    cols = x.reshape(x.shape[0], -1)
    ms = np.asarray(ms, dtype=np.int64)
    out = np.empty((len(ms), cols.shape[1]))
    s = np.empty(len(ms))
    for j in range(cols.shape[1]):
        second_difference_sums(np.ascontiguousarray(cols[:, j]), ms, s)
        out[:, j] = np.sqrt(s / (2.0 * (ms * tau0) ** 2 * (x.shape[0] - 2 * ms)))
    return out.reshape((len(ms),) + x.shape[1:])


def _grid(N, per_decade=PER_DECADE):
    """Integer averaging factors, ~per_decade per decade from 1 to N / 4."""
    top = max(1, N // 4)
    ms = np.unique(np.round(np.logspace(0, math.log10(top), int(per_decade *
                                                                 math.log10(top)) + 1)))
    return [int(m) for m in ms if m >= 1]


def analyse(src):
    """The overlapping Allan deviation of every channel of ``src`` on the whole record:
    dict tau (k,) [s], adev (k, 6) [rad/s, m/s^2], m (k,), N phase points, duration,
    dt, requested, what. One channel in memory at a time: its increments, overwritten by
    its phase (8 bytes a sample)."""
    from ..core.allan import phase, second_difference_sums
    n, dt = src.n, src.dt
    N = n + 1
    ms = np.asarray(_grid(N), dtype=np.int64)
    adev = np.empty((len(ms), 6))
    sums = np.empty(len(ms))
    x = np.empty(N)
    for c in range(6):
        y = x[1:]
        src.read(c, y)
        if not np.isfinite(y).all():
            k = int(np.flatnonzero(~np.isfinite(y))[0])
            raise InputError(src.what, f"finite increments; {AXES[c]} sample {k + 1} is "
                                       f"{y[k]}")
        phase(x, float(np.mean(y)))           # the mean: pairwise, no loss of digits
        second_difference_sums(x, ms, sums)
        adev[:, c] = np.sqrt(sums / (2.0 * (ms * dt) ** 2 * (N - 2 * ms)))
    return {"tau": ms * dt, "adev": adev, "m": ms, "N": N, "duration": n * dt, "dt": dt,
            "requested": src.requested, "what": src.what}


def requested(sc):
    """Per axis, the terms the scenario asks for (SI): white N, bias instability B with its
    model and correlation time, random walk K, LSB q."""
    out = []
    for s in (sc.imu.gyro, sc.imu.accel):
        for j in range(3):
            out.append({"white": float(s.noise[j]), "bias": float(s.bias_instability[j]),
                        "model": s.bias_model, "T": float(s.bias_correlation_time[j]),
                        "rw": float(s.bias_random_walk[j]), "q": float(s.quantization[j])})
    return out


def model_avar(tau, req):
    """Allan variance the requested terms of one axis give (the datasheet line)."""
    return (avar_quantization(tau, req["q"]) + avar_white(tau, req["white"])
            + avar_bias_instability(tau, req["model"], req["bias"], req["T"])
            + avar_random_walk(tau, req["rw"]))


def _basis(tau, req):
    """Columns of the fit (unit coefficients: the term's value squared), one per TERMS;
    the ramp only when nothing is asked (a record)."""
    if req is not None and req["bias"] > 0:
        bi = avar_bias_instability(tau, req["model"], 1.0, req["T"])
    else:
        bi = np.full_like(tau, ALLAN_FLOOR ** 2)
    cols = [avar_quantization(tau, 1.0), avar_white(tau, 1.0), bi, avar_random_walk(tau, 1.0),
            avar_rate_ramp(tau, 1.0) if req is None else np.zeros_like(tau)]
    return np.column_stack(cols)


def noise_alpha(tau, avar):
    """Power-law noise type per point from the local slope mu of a smooth Allan variance
    (alpha = -mu - 1 rounded to -2..2; mu = -2 is white PM, alpha 2: quantization)."""
    lt, la = np.log(tau), np.log(np.maximum(avar, 1e-300))
    mu = np.gradient(la, lt) if len(tau) > 1 else np.zeros(1)
    alpha = np.clip(np.rint(-mu - 1.0), -2, 2).astype(int)
    alpha[alpha == 1] = 2
    return alpha


def edf_greenhall(alpha, m, N):
    """Greenhall's equivalent degrees of freedom (k,) of overlapping ADEV points of noise
    types alpha (k,) at averaging factors m (k,) of N phase points (allantools)."""
    import allantools
    return np.array([allantools.edf_greenhall(int(a), 2, int(mm), int(N), overlapping=True)
                     for a, mm in zip(alpha, m)])


def intervals(adev, alpha, m, N):
    """(edf (k,), lower (k,), upper (k,)) of overlapping ADEV points: Greenhall's edf and
    the chi-square interval of CONFIDENCE (allantools)."""
    import allantools
    edf = edf_greenhall(alpha, m, N)
    lo, hi = np.empty_like(adev), np.empty_like(adev)
    for i, (d, e) in enumerate(zip(adev, edf)):
        lo[i], hi[i] = allantools.confidence_interval(d, e, ci=CONFIDENCE) if d > 0 else (0, 0)
    return edf, lo, hi


def _wnnls(A, y, sd):
    w = 1.0 / sd
    coef, _ = nnls(A * w[:, None], y * w)
    return coef


def _fit_terms(tau, y, A, m, N):
    """Weighted NNLS of the Allan variance y on the columns A (module docstring): the
    coefficients, their standard deviations and the fitted curve."""
    # neighbouring overlapping estimates share most of their data: one point in a factor
    # 4 of tau counts as independent (against the spread over seeds: stated / actual
    # sigma 0.8-1.3 for white, bias instability and random walk, docs/sensors.md)
    ppo = PER_DECADE * math.log10(4.0)
    edf = np.maximum(N / m - 1.0, 1.0)      # first weights: the interval count
    mod = np.maximum(y, 1e-300)
    coef = np.zeros(A.shape[1])
    sd_c = np.zeros_like(coef)
    if not y.any():
        return coef, sd_c, mod
    for _ in range(3):
        coef = _wnnls(A, y, mod * np.sqrt(2.0 / edf))
        mod = np.maximum(A @ coef, 1e-300)
        edf = edf_greenhall(noise_alpha(tau, mod), m, N)
    J = A / (mod * np.sqrt(2.0 / edf))[:, None]
    active = coef > 0
    full = np.linalg.pinv(J.T @ J) * ppo
    if active.any():
        Ja = J[:, active]
        sd_c[active] = np.sqrt(np.maximum(np.diag(np.linalg.pinv(Ja.T @ Ja)) * ppo, 0))
    sd_c[~active] = np.sqrt(np.maximum(np.diag(full)[~active], 0))
    return coef, sd_c, mod


def _values(used, coef, sd_c):
    """{term: value}, {term: sd} of the variance coefficients (sqrt, propagated)."""
    vals, sds = dict.fromkeys(TERMS, 0.0), dict.fromkeys(TERMS, 0.0)
    for j, c, s in zip(used, coef, sd_c):
        t = TERMS[j]
        vals[t] = float(math.sqrt(c))
        sds[t] = float(s / (2.0 * vals[t]) if c > 0 else math.sqrt(s))
    return vals, sds


def fit(result):
    """Per axis: the fitted terms (SI) with their standard deviations, the datasheet
    reading, and per point the noise type, edf and interval
    (module docstring)."""
    tau, adev, m, N = result["tau"], result["adev"], result["m"], result["N"]
    reqs = result["requested"] or [None] * 6
    fits = []
    for a, req in enumerate(reqs):
        y = adev[:, a] ** 2
        A = _basis(tau, req)
        used = [j for j in range(A.shape[1]) if A[:, j].any()]
        coef, sd_c, mod = _fit_terms(tau, y, A[:, used], m, N)
        vals, sds = _values(used, coef, sd_c)
        alpha = noise_alpha(tau, mod)
        edf, lo, hi = intervals(adev[:, a], alpha, m, N)
        fi = int(np.argmin(adev[:, a]))
        fits.append({"q": vals["q"], "white": vals["white"], "bias_fit": vals["bias"],
                     "rw": vals["rw"], "ramp": vals["ramp"],
                     "sigma": {"q": sds["q"], "white": sds["white"], "bias_fit": sds["bias"],
                               "rw": sds["rw"], "ramp": sds["ramp"]},
                     "ramp_fitted": req is None,
                     "floor": float(adev[fi, a]), "floor_tau": float(tau[fi]),
                     "bias_floor": float(adev[fi, a] / ALLAN_FLOOR),
                     "bias_floor_interval": (float(lo[fi] / ALLAN_FLOOR),
                                             float(hi[fi] / ALLAN_FLOOR)),
                     "adev_1s": float(np.interp(0.0, np.log(tau), adev[:, a]))
                     if tau[0] <= 1.0 <= tau[-1] else float("nan"),
                     "alpha": alpha, "edf": edf, "lower": lo, "upper": hi})
    return fits


def _num(x):
    """A JSON number, or None for NaN (JSON has none)."""
    return None if x is None or not math.isfinite(x) else float(x)


def report(result, fits=None):
    """JSON-ready dict: per axis the requested and fitted terms (with 1-sigma
    uncertainties) in datasheet units; the curve, its intervals and edf per channel."""
    fits = fit(result) if fits is None else fits
    reqs = result["requested"]
    axes = {}
    for a, f in enumerate(fits):
        req = reqs[a] if reqs is not None else None
        u = UNITS["gyro" if a < 3 else "accel"]
        s = f["sigma"]

        def asked(key, unit):
            return None if req is None else req[key] / unit

        axes[AXES[a]] = {
            "white": {"unit": u["white"][1], "asked": asked("white", u["white"][0]),
                      "fitted": f["white"] / u["white"][0],
                      "sigma": s["white"] / u["white"][0],
                      "adev_1s": _num(f["adev_1s"] / u["white"][0])},
            "bias_instability": {"unit": u["bias"][1], "asked": asked("bias", u["bias"][0]),
                                 "fitted": f["bias_fit"] / u["bias"][0],
                                 "sigma": s["bias_fit"] / u["bias"][0],
                                 "floor_over_0.664": f["bias_floor"] / u["bias"][0],
                                 "floor_over_0.664_interval":
                                     [v / u["bias"][0] for v in f["bias_floor_interval"]],
                                 "floor_tau_s": f["floor_tau"],
                                 "model": None if req is None or req["bias"] == 0
                                 else req["model"],
                                 "correlation_time_s": None if req is None or req["bias"] == 0
                                 else req["T"]},
            "random_walk": {"unit": u["rw"][1], "asked": asked("rw", u["rw"][0]),
                            "fitted": f["rw"] / u["rw"][0], "sigma": s["rw"] / u["rw"][0]},
            "quantization": {"unit": u["q"][1], "asked": asked("q", 1.0), "fitted": f["q"],
                             "sigma": s["q"]},
        }
        if f["ramp_fitted"]:
            axes[AXES[a]]["rate_ramp"] = {"unit": u["ramp"][1], "asked": None,
                                          "fitted": f["ramp"] / u["ramp"][0],
                                          "sigma": s["ramp"] / u["ramp"][0]}
    return {"source": result["what"], "duration_s": result["duration"], "dt_s": result["dt"],
            "axes": axes, "tau_s": result["tau"].tolist(), "adev_si": result["adev"].T.tolist(),
            "adev_interval_si": [np.column_stack([f["lower"], f["upper"]]).tolist()
                                 for f in fits],
            "edf": [f["edf"].tolist() for f in fits],
            "noise_alpha": [f["alpha"].tolist() for f in fits],
            "confidence": CONFIDENCE}


def format_report(rep):
    """The fitted terms (+- 1 sigma) beside the asked ones, one row per axis and term."""
    def g(v):
        return f"{'-':>11}" if v is None else f"{v:>11.4g}"
    lines = [f"Allan deviation of {rep['source']}, {rep['duration_s'] / 3600:g} h at "
             f"{1 / rep['dt_s']:g} Hz (overlapping, every tau on the whole record; fit: "
             f"weighted NNLS of the terms, +- 1 sigma)",
             f"{'axis':<8} {'term':<17} {'asked':>11} {'fitted':>11} {'+- sigma':>11}  unit"]
    for axis, t in rep["axes"].items():
        w, b, r, q = t["white"], t["bias_instability"], t["random_walk"], t["quantization"]
        name = "ARW" if axis.startswith("gyro") else "VRW"
        lo, hi = b["floor_over_0.664_interval"]
        model = "" if b["model"] is None else \
            f" ({b['model']}, T = {b['correlation_time_s']:g} s)"
        rows = [(f"{name} (tau=1 s)", w["asked"], w["adev_1s"], None, w["unit"]),
                (f"{name} (fit)", w["asked"], w["fitted"], w["sigma"], w["unit"]),
                ("bias instability", b["asked"], b["fitted"], b["sigma"], b["unit"] + model),
                ("  min adev/0.664", b["asked"], b["floor_over_0.664"], None,
                 f"{b['unit']} (at tau = {b['floor_tau_s']:.3g} s; 68 % interval "
                 f"{lo:.4g}..{hi:.4g})"),
                ("random walk", r["asked"], r["fitted"], r["sigma"], r["unit"]),
                ("quantization", q["asked"], q["fitted"], q["sigma"], q["unit"])]
        if "rate_ramp" in t:
            rr = t["rate_ramp"]
            rows.append(("rate ramp", None, rr["fitted"], rr["sigma"], rr["unit"]))
        for term, asked, fitted, sigma, unit in rows:
            lines.append(f"{axis:<8} {term:<17} {g(asked)} {g(fitted)} {g(sigma)}  {unit}")
    return "\n".join(lines)


def plot(result, path, fits=None):
    """Allan deviation per channel with its 68 % error bars, the asked (datasheet) curve
    and the fitted terms' lines (slopes -1, -1/2, 0, +1/2, +1), to ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fits = fit(result) if fits is None else fits
    tau, adev = result["tau"], result["adev"]
    reqs = result["requested"]
    fig, axs = plt.subplots(2, 3, figsize=(16, 9), squeeze=False)
    for a in range(6):
        ax = axs[a // 3][a % 3]
        u = UNITS["gyro" if a < 3 else "accel"]
        k = u["bias"][0]
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("tau [s]")
        ax.set_ylabel(f"Allan deviation [{u['bias'][1]}]")
        ax.set_title(AXES[a])
        ax.grid(True, which="both", alpha=0.3)
        if not adev[:, a].any():
            ax.text(0.5, 0.5, "zero (no error on this channel)", transform=ax.transAxes,
                    ha="center")
            continue
        f = fits[a]
        ax.errorbar(tau, adev[:, a] / k, yerr=[(adev[:, a] - f["lower"]) / k,
                                              (f["upper"] - adev[:, a]) / k],
                    fmt="o-", ms=2.5, lw=1, elinewidth=0.8, capsize=1.5, color="C0",
                    label="overlapping ADEV (68 % interval)")
        if reqs is not None and np.any(model_avar(tau, reqs[a]) > 0):
            ax.loglog(tau, np.sqrt(model_avar(tau, reqs[a])) / k, "--", color="k", lw=1.2,
                      label="asked (datasheet) terms")
            if reqs[a]["bias"] > 0:
                ax.axhline(ALLAN_FLOOR * reqs[a]["bias"] / k, color="k", ls=":", lw=1,
                           label=f"asked 0.664 B = {ALLAN_FLOOR * reqs[a]['bias'] / k:.3g}")
        lines = [("q", "quantization q/(2 tau), slope -1", lambda t, v: v / (2 * t)),
                 ("white", "white N/sqrt(tau), slope -1/2", lambda t, v: v / np.sqrt(t)),
                 ("bias_fit", "bias instability 0.664 B, slope 0",
                  lambda t, v: np.full_like(t, ALLAN_FLOOR * v)),
                 ("rw", "random walk K sqrt(tau/3), slope +1/2",
                  lambda t, v: v * np.sqrt(t / 3)),
                 ("ramp", "rate ramp R tau/sqrt(2), slope +1", lambda t, v: v * t / np.sqrt(2))]
        top = adev[:, a].max() * 3
        for i, (key, label, shape) in enumerate(lines):
            if f[key] > 0:
                val = shape(tau, f[key])
                keep = val <= top
                if keep.any():
                    ax.loglog(tau[keep], val[keep] / k, lw=1, color=f"C{i + 1}",
                              label=f"fit: {label}")
        ax.set_ylim(adev[:, a][adev[:, a] > 0].min() / k / 3, top / k)
        ax.legend(fontsize=7, loc="best")
    hours = result["duration"] / 3600.0
    span = f"{hours:.4g} h" if hours >= 1 else f"{result['duration'] / 60.0:.4g} min"
    what = str(result.get("what") or "the record").replace("$", r"\$")
    fig.suptitle(f"Allan deviation of {what}: {span} at {1.0 / result['dt']:.4g} Hz")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def allan(sc, duration=None):
    """The Allan deviation of the scenario's IMU at rest (``analyse`` of
    ``scenario_source``)."""
    with scenario_source(sc, duration) as src:
        return analyse(src)
