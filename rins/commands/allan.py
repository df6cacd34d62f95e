"""``rins allan SCENARIO [--set KEY=VALUE ...] [--duration TIME] [-o FIGURE.png] [--json]``:
the overlapping Allan deviation of the scenario's IMU at rest (``rins.sensors.allan``,
docs/sensors.md).

Exit 0; 2 (one line) for bad input; 1 for a failed write of the figure.
"""
import json

from . import base


def add_arguments(p):
    base.add_scenario_args(p)
    p.add_argument("-o", "--output", help="figure (PNG) of the Allan deviation per axis")
    p.add_argument("--force", action="store_true", help="overwrite an existing figure")
    base.add_json_arg(p)
    base.add_quiet_arg(p, "no report (the figure and --json still written)")
    p.add_argument("--duration", default=None, metavar="TIME",
                   help="length of the stationary record (default: the scenario's duration)")
    base.add_budget_args(p)


def main(args):
    from ..config.units import parse_quantity
    from ..exceptions import ScenarioError
    from ..sensors import allan
    sc = base.scenario(args)
    duration = sc.duration
    if args.duration is not None:
        duration = parse_quantity(args.duration, "time", "--duration")
        if not duration * sc.imu_rate >= 1000:
            raise ScenarioError("--duration", args.duration, f"a record of at least 1000 "
                                f"samples ({1000 / sc.imu_rate:g} s at {sc.imu_rate:g} Hz)")
    out = missing = None
    if args.output is not None:
        out, missing = base.output_path(args.output, force=args.force, suffixes=(".png",),
                                        inputs=[("scenario file", args.scenario)],
                                        what="a PNG file path")
    from .resources import estimate_allan
    base.check_budget(estimate_allan(sc, duration), out, args, "shorten --duration")
    result = allan.allan(sc, duration)
    rep = allan.report(result)
    if out is not None:
        base.make_folders(missing)
        try:
            with base.atomic_file(out) as tmp:
                allan.plot(result, tmp)
        except OSError as exc:
            base.remove_folders(missing)
            return base.write_failed(out, exc)
    if args.json:
        print(json.dumps(rep, indent=1))
    elif not args.quiet:
        print(allan.format_report(rep))
        if out is not None:
            print(f"wrote {out}")
    return base.EXIT_OK
