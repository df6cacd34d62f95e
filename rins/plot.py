"""The figures a navigation engineer looks at first, from a rins dataset (``rins plot``).

A SWEEP.h5 (``rins sweep``) gets the figures of ``rins.sweep.plot`` instead: errors
against the swept key with Monte Carlo bands, or over time, or histograms; an
ESTIMATE.h5 (``rins filter``) those of ``rins.filter.plot``: the errors with the filter's
sigma, NEES, NIS and the bias estimates.

One page of six panels over time (in h, or min up to 2 h, or s up to 2 min), units on
every axis:

1. position error on the ground: north, east and horizontal [m, or km above 10 km] (nmi
   on the right);
2. misalignment phi_E, phi_N (the level errors) [arcsec, arcmin from 1 arcmin, deg from
   1 deg: the unit that reads the largest value best];
3. phi_U and the body heading error, in one such unit (they differ off level: both
   shown, labelled, as docs/conventions.md asks);
4. velocity error east, north, up [m/s];
5. height error [m];
6. the turntable's gimbal angles [deg], modulo 360 (a line broken where it wraps), with
   the rate in the legend of an angle that turns one way; the inner angle only for a
   two-axis table (an inner angle that moves); a table that turns more than
   ``MAX_REVOLUTIONS`` times is drawn over its first revolutions.

The title says what was run (the scenario's name, duration, IMU rate and turntable
scheme, from the stored scenario); legends sit above their panels, never over the data.

Written with matplotlib's Agg backend (no screen needed) as PNG, PDF or SVG by the
suffix of the output, or as one self-contained HTML page with the PNG embedded. What the
user wrote (the file name in the HTML page, the scenario name in the title) is shown as
text: HTML-escaped in the page, drawn without mathtext in the figure.
"""
import base64
import io
from pathlib import Path

import numpy as np

from .axes import angle_unit, fold_offsets, plain_text
from .constants import NMI_M

SUFFIXES = (".png", ".pdf", ".svg", ".html")


def _series(path):
    """The arrays the figure needs, read from dataset ``path`` through the guarded reader
    (``rins.io.hdf5``), each checked (float64, as long as its group's t, the layout's
    width); ValueError (one line: a ``rins.dataset.DatasetFormatError``) when the file is
    not a rins dataset with /error and /truth."""
    from .dataset import _WIDTH
    from .io.hdf5 import open_hdf5
    with open_hdf5(path) as h:
        for g in ("error", "truth"):
            if not h.has(f"/{g}"):
                h.fail(f"/{g}", "a group of a rins run dataset (it is missing)")
        n = h.dataset("/error/t", "f8", (None,)).shape[0]
        out = {k: h.read(f"/error/{k}", "f8", (n,) + ((_WIDTH[k],) if k in _WIDTH else ()))
               for k in ("t", "phi", "dv", "dh", "euler", "north", "east", "horizontal")}
        out["angles"] = h.read("/truth/turntable_angles", "f8", (n, 2))
        name = h.attr("/", "name", required=False)
        out["name"] = name if isinstance(name, str) else Path(path).stem
        out["what"] = _what_was_run(h)
    return out


def _what_was_run(h):
    """'60 h at 100 Hz, turntable continuous 6 deg/s' from the stored scenario's text as
    written (read as YAML by the guarded loader, never run); '' when it cannot tell."""
    from .config.scenario import _load_yaml
    text = h.attr("/", "scenario", required=False)
    try:
        raw = _load_yaml(text, "stored scenario") if isinstance(text, str) else None
    except Exception:               # noqa: BLE001 - a title is not worth an error
        raw = None
    if not isinstance(raw, dict):
        return ""
    tt = raw.get("turntable") if isinstance(raw.get("turntable"), dict) else {}
    scheme = str(tt.get("scheme", "none"))
    parts = [f"{raw['duration']}" if "duration" in raw else "",
             f"at {raw['imu_rate']}" if "imu_rate" in raw else ""]
    table = "no turntable" if scheme == "none" else f"turntable {scheme}" + (
        f" {tt['rate']}" if "rate" in tt and scheme == "continuous" else "")
    return ", ".join(x for x in (" ".join(p for p in parts if p), table) if x)


