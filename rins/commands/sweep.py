"""``rins sweep``: run a scenario's sweep block into SWEEP.h5, resume it, print its summary.

    rins sweep SCENARIO.yaml [-o SWEEP.h5] [--workers N | --scheduler tcp://HOST:PORT]
               [--series] [--force] [--set KEY=VALUE ...] [-q]
    rins sweep SWEEP.h5 --summary

The output defaults to ``results/<name>-sweep.h5``. A scenario with a ``filter:`` block
runs the filter on every run (``rins.sweep.filtered``, docs/sweep.md). Finished runs are
journaled in ``SWEEP.h5.partial/`` (``rins.sweep.journal``); a sweep stopped by a signal exits 128 + n
with one line saying how many runs are kept, and the same command computes only the
others. Bad input (scenario, options, an unreachable scheduler) is one ``rins: error:``
line and exit 2; a lost worker exits 1 (resumable).
"""
import os
import sys
from pathlib import Path

from . import base


def add_arguments(p):
    base.add_scenario_args(p)
    p.add_argument("-o", "--output", help="SWEEP.h5 (default results/<name>-sweep.h5)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local processes (default: the cores; 1 runs in this process)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on an existing dask.distributed cluster instead")
    p.add_argument("--series", action="store_true",
                   help="also store each run's error series (/runs/<run>/error)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output "
                                                        "(and discard another sweep's journal)")
    p.add_argument("--summary", action="store_true",
                   help="with a SWEEP.h5 in place of the scenario: print its statistics")
    base.add_quiet_arg(p)
    base.add_budget_args(p)


def _summary(path):
    from ..sweep.output import read
    from ..sweep.stats import format_summary
    if not Path(path).is_file():
        return base.fail(f"'{path}': no such file")
    try:
        data = read(path)
    except ValueError as e:
        return base.fail(str(e))
    print(format_summary(data))
    return base.EXIT_OK


def main(args):
    from ..sweep.output import is_sweep_file
    from ..sweep.runner import connect

    if args.summary and (args.scenario.endswith(".h5") or is_sweep_file(args.scenario)):
        if args.overrides or args.output or args.series or args.scheduler or args.workers:
            return base.fail("--summary of a SWEEP.h5 takes no other option")
        return _summary(args.scenario)
    if is_sweep_file(args.scenario):
        return base.fail(f"'{args.scenario}' is a SWEEP.h5, not a scenario: add --summary to "
                         "print its statistics")
    message = base.workers_error(args)
    if message:
        return base.fail(message)
    if args.summary:
        return base.fail(f"--summary: got '{args.scenario}', which is not a SWEEP.h5; the "
                         "summary is of a finished sweep (without --summary: run it)")
    client = None
    if args.scheduler is not None:
        # first: an unreachable scheduler is reported within CONNECT_TIMEOUT of the start
        try:
            client = connect(args.scheduler)
        except ValueError as e:
            return base.fail(str(e))
    try:
        return _sweep(args, base.scenario(args), client)
    finally:
        if client is not None:
            client.close()


def _sweep(args, sc, client):
    from ..exceptions import ScenarioError
    from ..sweep import journal as _journal
    if sc.sweep is None:
        raise ScenarioError("sweep", "nothing", "a sweep block such as 'sweep: {runs: 20}' "
                                                "(or --set 'sweep={runs: 20}')")
    default = None if args.output is not None else \
        base.default_name(sc, "results/{name}-sweep.h5")
    out, missing = base.output_path(args.output, default=default, force=args.force,
                                    inputs=[("scenario file", args.scenario)])
    n = sc.sweep.n_runs
    from .resources import estimate_sweep
    workers = 1 if client is not None else min(args.workers or os.cpu_count() or 1, n)
    est = estimate_sweep(sc, n, args.series, workers)
    if sc.filter is not None:
        est = _with_filter(est, sc, n, workers)
    base.check_budget(est, out, args,
                      "fewer runs or grid points, a shorter duration or no --series")
    base.make_folders(missing)
    jr = _journal.Journal(out, sc.text, args.series, n)
    try:
        done = set(jr.open(discard=args.force))
    except _journal.JournalMismatch as e:
        return base.fail(str(e))
    try:
        return _run_journaled(args, sc, client, out, jr, done)
    finally:
        jr.close()


#: scalar rows of one epoch of each aiding sensor (those of ``rins filter``'s estimate: a
#: command does not import another's module)
FILTER_ROWS = {"gnss": 6, "baro": 1, "odometer": 1, "zupt": 3, "position": 3}


