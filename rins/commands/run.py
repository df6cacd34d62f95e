"""``rins run SCENARIO [-o OUT.h5] [--set KEY=VALUE ...] [--imu] [--force] [-q]``: simulate
a scenario into an HDF5 dataset (docs/dataset.md).

The output defaults to ``results/<name>.h5``. Before any work: the output path
(``base.output_path``) and the memory, disk and time the run needs
(``resources.estimate_run`` against ``--max-memory``, ``--max-disk``, ``--max-time``). Exit 0; 2 for bad input or a non-finite
result (one line, nothing written); 1 for a failed write; 128 + n for a signal. On a cold
numba cache the compile helper (``warmup``) compiles the run's last
kernels meanwhile.
"""
import sys

from . import base, warmup


def add_arguments(p):
    base.add_scenario_args(p)
    base.add_output_args(p, "HDF5 file", "results/<name>.h5")
    p.add_argument("--imu", action="store_true", help="also store full-rate increments in /imu")
    p.add_argument("--chunk", type=int, default=None, help="samples per kernel call")
    base.add_budget_args(p)


def main(args):
    from ..config import with_overrides
    from ..dataset import DatasetWriter
    from ..report import check_result, format_summary
    from ..simulation import DEFAULT_CHUNK, simulate
    from .resources import estimate_run

    if args.chunk is not None and args.chunk <= 0:
        return base.fail(f"--chunk: got {args.chunk}, expected a positive number of samples")
    sc = base.scenario(args)
    if args.imu and not sc.output.imu:
        sc = with_overrides(sc, ["output.imu=true"])   # the stored scenario says so
    store_imu = sc.output.imu
    default = None if args.output is not None else base.default_name(sc, "results/{name}.h5")
    out, missing = base.output_path(args.output, default=default, force=args.force,
                                    inputs=[("scenario file", args.scenario)])
    base.check_budget(estimate_run(sc, store_imu), out, args,
                      "lower output.rate, duration or drop --imu")
    guard = args.guard
    writer = DatasetWriter(out, sc, force=args.force, imu=store_imu)

    def work():
        # a cold numba cache: the kernels the run needs last compile meanwhile in a
        # helper process (a warm cache starts nothing)
        helper = warmup.start(sc)
        try:
            result = simulate(sc, chunk_size=args.chunk or DEFAULT_CHUNK,
                              progress=not args.quiet,
                              imu_sink=guard.wrap(writer.imu_sink) if store_imu else None,
                              sink=guard.wrap(writer.sink),
                              aiding_sink=guard.wrap(writer.aiding_sink))
        finally:
            warmup.stop(helper)
        return result, check_result(result)

    try:
        result, warning = base.write_atomically(guard, writer, work)
    except BaseException as exc:
        return base.failed(exc, out, missing)
    if warning:
        print(f"rins: warning: {warning}", file=sys.stderr)
    if not args.quiet:
        print(format_summary(result))
        if sc.trajectory.file:
            from ..truth.logged import format_residual
            print(format_residual(sc.trajectory.file, dict(sc.trajectory.residual)))
        print(f"wrote {out}")
    return base.EXIT_OK
