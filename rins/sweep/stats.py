"""Statistics of a sweep: the Monte Carlo spread per grid point (and per output time with
``--series``), and the linear covariance of the same scenario beside it.

Per grid point, over its runs that succeeded (empty status): ``mean``, ``std`` (sample
standard deviation, ddof = 1; NaN below two runs) and the percentiles ``p5``, ``p50``,
``p95`` (numpy's linear interpolation) of each summary column and, with series, of each
error series at each output time. Units are the columns' own (SI: m, rad, m/s).

The linear covariance is ``rins.theory.stochastic.covariance_for_scenario``: the
static-base error model of Eq. (1) driven through C_s^n(t) by the bias instability
(Gauss-Markov or the flicker-like sum), the turn-on biases (random constants in the s
frame, ``turn_on=True``) and the white noise (ARW, VRW) of the point's scenario; it gives
the 1-sigma of dV_E, dV_N, dL, phi_E, phi_N, phi_U and dlambda. It applies to a static
vehicle on a none/continuous table about z with an ideal mechanism; elsewhere its
columns are NaN and ``linear_reason`` says why. The random terms it leaves out (bias
random walk, quantization, encoder noise) are listed in ``not_modelled`` when the
scenario has them. ``format_summary`` prints the statistics of a read SWEEP.h5 as the
table of ``rins sweep --summary``.
"""
import numpy as np

from ..constants import ARCSEC_RAD

STATS = ("mean", "std", "p5", "p50", "p95")
PERCENTILES = {"p5": 5.0, "p50": 50.0, "p95": 95.0}
#: linear-covariance 1-sigma per summary column: (P index per component, or None)
LINEAR = {"final_dlat": (2,), "final_dlon": (6,), "final_phi": (3, 4, 5),
          "final_dv": (0, 1, None)}
#: the same for the error series (their names in rins.nav.error_series)
LINEAR_SERIES = {"dlat": (2,), "dlon": (6,), "phi": (3, 4, 5), "dv": (0, 1, None)}


def spread(values):
    """{stat: array} over axis 0 of ``values`` (n, ...): STATS, NaN where undefined."""
    values = np.asarray(values, dtype=float)
    n = values.shape[0]
    shape = values.shape[1:]
    nan = np.full(shape, np.nan)
    if n == 0:
        return {s: nan.copy() for s in STATS}
    out = {"mean": values.mean(axis=0),
           "std": values.std(axis=0, ddof=1) if n > 1 else nan.copy()}
    for name, q in PERCENTILES.items():
        out[name] = np.percentile(values, q, axis=0)
    return out


def per_point(columns, point, ok, n_points):
    """{column: {stat: (n_points, ...)}} of the summary ``columns`` ({name: (runs, ...)}),
    runs grouped by ``point`` (runs,), only where ``ok`` (runs,) holds; and n (n_points,)."""
    out = {}
    n = np.array([int(np.sum(ok & (point == p))) for p in range(n_points)])
    for name, values in columns.items():
        values = np.asarray(values, dtype=float)
        rows = [spread(values[ok & (point == p)]) for p in range(n_points)]
        out[name] = {s: np.stack([r[s] for r in rows]) for s in STATS}
    return out, n


#: a stream's per-epoch NIS series of a filter run: name -> (units, description)
NIS_SERIES = {"t": ("s", "epoch times"),
              "nis": ("1", "normalised innovation squared of the epoch"),
              "dof": ("1", "scalar updates of the epoch (the NIS's degrees of freedom)")}
#: the two-sided band of an average of chi-square variables: its probability
BAND = 0.95


def average_band(runs, dof):
    """The two-sided ``BAND`` band [lo, hi] of the average of ``runs`` independent
    chi-square variables of ``dof`` degrees of freedom each (their sum is chi-square with
    runs * dof): the quantiles (1 -+ BAND) / 2 of that sum over ``runs``, from the
    inverse of the regularised lower incomplete gamma function (chi2 quantile q of k
    degrees of freedom = 2 gammaincinv(k / 2, q)). ``dof`` may be an array (one band
    per element: (..., 2))."""
    from scipy.special import gammaincinv
    k = np.asarray(dof, dtype=float) * runs
    q = np.array([(1 - BAND) / 2, (1 + BAND) / 2])
    return 2.0 * gammaincinv(k[..., None] / 2.0, q) / runs


