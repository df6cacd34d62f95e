"""The figures of a SWEEP.h5 (``rins plot SWEEP.h5``), units on every axis.

* A grid sweep: the final errors (horizontal [m], latitude [arcsec], phi_U [arcsec],
  dV_N [m/s]) against the first swept key (in the unit its values were written in), one
  colour per combination of the other keys: the mean and the 5-95 % band over the Monte
  Carlo runs, and the spreads compared about zero: +- the runs' 1 sigma (dashed) beside
  +- the linear covariance's 1-sigma (dotted, where it applies). The theory gives a
  spread, not the runs' mean, so its band is drawn about zero rather than about a noisy
  sample mean. A grid sweep run with ``--series`` gets two more rows of panels: the mean
  error series over time [h] of each grid point, in its group's colour, darker for later
  values of the first key.
* A pure Monte Carlo with ``--series``: the mean, +- 1 sigma, 5-95 % band and median of
  the error series over time [h], and +- the linear 1-sigma about zero.
* A pure Monte Carlo without series: histograms of the final errors, with the normal
  density of the linear 1-sigma (about the sample mean) over them.
* A filter sweep (a ``filter:`` block): per grid point (a colour) the NEES averaged over
  its runs at each output row with the 95 % band of a K-run average, the NIS of each
  stream averaged over the runs at each epoch with its band, and the horizontal error and
  phi_U of every run with its own 3-sigma; GNSS outages shaded.

Legends sit outside the panels (one legend a figure, below them): colours name the grid
points, line and band styles the statistics.
"""
import numpy as np

from ..constants import ARCSEC_RAD, DEG_RAD

# (title, unit, summary column, component, factor SI -> unit, series name)
PANELS = (("horizontal position error", "m", "final_horizontal", None, 1.0, "horizontal"),
          ("latitude error dL", "arcsec", "final_dlat", None, 1 / ARCSEC_RAD, "dlat"),
          ("azimuth misalignment phi_U", "arcsec", "final_phi", 2, 1 / ARCSEC_RAD, "phi"),
          ("north velocity error dV_N", "m/s", "final_dv", 1, 1.0, "dv"))



def _text(name):
    """A name (or a key, a value as written) as plain text in a figure: '$' would start a
    mathtext formula."""
    return str(name).replace("$", r"\$")


def _pick(a, comp):
    a = np.asarray(a, dtype=float)
    return a if comp is None else a[..., comp]


def _axis_values(data, key):
    """(x values, unit label, tick labels or None) of swept key ``key`` at each of its
    values: the numbers as written when they share one unit, else the SI values, else
    categories."""
    written = data["written"][key]
    parts = [w.split(None, 1) if isinstance(w, str) else None for w in written]
    if all(p is not None and len(p) == 2 for p in parts) and len({p[1] for p in parts}) == 1:
        try:
            return np.array([float(p[0]) for p in parts]), parts[0][1], None
        except ValueError:
            pass
    si = data["stats"][key]
    if np.asarray(si).dtype.kind == "f" and np.ndim(si) == 1:
        # SI values of the distinct key values, in written order
        sizes = [len(data["written"][k]) for k in data["attrs"]["keys"]]
        j = data["attrs"]["keys"].index(key)
        vals = np.empty(len(written))
        for p in range(int(data["attrs"]["points"])):
            vals[np.unravel_index(p, sizes)[j]] = si[p]
        return vals, data["units"].get(key, "SI") or "-", None
    return np.arange(len(written), dtype=float), "", [str(w) for w in written]


def figure(path):
    """The matplotlib Figure of SWEEP.h5 ``path`` (module docstring)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .output import read
    data = read(path)
    a = data["attrs"]
    if data["filter_stats"]:
        return _filter_figure(plt, path, data)
    series = bool(a["keys"]) and bool(data["series_stats"])
    fig, ax = plt.subplots(4 if series else 2, 2, figsize=(12, 16 if series else 9.5),
                           layout="constrained")
    if a["keys"]:
        handles = _grid(fig, ax[:2], data)
        if series:
            handles += _grid_series(ax[2:], data)
    elif data["series_stats"]:
        handles = _over_time(fig, ax, data)
    else:
        handles = _histograms(fig, ax, data)
    for x in ax.ravel():
        x.grid(True, alpha=0.3)
    fig.legend(handles=handles, loc="outside lower center", ncol=min(4, len(handles)),
               fontsize=9, frameon=False)
    return fig


def _style_handles(linear):
    """Legend entries of the statistics' styles (grey: the colours are the points')."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    out = [Line2D([], [], color="0.3", marker="o", label="mean of the runs"),
           Patch(color="0.3", alpha=0.15, label="5-95 % of the runs"),
           Line2D([], [], color="0.3", ls="--", label="+- 1 sigma of the runs, about 0")]
    if linear:
        out.append(Line2D([], [], color="k", ls=":", lw=1.5,
                          label="+- 1 sigma, linear covariance, about 0"))
    return out