def _legend(a):
    """The panel's legend above it, outside the data."""
    a.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), ncol=3, fontsize="small",
             frameon=False, borderaxespad=0.2)


def _wrapped_deg(angle, t):
    """(angle modulo 360 [deg] with NaN where it wraps, so that a line breaks there, and
    the times [s] to go with it)."""
    w = np.mod(np.degrees(angle), 360.0)
    jumps = np.flatnonzero(np.abs(np.diff(w)) > 180.0)
    return np.insert(w, jumps + 1, np.nan), np.insert(t, jumps + 1, np.nan)


#: revolutions of the table above which its panel shows the first ones only (a denser
#: sawtooth is a solid block)
MAX_REVOLUTIONS = 40


def _angle_panel(a, t, angles):
    """The turntable panel: each gimbal angle modulo 360 [deg] (the inner one only if it
    moves), its rate in the legend when it turns one way at a constant mean rate; over
    the first revolutions when the run has more than ``MAX_REVOLUTIONS``."""
    travel = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(np.degrees(angles), axis=0)),
                                              axis=0).max(axis=1)])
    end = len(t)
    if travel[-1] > 360.0 * MAX_REVOLUTIONS:
        end = int(np.searchsorted(travel, 4 * 360.0)) + 1
    span = t[end - 1] - t[0]
    scale, unit = (3600.0, "h") if span > 7200 else (60.0, "min") if span > 120 else (1.0, "s")
    for col, label in ((0, "outer (alpha)"), (1, "inner (beta)")):
        x = angles[:, col]
        if col == 1 and not np.any(x != x[0]):
            continue                    # a single-axis table (or an inner axis at rest)
        d = np.diff(x)
        if len(t) > 1 and (np.all(d >= 0) or np.all(d <= 0)) and t[-1] > t[0]:
            label += f", {np.degrees(x[-1] - x[0]) / (t[-1] - t[0]):.4g} deg/s"
        w, tw = _wrapped_deg(x[:end], t[:end])
        a.plot(tw / scale, w, lw=0.9, label=label)
    a.set_ylim(-5, 365)
    a.set_yticks([0, 90, 180, 270, 360])
    a.set_ylabel("turntable angle, modulo 360 [deg]")
    a.set_xlabel(f"time [{unit}]")
    if end < len(t):
        a.set_title(f"the first revolutions of {travel[-1] / 360.0:.0f}", fontsize="small",
                    loc="right")
    _legend(a)



