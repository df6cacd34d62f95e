"""The scheme designer: search each family against the budget's linear theory, rank,
confirm the finalists by Monte Carlo through the sweep machinery (docs/design.md).

* ``search(sc, design)``: every candidate of every family (``rins.design.families``)
  predicted by ``rins.design.budget.predict`` and its metric (``predicted_metric``),
  sorted best first;
* ``finalists(ranked, n, sc)``: the best candidate of each family, best first, then the next
  best of any family, up to n;
* ``describe(sc, design, cand, pred)``: each error term's fate under the candidate, the
  term that dominates it, in words;
* ``confirm(sc, design, finals, ...)``: each finalist's Monte Carlo, run by
  ``rins.sweep.runner.execute`` (this process, local processes or a Dask cluster) on the
  seeds of ``rins sweep`` (``run_seed(seed, k)``, the same for every finalist), journaled
  by ``rins.sweep.journal`` so that a stopped design computes only its missing runs;
* ``monte_carlo_metric(metric, rows, sc)``: the metric over the runs and its 95 %
  confidence interval.

Metrics, SI: ``final_horizontal`` (mean over the runs of the horizontal position error at
the end [m]), ``peak_horizontal`` (mean of each run's largest [m]), ``final_heading``
(mean of |heading error| at the end [rad]), ``cep50`` (median of the final horizontal
error [m]).
"""
import math
from dataclasses import dataclass, field

import numpy as np
import yaml

from .budget import N_NAV, not_modelled, predict, site_of, stochastic_sources
from .families import candidates

#: fixed standard normal draws of the predicted metric's distribution (2-D Gaussian
#: position error -> its radial statistics): the prediction is deterministic
_DRAWS = 40000
_Z = np.random.default_rng(26).standard_normal((_DRAWS, 2))
RAD_ARCSEC = 180.0 / math.pi * 3600.0
RAD_S_DEG_H = 180.0 / math.pi * 3600.0
G0 = 9.80665
MIN_RAMP_SAMPLES = 2        # a move's ramp lasts at least two IMU samples


@dataclass
class Ranked:
    """A candidate with its prediction: ``predicted``, ``predicted_sigma`` (the metric's
    1-sigma over runs, SI), ``prediction`` (budget.Prediction); after ``confirm``:
    ``monte_carlo``, ``monte_carlo_interval`` (lo, hi), ``rows`` (the runs' summary rows),
    ``statuses``; after ``describe``: ``dominant`` (text), ``fates`` (list of text)."""
    candidate: object
    predicted: float
    predicted_sigma: float
    prediction: object
    monte_carlo: float = math.nan
    monte_carlo_interval: tuple = (math.nan, math.nan)
    rows: list = field(default_factory=list)
    statuses: list = field(default_factory=list)
    dominant: str = ""
    fates: list = field(default_factory=list)
    note: str = ""


def _J(site):
    """(2, 7): north, east [m] of the state."""
    J = np.zeros((2, N_NAV))
    J[0, 2] = site["RM"]
    J[1, 6] = site["RN"] * math.cos(site["lat"])
    return J


def _radial(mean2, cov2):
    """(mean, std, median) of |x| for x ~ N(mean2, cov2) (2-D), from the fixed draws."""
    w, V = np.linalg.eigh(0.5 * (cov2 + cov2.T))
    L = V * np.sqrt(np.clip(w, 0.0, None))
    r = np.hypot(*(mean2[:, None] + L @ _Z.T))
    return float(r.mean()), float(r.std(ddof=1)), float(np.median(r))


def _folded(m, s):
    """(mean, std) of |h| for h ~ N(m, s^2): the folded normal, closed form."""
    if s <= 0:
        return abs(m), 0.0
    from scipy.special import erf
    mean = s * math.sqrt(2 / math.pi) * math.exp(-m * m / (2 * s * s)) + m * erf(m / (s * math.sqrt(2)))
    return float(mean), float(math.sqrt(max(m * m + s * s - mean * mean, 0.0)))


def predicted_metric(metric, pred, site):
    """(value, 1-sigma over runs) of ``metric`` for Prediction ``pred`` (SI)."""
    J = _J(site)
    if metric == "final_heading":
        r = site["heading_row"]
        m = float(r @ pred.final.sum(axis=0)[3:6])
        s = float(math.sqrt(max(r @ pred.P[3:6, 3:6] @ r, 0.0)))
        return _folded(m, s)
    if metric == "peak_horizontal":
        best = (0.0, 0.0)
        for x, P in zip(pred.boundary_mean, pred.boundary_P):
            mean, std, _ = _radial(J @ x, J @ P @ J.T)
            if mean > best[0]:
                best = (mean, std)
        return best
    mean, std, med = _radial(J @ pred.final.sum(axis=0), J @ pred.P @ J.T)
    if metric == "cep50":
        return med, std
    return mean, std


