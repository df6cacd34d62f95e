"""Command line: ``rins run``, ``rins theory``, ``rins validate``, ``rins allan``.

Errors in the user's input (the scenario, the options, the output path) end the program
with one line on stderr, ``rins: error: ...``, and exit status 2; nothing is written.
A run ended by a signal prints one line and exits 128 + the signal number (130 SIGINT,
143 SIGTERM, 129 SIGHUP); a failed write (full disk, I/O error) one line and exit 1. In
every case the temporary file is removed and an existing output is left as it was:
the replacing rename is the last thing a run does. ``rins validate`` exits 1 when a term
fails its tolerance.
"""
import argparse
import gc
import json
import sys
from pathlib import Path

from .interrupts import Interrupted, SignalGuard

EXIT_FAIL = 1
EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one ``rins: error:`` line (not usage + message)."""

    def error(self, message):
        raise _UsageError(" ".join(message.split()))


class _UsageError(Exception):
    pass


def _add_scenario_args(p):
    p.add_argument("scenario", help="scenario YAML file")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help='override a scenario key, e.g. --set duration="2 h" (repeatable)')


def build_parser():
    p = _Parser(prog="rins", description="Rotation-modulated SINS simulator")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="simulate a scenario into an HDF5 dataset")
    _add_scenario_args(r)
    r.add_argument("-o", "--output", help="HDF5 file (default results/<name>.h5)")
    r.add_argument("--force", action="store_true", help="overwrite an existing output file")
    r.add_argument("--imu", action="store_true", help="also store full-rate increments in /imu")
    r.add_argument("--chunk", type=int, default=None, help="samples per kernel call")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")
    r.add_argument("--max-memory", default="8 GiB", metavar="SIZE",
                   help="refuse a run that needs more memory (default 8 GiB)")
    r.add_argument("--max-disk", default=None, metavar="SIZE",
                   help="refuse a run that writes more (default: the free space)")

    t = sub.add_parser("theory", help="linear-theory constant terms for a scenario")
    _add_scenario_args(t)
    t.add_argument("--json", action="store_true", help="print one JSON object")

    v = sub.add_parser("validate", help="nonlinear simulation against the linear theory")
    _add_scenario_args(v)
    v.add_argument("--json", action="store_true", help="print one JSON object")

    a = sub.add_parser("allan", help="Allan deviation of the scenario's IMU at rest")
    _add_scenario_args(a)
    a.add_argument("-o", "--output", help="figure (PNG) of the Allan deviation per axis")
    a.add_argument("--json", action="store_true", help="print one JSON object")
    a.add_argument("--duration", default=None, metavar="TIME",
                   help="length of the stationary record (default: the scenario's duration)")

    sw = sub.add_parser("sweep", help="Monte Carlo runs and parameter sweeps into SWEEP.h5 "
                                      "(the scenario's sweep block; docs/sweep.md)")
    _add_scenario_args(sw)
    sw.add_argument("-o", "--output", help="SWEEP.h5 (default results/<name>-sweep.h5)")
    sw.add_argument("--workers", type=int, default=None, metavar="N",
                    help="local processes (default: the cores; 1 runs in this process)")
    sw.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                    help="run on an existing dask.distributed cluster instead")
    sw.add_argument("--series", action="store_true",
                    help="also store each run's error series (/runs/<run>/error)")
    sw.add_argument("--force", action="store_true", help="overwrite an existing output "
                                                         "(and discard another sweep's journal)")
    sw.add_argument("--summary", action="store_true",
                    help="with a SWEEP.h5 in place of the scenario: print its statistics")
    sw.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")

    from .filter.command import add_parser as add_filter_parser
    add_filter_parser(sub)

    mz = sub.add_parser("mechanize", help="navigate a recorded IMU stream (rins.mechanize)")
    mz.add_argument("record", help="a rins dataset with /imu, a gnss-ins-sim or PSINS folder, "
                                   "or a CSV (docs/motion.md)")
    mz.add_argument("-o", "--output", required=True, help="HDF5 file (the layout of rins run)")
    mz.add_argument("--scenario", default=None, help="scenario whose navigation block is used")
    mz.add_argument("--set", dest="overrides", action="append", default=[],
                    metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    mz.add_argument("--init", action="append", default=[], metavar="KEY=VALUE",
                    help="initial lat, lon, h, heading, pitch, roll, vE, vN, vU, e.g. "
                         "--init 'heading=10 deg' (repeatable; default: the reference)")
    mz.add_argument("--layout", choices=("rins", "gnss-ins-sim", "psins", "csv", "hdf5"),
                    default=None, help="the record's layout (default: detected)")
    mz.add_argument("--force", action="store_true", help="overwrite an existing output file")
    mz.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")

    pl = sub.add_parser("plot", help="figures of a dataset's errors and turntable angles")
    pl.add_argument("dataset", help="HDF5 dataset written by rins run")
    pl.add_argument("-o", "--output", help="report file: .png, .pdf, .svg or .html "
                                           "(default: the dataset's name with .png)")
    pl.add_argument("--force", action="store_true", help="overwrite an existing report")
    return p


def cmd_plot(args):
    from .plot import write_report
    out = args.output if args.output is not None else str(Path(args.dataset).with_suffix(".png"))
    if not Path(args.dataset).is_file():
        return _fail(f"dataset '{args.dataset}': no such file")
    try:
        with args.guard.protected():
            path = write_report(args.dataset, out, force=args.force)
    except ValueError as e:
        return _fail(str(e))
    print(f"wrote {path}")
    return 0


def cmd_sweep(args):
    from .sweep.cli import cmd_sweep as sweep
    return sweep(args)


def _cmd_filter(args):
    from .filter.command import cmd_filter
    return cmd_filter(args)


def _fail(msg):
    print(f"rins: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


def _output_path(args, sc):
    """The output file of ``rins run``, refused with one line (ValueError) when it cannot
    be written: a directory, the scenario itself, below a file, in a folder it may not
    write, or present without --force. Returns (path, folders the run will create)."""
    from .exceptions import ScenarioError
    if args.output is not None:
        if not args.output.strip():
            raise ValueError("--output: got '', expected an HDF5 file path")
        if args.output.endswith(("/", "\\")):
            raise ValueError(f"--output: got '{args.output}', expected a file path, not a folder")
        out = Path(args.output)
    else:
        name = sc.name
        if not name or Path(name).name != name or name in (".", "..") or "\\" in name:
            raise ScenarioError("name", name, "a plain file name (no folders) for the default "
                                              "output results/<name>.h5, or give -o")
        out = Path("results") / f"{name}.h5"
    if out.is_dir():
        raise ValueError(f"output '{out}' is a folder; expected an HDF5 file path")
    scenario = Path(args.scenario)
    if out.exists() and scenario.exists() and out.resolve() == scenario.resolve():
        raise ValueError(f"output '{out}' is the scenario file itself; choose another -o")
    missing, parent = [], out.parent
    while not parent.exists():
        missing.append(parent)
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"output '{out}': '{parent}' is a file, not a folder")
    import os
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"output '{out}': the folder '{parent}' is not writable")
    if out.exists() and not args.force:
        raise ValueError(f"output '{out}' exists; pass --force to overwrite it")
    return out, missing[::-1]


def _check_budget(sc, store_imu, args, out):
    """Refuse, before any work, a run whose memory or disk need exceeds the limits."""
    import shutil
    from .resources import estimate, format_bytes, parse_bytes
    memory, disk = estimate(sc, store_imu)
    max_memory = parse_bytes(args.max_memory, "--max-memory")
    if memory > max_memory:
        raise ValueError(f"the run needs about {format_bytes(memory)} of memory, above "
                         f"--max-memory {args.max_memory}; raise --max-memory")
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    free = shutil.disk_usage(parent).free
    limit = free if args.max_disk is None else min(free, parse_bytes(args.max_disk, "--max-disk"))
    if disk > limit:
        what = "free on the disk" if args.max_disk is None else f"--max-disk {args.max_disk}"
        raise ValueError(f"the run writes up to {format_bytes(disk)}, above the "
                         f"{format_bytes(limit)} {what}; lower output.rate, duration or "
                         "drop --imu")


def cmd_run(args):
    from .config import load_scenario, with_overrides
    from .dataset import DatasetWriter
    from .report import check_result, format_summary
    from .simulation import DEFAULT_CHUNK, simulate

    if args.chunk is not None and args.chunk <= 0:
        return _fail(f"--chunk: got {args.chunk}, expected a positive number of samples")
    sc = load_scenario(args.scenario, args.overrides)
    if args.imu and not sc.output.imu:
        sc = with_overrides(sc, ["output.imu=true"])   # the stored scenario says so
    store_imu = sc.output.imu
    try:
        out, missing = _output_path(args, sc)
        _check_budget(sc, store_imu, args, out)
    except ValueError as e:
        if type(e).__name__ == "ScenarioError":
            raise
        return _fail(str(e))
    guard = args.guard
    writer = DatasetWriter(out, sc, force=args.force, imu=store_imu)
    writer.before_commit = guard.raise_if_received
    try:
        try:
            with guard.protected():
                writer.__enter__()
            result = simulate(sc, chunk_size=args.chunk or DEFAULT_CHUNK,
                              progress=not args.quiet,
                              imu_sink=guard.wrap(writer.imu_sink) if store_imu else None,
                              sink=guard.wrap(writer.sink),
                              aiding_sink=guard.wrap(writer.aiding_sink))
            warning = check_result(result)
            with guard.protected():
                writer.finish()
            guard.check()               # the last moment a signal can stop the rename
        except BaseException as exc:
            with guard.protected():
                writer.__exit__(type(exc), exc, exc.__traceback__)
            raise
        with guard.protected(final=True):      # the rename: a signal now changes nothing
            writer.__exit__(None, None, None)
    except BaseException as exc:
        # folders made for the output go again when the run did not complete
        for d in reversed(missing):
            try:
                d.rmdir()
            except OSError:
                break
        if isinstance(exc, OSError):
            reason = exc.strerror or str(exc)
            print(f"rins: error: cannot write '{out}': {reason}; nothing written",
                  file=sys.stderr)
            return EXIT_FAIL
        if type(exc).__name__ == "NonFiniteResult":
            return _fail(str(exc))
        raise
    if warning:
        print(f"rins: warning: {warning}", file=sys.stderr)
    if not args.quiet:
        print(format_summary(result))
        if sc.trajectory.file:
            from .truth.logged import format_residual
            print(format_residual(sc.trajectory.file, dict(sc.trajectory.residual)))
        print(f"wrote {out}")
    return 0


def cmd_theory(args):
    import numpy as np
    from .config import load_scenario
    from . import theory
    from .theory.predict import check_averageable, unmodelled_inputs
    sc = load_scenario(args.scenario, args.overrides)
    try:
        check_averageable(sc)
        pred = theory.predict_for_scenario(sc)
    except ValueError as e:          # outside what the linear theory covers
        return _fail(str(e))
    missing = unmodelled_inputs(sc)
    if args.json:
        out = {k: (float(v) if np.ndim(v) == 0 else np.asarray(v, float).tolist())
               for k, v in pred.items() if isinstance(v, (int, float, np.floating, np.ndarray))}
        out["not_modelled"] = missing
        print(json.dumps(out, indent=1))
    else:
        print(theory.format_prediction(pred))
        if missing:
            print(f"not modelled (the constant terms above leave them out): {', '.join(missing)}")
    return 0


def cmd_validate(args):
    from .config import load_scenario
    from . import validate
    sc = load_scenario(args.scenario, args.overrides)
    try:
        report = validate.validate(sc)
    except ValueError as e:
        return _fail(str(e))
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        print(validate.format_report(report))
    return EXIT_FAIL if report["verdict"] == "fail" else 0


def cmd_allan(args):
    from .config import load_scenario
    from .config.units import parse_quantity
    from .exceptions import ScenarioError
    from .sensors import allan
    sc = load_scenario(args.scenario, args.overrides)
    duration = sc.duration
    if args.duration is not None:
        duration = parse_quantity(args.duration, "time", "--duration")
        if not duration * sc.imu_rate >= 1000:
            raise ScenarioError("--duration", args.duration, f"a record of at least 1000 "
                                f"samples ({1000 / sc.imu_rate:g} s at {sc.imu_rate:g} Hz)")
    if args.output is not None and not args.output.strip():
        return _fail("--output: got '', expected a PNG file path")
    result = allan.allan(sc, duration)
    rep = allan.report(result)
    if args.output:
        allan.plot(result, args.output)
    if args.json:
        print(json.dumps(rep, indent=1))
    else:
        print(allan.format_report(rep))
        if args.output:
            print(f"wrote {args.output}")
    return 0


def main(argv=None, *, command=False):
    """Run the command line ``argv`` (``sys.argv[1:]`` by default); the exit status.
    command: the ``rins`` program itself (``console``), which imports pint as
    ``_import_pint`` says."""
    # the handlers first: a signal during start-up (imports, loading the numba cache)
    # ends the program with one line as well
    with SignalGuard(at_exit="ignore") as guard:
        try:
            if command:
                _import_pint()
            status = _dispatch(argv, guard)
            sys.stdout.flush()           # a full device fails here, not at shutdown
            return status
        except Interrupted as e:
            print(f"rins: interrupted ({e.name}); no output written", file=sys.stderr)
            return e.exit_status
        except BrokenPipeError:          # output piped into e.g. head
            _drop_stdout()
            return 0
        except OSError as e:
            if e.errno is None or e.filename is not None:
                raise
            _drop_stdout()               # printing the report failed (e.g. /dev/full)
            print(f"rins: error: cannot write to standard output: {e.strerror}",
                  file=sys.stderr)
            return EXIT_FAIL
        except Exception:                # after the OSError clause: it re-raises
            if guard.received is None:
                raise
            # the signal's exception was turned into another on its way (numpy's import
            # makes an ImportError of whatever stops it): the signal is what happened
            e = Interrupted(guard.received)
            print(f"rins: interrupted ({e.name}); no output written", file=sys.stderr)
            return e.exit_status


def _drop_stdout():
    """Point stdout at /dev/null, so that the interpreter's final flush of what could not
    be written does not print a traceback at exit."""
    import os
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def _cmd_mechanize(args):
    from .mechanize import cmd_mechanize
    return cmd_mechanize(args)


def _dispatch(argv, guard):
    from .exceptions import ScenarioError
    try:
        args = build_parser().parse_args(argv)
    except _UsageError as e:
        return _fail(str(e))
    handler = {"run": cmd_run, "theory": cmd_theory, "validate": cmd_validate,
               "allan": cmd_allan, "plot": cmd_plot, "sweep": cmd_sweep,
               "filter": _cmd_filter, "mechanize": _cmd_mechanize}[args.command]
    args.guard = guard
    try:
        return handler(args)
    except ScenarioError as e:
        return _fail(str(e))
    except KeyboardInterrupt:            # a SIGINT the guard could not catch
        print("rins: interrupted (SIGINT); no output written", file=sys.stderr)
        return 130


def _import_pint():
    """pint imported with dask hidden from it: pint imports dask at its own import when
    dask is installed (the ``dask`` extra), 0.12 s of every command's start, for its
    support of dask arrays, which rins never gives it. dask itself imports as ever
    afterwards (``rins sweep --scheduler``). The program only (``main(command=True)``):
    a program that imports rins keeps pint as it is."""
    if "pint" not in sys.modules and "dask" not in sys.modules:
        sys.modules["dask"] = None
        try:
            import pint  # noqa: F401
        finally:
            del sys.modules["dask"]


def console(argv=None):
    """The ``rins`` command: ``main`` (on ``sys.argv`` by default), then the exit without the
    interpreter's last garbage collection (its objects frozen): that collection visits
    every object numba's compiler left, 0.4 s of a cold run's exit on this machine
    (``python -m tools.cold_start``). Files are closed by then; exit handlers still run."""
    status = main(argv, command=True)
    gc.freeze()
    return status


if __name__ == "__main__":
    sys.exit(console())