def figure(path):
    """The matplotlib Figure of dataset ``path`` (module docstring), or of a SWEEP.h5
    (its format attribute; ``rins.sweep.plot``)."""
    from .sweep.output import is_sweep_file
    if is_sweep_file(path):
        from .sweep.plot import figure as sweep_figure
        return sweep_figure(path)
    from .filter import plot as estimate_plot
    from .io.hdf5 import open_hdf5
    with open_hdf5(path) as h:
        estimate = estimate_plot.is_estimate(h)
    if estimate:
        return estimate_plot.figure(path)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    d = _series(path)
    span = d["t"][-1] - d["t"][0] if len(d["t"]) else 0.0
    t_scale, t_unit = (3600.0, "h") if span > 7200 else (60.0, "min") if span > 120 else \
        (1.0, "s")
    t = d["t"] / t_scale
    fig, ax = plt.subplots(3, 2, figsize=(12, 10), constrained_layout=True)
    for a in ax.ravel()[1:5]:
        a.sharex(ax[0, 0])              # the angle panel keeps its own time axis
    what = f" ({plain_text(d['what'])})" if d["what"] else ""
    fig.suptitle(f"{plain_text(d['name'])}{what}: navigation errors (computed minus true)")
    a = ax[0, 0]
    k, unit = (1e3, "km") if np.nanmax(np.abs(d["horizontal"]), initial=0.0) > 1e4 else \
        (1.0, "m")
    for key, label in (("north", "north"), ("east", "east"), ("horizontal", "horizontal")):
        a.plot(t, d[key] / k, label=label)
    a.set_ylabel(f"position error [{unit}]")
    _legend(a)
    right = a.secondary_yaxis("right", functions=(lambda x, k=k: x * k / NMI_M,
                                                  lambda n, k=k: n * NMI_M / k))
    right.set_ylabel("[nmi]")
    a = ax[0, 1]
    k, unit = angle_unit(d["phi"][:, :2])
    a.plot(t, d["phi"][:, 0] / k, label="phi_E")
    a.plot(t, d["phi"][:, 1] / k, label="phi_N")
    a.set_ylabel(f"level misalignment [{unit}]")
    _legend(a)
    a = ax[1, 0]
    k, unit = angle_unit(np.stack([d["phi"][:, 2], d["euler"][:, 0]]))
    a.plot(t, d["phi"][:, 2] / k, label="phi_U (azimuth misalignment)")
    a.plot(t, d["euler"][:, 0] / k, "--", label="body heading error")
    a.set_ylabel(f"azimuth / heading error [{unit}]")
    _legend(a)
    a = ax[1, 1]
    for i, c in enumerate("ENU"):
        a.plot(t, d["dv"][:, i], label=f"dV_{c}")
    a.set_ylabel("velocity error [m/s]")
    _legend(a)
    a = ax[2, 0]
    k, unit = (1e3, "km") if np.nanmax(np.abs(d["dh"]), initial=0.0) > 1e4 else (1.0, "m")
    a.plot(t, d["dh"] / k, color="C4")
    a.set_ylabel(f"height error [{unit}]")
    if not np.any(d["dh"]):
        a.text(0.5, 0.6, "0: the vertical channel is held\n(navigation.vertical: fixed)",
               transform=a.transAxes, ha="center", va="center", color="0.4")
    _angle_panel(ax[2, 1], d["t"], d["angles"])
    for a in ax.ravel()[:5]:
        a.set_xlabel(f"time [{t_unit}]")
        a.yaxis.get_major_formatter().set_useOffset(False)
    for a in ax.ravel():
        a.grid(True, alpha=0.3)
    fold_offsets(fig)
    return fig


def html_page(dataset, png):
    """The self-contained HTML page of a figure: the PNG bytes ``png`` embedded, titled by
    the file name of ``dataset``, which is the user's text and so escaped (a file named
    ``<img src=x onerror=alert(1)>.h5`` is shown as that text, never run as markup)."""
    import html
    name = html.escape(Path(dataset).name, quote=True)
    img = base64.b64encode(png).decode("ascii")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
            f"{name}</title></head><body><h1>{name}</h1>"
            f"<img alt='navigation errors of {name}' src='data:image/png;base64,{img}'>"
            "</body></html>\n")


def write_report(dataset, out, force=False):
    """Write the figure of ``dataset`` to ``out`` (.png, .pdf, .svg or .html) atomically;
    ValueError (one line) for a bad suffix or an existing ``out`` without ``force``, and
    FileExistsError for one that appeared while the figure was drawn."""
    import os
    import tempfile
    from .dataset import share
    out = Path(out)
    if out.suffix.lower() not in SUFFIXES:
        raise ValueError(f"-o: got '{out}', expected a file ending in {', '.join(SUFFIXES)}")
    if out.exists() and not force:
        raise ValueError(f"output '{out}' exists; pass force=True to overwrite it")
    if out.is_dir():
        raise ValueError(f"output '{out}' is a folder; expected a file path")
    fig = figure(dataset)
    import matplotlib.pyplot as plt
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=out.name + ".", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            if out.suffix.lower() == ".html":
                buf = io.BytesIO()
                fig.savefig(buf, format="png", dpi=110)
                f.write(html_page(dataset, buf.getvalue()).encode())
            else:
                fig.savefig(f, format=out.suffix.lower()[1:], dpi=110)
        share(tmp)
        if force:
            os.replace(tmp, out)
        else:
            # another report made meanwhile is not replaced: a hard link fails on an
            # existing name (FileExistsError), where a rename would replace it
            os.link(tmp, out)
            os.unlink(tmp)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        plt.close(fig)
    return out
