"""``rins sweep``: run a scenario's sweep block into SWEEP.h5, resume it, print its summary.

    rins sweep SCENARIO.yaml [-o SWEEP.h5] [--workers N | --scheduler tcp://HOST:PORT]
               [--series] [--force] [--set KEY=VALUE ...] [-q]
    rins sweep SWEEP.h5 --summary

The output defaults to ``results/<name>-sweep.h5``. Finished runs are journaled in
``SWEEP.h5.partial/`` (``rins.sweep.journal``); a sweep stopped by a signal exits 128 + n
with one line saying how many runs are kept, and the same command computes only the
others. Bad input (scenario, options, an unreachable scheduler) is one ``rins: error:``
line and exit 2; a lost worker exits 1 (resumable).
"""
import os
import sys
from pathlib import Path
from types import SimpleNamespace

from ..constants import ARCSEC_RAD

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
    failed = [(int(r), s) for r, s in zip(data["summary"]["run"], status) if s]
    if failed:
        lines.append("")
        lines.append(f"{len(failed)} run(s) failed; first: run {failed[0][0]}: {failed[0][1]}")
    return "\n".join(lines)


def _point_indices(data, p):
    sizes = [len(data["written"][k]) for k in data["attrs"]["keys"]]
    import numpy as np
    return tuple(int(i) for i in np.unravel_index(p, sizes)) if sizes else ()


def _fail(msg):
    print(f"rins: error: {msg}", file=sys.stderr)
    return 2


def _summary(path):
    from .output import read
    if not Path(path).is_file():
        return _fail(f"'{path}': no such file")
    try:
        data = read(path)
    except ValueError as e:
        return _fail(str(e))
    print(format_summary(data))
    return 0


def _output(args, sc):
    from ..cli import _output_path
    from ..exceptions import ScenarioError
    output = args.output
    if output is None:
        name = sc.name
        if not name or Path(name).name != name or name in (".", "..") or "\\" in name:
            raise ScenarioError("name", name, "a plain file name (no folders) for the default "
                                              "output results/<name>-sweep.h5, or give -o")
        output = str(Path("results") / f"{name}-sweep.h5")
    ns = SimpleNamespace(output=output, scenario=args.scenario, force=args.force)
    return _output_path(ns, sc)


def cmd_sweep(args):
    """The ``rins sweep`` handler (options in ``rins.cli.build_parser``)."""
    from ..config import load_scenario
    from .output import is_sweep_file
    from .runner import connect

    if args.summary and (args.scenario.endswith(".h5") or is_sweep_file(args.scenario)):
        if args.overrides or args.output or args.series or args.scheduler or args.workers:
            return _fail("--summary of a SWEEP.h5 takes no other option")
        return _summary(args.scenario)
    if is_sweep_file(args.scenario):
        return _fail(f"'{args.scenario}' is a SWEEP.h5, not a scenario: add --summary to print "
                     "its statistics")
    if args.workers is not None and args.scheduler is not None:
        return _fail("--workers and --scheduler: give one (the scheduler's cluster has its "
                     "own workers)")
    if args.workers is not None and args.workers < 1:
        return _fail(f"--workers: got {args.workers}, expected a number of processes >= 1")
    client = None
    if args.scheduler is not None:
        # first: an unreachable scheduler is reported within CONNECT_TIMEOUT of the start
        try:
            client = connect(args.scheduler)
        except ValueError as e:
            return _fail(str(e))
    try:
        return _sweep(args, load_scenario(args.scenario, args.overrides), client)
    finally:
        if client is not None:
            client.close()


def _sweep(args, sc, client):
    from ..exceptions import ScenarioError
    from ..interrupts import Interrupted
    from . import journal as _journal
    from .output import assemble
    from .runner import WorkerLost, execute
    if sc.sweep is None:
        raise ScenarioError("sweep", "nothing", "a sweep block such as 'sweep: {runs: 20}' "
                                                "(or --set 'sweep={runs: 20}')")
    try:
        out, missing = _output(args, sc)
    except ValueError as e:
        if type(e).__name__ == "ScenarioError":
            raise
        return _fail(str(e))
    guard = args.guard
    n = sc.sweep.n_runs
    for d in missing:
        d.mkdir(exist_ok=True)
    jr = _journal.Journal(out, sc.text, args.series, n)
    try:
        done = set(jr.open(discard=args.force))
    except _journal.JournalMismatch as e:
        return _fail(str(e))
    todo = [r for r in range(n) if r not in done]
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    where = f"on {args.scheduler}" if client is not None else \
        f"{min(workers, max(len(todo), 1))} local process(es)"
    if not args.quiet:
        print(f"{len(done)} of {n} runs already done, {len(todo)} to compute ({where})",
              flush=True)
    from tqdm import tqdm
    bar = tqdm(total=n, initial=len(done), unit="run", disable=args.quiet, desc=sc.name,
               leave=False)
    runs = execute(sc, todo, args.series, workers=workers, scheduler=client)
    failed = 0
    try:
        try:
            for run, row, series, status in runs:
                with guard.protected():
                    jr.write(run, row, series, status)
                done.add(run)
                failed += bool(status)
                bar.update(1)
        finally:
            with guard.protected():
                runs.close()            # stops the workers of an interrupted sweep
                bar.close()
        # the rename is the point of no return: a signal after it changes nothing
        with guard.protected(final=True):
            assemble(out, sc, jr, force=args.force, before_commit=guard.raise_if_received)
    except Interrupted as e:
        print(f"rins: interrupted ({e.name}); {len(done)} of {n} runs kept in "
              f"'{jr.path}'; the same command computes the others", file=sys.stderr)
        return e.exit_status
    except WorkerLost as e:
        print(f"rins: error: {e}; {len(done)} of {n} runs kept in '{jr.path}'; the same "
              "command computes the others", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"rins: error: cannot write '{out}': {e.strerror or e}; the runs are kept in "
              f"'{jr.path}'", file=sys.stderr)
        return 1
    jr.remove()
    if not args.quiet:
        from .output import read
        print(format_summary(read(out)))
        print(f"wrote {out}")
    if failed:
        print(f"rins: warning: {failed} of {n} runs failed (their status is in "
              f"/summary/status)", file=sys.stderr)
    return 0
