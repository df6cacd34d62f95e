"""``rins design``: the rotation scheme for an IMU error budget (docs/design.md).

    rins design BUDGET.yaml [-o DESIGN.h5] [--json] [--workers N | --scheduler tcp://HOST:PORT]
                [--force] [--set KEY=VALUE ...] [-q]

BUDGET.yaml is a scenario with a ``design:`` block (``rins.config.design``). The command
searches every family's parameters within the table's limits against the linear theory
(``rins.design.search``), confirms the finalists by Monte Carlo through the sweep
machinery (``rins.sweep.runner``: this process, local processes or a Dask cluster; the
runs journaled in ``DESIGN.h5.partial/``, so that the same command resumes a stopped
design), prints the ranked table and the winner as a ``turntable:`` block (``--json``: one
object), and writes DESIGN.h5 (default ``results/<name>-design.h5``) with its figure
beside it (the same name, ``.png``). Bad input (the budget, a table limit no family
meets, an unknown family or metric, a budget with no error at all, the options) is one
``rins: error:`` line and exit 2, nothing written; a failed write or lost worker exit 1
(the journal kept); 128 + n for a signal (the journal kept).
"""
import json
import os
import sys
from pathlib import Path

from . import base


def add_arguments(p):
    base.add_scenario_args(p, json=True)
    p.add_argument("-o", "--output", help="DESIGN.h5 (default results/<name>-design.h5; the "
                                          "figure beside it, .png)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local processes for the Monte Carlo (default: the cores; 1 runs in "
                        "this process)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run the Monte Carlo on an existing dask.distributed cluster")
    p.add_argument("--force", action="store_true", help="overwrite an existing output (and "
                                                        "discard another design's journal)")
    base.add_quiet_arg(p)
    base.add_budget_args(p)


def _design(args):
    """(Scenario, Design, the budget's text) of the budget file with its overrides."""
    import yaml
    from ..config.design import read_design
    from ..config.scenario import apply_overrides
    sc = base.scenario(args)            # the file and every scenario key checked first
    with open(args.scenario, encoding="utf-8") as f:
        raw = apply_overrides(yaml.safe_load(f) or {}, args.overrides)
    args.written_turntable = raw.get("turntable") or {}
    return sc, read_design(raw), yaml.safe_dump(raw, sort_keys=False, width=100)


def _check(sc, design):
    """ScenarioError for a budget with no error, or a table no family meets."""
    from ..design.families import candidates
    from ..design.search import MIN_RAMP_SAMPLES, budget_is_empty
    from ..exceptions import ScenarioError
    if budget_is_empty(sc):
        raise ScenarioError("imu", "no error at all", "a budget with at least one error "
                                                      "term (a bias, scale factor, noise, ...: "
                                                      "docs/sensors.md)")
    counts = {f: len(candidates(f, design.table, MIN_RAMP_SAMPLES / sc.imu_rate)) for f in design.families}
    if not any(counts.values()):
        from ..design.families import MIN_RATE_DEG_S
        t = design.written.get("table") or {}
        fams = ", ".join(design.families)
        if design.table.max_rate < MIN_RATE_DEG_S * 3.141592653589793 / 180:
            raise ScenarioError("design.table.max_rate", t.get("max_rate"),
                                f"a rate of at least {MIN_RATE_DEG_S} deg/s, the slowest any "
                                f"family ({fams}) turns")
        if design.table.axes == 1:
            raise ScenarioError("design.table.axes", t.get("axes", 1),
                                f"2 (a dual-axis table) for the families {fams}, or a "
                                f"single-axis family")
        raise ScenarioError("design.table", t, f"limits that one of the families {fams} can "
                                               "run")
    return [f for f, n in counts.items() if not n]