def search(sc, design, duration=None, progress=None):
    """[Ranked] of every candidate of the design's families, best predicted first (ties
    in the order of the families and parameters)."""
    site = site_of(sc)
    out = []
    for fam in design.families:
        for cand in candidates(fam, design.table, min_ramp=MIN_RAMP_SAMPLES / sc.imu_rate):
            pred = predict(sc, cand.config, duration)
            v, s = predicted_metric(design.metric, pred, site)
            out.append(Ranked(cand, v, s, pred))
            if progress is not None:
                progress()
    order = sorted(range(len(out)), key=lambda i: (out[i].predicted, i))
    return [out[i] for i in order]


def finalists(ranked, n, sc=None):
    """The best of each family (best first), then the next best of any family, up to n;
    with the budget ``sc``, only candidates its scenario can run (the check of every
    scenario value, made on the finalists only: parsing is half a prediction's time)."""
    from ..exceptions import ScenarioError

    def runnable(r):
        if sc is None:
            return True
        try:
            sweep_scenario(sc, r.candidate, 1)
            return True
        except ScenarioError:
            return False
    best, seen = [], set()
    for r in ranked:
        if r.candidate.family not in seen and runnable(r):
            seen.add(r.candidate.family)
            best.append(r)
    out = sorted(best, key=lambda r: r.predicted)[:n]
    for r in ranked:
        if len(out) >= n:
            break
        if r not in best and runnable(r):
            out.append(r)
    return out


def _contribution(metric, site, vec_or_cov, deterministic):
    """The metric's scale of one term alone: |x| of its mean (deterministic) or the RMS
    of its covariance (stochastic), SI."""
    if metric == "final_heading":
        r = site["heading_row"]
        if deterministic:
            return abs(float(r @ vec_or_cov[3:6]))
        return math.sqrt(max(float(r @ vec_or_cov[3:6, 3:6] @ r), 0.0))
    J = _J(site)
    if deterministic:
        return float(np.hypot(*(J @ vec_or_cov)))
    return math.sqrt(max(float(np.trace(J @ vec_or_cov @ J.T)), 0.0))


def _fate(term, pred, k, cand, unrot, axes, axis=2):
    """One line: what the candidate leaves of error term ``term`` to first order
    (``axis``: the index of the table's outer axis in s)."""
    if term.kind == "initial":
        return "initial navigation errors: not modulated by any scheme"
    if cand.family == "none":
        return f"{term.name}: not modulated (the table at rest)"
    d = pred.drift[k]
    if term.sensor == "gyro":
        left = float(np.linalg.norm(d)) * RAD_S_DEG_H
        was = float(np.linalg.norm(unrot.drift[k])) * RAD_S_DEG_H
        if was > 0 and left < 1e-6 * was:
            return (f"{term.name}: averaged out over each {pred.period:.4g} s period (of "
                    f"{was:.3g} deg/h at rest); its swing within the period remains")
        if left < 1e-9:
            # a rate-dependent term (misalignment x table rate) that leaves no drift: what
            # it costs is the attitude error it makes during the moves
            return (f"{term.name}: no drift left over each {pred.period:.4g} s period; "
                    "its swing within the period (during the moves) remains")
        text = f"{term.name}: {left:.3g} deg/h left in n"
        if term.kind in ("scale_factor", "asymmetry", "misalignment") and \
                abs(pred.per_period[k]) * RAD_ARCSEC > 1e-6:
            per = abs(pred.per_period[k]) * RAD_ARCSEC
            if cand.family == "reversing" and term.kind == "asymmetry":
                text += f" ({per / 2:.3g} arcsec per reversal)"
            elif math.isfinite(pred.period):
                text += f" ({per:.3g} arcsec per {pred.period:.4g} s period)"
        elif term.kind == "bias" and term.axis == axis and axes == 1:
            text += " (not modulated: parallel to the single table axis; no single-axis " \
                    "scheme removes it)"
        elif was > 0:
            text += f" ({100 * left / was:.3g} % of it on a table at rest)"
        return text
    left = float(np.linalg.norm(d[:2])) / G0 * 1e6
    was = float(np.linalg.norm(unrot.drift[k][:2])) / G0 * 1e6
    if was > 0 and left < 1e-6 * was:
        return (f"{term.name}: averaged out over each {pred.period:.4g} s period (of "
                f"{was:.3g} ug at rest)")
    if left < 1e-9:
        return (f"{term.name}: no horizontal error left over each {pred.period:.4g} s "
                "period; its swing within the period remains")
    text = f"{term.name}: {left:.3g} ug left in the horizontal"
    if term.kind == "bias" and term.axis == axis and axes == 1:
        text += " (parallel to the table axis: it only enters the vertical channel)"
    elif was > 0:
        text += f" ({100 * left / was:.3g} % of it on a table at rest)"
    return text