def _groups(data):
    """({other keys' indices: [points]}, point indices (P, keys)) of a grid sweep."""
    keys = data["attrs"]["keys"]
    sizes = [len(data["written"][k]) for k in keys]
    idx = np.array([np.unravel_index(p, sizes) for p in range(int(data["attrs"]["points"]))])
    groups = {}
    for p in range(len(idx)):
        groups.setdefault(tuple(idx[p][1:]), []).append(p)
    return dict(sorted(groups.items())), idx


def _group_label(data, rest):
    keys = data["attrs"]["keys"]
    return ", ".join(f"{_text(k)} = {_text(data['written'][k][i])}"
                     for k, i in zip(keys[1:], rest))


def _grid(fig, ax, data):
    from matplotlib.lines import Line2D
    a, st, lin = data["attrs"], data["stats"], data["linear"]
    key = a["keys"][0]
    x_vals, unit, ticks = _axis_values(data, key)
    groups, idx = _groups(data)
    fig.suptitle(f"{_text(a['name'])}: final errors against {_text(key)}, "
                 f"{a['runs_per_point']} Monte Carlo run(s) per grid point")
    linear = False
    for x, (title, yunit, col, comp, factor, _) in zip(ax.ravel(), PANELS):
        for g, (rest, pts) in enumerate(groups.items()):
            pts = sorted(pts, key=lambda p: idx[p][0])
            xs = x_vals[[idx[p][0] for p in pts]]
            s = {name: _pick(st[col][name][pts], comp) * factor
                 for name in ("mean", "std", "p5", "p95")}
            c = f"C{g % 10}"
            x.plot(xs, s["mean"], "o-", color=c)
            x.fill_between(xs, s["p5"], s["p95"], color=c, alpha=0.15, lw=0)
            x.plot(xs, s["std"], "--", color=c, lw=1)
            x.plot(xs, -s["std"], "--", color=c, lw=1)
            sig = lin.get(col)
            if sig is not None:
                sg = _pick(sig[pts], comp) * factor
                if np.isfinite(sg).any():
                    linear = True
                    x.plot(xs, sg, ":", color="k", lw=1.5)
                    x.plot(xs, -sg, ":", color="k", lw=1.5)
        x.axhline(0.0, color="0.5", lw=0.6)
        x.set_title(title)
        x.set_ylabel(f"final {title} [{yunit}]")
        x.set_xlabel(_text(f"{key} [{unit}]" if unit else key))
        if ticks is not None:
            x.set_xticks(x_vals, [_text(t) for t in ticks])
    handles = _style_handles(linear)
    if len(groups) > 1:
        handles += [Line2D([], [], color=f"C{g % 10}", lw=3, label=_group_label(data, rest))
                    for g, rest in enumerate(groups)]
    return handles


def _grid_series(ax, data):
    """The mean error series of each grid point over time: the colour of its group (as in
    the panels above), darker for later values of the first key. Returns the legend
    entries of those shades."""
    from matplotlib.lines import Line2D
    a = data["attrs"]
    key = a["keys"][0]
    groups, idx = _groups(data)
    written = data["written"][key]

    def shade(i):
        return 0.3 + 0.7 * (i + 1) / len(written)
    for x, (title, yunit, _, comp, factor, q) in zip(ax.ravel(), PANELS):
        for p, s in sorted(data["series_stats"].items()):
            g = list(groups).index(tuple(idx[p][1:]))
            x.plot(s["t"] / 3600.0, _pick(s[q]["mean"], comp) * factor, color=f"C{g % 10}",
                   alpha=shade(idx[p][0]), lw=1.3)
        x.axhline(0.0, color="0.5", lw=0.6)
        x.set_title(f"{title}, mean of the runs")
        x.set_ylabel(f"{title} [{yunit}]")
        x.set_xlabel("time [h]")
    return [Line2D([], [], color="0.2", alpha=shade(i), lw=2,
                   label=_text(f"{key} = {w} (over time)")) for i, w in enumerate(written)]


