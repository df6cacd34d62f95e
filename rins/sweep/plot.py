"""The figures of a SWEEP.h5 (``rins plot SWEEP.h5``), units on every axis.

* A grid sweep: the final errors (horizontal [m], latitude [arcsec], phi_U [arcsec],
  dV_N [m/s]) against the first swept key (in the unit its values were written in), one
  line per combination of the other keys: the mean, the mean +- 1 sigma and the
  5-95 % band over the Monte Carlo runs, the median, and the mean +- the linear
  covariance's 1-sigma where it applies.
* A pure Monte Carlo with ``--series``: the same bands of the error series over time [h].
* A pure Monte Carlo without series: histograms of the final errors, with the normal
  density of the linear 1-sigma (about the sample mean) over them.
"""
import numpy as np

from ..constants import ARCSEC_RAD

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
    fig, ax = plt.subplots(2, 2, figsize=(12, 9), constrained_layout=True)
    if a["keys"]:
        _grid(fig, ax, data)
    elif data["series_stats"]:
        _over_time(fig, ax, data)
    else:
        _histograms(fig, ax, data)
    for x in ax.ravel():
        x.grid(True, alpha=0.3)
    return fig


def _grid(fig, ax, data):
    a, st, lin = data["attrs"], data["stats"], data["linear"]
    keys = a["keys"]
    key = keys[0]
    x_vals, unit, ticks = _axis_values(data, key)
    sizes = [len(data["written"][k]) for k in keys]
    P = int(a["points"])
    idx = np.array([np.unravel_index(p, sizes) for p in range(P)])
    groups = {}
    for p in range(P):
        groups.setdefault(tuple(idx[p][1:]), []).append(p)
    fig.suptitle(f"{_text(a['name'])}: final errors against {_text(key)} over "
                 f"{a['runs_per_point']} Monte Carlo run(s) per point")
    for x, (title, yunit, col, comp, factor, _) in zip(ax.ravel(), PANELS):
        for g, (rest, pts) in enumerate(sorted(groups.items())):
            pts = sorted(pts, key=lambda p: idx[p][0])
            xs = x_vals[[idx[p][0] for p in pts]]
            s = {name: _pick(st[col][name][pts], comp) * factor
                 for name in ("mean", "std", "p5", "p50", "p95")}
            label = ", ".join(f"{_text(k)} = {_text(data['written'][k][i])}"
                              for k, i in zip(keys[1:], rest))
            c = f"C{g % 10}"
            x.plot(xs, s["mean"], "o-", color=c, label=f"mean{' ' + label if label else ''}")
            x.fill_between(xs, s["mean"] - s["std"], s["mean"] + s["std"], color=c,
                           alpha=0.3, label="mean +- 1 sigma" if g == 0 else None)
            x.fill_between(xs, s["p5"], s["p95"], color=c, alpha=0.12,
                           label="5-95 %" if g == 0 else None)
            x.plot(xs, s["p50"], "--", color=c, lw=1, label="median" if g == 0 else None)
            sig = lin.get(col)
            if sig is not None:
                sg = _pick(sig[pts], comp) * factor
                if np.isfinite(sg).any():
                    x.plot(xs, s["mean"] + sg, ":", color="k", lw=1.2,
                           label="mean +- linear 1-sigma" if g == 0 else None)
                    x.plot(xs, s["mean"] - sg, ":", color="k", lw=1.2)
        x.set_title(title)
        x.set_ylabel(f"final {title} [{yunit}]")
        x.set_xlabel(_text(f"{key} [{unit}]" if unit else key))
        if ticks is not None:
            x.set_xticks(x_vals, [_text(t) for t in ticks])
        x.legend(loc="best", fontsize=8)


def _over_time(fig, ax, data):
    a = data["attrs"]
    s = data["series_stats"][0]
    t = s["t"] / 3600.0
    n = int(data["stats"]["n"][0])
    fig.suptitle(f"{_text(a['name'])}: error series over {n} Monte Carlo runs")
    for x, (title, yunit, _, comp, factor, q) in zip(ax.ravel(), PANELS):
        st = {name: _pick(s[q][name], comp) * factor for name in ("mean", "std", "p5", "p95",
                                                                  "p50")}
        x.plot(t, st["mean"], color="C0", label="mean")
        x.fill_between(t, st["mean"] - st["std"], st["mean"] + st["std"], color="C0",
                       alpha=0.3, label="mean +- 1 sigma")
        x.fill_between(t, st["p5"], st["p95"], color="C0", alpha=0.12, label="5-95 %")
        x.plot(t, st["p50"], "--", color="C0", lw=1, label="median")
        lin = s.get("linear", {}).get(q)
        if lin is not None:
            sg = _pick(lin, comp) * factor
            x.plot(t, st["mean"] + sg, ":", color="k", label="mean +- linear 1-sigma")
            x.plot(t, st["mean"] - sg, ":", color="k")
        x.set_title(title)
        x.set_ylabel(f"{title} [{yunit}]")
        x.set_xlabel("time [h]")
        x.legend(loc="best", fontsize=8)


def _histograms(fig, ax, data):
    a, summ, lin = data["attrs"], data["summary"], data["linear"]
    ok = np.array([s == "" for s in summ["status"]])
    fig.suptitle(f"{_text(a['name'])}: final errors of {int(ok.sum())} Monte Carlo runs")
    for x, (title, yunit, col, comp, factor, _) in zip(ax.ravel(), PANELS):
        v = _pick(summ[col][ok], comp) * factor
        v = v[np.isfinite(v)]
        if v.size:
            x.hist(v, bins=max(5, min(40, int(np.sqrt(v.size)) + 1)), density=True,
                   color="C0", alpha=0.6, label="runs")
        sig = lin.get(col)
        if sig is not None and v.size:
            sg = float(_pick(sig[0], comp)) * factor
            if np.isfinite(sg) and sg > 0:
                xs = np.linspace(v.mean() - 4 * sg, v.mean() + 4 * sg, 200)
                x.plot(xs, np.exp(-0.5 * ((xs - v.mean()) / sg) ** 2) / (sg * np.sqrt(2 * np.pi)),
                       "k:", label="normal, linear 1-sigma")
        x.set_title(title)
        x.set_xlabel(f"final {title} [{yunit}]")
        x.set_ylabel(f"density [1/{yunit}]")
        x.legend(loc="best", fontsize=8)