def filter_stats(runs, streams):
    """The filter figures of a grid point from its successful runs' filter series
    (``rins.sweep.filtered``: {"t", "nees", ..., "nis.<sensor>.t", ...} each): {"t",
    "nees" (the average over the runs at each output row), "runs" (K), "dof", "band"
    ([lo, hi] of a K-run average), "inside" (the share of the rows after t = 0 whose
    average is in the band), "nis": {sensor: {"t", "mean", "lo", "hi"} per epoch}}."""
    K = len(runs)
    t = runs[0]["t"]
    dof = int(round(float(runs[0]["nees_dof"][0])))
    nees = np.mean(np.stack([r["nees"] for r in runs]), axis=0)
    out = {"t": t, "nees": nees, "runs": K}
    out["dof"] = dof
    band = average_band(K, dof)
    out["band"] = band
    out["inside"] = float(np.mean((nees[1:] >= band[0]) & (nees[1:] <= band[1]))) \
        if nees.shape[0] > 1 else float("nan")
    out["nis"] = {}
    for sensor in streams:
        ts = [r[f"nis.{sensor}.t"] for r in runs]
        if not ts[0].shape[0] or any(x.shape != ts[0].shape for x in ts):
            continue
        mean = np.mean(np.stack([r[f"nis.{sensor}.nis"] for r in runs]), axis=0)
        b = average_band(K, runs[0][f"nis.{sensor}.dof"])
        out["nis"][sensor] = {"t": ts[0], "mean": mean, "lo": b[:, 0], "hi": b[:, 1]}
    return out


def not_modelled(sc):
    """The random sensor terms of ``sc`` that the linear covariance leaves out."""
    out = []
    for sensor in ("gyro", "accel"):
        s = getattr(sc.imu, sensor)
        for term in ("bias_random_walk", "quantization"):
            if np.any(np.asarray(getattr(s, term)) != 0):
                out.append(f"imu.{sensor}.{term}")
    if np.any(np.asarray(sc.turntable.encoder_noise) != 0):
        out.append("turntable.encoder.noise")
    return out


def linear_reason(sc):
    """Why the linear covariance does not apply to ``sc`` (None when it does)."""
    if sc is None:
        return "the grid point's values do not make a valid scenario (see its runs' status)"
    if sc.trajectory.moving:
        return "a moving vehicle (the covariance model is the static-base Eq. (1))"
    if not sc.turntable.closed_form:
        return ("a turntable other than an ideal none/continuous table about z (the "
                "covariance model turns the biases by Rz(alpha0 + omega_c t))")
    return None


def linear_sigma(sc, t):
    """{LINEAR_SERIES name: (len(t), ...) 1-sigma} of the linear covariance at times t [s]
    (rad, m/s; NaN for dV_U, not modelled), or None where ``linear_reason(sc)``."""
    if linear_reason(sc) is not None:
        return None
    from ..theory.stochastic import covariance_for_scenario
    P = covariance_for_scenario(sc, np.asarray(t, dtype=float), turn_on=True)["P"]
    diag = np.sqrt(np.maximum(np.einsum("tii->ti", P), 0.0))
    out = {}
    for name, idx in LINEAR_SERIES.items():
        cols = [diag[:, i] if i is not None else np.full(len(t), np.nan) for i in idx]
        out[name] = cols[0] if len(cols) == 1 else np.stack(cols, axis=-1)
    return out


def linear_final(point_scenarios):
    """({LINEAR column: (n_points, ...)}, reason per point ('' where it applies)) at each
    point scenario's final time."""
    out = {name: [] for name in LINEAR}
    reasons = []
    for sc in point_scenarios:
        sig = None if sc is None else linear_sigma(sc, [0.0, sc.duration])
        reasons.append(linear_reason(sc) or "")
        for name, series in zip(LINEAR, LINEAR_SERIES):
            width = len(LINEAR[name])
            out[name].append(np.full(width, np.nan) if sig is None and width > 1 else
                             np.nan if sig is None else sig[series][-1])
    return {k: np.array(v, dtype=float) for k, v in out.items()}, reasons


#: rows of the printed summary: (label, unit, summary column, component, factor SI -> unit)
QUANTITIES = (("latitude error", "arcsec", "final_dlat", None, 1 / ARCSEC_RAD),
              ("longitude error", "arcsec", "final_dlon", None, 1 / ARCSEC_RAD),
              ("phi_E", "arcsec", "final_phi", 0, 1 / ARCSEC_RAD),
              ("phi_N", "arcsec", "final_phi", 1, 1 / ARCSEC_RAD),
              ("phi_U", "arcsec", "final_phi", 2, 1 / ARCSEC_RAD),
              ("dV_E", "m/s", "final_dv", 0, 1.0),
              ("dV_N", "m/s", "final_dv", 1, 1.0),
              ("horizontal error", "m", "final_horizontal", None, 1.0),
              ("peak horizontal", "m", "peak_horizontal", None, 1.0))


