"""One run of a filter sweep (a scenario with a ``filter:`` block, docs/sweep.md): the
run's dataset (``/imu`` and ``/aiding``) written to a temporary file in the worker,
filtered by ``rins.filter.kalman.run_filter`` with the block's options, reduced to its
summary row and per-epoch series, and deleted.

Row (SI): the summary columns of every sweep (``runner.ROW_COLUMNS``) of the *filtered*
solution, and ``filter_columns(streams)``: the final 1-sigma of the errors and of the
bias estimates, the final bias estimates and (with ``/truth/imu_errors`` in the dataset)
their errors, the mean NEES (over the output rows after t = 0), the mean NIS per scalar
update of each stream fused, the share of GNSS-outage rows whose horizontal error is
within 3 sigma and its largest error / sigma, and the share of rows after
``BIAS_SETTLE`` whose bias estimate minus the truth is within 3 sigma, per axis (NaN
without ``/truth/imu_errors``, or without an outage).

Series (always, the per-epoch figures the summary and the plot need): ``FILTER_SERIES``
at the output rows, and per stream its epochs' NIS (``nis.<sensor>.t``, ``.nis``,
``.dof``), under ``filter.`` in the run's series.

The horizontal 1-sigma is sqrt(sigma_N^2 + sigma_E^2) of ``/sigma/north``, ``/east``:
the horizontal error is within 3 sigma when it is at most 3 times that.
"""
import os
import shutil
import tempfile

import numpy as np

#: s: the bias estimates are scored after this time (the filter's first minutes are its
#: convergence)
BIAS_SETTLE = 300.0
#: the prefix of a filter series in a run's series (and of its journal entries)
PREFIX = "filter."
#: the per-output-row series of a filtered run: name -> (units, description)
FILTER_SERIES = {
    "t": ("s", "output times"),
    "nees": ("1", "normalised estimation error squared of the navigation states"),
    "horizontal": ("m", "horizontal position error of the filtered solution"),
    "sigma_horizontal": ("m", "the filter's 1-sigma of it, sqrt(sigma_N^2 + sigma_E^2)"),
    "phi_u": ("rad", "azimuth misalignment phi_U of the filtered solution"),
    "sigma_phi_u": ("rad", "the filter's 1-sigma of phi_U"),
}
#: the temporary folders of the runs, in the system's temporary folder: ``rins-sweep-``
#: and the worker's process id (so that the sweep removes those of a worker it stopped)
TEMP_PREFIX = "rins-sweep-"


def filter_columns(streams):
    """{column: (shape per run, unit, description)} of a filter run's row beyond
    ``runner.ROW_COLUMNS``, for the fused ``streams``."""
    cols = {
        "final_sigma_phi": ((3,), "rad", "filter 1-sigma of phi E, N, U at the end"),
        "final_sigma_dv": ((3,), "m/s", "filter 1-sigma of the velocity error E, N, U at "
                                        "the end"),
        "final_sigma_dlat": ((), "rad", "filter 1-sigma of the latitude error at the end"),
        "final_sigma_dlon": ((), "rad", "filter 1-sigma of the longitude error at the end"),
        "final_sigma_horizontal": ((), "m", "filter 1-sigma of the horizontal error at the "
                                            "end, sqrt(sigma_N^2 + sigma_E^2)"),
        "final_gyro_bias": ((3,), "rad/s", "gyro bias estimate x, y, z at the end, IMU frame"),
        "final_sigma_gyro_bias": ((3,), "rad/s", "its 1-sigma"),
        "final_gyro_bias_error": ((3,), "rad/s", "gyro bias estimate minus "
                                                 "/truth/imu_errors at the end (NaN without)"),
        "final_accel_bias": ((3,), "m/s^2", "accelerometer bias estimate x, y, z at the end"),
        "final_sigma_accel_bias": ((3,), "m/s^2", "its 1-sigma"),
        "final_accel_bias_error": ((3,), "m/s^2", "accelerometer bias estimate minus "
                                                  "/truth/imu_errors at the end (NaN without)"),
        "mean_nees": ((), "1", "mean NEES of the navigation states over the output rows "
                              "after t = 0"),
        "nees_dof": ((), "1", "the NEES's degrees of freedom (9, or 7 with a held vertical "
                             "channel)"),
        "outage_inside": ((), "1", "share of the output rows in GNSS outages with the "
                                   "horizontal error within 3 sigma (NaN without outage)"),
        "outage_peak_ratio": ((), "1", "largest horizontal error / its 1-sigma in GNSS "
                                       "outages (NaN without outage)"),
        "gyro_bias_inside": ((3,), "1", f"share of the output rows after {BIAS_SETTLE:g} s "
                                        "with the gyro bias estimate minus /truth/imu_errors "
                                        "within 3 sigma, x, y, z (NaN without the truth)"),
        "accel_bias_inside": ((3,), "1", "the same for the accelerometer bias"),
    }
    for s in streams:
        cols[f"nis_{s}"] = ((), "1", f"mean NIS per scalar update of the {s} stream (1 for "
                                     "a consistent filter)")
    return cols


