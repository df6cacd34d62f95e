"""The figure of an ESTIMATE.h5 (``rins plot ESTIMATE.h5``, written by ``rins filter``):
what a filter developer reads to judge the filter, units on every axis.

Ten panels over time (h, or min up to 2 h, or s up to 2 min):

* the position error north, east and up [m], each with the filter's +-1 sigma (band)
  and +-3 sigma (dashed) about zero (``/error`` against ``/sigma``'s north, east, up);
* the velocity error E, N, U [m/s] with +-3 sigma of each;
* the level misalignment phi_E, phi_N and the azimuth misalignment phi_U [arcsec, arcmin
  or deg] with +-3 sigma (phi_U also +-1 sigma);
* the NEES of the navigation states with its chi-square 95 % band for their ``dof``;
* the NIS of each stream per epoch over its scalar updates (``nis / dof``, 1 for a
  consistent filter) with the 95 % band of chi2(dof) / dof;
* the gyro [deg/h] and accelerometer [ug] bias estimates of each axis with +-1 sigma,
  and the true total bias where the dataset stores it (``/truth/imu_errors``).

An estimate of a record without /truth (``rins filter --align``) has no /error and no
/nees: the panels then draw the filter's sigma alone and say that there is no NEES.

Aiding outages (a gap of more than 2.5 epochs in ``/aiding/<sensor>/t``) are shaded grey
in every panel over time. Legends sit above their panels; the title names the dataset
and the streams fused.
"""
from pathlib import Path

import numpy as np

from ..axes import angle_unit, fold_offsets, plain_text
from ..constants import DEG_H_RAD_S

UG = 9.80665e-6                 # m/s^2 per micro-g


def is_estimate(h):
    """Whether the open file ``h`` (``rins.io.hdf5.HDF5File``) is an ESTIMATE.h5."""
    return h.has("/sigma") and h.has("/estimate")


def _read(path):
    from ..dataset import _WIDTH
    from ..io.hdf5 import open_hdf5
    d = {}
    with open_hdf5(path) as h:
        n = h.dataset("/sigma/t", "f8", (None,)).shape[0]

        def rows(g, k):
            return h.read(f"/{g}/{k}", "f8", (n,) + ((_WIDTH[k],) if k in _WIDTH else
                                                    (3,) if k.endswith("_bias") else ()))
        d["t"] = rows("sigma", "t")
        # a record filtered without /truth has no /error and no /nees: sigma alone
        d["truth"] = h.has("/error")
        for k in ("north", "east", "dh", "dv", "phi"):
            d[k] = rows("error", k) if d["truth"] else None
        d["sigma"] = {k: rows("sigma", k) for k in ("north", "east", "up", "dv", "phi",
                                                    "gyro_bias", "accel_bias")}
        d["estimate"] = {k: rows("estimate", k) for k in ("gyro_bias", "accel_bias")}
        d["nees"] = rows("nees", "nees") if h.has("/nees") else None
        d["dof"] = int(h.attr("/nees", "dof", "int")) if h.has("/nees") else 0
        d["truth_bias"] = {k: rows("truth/imu_errors", k) for k in ("gyro_bias", "accel_bias")
                           if h.has(f"/truth/imu_errors/{k}")}
        d["nis"] = {}
        if h.has("/innovation"):
            for s in h.group("/innovation"):
                g = f"/innovation/{s}/epoch"
                m = h.dataset(g + "/t", "f8", (None,)).shape[0]
                d["nis"][s] = tuple(h.read(f"{g}/{k}", "f8", (m,)) for k in ("t", "nis", "dof"))
        d["epochs"] = {}
        if h.has("/aiding"):
            for s in h.group("/aiding"):
                m = h.dataset(f"/aiding/{s}/t", "f8", (None,)).shape[0]
                d["epochs"][s] = h.read(f"/aiding/{s}/t", "f8", (m,))
        name = h.attr("/", "name", required=False)
        d["name"] = name if isinstance(name, str) else Path(path).stem
        fused = h.attr("/", "filter_aiding", required=False)
        d["fused"] = fused if isinstance(fused, str) else ""
    return d


def outages(epochs):
    """[(start, end)] [s] of the gaps in aiding epoch times ``epochs`` [s] longer than
    2.5 times their median interval."""
    if epochs.shape[0] < 3:
        return []
    dt = np.diff(epochs)
    step = np.median(dt)
    return [(epochs[i], epochs[i + 1]) for i in np.flatnonzero(dt > 2.5 * step)]


def _banded(a, t, err, sig, color, label, one_sigma=True):
    if err is not None:
        a.plot(t, err, color=color, lw=1.0, label=label)
    else:                   # no truth: the filter's sigma alone, labelled with the axis
        a.plot([], [], color=color, lw=1.0, label=label.replace("error", "sigma"))
    if one_sigma:
        a.fill_between(t, -sig, sig, color=color, alpha=0.15, lw=0)
    a.plot(t, 3 * sig, "--", color=color, lw=0.8)
    a.plot(t, -3 * sig, "--", color=color, lw=0.8)