def _over_time(fig, ax, data):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    a = data["attrs"]
    s = data["series_stats"][0]
    t = s["t"] / 3600.0
    n = int(data["stats"]["n"][0])
    fig.suptitle(f"{_text(a['name'])}: error series over {n} Monte Carlo runs")
    linear = False
    for x, (title, yunit, _, comp, factor, q) in zip(ax.ravel(), PANELS):
        st = {name: _pick(s[q][name], comp) * factor for name in ("mean", "std", "p5", "p95",
                                                                  "p50")}
        x.plot(t, st["mean"], color="C0")
        x.fill_between(t, st["mean"] - st["std"], st["mean"] + st["std"], color="C0",
                       alpha=0.3, lw=0)
        x.fill_between(t, st["p5"], st["p95"], color="C0", alpha=0.12, lw=0)
        x.plot(t, st["p50"], "--", color="C0", lw=1)
        lin = s.get("linear", {}).get(q)
        if lin is not None:
            linear = True
            sg = _pick(lin, comp) * factor
            x.plot(t, sg, ":", color="k", lw=1.5)
            x.plot(t, -sg, ":", color="k", lw=1.5)
        x.set_title(title)
        x.set_ylabel(f"{title} [{yunit}]")
        x.set_xlabel("time [h]")
    handles = [Line2D([], [], color="C0", label="mean of the runs"),
               Patch(color="C0", alpha=0.3, label="mean +- 1 sigma of the runs"),
               Patch(color="C0", alpha=0.12, label="5-95 % of the runs"),
               Line2D([], [], color="C0", ls="--", lw=1, label="median")]
    if linear:
        handles.append(Line2D([], [], color="k", ls=":", lw=1.5,
                              label="+- 1 sigma, linear covariance, about 0"))
    return handles


def _histograms(fig, ax, data):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    a, summ, lin = data["attrs"], data["summary"], data["linear"]
    ok = np.array([s == "" for s in summ["status"]])
    fig.suptitle(f"{_text(a['name'])}: final errors of {int(ok.sum())} Monte Carlo runs")
    linear = False
    for x, (title, yunit, col, comp, factor, _) in zip(ax.ravel(), PANELS):
        v = _pick(summ[col][ok], comp) * factor
        v = v[np.isfinite(v)]
        if v.size:
            x.hist(v, bins=max(5, min(40, int(np.sqrt(v.size)) + 1)), density=True,
                   color="C0", alpha=0.6)
        sig = lin.get(col)
        if sig is not None and v.size:
            sg = float(_pick(sig[0], comp)) * factor
            if np.isfinite(sg) and sg > 0:
                linear = True
                xs = np.linspace(v.mean() - 4 * sg, v.mean() + 4 * sg, 200)
                x.plot(xs, np.exp(-0.5 * ((xs - v.mean()) / sg) ** 2) / (sg * np.sqrt(2 * np.pi)),
                       "k:")
        x.set_title(title)
        x.set_xlabel(f"final {title} [{yunit}]")
        x.set_ylabel(f"density [1/{yunit}]")
    handles = [Patch(color="C0", alpha=0.6, label="runs")]
    if linear:
        handles.append(Line2D([], [], color="k", ls=":",
                              label="normal density, linear 1-sigma, about the runs' mean"))
    return handles


def _outages(text):
    """[(start, duration)] [s] of the GNSS outages of the stored scenario ``text``."""
    from ..config import parse_scenario
    try:
        sc = parse_scenario(text)
    except Exception:               # noqa: BLE001 - shading is not worth an error
        return []
    return list(sc.aiding.gnss.outages) if sc.aiding is not None and \
        sc.aiding.gnss is not None else []


def _gapped(t, *ys):
    """(t, [y, ...]) with a NaN row in every gap of more than 2.5 median steps (an outage
    of the stream), so that a line breaks there rather than bridging it."""
    t = np.asarray(t, dtype=float)
    if t.shape[0] < 3:
        return t, [np.asarray(y, dtype=float) for y in ys]
    cut = np.flatnonzero(np.diff(t) > 2.5 * np.median(np.diff(t))) + 1
    return (np.insert(t, cut, np.nan),
            [np.insert(np.asarray(y, dtype=float), cut, np.nan) for y in ys])