def failed_columns(streams):
    """NaN in every filter column."""
    return {k: np.full(shape, np.nan) if shape else np.nan
            for k, (shape, _, _) in filter_columns(streams).items()}


def _dataset(sc, folder):
    """The run's dataset with /imu and /aiding in ``folder``: its path."""
    from ..dataset import DatasetWriter
    from ..simulation import simulate
    path = os.path.join(folder, "run.h5")
    with DatasetWriter(path, sc, force=True, imu=True) as w:
        simulate(sc, threads=1, read_ahead=False, sink=w.sink, imu_sink=w.imu_sink,
                 aiding_sink=w.aiding_sink)
    return path


def _true_biases(path, n):
    """(gyro_bias, accel_bias) (n, 3) of the dataset's /truth/imu_errors, or None."""
    from ..io.hdf5 import open_hdf5
    with open_hdf5(path) as h:
        if not h.has("/truth/imu_errors/gyro_bias"):
            return None
        return tuple(h.read(f"/truth/imu_errors/{k}", "f8", (n, 3))
                     for k in ("gyro_bias", "accel_bias"))


def run_filtered(sc, streams, errors=()):
    """(row, series) of one filter run of scenario ``sc`` (its seed set; its filter block
    ``sc.filter``), fusing ``streams``; ``errors``: names of the filtered solution's error
    series (``rins.nav.error_series``) to add to the series (``--series``). Raises what
    the run or the filter raises."""
    from ..filter.kalman import run_filter
    from ..report import check_finite
    fc = sc.filter
    folder = tempfile.mkdtemp(prefix=f"{TEMP_PREFIX}{os.getpid()}-")
    try:
        path = _dataset(sc, folder)
        result = run_filter(path, fc.aiding, fc.filter_options())
        truth = _true_biases(path, result.t.shape[0])
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    check_finite(result.t, {"error": result.error, "sigma": result.sigma,
                            "estimate": result.estimate, "nees": {"nees": result.nees}},
                 "the filter")
    row, series = reduce(sc, result, streams, truth)
    if errors:
        series["t"] = np.asarray(result.t, dtype=float)
        series.update({k: np.ascontiguousarray(result.error[k], dtype=float) for k in errors})
    return row, series


