"""What ``rins design`` writes and prints: DESIGN.h5 (format ``rins-design 1``), its figure,
the ranked table, the winner's ``turntable:`` block and the ``--json`` object
(docs/design.md, "DESIGN.h5").

SI inside every array (m, rad); the printed table in m (horizontal metrics) or arcsec
(heading)."""
import json
import math

import numpy as np
import yaml

from ..config.design import METRICS

FORMAT = "rins-design 1"
ROW_KEYS = ("final_horizontal", "peak_horizontal", "final_dlat", "final_dlon")


def _unit_scale(metric):
    """(factor from SI, unit) of the printed metric."""
    return (180 / math.pi * 3600, "arcsec") if metric == "final_heading" else (1.0, "m")


def ranking_json(design, finals, block_of):
    """The ``--json`` object: ``{"metric", "ranking": [...]}``, best first, SI."""
    def num(x):
        return None if not math.isfinite(x) else float(x)
    return {"metric": design.metric,
            "ranking": [{"turntable": block_of(r.candidate), "predicted": num(r.predicted),
                         "predicted_sigma": num(r.predicted_sigma),
                         "monte_carlo": num(r.monte_carlo),
                         "monte_carlo_interval": [num(r.monte_carlo_interval[0]),
                                                  num(r.monte_carlo_interval[1])],
                         "dominant": r.dominant} for r in finals]}


def format_table(design, finals):
    """The ranked table of the finalists (best Monte Carlo first)."""
    f, unit = _unit_scale(design.metric)
    lines = [f"metric: {design.metric} [{unit}], {design.runs} Monte Carlo run(s) per finalist",
             f"{'#':>2} {'scheme and parameters':<46} {'predicted':>10} {'+-1 sigma':>10} "
             f"{'Monte Carlo':>11} {'95 % interval':>21}"]
    for i, r in enumerate(finals, 1):
        lo, hi = r.monte_carlo_interval
        lines.append(f"{i:>2} {r.candidate.label:<46} {r.predicted * f:>10.4g} "
                     f"{r.predicted_sigma * f:>10.3g} {r.monte_carlo * f:>11.4g} "
                     f"[{lo * f:>9.4g}, {hi * f:>9.4g}]")
        lines.append(f"   dominated by {r.dominant}")
        if r.note:
            lines.append(f"   note: {r.note}")
    return "\n".join(lines)


def winner_block(block):
    """The winner as a ``turntable:`` block ready to paste into a scenario."""
    return yaml.safe_dump({"turntable": block}, sort_keys=False, default_flow_style=False,
                          allow_unicode=True, width=100).rstrip()


def write_h5(path, sc, design, ranked, finals, block_of, budget_text):
    """DESIGN.h5 at ``path`` (a temporary path the caller renames): every candidate's
    prediction, every finalist's Monte Carlo rows."""
    import h5py
    str_t = h5py.string_dtype()
    with h5py.File(path, "w", track_order=True) as h:
        h.attrs.update(format=FORMAT, metric=design.metric, metric_unit=METRICS[design.metric],
                       budget=budget_text, name=sc.name, seed=int(sc.seed),
                       runs_per_finalist=int(design.runs),
                       winner=json.dumps(block_of(finals[0].candidate)) if finals else "")
        c = h.create_group("candidates")
        c.create_dataset("label", data=[r.candidate.label for r in ranked], dtype=str_t)
        c.create_dataset("family", data=[r.candidate.family for r in ranked], dtype=str_t)
        c.create_dataset("turntable", data=[json.dumps(block_of(r.candidate)) for r in ranked],
                         dtype=str_t)
        for key in ("predicted", "predicted_sigma"):
            d = c.create_dataset(key, data=np.array([getattr(r, key) for r in ranked]))
            d.attrs["units"] = METRICS[design.metric]
        g = h.create_group("finalists")
        g.create_dataset("label", data=[r.candidate.label for r in finals], dtype=str_t)
        g.create_dataset("turntable", data=[json.dumps(block_of(r.candidate)) for r in finals],
                         dtype=str_t)
        g.create_dataset("dominant", data=[r.dominant for r in finals], dtype=str_t)
        g.create_dataset("note", data=[r.note for r in finals], dtype=str_t)
        g.create_dataset("fates", data=["\n".join(r.fates) for r in finals], dtype=str_t)
        for key in ("predicted", "predicted_sigma", "monte_carlo"):
            d = g.create_dataset(key, data=np.array([getattr(r, key) for r in finals]))
            d.attrs["units"] = METRICS[design.metric]
        d = g.create_dataset("monte_carlo_interval",
                             data=np.array([r.monte_carlo_interval for r in finals]).reshape(-1, 2))
        d.attrs["units"] = METRICS[design.metric]
        for i, r in enumerate(finals):
            rg = g.create_group(f"runs/{i}")
            for key in ROW_KEYS:
                v = np.array([np.nan if row is None else float(row[key]) for row in r.rows])
                rg.create_dataset(key, data=v).attrs["units"] = "m" if "horizontal" in key \
                    else "rad"
            phi = np.array([np.full(3, np.nan) if row is None else np.asarray(row["final_phi"])
                            for row in r.rows]).reshape(-1, 3)
            rg.create_dataset("final_phi", data=phi).attrs["units"] = "rad"
            rg.create_dataset("status", data=list(r.statuses), dtype=str_t)


def write_figure(path, design, ranked, finals):
    """Two panels: every candidate's predicted metric by family; the finalists' predicted
    metric (+-1 sigma) beside their Monte Carlo metric (95 % interval)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    f, unit = _unit_scale(design.metric)
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    fams = list(dict.fromkeys(r.candidate.family for r in ranked))
    for i, fam in enumerate(fams):
        v = [r.predicted * f for r in ranked if r.candidate.family == fam]
        a.scatter(np.full(len(v), i) + np.linspace(-0.25, 0.25, len(v)), v, s=12)
    a.set_xticks(range(len(fams)), fams, rotation=20)
    a.set_yscale("log")
    a.set_ylabel(f"predicted {design.metric} [{unit}]")
    a.set_title("every candidate (linear theory)")
    x = np.arange(len(finals))
    b.errorbar(x - 0.1, [r.predicted * f for r in finals],
               yerr=[r.predicted_sigma * f for r in finals], fmt="o", label="predicted +-1 sigma")
    mc = np.array([r.monte_carlo * f for r in finals])
    lo = np.array([r.monte_carlo_interval[0] * f for r in finals])
    hi = np.array([r.monte_carlo_interval[1] * f for r in finals])
    b.errorbar(x + 0.1, mc, yerr=[mc - lo, hi - mc], fmt="s", label="Monte Carlo, 95 % interval")
    b.set_xticks(x, [r.candidate.label for r in finals], rotation=20, ha="right", fontsize=7)
    b.set_ylabel(f"{design.metric} [{unit}]")
    b.set_title("finalists, best Monte Carlo first")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def read(path):
    """{'attrs', 'candidates': {...}, 'finalists': {...}} of a DESIGN.h5 (SI)."""
    import h5py
    with h5py.File(path, "r") as h:
        return _read(h)


def _read(h):
    out = {"attrs": dict(h.attrs)}
    for grp in ("candidates", "finalists"):
        out[grp] = {k: h[grp][k][()] for k in h[grp] if k != "runs"}
    return out