def _filter_figure(plt, path, data):
    """The figure of a filter sweep (module docstring)."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from .output import read_filter_runs
    a, summ, fst = data["attrs"], data["summary"], data["filter_stats"]
    ok = np.array([x == "" for x in summ["status"]])
    fig, ax = plt.subplots(2, 2, figsize=(13, 9.5), layout="constrained")
    t_end = max(float(d["t"][-1]) for d in fst.values())
    scale, tu = (60.0, "min") if t_end <= 7200 else (3600.0, "h")
    n_runs = sum(d["runs"] for d in fst.values())
    fig.suptitle(f"{_text(a['name'])}: the filter on each of {n_runs} Monte Carlo run(s)"
                 f"{f' at {len(fst)} grid points' if len(fst) > 1 else ''}")
    x_nees, x_nis, x_h, x_psi = ax.ravel()
    for p, d in sorted(fst.items()):
        c = f"C{p % 10}"
        x_nees.plot(d["t"][1:] / scale, d["nees"][1:], color=c, lw=1)
        for b in d["band"]:
            x_nees.axhline(b, color=c, ls="--", lw=1)
        for j, (sensor, e) in enumerate(d["nis"].items()):
            cs = f"C{(p + j) % 10}"
            te, ys = _gapped(e["t"] / scale, e["mean"], e["lo"], e["hi"])
            x_nis.plot(te, ys[0], color=cs, lw=0.8)
            x_nis.plot(te, ys[1], color=cs, ls="--", lw=1)
            x_nis.plot(te, ys[2], color=cs, ls="--", lw=1)
    runs = read_filter_runs(path, [int(r) for r, good in zip(summ["run"], ok) if good])
    point = dict(zip((int(r) for r in summ["run"]), (int(q) for q in summ["point"])))
    for run, r in runs.items():
        c = f"C{point[run] % 10}"
        tt = r["t"] / scale
        x_h.plot(tt, r["horizontal"], color=c, lw=0.6, alpha=0.6)
        x_h.plot(tt, 3 * r["sigma_horizontal"], color="k", lw=0.6, ls="--", alpha=0.5)
        x_psi.plot(tt, r["phi_u"] / DEG_RAD * 60, color=c, lw=0.6, alpha=0.6)
        for sgn in (1, -1):
            x_psi.plot(tt, sgn * 3 * r["sigma_phi_u"] / DEG_RAD * 60, color="k", lw=0.6,
                       ls="--", alpha=0.5)
    outages = _outages(a["scenario"])
    for x in ax.ravel():
        for start, length in outages:
            x.axvspan(start / scale, (start + length) / scale, color="0.85", lw=0, zorder=0)
        x.set_xlabel(f"time [{tu}]")
        x.grid(True, alpha=0.3)
    x_nees.set_title("NEES averaged over the runs, with its 95 % band")
    x_nees.set_ylabel("average NEES [-]")
    x_nis.set_title("NIS per epoch averaged over the runs, with its 95 % band")
    x_nis.set_ylabel("average NIS [-]")
    x_h.set_title("horizontal error of every run, and its 3-sigma")
    x_h.set_ylabel("horizontal error [m]")
    x_psi.set_title("azimuth misalignment phi_U of every run, and +-3 sigma")
    x_psi.set_ylabel("phi_U [arcmin]")
    streams = a["filter_streams"]
    handles = [Line2D([], [], color="0.3", lw=1, label="average over the runs (NEES; NIS "
                                                         f"of {', '.join(streams)})"),
               Line2D([], [], color="0.3", ls="--", lw=1,
                      label="95 % chi-square band of a K-run average"),
               Line2D([], [], color="0.3", lw=0.6, alpha=0.6, label="each run's error"),
               Line2D([], [], color="k", ls="--", lw=0.6, label="each run's 3-sigma")]
    if outages:
        handles.append(Patch(color="0.85", label="GNSS outage"))
    if len(fst) > 1:
        handles += [Line2D([], [], color=f"C{p % 10}", lw=3, label=f"grid point {p}")
                    for p in sorted(fst)]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(4, len(handles)),
               fontsize=9, frameon=False)
    return fig
