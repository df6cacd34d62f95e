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
import errno
import json
import os
import shutil
import tempfile
from pathlib import Path

import h5py
import numpy as np

from ..dataset import share
from .filtered import FILTER_SERIES, PREFIX as FILTER_PREFIX, filter_columns
from .runner import ROW_COLUMNS, SERIES
from .stats import (LINEAR, NIS_SERIES, STATS, filter_stats, linear_final, linear_sigma,
                    not_modelled, per_point, spread)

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
    """True when ``path`` is an HDF5 file with the SWEEP.h5 format attribute (opened
    through the guarded reader, ``rins.io.hdf5``; a file it refuses is not one)."""
    from ..io.hdf5 import HDF5FormatError, open_hdf5
    try:
        with open_hdf5(path) as h:
            return h.attr("/", "format", required=False) == FORMAT
    except HDF5FormatError:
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
    streams = sc.filter.streams(sc.aiding) if sc.filter is not None else ()
    layout = row_layout(sc)
    rows, statuses, series, filtered = [], [], {}, {}
    for run in range(n):
        row, ser, status = journal.read(run)
        rows.append(row)
        statuses.append(status)
        if ser is not None:
            err = {q: v for q, v in ser.items() if not q.startswith(FILTER_PREFIX)}
            if err:
                series[run] = err
            if len(err) < len(ser):
                filtered[run] = {q[len(FILTER_PREFIX):]: v for q, v in ser.items()
                                 if q.startswith(FILTER_PREFIX)}
    ok = np.array([s == "" for s in statuses])
    # a run that failed before its filter (a grid point's error) has no filter columns
    columns = {c: np.array([r.get(c, np.full(shape, np.nan)) for r in rows], dtype=float)
               for c, (shape, _, _) in layout.items()}
    point_sc = [_point_or_none(point_scenario, sc, p) for p in range(P)]
    if out.exists() and not force:
        raise FileExistsError(f"output '{out}' exists; pass force=True to overwrite it")
    fd, tmp = tempfile.mkstemp(prefix=out.name + ".", suffix=".tmp", dir=out.parent)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            a = f.attrs
            a["format"], a["scenario"], a["name"] = FORMAT, sc.text, sc.name
            a["seed"], a["rins_version"], a["runs"], a["points"] = sc.seed, __version__, n, P
            a["runs_per_point"], a["keys"] = sw.runs, json.dumps(list(sw.keys))
            a["series"], a["conventions"] = bool(series), CONVENTIONS
            a["filter"] = sc.filter is not None
            a["filter_streams"] = json.dumps(list(streams))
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
            for c, (_, unit, what) in layout.items():
                _ds(s, c, columns[c], unit, what)
            _ds(s, "status", np.array(statuses, dtype=np.str_), "", DESCRIPTIONS["status"])
            spreads, n_ok = per_point(columns, point, ok, P)
            _ds(st, "n", n_ok, "", "successful runs per grid point")
            for c, stats in spreads.items():
                g = st.create_group(c, track_order=True)
                for name in STATS:
                    _ds(g, name, stats[name], layout[c][1], f"{name} of {c} over the "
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
            if sc.filter is not None:
                _write_filter(f, filtered, point, ok, P, streams)
        if before_commit is not None:
            before_commit()
        share(tmp)
        os.replace(tmp, out)
    except RuntimeError as e:
        # HDF5's own failed writes (a full disk among them) surface as RuntimeError
        Path(tmp).unlink(missing_ok=True)
        full = shutil.disk_usage(out.parent).free < 1 << 20
        raise OSError(errno.ENOSPC if full else errno.EIO,
                      os.strerror(errno.ENOSPC) if full else f"HDF5 write failed ({e})") from e
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


def row_layout(sc):
    """{summary column: (shape per run, unit, description)} of sweep scenario ``sc``: the
    columns of every sweep, and a filter sweep's (``rins.sweep.filtered``)."""
    out = {c: (shape, unit, DESCRIPTIONS[c]) for c, (shape, unit) in ROW_COLUMNS.items()}
    if sc.filter is not None:
        out.update(filter_columns(sc.filter.streams(sc.aiding)))
    return out


def _write_filter(f, filtered, point, ok, n_points, streams):
    """/runs/<run>/filter: each run's per-epoch filter series; /stats/filter/<p>: the
    average NEES of the point's successful runs per output row with the 95 % band of a
    K-run average, and the average NIS of each stream per epoch with its band."""
    r = f.require_group("runs")
    for run in sorted(filtered):
        g = r.require_group(str(run)).create_group("filter", track_order=True)
        ser = filtered[run]
        for q, (unit, what) in FILTER_SERIES.items():
            _ds(g, q, ser[q], unit, what, compression="gzip", shuffle=True)
        for sensor in streams:
            gs = g.create_group(f"nis/{sensor}", track_order=True)
            for q, (unit, what) in NIS_SERIES.items():
                _ds(gs, q, ser[f"nis.{sensor}.{q}"], unit, what, compression="gzip",
                    shuffle=True)
    st = f.create_group("stats/filter", track_order=True)
    for p in range(n_points):
        members = [run for run in sorted(filtered) if point[run] == p and ok[run]]
        g = st.create_group(str(p), track_order=True)
        if not members:
            continue
        fs = filter_stats([filtered[run] for run in members], streams)
        _ds(g, "t", fs["t"], "s", "output times")
        gn = g.create_group("nees", track_order=True)
        gn.attrs["runs"], gn.attrs["dof"] = fs["runs"], fs["dof"]
        gn.attrs["inside"] = fs["inside"]
        _ds(gn, "mean", fs["nees"], "1", "NEES averaged over the runs at each output row")
        _ds(gn, "band", fs["band"], "1", "two-sided 95 % band of a K-run average NEES, "
                                         "chi2.ppf([0.025, 0.975], K dof) / K")
        for sensor, d in fs["nis"].items():
            gs = g.create_group(f"nis/{sensor}", track_order=True)
            _ds(gs, "t", d["t"], "s", "epoch times")
            _ds(gs, "mean", d["mean"], "1", "NIS averaged over the runs at each epoch")
            _ds(gs, "lo", d["lo"], "1", "lower end of the 95 % band of that average")
            _ds(gs, "hi", d["hi"], "1", "upper end of the 95 % band of that average")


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


_SERIES_TAILS = {"phi": (3,), "dv": (3,), "euler": (3,)}


def read(path):
    """{"attrs", "summary", "stats", "linear", "series_stats"} of SWEEP.h5 ``path``
    (arrays in SI); ValueError (one line: a ``rins.io.hdf5.HDF5FormatError`` naming the
    file and the path in it) when it is not one. Read through the guarded reader
    (``rins.io.hdf5``: no external links, external storage or virtual datasets, no
    declared size beyond the file) and checked against its own attributes: a row per run
    in /summary, a row per grid point in /stats."""
    from ..io.hdf5 import open_hdf5
    with open_hdf5(path) as h:
        if h.attr("/", "format", required=False) != FORMAT:
            h.fail("/@format", f"{FORMAT!r}: not a sweep file")
        attrs = h.attrs("/")
        for k in ("runs", "points", "runs_per_point"):
            v = h.attr("/", k, "int")
            if np.ndim(v) != 0 or v < 1:
                h.fail(f"/@{k}", f"a count >= 1, got {v!r}")
        n, P = int(attrs["runs"]), int(attrs["points"])
        if n != P * int(attrs["runs_per_point"]):
            h.fail("/@runs", f"points * runs_per_point = {P * int(attrs['runs_per_point'])}, "
                             f"got {n}")
        keys = _json(h, "/", "keys")
        if not isinstance(keys, list) or not all(isinstance(k, str) for k in keys):
            h.fail("/@keys", "a JSON list of the swept keys")
        attrs["keys"] = keys
        summary = {}
        for k in ("run", "point", "k", "seed"):
            summary[k] = h.read(f"/summary/{k}", "int", (n,))
        for c, (tail, _) in ROW_COLUMNS.items():
            summary[c] = h.read(f"/summary/{c}", "float", (n,) + tail)
        summary["status"] = h.read("/summary/status", "str", (n,))
        for key in keys:
            summary[key] = h.read(f"/summary/{key}", None, (n,))
        stats = {c: {s: h.read(f"/stats/{c}/{s}", "float", (P,) + ROW_COLUMNS[c][0])
                     for s in STATS} for c in ROW_COLUMNS}
        stats["n"] = h.read("/stats/n", "real", (P,))
        for key in keys:
            stats[key] = h.read(f"/stats/{key}", None, (P,))
        linear = {c: h.read(f"/stats/linear/{c}", "float", (P,) + ROW_COLUMNS[c][0])
                  for c in LINEAR}
        linear["reason"] = _json(h, "/stats/linear", "reason")
        linear["not_modelled"] = _json(h, "/stats/linear", "not_modelled")
        series_stats = {}
        g = h.group("/stats/series", required=False)
        if g is not None:
            for p in list(g):
                gp = f"/stats/series/{p}"
                if not p.isdigit() or int(p) >= P:
                    h.fail(gp, f"a grid point 0 .. {P - 1}")
                if not h.has(gp + "/t"):
                    continue
                T = h.dataset(gp + "/t", "float", (None,)).shape[0]
                d = {"t": h.read(gp + "/t", "float", (T,))}
                for q in SERIES:
                    d[q] = {s: h.read(f"{gp}/{q}/{s}", "float",
                                      (T,) + _SERIES_TAILS.get(q, ())) for s in STATS}
                if h.has(gp + "/linear"):
                    d["linear"] = {q: h.read(f"{gp}/linear/{q}", "float",
                                             (T,) + _SERIES_TAILS.get(q, ()))
                                   for q in h.group(gp + "/linear") if q in SERIES}
                series_stats[int(p)] = d
        filter_stats = _read_filter(h, attrs, n, P, summary, stats)
        units = {k: h.attr(f"/summary/{k}", "units", required=False, default="")
                 for k in h.group("/summary")}
        written = {}
        for k in keys:
            w = _json(h, f"/summary/{k}", "written")
            if not isinstance(w, list):
                h.fail(f"/summary/{k}@written", "a JSON list of the values as written")
            written[k] = w
    return {"attrs": attrs, "summary": summary, "stats": stats, "linear": linear,
            "series_stats": series_stats, "units": units, "written": written,
            "filter_stats": filter_stats}


def _read_filter(h, attrs, n, P, summary, stats):
    """A filter sweep's columns (into ``summary`` and ``stats``) and {point: its
    /stats/filter figures}; {} for a sweep without a filter."""
    if not attrs.get("filter", False):
        return {}
    streams = _json(h, "/", "filter_streams")
    if not isinstance(streams, list) or not all(isinstance(x, str) for x in streams):
        h.fail("/@filter_streams", "a JSON list of the fused streams")
    attrs["filter_streams"] = streams
    for c, (tail, _, _) in filter_columns(streams).items():
        summary[c] = h.read(f"/summary/{c}", "float", (n,) + tail)
        stats[c] = {s: h.read(f"/stats/{c}/{s}", "float", (P,) + tail) for s in STATS}
    out = {}
    for p in range(P):
        gp = f"/stats/filter/{p}"
        if not h.has(gp + "/t"):
            continue
        T = h.dataset(gp + "/t", "float", (None,)).shape[0]
        d = {"t": h.read(gp + "/t", "float", (T,)),
             "nees": h.read(gp + "/nees/mean", "float", (T,)),
             "band": h.read(gp + "/nees/band", "float", (2,)),
             "runs": int(h.attr(gp + "/nees", "runs", "int")),
             "dof": int(h.attr(gp + "/nees", "dof", "int")),
             "inside": float(h.attr(gp + "/nees", "inside", "float")), "nis": {}}
        for sensor in streams:
            gs = f"{gp}/nis/{sensor}"
            if h.has(gs + "/t"):
                E = h.dataset(gs + "/t", "float", (None,)).shape[0]
                d["nis"][sensor] = {q: h.read(f"{gs}/{q}", "float", (E,))
                                    for q in ("t", "mean", "lo", "hi")}
        out[p] = d
    return out


def read_filter_runs(path, runs):
    """{run: {FILTER_SERIES name: array}} of a filter sweep's runs ``runs`` (those with
    a /runs/<run>/filter group), read through the guarded reader."""
    from ..io.hdf5 import open_hdf5
    out = {}
    with open_hdf5(path) as h:
        for run in runs:
            g = f"/runs/{int(run)}/filter"
            if not h.has(g + "/t"):
                continue
            T = h.dataset(g + "/t", "float", (None,)).shape[0]
            out[int(run)] = {q: h.read(f"{g}/{q}", "float", (T,)) for q in FILTER_SERIES}
    return out


def _json(h, path, name):
    """The JSON value of the text attribute ``name`` of ``path`` (one line if it is not)."""
    text = h.attr(path, name, "str")
    try:
        return json.loads(text)
    except ValueError:
        where = f"{path.rstrip('/')}@{name}" if path != "/" else f"/@{name}"
        h.fail(where, "JSON text")