def reduce(sc, result, streams, truth=None):
    """(row, series) of a ``FilterResult`` of scenario ``sc``; ``truth``: (gyro_bias,
    accel_bias) (N, 3) of /truth/imu_errors, or None."""
    e, s, t = result.error, result.sigma, result.t
    sig_h = np.hypot(s["north"], s["east"])
    row = {"final_horizontal": float(e["horizontal"][-1]),
           "peak_horizontal": float(np.max(np.abs(e["horizontal"]))),
           "final_phi": np.array(e["phi"][-1], dtype=float),
           "final_dv": np.array(e["dv"][-1], dtype=float),
           "final_dlat": float(e["dlat"][-1]), "final_dlon": float(e["dlon"][-1]),
           "final_sigma_phi": np.array(s["phi"][-1], dtype=float),
           "final_sigma_dv": np.array(s["dv"][-1], dtype=float),
           "final_sigma_dlat": float(s["dlat"][-1]), "final_sigma_dlon": float(s["dlon"][-1]),
           "final_sigma_horizontal": float(sig_h[-1]),
           "mean_nees": float(np.mean(result.nees[1:])) if t.shape[0] > 1 else np.nan,
           "nees_dof": float(result.dof)}
    for k in ("gyro_bias", "accel_bias"):
        row[f"final_{k}"] = np.array(result.estimate[k][-1], dtype=float)
        row[f"final_sigma_{k}"] = np.array(s[k][-1], dtype=float)
        row[f"final_{k}_error"] = np.full(3, np.nan)
        row[f"{k}_inside"] = np.full(3, np.nan)
    if truth is not None:
        late = t >= BIAS_SETTLE
        for k, true in zip(("gyro_bias", "accel_bias"), truth):
            err = result.estimate[k] - true
            row[f"final_{k}_error"] = np.array(err[-1], dtype=float)
            if late.any():
                row[f"{k}_inside"] = np.mean(np.abs(err[late]) <= 3 * s[k][late], axis=0)
    m = outage_rows(sc, t)
    if m.any():
        ratio = e["horizontal"][m] / sig_h[m]
        row["outage_inside"] = float(np.mean(ratio <= 3.0))
        row["outage_peak_ratio"] = float(np.max(ratio))
    else:
        row["outage_inside"] = row["outage_peak_ratio"] = np.nan
    series = {PREFIX + "t": np.asarray(t, dtype=float),
              PREFIX + "nees": np.asarray(result.nees, dtype=float),
              PREFIX + "horizontal": np.asarray(e["horizontal"], dtype=float),
              PREFIX + "sigma_horizontal": sig_h.astype(float),
              PREFIX + "phi_u": np.ascontiguousarray(e["phi"][:, 2], dtype=float),
              PREFIX + "sigma_phi_u": np.ascontiguousarray(s["phi"][:, 2], dtype=float),
              PREFIX + "nees_dof": np.array([float(result.dof)])}
    for sensor in streams:
        rec = result.innovation.get(sensor)
        if rec is None or not rec["nis"].shape[0]:
            row[f"nis_{sensor}"] = np.nan
            rec = {"epoch_t": np.zeros(0), "nis": np.zeros(0), "dof": np.zeros(0)}
        else:
            row[f"nis_{sensor}"] = float(rec["nis"].sum() / rec["dof"].sum())
        series[f"{PREFIX}nis.{sensor}.t"] = np.asarray(rec["epoch_t"], dtype=float)
        series[f"{PREFIX}nis.{sensor}.nis"] = np.asarray(rec["nis"], dtype=float)
        series[f"{PREFIX}nis.{sensor}.dof"] = np.asarray(rec["dof"], dtype=float)
    return row, series


def outage_rows(sc, t):
    """Mask of the output times ``t`` [s] inside a GNSS outage of ``sc``: start <= t <=
    start + duration."""
    m = np.zeros(np.shape(t), dtype=bool)
    gnss = sc.aiding.gnss if sc.aiding is not None else None
    for start, length in (gnss.outages if gnss is not None else ()):
        m |= (t >= start) & (t <= start + length)
    return m


def remove_temporaries(pids):
    """Remove the temporary folders of the worker processes ``pids`` (stopped by the sweep
    before they could)."""
    import glob
    for pid in pids:
        for p in glob.glob(os.path.join(tempfile.gettempdir(), f"{TEMP_PREFIX}{pid}-*")):
            shutil.rmtree(p, ignore_errors=True)