def main(args):
    from ..sweep.runner import connect
    message = base.workers_error(args)
    if message:
        return base.fail(message)
    sc, design, text = _design(args)
    empty = _check(sc, design)
    default = None if args.output is not None else \
        base.default_name(sc, "results/{name}-design.h5")
    out, missing = base.output_path(args.output, default=default, force=args.force,
                                    inputs=[("budget file", args.scenario)], suffixes=(".h5",))
    figure, _ = base.output_path(str(out.with_suffix(".png")), force=args.force,
                                 inputs=[("budget file", args.scenario)], what="a PNG path")
    from ..design.families import candidates
    from ..design.search import MIN_RAMP_SAMPLES, sweep_scenario
    from .resources import estimate_sweep
    first = next(c for f in design.families for c in candidates(f, design.table, MIN_RAMP_SAMPLES / sc.imu_rate))
    n = design.finalists * design.runs
    workers = 1 if args.scheduler else min(args.workers or os.cpu_count() or 1, n)
    base.check_budget(estimate_sweep(sweep_scenario(sc, first, n), n, False, workers), out,
                      args, "fewer finalists or runs, or a shorter duration")
    client = None
    if args.scheduler is not None:
        try:
            client = connect(args.scheduler)
        except ValueError as e:
            return base.fail(str(e))
    for f in empty:
        print(f"rins: warning: family {f}: no candidate within the table's limits "
              f"(design.table)", file=sys.stderr)
    try:
        return _run(args, sc, design, text, out, figure, missing, workers, client)
    finally:
        if client is not None:
            client.close()


def _run(args, sc, design, text, out, figure, missing, workers, client):
    import shutil
    from ..design import output
    from ..design.search import axis_bias_line, confirm, describe, finalists, search, \
        turntable_block
    from ..sweep.runner import WorkerLost
    from .interrupts import Interrupted
    from tqdm import tqdm
    quiet = args.quiet or args.json
    ranked = search(sc, design)
    finals = finalists(ranked, design.finalists, sc)
    if not quiet:
        print(f"{len(ranked)} candidates in {len(design.families)} families predicted; "
              f"{len(finals)} finalists x {design.runs} runs to confirm "
              f"({'on ' + args.scheduler if client else f'{workers} local process(es)'})",
              flush=True)
    base.make_folders(missing)
    folder = Path(str(out) + ".partial")
    bar = tqdm(total=len(finals) * design.runs, unit="run", disable=quiet, leave=False,
               desc=sc.name)
    try:
        confirm(sc, design, finals, journal_folder=folder, workers=workers, scheduler=client,
                discard=args.force, guard=args.guard, progress=lambda: bar.update(1))
    except Interrupted as e:
        print(f"rins: interrupted ({e.name}); the finished runs are kept in '{folder}'; the "
              "same command computes the others", file=sys.stderr)
        return e.exit_status
    except WorkerLost as e:
        print(f"rins: error: {e}; the finished runs are kept in '{folder}'; the same command "
              "computes the others", file=sys.stderr)
        return base.EXIT_FAIL
    finally:
        bar.close()
    for r in finals:
        describe(sc, design, r)
    # best Monte Carlo first; a finalist without a successful run last
    finals.sort(key=lambda r: (not r.monte_carlo == r.monte_carlo, r.monte_carlo))

    def block_of(cand):
        return turntable_block(sc, cand, args.written_turntable)
    try:
        with args.guard.protected():
            with base.atomic_file(figure) as tmp:
                output.write_figure(tmp, design, ranked, finals)
            with base.atomic_file(out) as tmp:
                output.write_h5(tmp, sc, design, ranked, finals, block_of, text)
    except OSError as e:
        return base.write_failed(out, e, kept=f"the runs are kept in '{folder}'")
    shutil.rmtree(folder, ignore_errors=True)
    if args.json:
        print(json.dumps(output.ranking_json(design, finals, block_of)))
        return base.EXIT_OK
    if not args.quiet:
        print(output.format_table(design, finals))
        line = axis_bias_line(sc, design.table)
        if line:
            print(line)
        print("winner, ready to paste into a scenario:")
        print(output.winner_block(block_of(finals[0].candidate)))
        print(f"wrote {out} and {figure}")
    return base.EXIT_OK