def describe(sc, design, r, duration=None):
    """Fill ``r.fates`` (each term's fate under the candidate) and ``r.dominant`` (the
    term or stochastic source with the largest contribution to the metric, in words)."""
    site = site_of(sc)
    pred = predict(sc, r.candidate.config, duration, per_source=True,
                   terms=r.prediction.terms)
    unrot = predict(sc, {"scheme": "none"}, duration, terms=r.prediction.terms)
    fates = [_fate(t, pred, k, r.candidate, unrot, design.table.axes,
                   "xyz".index(sc.turntable.axis))
             for k, t in enumerate(pred.terms)]
    parts = [(_contribution(design.metric, site, pred.final[k], True), fates[k])
             for k in range(len(pred.terms))]
    for name, P in pred.sources.items():
        if P is not None:
            parts.append((_contribution(design.metric, site, P, False),
                          f"{name} (its covariance under this scheme)"))
    r.fates = fates + [f"{n}: covariance under rotation" for n in pred.sources]
    if parts:
        total = math.sqrt(sum(c * c for c, _ in parts)) or 1.0
        c, text = max(parts, key=lambda p: p[0])
        r.dominant = f"{text} [{100 * c * c / total ** 2:.3g} % of the sum of the terms' squares]"
    return r


def axis_bias_line(sc, table):
    """The report's line on the biases along a single table axis ('' when none)."""
    if table.axes != 1:
        return ""
    axis = "xyz".index(sc.turntable.axis)
    parts = []
    b = float(sc.imu.gyro.bias[axis])
    if b:
        parts.append(f"the {sc.turntable.axis} gyro bias ({b * RAD_S_DEG_H:.3g} deg/h)")
    b = float(sc.imu.accel.bias[axis])
    if b:
        parts.append(f"the {sc.turntable.axis} accelerometer bias ({b / G0 * 1e6:.3g} ug)")
    if not parts:
        return ""
    return (f"a single-axis table leaves {' and '.join(parts)} along its axis unmodulated: "
            "no single-axis scheme removes it")


def budget_is_empty(sc):
    """True when the IMU has no error the designer or the Monte Carlo would see."""
    from .budget import error_terms
    return not error_terms(sc) and not stochastic_sources(sc) and not not_modelled(sc) \
        and not any(np.any(np.asarray(getattr(getattr(sc.imu, s), k)) != 0)
                    for s in ("gyro", "accel") for k in ("bias_random_walk", "quantization"))


# ---------------------------------------------------------------------------------
# the Monte Carlo confirmation
# ---------------------------------------------------------------------------------
def turntable_block(sc, cand, written=None):
    """The candidate's ``turntable:`` block merged with the base scenario's gimbal (axes,
    encoder, axis misalignment, lever arm, start angle), as a scenario writes it: those
    the budget ``written`` (its own turntable block) has, or with ``written=None`` all of
    them from the effective scenario."""
    base = written if written is not None else \
        (yaml.safe_load(sc.text) or {}).get("turntable") or {}
    keep = {k: base[k] for k in ("axis", "inner_axis", "encoder", "axis_misalignment",
                                 "lever_arm", "start_angle") if k in base}
    return dict(cand.written, **keep)


def sweep_scenario(sc, cand, runs):
    """The sweep scenario (``sweep: {runs}``) of a finalist: the budget's effective text
    with the candidate's turntable block."""
    from ..config import parse_scenario
    raw = yaml.safe_load(sc.text) or {}
    raw.pop("design", None)
    raw["turntable"] = turntable_block(sc, cand)
    raw["sweep"] = {"runs": runs}
    text = yaml.safe_dump(raw, sort_keys=False, default_flow_style=None, allow_unicode=True,
                          width=100)
    return parse_scenario(text, source=sc.source)


