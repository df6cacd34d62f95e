"""SWEEP.h5: the layout of a sweep's results, assembled from its journal, and read back
(docs/sweep.md). Every dataset has ``units`` and ``description`` attributes; SI inside.

    /                        attrs: format ("rins-sweep 1"), scenario (the effective YAML,
                             sweep block included), name, seed, rins_version, runs,
                             points, runs_per_point, keys (JSON list of swept keys),
                             series (bool), conventions
    /summary/<column>        one row per run, in run order (run = point * runs + k):
                             run, point, k, seed, one column per swept key (named by its
                             dotted key, SI values; ``written`` attr: the values as
                             written), final_horizontal, peak_horizontal [m],
                             final_phi (N x 3) [rad], final_dv (N x 3) [m/s],
                             final_dlat, final_dlon [rad], status (empty or the error)
    /stats/n                 (P) successful runs per grid point
    /stats/<key>             (P) the swept key's value at each point (SI)
    /stats/<column>/<stat>   (P, ...) mean, std, p5, p50, p95 of a summary column
    /stats/linear/<column>   (P, ...) 1-sigma of the linear covariance (final_dlat,
                             final_dlon, final_phi, final_dv), NaN where it does not apply;
                             attrs reason (per point), not_modelled
    /runs/<run>/error/<q>    with --series: t [s], phi, dv, dlat, dlon, dh, euler, north,
                             east, horizontal, as in a dataset's /error
    /stats/series/<p>/t      with --series, per point p: the output times [s],
    /stats/series/<p>/<q>/<stat>   the spread of each series over the runs at each time,
    /stats/series/<p>/linear/<q>   and the linear 1-sigma (dlat, dlon, phi, dv)

The file is written to a temporary name beside the output and renamed when complete;
an existing output is only replaced with ``force``. Its contents depend only on the
scenario and the runs' results: no timestamps (``track_times=False``).
"""
import json
import os
import tempfile
from pathlib import Path

import h5py
import numpy as np

from ..dataset import share
from .runner import ROW_COLUMNS, SERIES
from .stats import LINEAR, STATS, linear_final, linear_sigma, not_modelled, per_point, spread

FORMAT = "rins-sweep 1"
SERIES_UNITS = {"phi": "rad", "dv": "m/s", "dlat": "rad", "dlon": "rad", "dh": "m",
                "euler": "rad", "north": "m", "east": "m", "horizontal": "m", "t": "s"}
DESCRIPTIONS = {
    "run": "run number (point * runs_per_point + k)", "point": "grid point index",
    "k": "Monte Carlo index within the grid point", "seed": "the run's seed",
    "final_horizontal": "horizontal position error at the end", "peak_horizontal":
    "largest horizontal position error", "final_phi": "misalignment E, N, U at the end",
    "final_dv": "velocity error E, N, U at the end", "final_dlat": "latitude error at the end",
    "final_dlon": "longitude error at the end",
    "status": "empty, or the run's one-line error"}


def is_sweep_file(path):
    """True when ``path`` is an HDF5 file with the SWEEP.h5 format attribute."""
    try:
        with h5py.File(path, "r") as f:
            return f.attrs.get("format", "") == FORMAT
    except OSError:
        return False


def _ds(group, name, data, units="", description="", **kw):
    data = np.asarray(data)
    if data.dtype.kind == "U":
        data = data.astype(object)
        d = group.create_dataset(name, data=data, dtype=h5py.string_dtype(), track_times=False)
    else:
        d = group.create_dataset(name, data=data, track_times=False, **kw)
    d.attrs["units"] = units
    d.attrs["description"] = description
    return d


def _key_column(values, indices):
    """The summary column of a swept key: its SI values at each run's grid index."""
    v = [values[i] for i in indices]
    if all(isinstance(x, (float, np.ndarray)) for x in values):
        return np.array(v, dtype=float)
    return np.array([json.dumps(x) if not isinstance(x, str) else x for x in v], dtype=np.str_)


def _key_units(key):
    from ..config.sweep import _leaf
    from ..config.units import KINDS
    leaf = _leaf(key)
    return KINDS[leaf.kind][0] if isinstance(leaf.kind, str) and leaf.kind in KINDS else ""


def _point_or_none(point_scenario, sc, p):
    from ..exceptions import ScenarioError
    try:
        return point_scenario(sc, p)
    except ScenarioError:            # its runs failed with this error in their status
        return None


