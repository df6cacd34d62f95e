"""``rins mechanize RECORD -o OUT.h5 [--scenario S.yaml] [--set KEY=VALUE ...]
[--init KEY=VALUE ...] [--layout L | --layout FILE.yaml] [--turntable none] [--force] [-q]``: navigate a recorded IMU stream
(``rins.mechanize.mechanize_record``; docs/motion.md, "Navigating a record").

Exit 0; 2 (one line) for bad input (the record, the scenario, the options, the output
path); 1 for a failed write; 128 + n for a signal. The output is written atomically in
the layout of ``rins run``.
"""
import sys

from . import base


def add_arguments(p):
    p.add_argument("record", help="a rins dataset with /imu, a gnss-ins-sim or PSINS folder, "
                                  "a CSV or HDF5 file (any columns with --layout "
                                  "FILE.yaml; docs/motion.md)")
    p.add_argument("-o", "--output", required=True, help="HDF5 file (the layout of rins run)")
    p.add_argument("--scenario", default=None,
                   help="scenario whose navigation block is used (for an imported record its "
                        "earth, output and turntable blocks too)")
    base.add_set_arg(p)
    p.add_argument("--init", action="append", default=[], metavar="KEY=VALUE",
                   help="initial lat, lon, h, heading, pitch, roll (the body's), vE, vN, vU, "
                        "e.g. --init 'heading=10 deg', or at-rest / 'velocity=0 m/s' "
                        "(repeatable; default: the reference)")
    p.add_argument("--layout", default=None, metavar="LAYOUT",
                   help="the record's layout: rins, gnss-ins-sim, psins, csv, hdf5, or a "
                        "layout file FILE.yaml of its columns, units and axes "
                        "(docs/motion.md; default: detected)")
    p.add_argument("--turntable", choices=("none",), default=None,
                   help="none: the IMU is body-fixed (the scenario's turntable is not used "
                        "for a record without table angles)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")
    base.add_budget_args(p)


def main(args):
    from ..dataset import DatasetWriter
    from ..mechanize import parse_init, prepare_record
    from ..io.layout import is_layout_file
    from ..report import check_finite, format_summary
    out, missing = base.output_path(args.output, force=args.force,
                                    inputs=[("record", args.record),
                                            ("scenario file", args.scenario),
                                            ("layout file", args.layout
                                             if is_layout_file(args.layout) else None)])
    init = parse_init(args.init)
    sc, run, has_ref = prepare_record(args.record, scenario=args.scenario,
                                      overrides=args.overrides, init=init, layout=args.layout,
                                      turntable=args.turntable)
    if run.note:
        print(f"rins: note: {run.note}", file=sys.stderr)
    from .resources import estimate_mechanize
    base.check_budget(estimate_mechanize(sc), out, args, "navigate a shorter record")
    guard = args.guard
    writer = DatasetWriter(out, sc, force=args.force)

    def work():
        result = run(sink=guard.wrap(writer.sink), progress=not args.quiet)
        # a record without a reference has NaN for its truth and errors, by design
        check_finite(result.t, {"nav": result.nav, **({"error": result.error} if has_ref
                                                      else {})}, "the navigation")
        return result

    try:
        result = base.write_atomically(guard, writer, work)
    except BaseException as exc:
        return base.failed(exc, out, missing)
    if not args.quiet:
        if has_ref:
            print(format_summary(result))
        else:
            print("no reference in the record: /truth and /error hold NaN")
        print(f"wrote {out}")
    return base.EXIT_OK