def monte_carlo_metric(metric, rows, sc):
    """(value, (lo, hi)) of ``metric`` over the successful runs' rows, SI: the mean with
    its 95 % Student-t interval, or for cep50 the median with its binomial
    order-statistic interval (at least 95 %); the interval's lower end at least 0."""
    from scipy import stats
    site = site_of(sc)
    ok = [r for r in rows if r is not None and np.isfinite(r["final_horizontal"])]
    if metric == "final_heading":
        v = np.array([abs(float(site["heading_row"] @ np.asarray(r["final_phi"])))
                      for r in ok])
    elif metric == "peak_horizontal":
        v = np.array([r["peak_horizontal"] for r in ok])
    else:
        v = np.array([r["final_horizontal"] for r in ok])
    n = v.size
    if n == 0:
        return math.nan, (math.nan, math.nan)
    if metric == "cep50":
        med = float(np.median(v))
        if n < 3:
            return med, (float(v.min()), float(v.max()))
        s = np.sort(v)
        lo = int(stats.binom.ppf(0.025, n, 0.5))
        hi = int(stats.binom.isf(0.025, n, 0.5))
        return med, (float(s[max(lo - 1, 0)]), float(s[min(hi, n - 1)]))
    mean = float(v.mean())
    if n < 2:
        return mean, (mean, mean)
    half = float(stats.t.ppf(0.975, n - 1) * v.std(ddof=1) / math.sqrt(n))
    return mean, (max(mean - half, 0.0), mean + half)      # the metrics are >= 0


def confirm(sc, design, finals, journal_folder=None, workers=1, scheduler=None,
            discard=False, guard=None, progress=None):
    """Run each finalist's Monte Carlo (``design.runs`` runs, the seeds of ``rins sweep``)
    through ``rins.sweep.runner.execute``; fill ``monte_carlo``, ``monte_carlo_interval``,
    ``rows``, ``statuses``. ``journal_folder``: where each finalist's runs are journaled
    (``<folder>/finalist-<i>.partial``, rins.sweep.journal); runs found there are not
    computed again. ``guard``: the command's SignalGuard (protected writes)."""
    import contextlib
    from pathlib import Path
    from ..sweep.journal import Journal
    from ..sweep.runner import execute
    n = design.runs
    for i, r in enumerate(finals):
        scf = sweep_scenario(sc, r.candidate, n)
        jr = None
        done = set()
        if journal_folder is not None:
            Path(journal_folder).mkdir(exist_ok=True)
            jr = Journal(Path(journal_folder) / f"finalist-{i}", scf.text, False, n)
            done = set(jr.open(discard=discard))
        rows = [None] * n
        statuses = [""] * n
        for run in sorted(done):
            rows[run], _, statuses[run] = jr.read(run)
            if progress is not None:
                progress()
        todo = [k for k in range(n) if k not in done]
        it = execute(scf, todo, False, workers=workers, scheduler=scheduler)
        try:
            for run, row, _, status in it:
                with (guard.protected() if guard is not None else contextlib.nullcontext()):
                    if jr is not None:
                        jr.write(run, row, None, status)
                rows[run], statuses[run] = row, status
                if progress is not None:
                    progress()
        finally:
            it.close()
            if jr is not None:
                jr.close()
        r.rows = rows
        r.statuses = statuses
        ok = [row for row, st in zip(rows, statuses) if not st]
        r.monte_carlo, r.monte_carlo_interval = monte_carlo_metric(design.metric, ok, sc)
        r.note = agreement_note(sc, r)
    return finals


def agreement_note(sc, r):
    """'' when the predicted metric is within 20 % of the Monte Carlo's, else why not."""
    mc, p = r.monte_carlo, r.predicted
    if not (math.isfinite(mc) and mc > 0):
        return "no successful Monte Carlo run"
    ratio = p / mc
    if abs(ratio - 1.0) <= 0.2:
        return ""
    lo, hi = r.monte_carlo_interval
    why = []
    nm = not_modelled(sc)
    if nm:
        why.append("the theory leaves out " + ", ".join(nm))
    if lo <= p <= hi:
        why.append("the prediction is inside the Monte Carlo's 95 % interval (too few runs "
                   "to tell them apart)")
    if not why:
        why.append("the period-averaged first-order theory misses what the simulation has "
                   "(the in-period ripple, second-order terms)")
    return f"predicted / Monte Carlo = {ratio:.3g}: " + "; ".join(why)