def format_summary(data):
    """The statistics table of a read SWEEP.h5 (``rins.sweep.output.read``) as text: per
    grid point its swept values and, per quantity at the end of the runs, mean, std,
    p5, p50, p95 over the runs and the linear covariance's 1-sigma."""
    a, st, lin = data["attrs"], data["stats"], data["linear"]
    keys = a["keys"]
    lines = [f"sweep {a['name']}: {a['runs']} runs = {a['points']} grid point(s) x "
             f"{a['runs_per_point']} run(s); statistics at the end of the runs over the "
             "successful runs of each point; 'linear': 1-sigma of the linear covariance"]
    if lin["not_modelled"]:
        lines.append("linear covariance leaves out: " + ", ".join(lin["not_modelled"]))
    head = f"{'quantity':<18}{'unit':>7}{'mean':>12}{'std':>12}{'p5':>12}{'p50':>12}" \
           f"{'p95':>12}{'linear':>12}{'std/lin':>9}"
    status = data["summary"]["status"]
    for p in range(int(a["points"])):
        idx = _point_indices(data, p)
        where = ", ".join(f"{k} = {data['written'][k][i]}" for k, i in zip(keys, idx))
        lines.append("")
        lines.append(f"point {p}{': ' + where if where else ''} ({int(st['n'][p])} of "
                     f"{a['runs_per_point']} runs succeeded)")
        if lin["reason"][p]:
            lines.append(f"  no linear covariance: {lin['reason'][p]}")
        lines.append("  " + head)
        for label, unit, col, comp, factor in QUANTITIES:
            vals = [st[col][s][p] if comp is None else st[col][s][p][comp]
                    for s in ("mean", "std", "p5", "p50", "p95")]
            sig = lin.get(col)
            sig = None if sig is None else (sig[p] if comp is None else sig[p][comp])
            cells = "".join(f"{v * factor:>12.4g}" for v in vals)
            if sig is not None and sig == sig:
                cells += f"{sig * factor:>12.4g}{vals[1] / sig if sig else float('nan'):>9.3f}"
            lines.append(f"  {label:<18}{unit:>7}{cells}")
        if a.get("filter", False):
            lines += _filter_lines(data, p)
    failed = [(int(r), s) for r, s in zip(data["summary"]["run"], status) if s]
    if failed:
        lines.append("")
        lines.append(f"{len(failed)} run(s) failed; first: run {failed[0][0]}: {failed[0][1]}")
    return "\n".join(lines)


def _filter_lines(data, p):
    """The filter figures of grid point ``p`` of a filter sweep, for ``format_summary``."""
    from .filtered import BIAS_SETTLE
    summ, fs = data["summary"], data["filter_stats"].get(p)
    streams = data["attrs"]["filter_streams"]
    ok = (np.asarray(summ["point"]) == p) & np.array([x == "" for x in summ["status"]])
    out = [f"  filter on every run, fusing {', '.join(streams)}:"]
    if fs is None:
        return out + ["    no run of this point succeeded"]
    lo, hi = fs["band"]
    out.append(f"    average NEES of the {fs['runs']} runs ({fs['dof']} states), over the "
               f"rows after t = 0: {np.mean(fs['nees'][1:]):.3f}; 95 % band of a "
               f"{fs['runs']}-run average [{lo:.3f}, {hi:.3f}]; rows inside it: "
               f"{100 * fs['inside']:.1f} %")
    for sensor in streams:
        v = summ[f"nis_{sensor}"][ok]
        out.append(f"    mean NIS per scalar update, {sensor}: {np.mean(v):.3f} (runs from "
                   f"{np.min(v):.3f} to {np.max(v):.3f}; 1 for a consistent filter)")
    inside = summ["outage_inside"][ok]
    if np.isfinite(inside).any():
        out.append(f"    GNSS outage: {int(np.sum(inside == 1.0))} of {int(ok.sum())} runs "
                   "with the horizontal error within 3 sigma at every outage row (rows "
                   f"inside over the runs: {100 * np.mean(inside):.1f} %; largest error / "
                   f"sigma {np.max(summ['outage_peak_ratio'][ok]):.2f})")
    else:
        out.append("    GNSS outage: n/a (no outage)")
    for k, what in (("gyro_bias", "gyro"), ("accel_bias", "accelerometer")):
        v = summ[f"{k}_inside"][ok]
        if np.isfinite(v).all() and v.size:
            m = 100 * np.mean(v, axis=0)
            out.append(f"    {what} bias estimate - truth within 3 sigma after "
                       f"{BIAS_SETTLE:g} s, x, y, z: " + ", ".join(f"{x:.1f}" for x in m)
                       + f" % of the rows (the worst run's worst axis {100 * v.min():.1f} %)")
        else:
            out.append(f"    {what} bias estimate - truth: n/a (no /truth/imu_errors in the "
                       f"runs' datasets, or no row after {BIAS_SETTLE:g} s)")
    return out


def _point_indices(data, p):
    sizes = [len(data["written"][k]) for k in data["attrs"]["keys"]]
    return tuple(int(i) for i in np.unravel_index(p, sizes)) if sizes else ()