def assemble(out, sc, journal, force=False, before_commit=None):
    """Write SWEEP.h5 ``out`` from the finished runs in ``journal`` (all of them) for sweep
    scenario ``sc``; ``before_commit``: called just before the rename (a last signal
    check). Returns the path."""
    from .. import __version__
    from ..config.sweep import run_seed
    from .points import point_scenario
    from ..dataset import CONVENTIONS
    sw = sc.sweep
    out = Path(out)
    n, P = sw.n_runs, sw.n_points
    runs = np.arange(n)
    point, k = runs // sw.runs, runs % sw.runs
    rows, statuses, series = [], [], {}
    for run in range(n):
        row, ser, status = journal.read(run)
        rows.append(row)
        statuses.append(status)
        if ser is not None:
            series[run] = ser
    ok = np.array([s == "" for s in statuses])
    columns = {c: np.array([r[c] for r in rows], dtype=float) for c in ROW_COLUMNS}
    point_sc = [_point_or_none(point_scenario, sc, p) for p in range(P)]
    if out.exists() and not force:
        raise FileExistsError(f"output '{out}' exists; pass --force to overwrite it")
    fd, tmp = tempfile.mkstemp(prefix=out.name + ".", suffix=".tmp", dir=out.parent)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            a = f.attrs
            a["format"], a["scenario"], a["name"] = FORMAT, sc.text, sc.name
            a["seed"], a["rins_version"], a["runs"], a["points"] = sc.seed, __version__, n, P
            a["runs_per_point"], a["keys"] = sw.runs, json.dumps(list(sw.keys))
            a["series"], a["conventions"] = bool(series), CONVENTIONS
            s = f.create_group("summary", track_order=True)
            _ds(s, "run", runs, "", DESCRIPTIONS["run"])
            _ds(s, "point", point, "", DESCRIPTIONS["point"])
            _ds(s, "k", k, "", DESCRIPTIONS["k"])
            _ds(s, "seed", np.array([run_seed(sc.seed, j) for j in k], dtype=np.int64), "",
                DESCRIPTIONS["seed"])
            st = f.create_group("stats", track_order=True)
            for j, key in enumerate(sw.keys):
                idx = [sw.point(p)[j] for p in range(P)]
                d = _ds(s, key, _key_column(sw.values[j], [idx[p] for p in point]),
                        _key_units(key), f"swept key {key} (SI)")
                d.attrs["written"] = json.dumps(list(sw.written[j]))
                _ds(st, key, _key_column(sw.values[j], idx), _key_units(key),
                    f"swept key {key} at each grid point (SI)")
            for c, (_, unit) in ROW_COLUMNS.items():
                _ds(s, c, columns[c], unit, DESCRIPTIONS[c])
            _ds(s, "status", np.array(statuses, dtype=np.str_), "", DESCRIPTIONS["status"])
            spreads, n_ok = per_point(columns, point, ok, P)
            _ds(st, "n", n_ok, "", "successful runs per grid point")
            for c, stats in spreads.items():
                g = st.create_group(c, track_order=True)
                for name in STATS:
                    _ds(g, name, stats[name], ROW_COLUMNS[c][1], f"{name} of {c} over the "
                                                                 "runs of each grid point")
            lin, reasons = linear_final(point_sc)
            g = st.create_group("linear", track_order=True)
            g.attrs["reason"] = json.dumps(reasons)
            g.attrs["not_modelled"] = json.dumps(sorted({t for p in point_sc if p is not None
                                                         for t in not_modelled(p)}))
            for c, sig in lin.items():
                _ds(g, c, sig, ROW_COLUMNS[c][1], f"1-sigma of {c}, linear covariance "
                                                  "(rins.theory.stochastic)")
            if series:
                _write_series(f, series, point, ok, point_sc)
        if before_commit is not None:
            before_commit()
        share(tmp)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


def _write_series(f, series, point, ok, point_sc):
    r = f.create_group("runs", track_order=True)
    for run in sorted(series):
        g = r.create_group(str(run)).create_group("error")
        for q, v in series[run].items():
            _ds(g, q, v, SERIES_UNITS.get(q, ""), f"{q} of run {run}", compression="gzip",
                shuffle=True)
    ss = f.create_group("stats/series", track_order=True)
    for p, sc in enumerate(point_sc):
        members = [run for run in sorted(series) if point[run] == p and ok[run]]
        g = ss.create_group(str(p))
        if not members:
            continue
        t = series[members[0]]["t"]
        _ds(g, "t", t, "s", "output times")
        for q in SERIES:
            stats = spread(np.stack([series[run][q] for run in members]))
            gq = g.create_group(q, track_order=True)
            for name in STATS:
                _ds(gq, name, stats[name], SERIES_UNITS[q], f"{name} of {q} over the runs")
        sig = linear_sigma(sc, t)
        if sig is not None:
            gl = g.create_group("linear")
            for q, v in sig.items():
                _ds(gl, q, v, SERIES_UNITS[q], f"1-sigma of {q}, linear covariance")


def read(path):
    """{"attrs", "summary", "stats", "linear", "series_stats"} of SWEEP.h5 ``path``
    (arrays in SI); ValueError (one line) when it is not one."""
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ValueError(f"'{path}': cannot be read as HDF5 ({' '.join(str(e).split())})")
    with f:
        if f.attrs.get("format", "") != FORMAT:
            raise ValueError(f"'{path}' is not a sweep file (format {FORMAT!r})")
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        attrs["keys"] = json.loads(attrs["keys"])
        summary = {}
        for k, d in f["summary"].items():
            v = d[()]
            summary[k] = (np.array([x.decode() if isinstance(x, bytes) else x for x in v])
                          if d.dtype.kind == "O" else v)
        st = f["stats"]
        stats = {c: {s: st[c][s][()] for s in STATS} for c in ROW_COLUMNS}
        stats["n"] = st["n"][()]
        for key in attrs["keys"]:
            d = st[key]
            stats[key] = d[()] if d.dtype.kind != "O" else np.array(
                [x.decode() if isinstance(x, bytes) else x for x in d[()]])
        linear = {c: st["linear"][c][()] for c in LINEAR}
        linear["reason"] = json.loads(st["linear"].attrs["reason"])
        linear["not_modelled"] = json.loads(st["linear"].attrs["not_modelled"])
        series_stats = {}
        if "series" in st:
            for p, g in st["series"].items():
                if "t" not in g:
                    continue
                d = {"t": g["t"][()]}
                for q in SERIES:
                    d[q] = {s: g[q][s][()] for s in STATS}
                if "linear" in g:
                    d["linear"] = {q: g["linear"][q][()] for q in g["linear"]}
                series_stats[int(p)] = d
        units = {k: d.attrs.get("units", "") for k, d in f["summary"].items()}
        written = {k: json.loads(f["summary"][k].attrs["written"]) for k in attrs["keys"]}
    return {"attrs": attrs, "summary": summary, "stats": stats, "linear": linear,
            "series_stats": series_stats, "units": units, "written": written}