def figure(path):
    """The matplotlib Figure of ESTIMATE.h5 ``path`` (module docstring)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from scipy.stats import chi2
    d = _read(path)
    span = d["t"][-1] - d["t"][0] if d["t"].shape[0] else 0.0
    scale, unit = (3600.0, "h") if span > 7200 else (60.0, "min") if span > 120 else \
        (1.0, "s")
    t = d["t"] / scale
    fig, ax = plt.subplots(5, 2, figsize=(13, 17), sharex=True, layout="constrained")
    fused = f", fused: {plain_text(d['fused'])}" if d["fused"] else ""
    what = "filter errors against the truth, with the filter's sigma" if d["truth"] else \
        "the filter's sigma (no /truth to score it against)"
    fig.suptitle(f"{plain_text(d['name'])}: {what}{fused}")
    s = d["sigma"]
    for a, key, sk, label in ((ax[0, 0], "north", "north", "north"),
                              (ax[0, 1], "east", "east", "east"),
                              (ax[1, 0], "dh", "up", "up (height)")):
        _banded(a, t, d[key], s[sk], "C0", f"{label} error")
        a.set_ylabel(f"{label} position error [m]")
    a = ax[1, 1]
    for i, c in enumerate("ENU"):
        _banded(a, t, d["dv"][:, i] if d["truth"] else None, s["dv"][:, i], f"C{i}",
                f"dV_{c}", one_sigma=False)
    a.set_ylabel("velocity error [m/s]")
    phi = d["phi"] if d["truth"] else np.zeros_like(s["phi"])
    k, au = angle_unit(np.concatenate([phi[:, :2].ravel(), 3 * s["phi"][:, :2].ravel()]))
    a = ax[2, 0]
    for i, c in enumerate("EN"):
        _banded(a, t, d["phi"][:, i] / k if d["truth"] else None, s["phi"][:, i] / k,
                f"C{i}", f"phi_{c}", one_sigma=False)
    a.set_ylabel(f"level misalignment [{au}]")
    k, au = angle_unit(np.concatenate([phi[:, 2], 3 * s["phi"][:, 2]]))
    a = ax[2, 1]
    _banded(a, t, d["phi"][:, 2] / k if d["truth"] else None, s["phi"][:, 2] / k, "C2",
            "phi_U (azimuth)")
    a.set_ylabel(f"azimuth misalignment [{au}]")
    a = ax[3, 0]
    if d["nees"] is not None:
        lo, hi = chi2.ppf([0.025, 0.975], d["dof"])
        a.semilogy(t[1:], d["nees"][1:], color="C0", lw=0.8,
                   label=f"NEES ({d['dof']} states)")
        a.axhspan(lo, hi, color="C2", alpha=0.15, label="chi-square 95 %")
        a.axhline(d["dof"], color="C2", lw=0.8)
    else:
        a.text(0.5, 0.5, "no NEES: the file has no /truth", ha="center", va="center",
               transform=a.transAxes)
    a.set_ylabel("NEES [1]")
    a = ax[3, 1]
    for i, (sensor, (te, nis, dof)) in enumerate(sorted(d["nis"].items())):
        if te.shape[0]:
            m = int(np.median(dof))
            a.semilogy(te / scale, nis / dof, ".", ms=2, color=f"C{i}",
                       label=f"{sensor}: NIS / dof (mean {nis.sum() / dof.sum():.3g})")
            lo, hi = chi2.ppf([0.025, 0.975], m) / m
            a.axhspan(lo, hi, color=f"C{i}", alpha=0.1)
    a.axhline(1.0, color="k", lw=0.8)
    a.set_ylabel("NIS per scalar update [1]")
    for a, key, factor, bu, label in ((ax[4, 0], "gyro_bias", DEG_H_RAD_S, "deg/h", "gyro"),
                                      (ax[4, 1], "accel_bias", UG, "ug", "accel")):
        est, sg = d["estimate"][key] / factor, s[key] / factor
        for i, c in enumerate("xyz"):
            a.plot(t, est[:, i], color=f"C{i}", lw=1.0, label=f"{label} {c}")
            a.fill_between(t, est[:, i] - sg[:, i], est[:, i] + sg[:, i], color=f"C{i}",
                           alpha=0.15, lw=0)
            if key in d["truth_bias"]:
                a.plot(t, d["truth_bias"][key][:, i] / factor, ":", color=f"C{i}", lw=1.2,
                       label="true (/truth/imu_errors)" if i == 0 else None)
        a.set_ylabel(f"{label} bias estimate [{bu}]")
    shaded = [(s0 / scale, s1 / scale) for ep in d["epochs"].values() for s0, s1 in outages(ep)]
    for a in ax.ravel():
        for s0, s1 in shaded:
            a.axvspan(s0, s1, color="0.5", alpha=0.15, lw=0)
        a.grid(True, alpha=0.3)
        if a.get_yscale() == "linear":
            a.yaxis.get_major_formatter().set_useOffset(False)
    for a in ax.ravel():
        handles, labels = a.get_legend_handles_labels()
        extra = []
        if a in (ax[0, 0], ax[0, 1], ax[1, 0], ax[2, 1]):
            extra = [Patch(color="C0" if a is not ax[2, 1] else "C2", alpha=0.15,
                           label="+-1 sigma"),
                     Line2D([], [], ls="--", color="0.3", lw=0.8, label="+-3 sigma")]
        elif a in (ax[1, 1], ax[2, 0]):
            extra = [Line2D([], [], ls="--", color="0.3", lw=0.8, label="+-3 sigma")]
        elif a in (ax[4, 0], ax[4, 1]):
            extra = [Patch(color="0.3", alpha=0.15, label="+-1 sigma")]
            if d["truth_bias"]:
                extra.append(Line2D([], [], ls=":", color="0.3", label="truth"))
        if shaded:
            extra.append(Patch(color="0.5", alpha=0.15, label="aiding outage"))
        a.legend(handles=handles + extra, loc="lower left", bbox_to_anchor=(0.0, 1.0),
                 ncol=4, fontsize="small", frameon=False, borderaxespad=0.2)
    for a in ax[-1]:
        a.set_xlabel(f"time [{unit}]")
    fold_offsets(fig)
    return fig
