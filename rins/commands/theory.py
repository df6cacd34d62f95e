"""``rins theory SCENARIO [--set KEY=VALUE ...] [--json]``: the linear theory's constant
error terms for a scenario (``rins.theory.predict_for_scenario``, docs/theory.md).

Exit 0; 2 (one line) for bad input or a scenario outside what the linear theory covers.
"""
import json

from . import base


def add_arguments(p):
    base.add_scenario_args(p, json=True)
    base.add_quiet_arg(p, "print nothing: the exit status says whether the theory covers "
                          "the scenario")


def main(args):
    import numpy as np
    from .. import theory
    from ..theory.predict import check_averageable, unmodelled_inputs
    sc = base.scenario(args)
    try:
        check_averageable(sc)
        pred = theory.predict_for_scenario(sc)
    except ValueError as e:          # outside what the linear theory covers
        return base.fail(str(e))
    missing = unmodelled_inputs(sc)
    if args.quiet and not args.json:
        return base.EXIT_OK
    if args.json:
        out = {k: (float(v) if np.ndim(v) == 0 else np.asarray(v, float).tolist())
               for k, v in pred.items() if isinstance(v, (int, float, np.floating, np.ndarray))}
        out["not_modelled"] = missing
        print(json.dumps(out, indent=1))
    else:
        print(theory.format_prediction(pred))
        if missing:
            print(f"not modelled (the constant terms above leave them out): {', '.join(missing)}")
    return base.EXIT_OK