def _with_filter(est, sc, runs, workers):
    """The ``resources.Estimate`` ``est`` of a sweep with the filter of each run beside it
    (``rins.sweep.filtered``): each worker also writes its run's dataset with /imu to a
    temporary file and holds the filter's result; the filter's seconds a run (those of
    ``rins filter`` without its start) on each worker in turn."""
    from dataclasses import replace
    from .resources import (IMU_SAMPLE_DISK, ROW_DISK, SECONDS, estimate_filter,
                            speed_factor)
    streams = sc.filter.streams(sc.aiding)
    f = estimate_filter(sc, sum(sc.aiding[s].rate * FILTER_ROWS[s] for s in streams))
    per_run = f.seconds - speed_factor() * SECONDS["start"]
    temp = (sc.n_steps + 1) * IMU_SAMPLE_DISK + sc.n_out * ROW_DISK
    return replace(est, memory=max(est.memory, f.memory),
                   disk=est.disk + workers * temp + runs * sc.n_out * 6 * 8 * 2,
                   seconds=est.seconds + per_run * -(-runs // max(workers, 1)))


def _same_runs(sc, todo, done):
    """(runs to compute, {computed run: [runs that are the same]}, [(run done, run that
    is the same)]) of the runs ``todo`` of sweep scenario ``sc``: run k of a grid point
    that is the same scenario as an earlier point (``Sweep.representatives``: a table at
    rest whatever its rate) is that point's run k, copied rather than computed."""
    sw = sc.sweep
    rep = sw.representatives(sc.turntable.scheme)
    compute, copies, from_journal = [], {}, []
    for run in todo:
        p, k = sw.locate(run)
        r0 = rep[p] * sw.runs + k
        if r0 == run:
            compute.append(run)
        elif r0 in done:
            from_journal.append((r0, run))
        else:
            copies.setdefault(r0, []).append(run)
    return compute, copies, from_journal


def _run_journaled(args, sc, client, out, jr, done):
    """Compute the runs not in ``done`` into journal ``jr``, then assemble ``out``."""
    from ..sweep.output import assemble
    from ..sweep.runner import WorkerLost, execute
    from ..sweep.stats import format_summary
    from .interrupts import Interrupted
    guard = args.guard
    n = sc.sweep.n_runs
    todo = [r for r in range(n) if r not in done]
    compute, copies, from_journal = _same_runs(sc, todo, done)
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    where = f"on {args.scheduler}" if client is not None else \
        f"{min(workers, max(len(compute), 1))} local process(es)"
    if jr.recomputed:
        print(f"rins: warning: {jr.recomputed} damaged run file(s) in '{jr.path}' removed; "
              "those runs are computed again", file=sys.stderr)
    if not args.quiet:
        same = len(todo) - len(compute)
        print((f"{len(done)} of {n} runs already done, " if done else "")
              + f"{len(compute)} to compute ({where})"
              + (f", {same} the same as another grid point's (copied)" if same else ""),
              flush=True)
    from tqdm import tqdm
    bar = tqdm(total=n, initial=len(done), unit="run", disable=args.quiet, desc=sc.name,
               leave=False)
    failed = 0
    for r0, run in from_journal:         # a resumed sweep: its copies of runs done before
        with guard.protected():
            jr.write(run, *jr.read(r0))
        done.add(run)
        bar.update(1)
    runs = execute(sc, compute, args.series, workers=workers, scheduler=client)
    try:
        try:
            for run, row, series, status in runs:
                with guard.protected():
                    for r in (run, *copies.get(run, ())):
                        jr.write(r, row, series, status)
                        done.add(r)
                        failed += bool(status)
                bar.update(1 + len(copies.get(run, ())))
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
        return base.EXIT_FAIL
    except OSError as e:
        print(f"rins: error: cannot write '{out}': {e.strerror or e}; the runs are kept in "
              f"'{jr.path}'", file=sys.stderr)
        return base.EXIT_FAIL
    jr.remove()
    if not args.quiet:
        from ..sweep.output import read
        print(format_summary(read(out)))
        print(f"wrote {out}")
    if failed:
        print(f"rins: warning: {failed} of {n} runs failed (their status is in "
              f"/summary/status)", file=sys.stderr)
    # a sweep none of whose runs succeeded has no result, though its file says why
    return base.EXIT_FAIL if n and failed == n else base.EXIT_OK
