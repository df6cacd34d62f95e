"""``rins validate SCENARIO [--set KEY=VALUE ...] [--json]``: the nonlinear simulation
against the linear theory, term by term (``rins.validate``).

Exit 0 when every term is within its tolerance, 1 when one fails, 2 (one line) for bad
input or a scenario the comparison does not cover.
"""
import json

from . import base


def add_arguments(p):
    base.add_scenario_args(p, json=True)
    base.add_quiet_arg(p, "print the verdict line alone (the exit status says it too)")
    base.add_budget_args(p)


def main(args):
    from .. import validate
    from .resources import estimate_validate
    sc = base.scenario(args)
    base.check_budget(estimate_validate(sc), None, args, "shorten duration or lower "
                      "output.rate (the run is held whole for the fits)")
    try:
        report = validate.validate(sc)
    except ValueError as e:
        return base.fail(str(e))
    if args.json:
        print(json.dumps(report, indent=1))
    elif args.quiet:
        print(f"verdict: {report['verdict'].upper()}")
    else:
        print(validate.format_report(report))
    return base.EXIT_FAIL if report["verdict"] == "fail" else base.EXIT_OK
