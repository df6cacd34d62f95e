"""``rins calibrate DATASET.h5 [-o CAL.yaml] [--states NAMES] [--json] [--observability]
[--force] [-q]``: the IMU's deterministic errors estimated from a calibration run on the
turntable (``rins.calibration``, docs/calibration.md).

DATASET.h5 is an ordinary ``rins run`` of a static vehicle on a turning table with
``output.imu: true``. Prints the table (parameter, unit, estimate, 1-sigma, truth and
(estimate - truth) / sigma on a simulated run) and writes CAL.yaml (default: the dataset's
name with ``-cal.yaml``), an ``imu:`` block of the estimates in scenario units.
``--json`` prints one object ``{"parameters": [...]}`` instead of the table;
``--observability`` ranks the parameters by sigma / prior from the covariance alone and
writes nothing. Exit 0; 2 (one line) for bad input (the dataset, the states, the output
path); 1 for a failed write; 128 + n for a signal. CAL.yaml is written atomically.
"""
import json
import sys
from pathlib import Path

from . import base


def add_arguments(p):
    p.add_argument("dataset", help="HDF5 dataset of a calibration run (rins run with "
                                   "output.imu: true, a turning table)")
    base.add_output_args(p, "CAL.yaml", "the dataset's name with -cal.yaml")
    base.add_budget_args(p)
    p.add_argument("--states", default="", metavar="NAMES",
                   help="further parameters, comma-separated: gyro.scale_factor_asymmetry, "
                        "gyro.g_sensitivity, accel.scale_factor_asymmetry, accel.quadratic, "
                        "accel.inner_lever_arm, or all (default: biases, scale factors, "
                        "misalignments)")
    base.add_json_arg(p)
    p.add_argument("--observability", action="store_true",
                   help="rank the parameters by how much the sequence reduces their sigma "
                        "(the covariance alone; nothing written)")


def main(args):
    from ..calibration import (CalibrationError, as_json, cal_yaml, calibrate,
                               format_observability, format_table, parameter_names,
                               parse_states, read_record, state_count, truth_values)
    from .resources import estimate_calibrate
    src = Path(args.dataset)
    if not src.is_file():
        return base.fail(f"dataset '{args.dataset}': no such file")
    try:
        groups = parse_states(w.strip() for w in args.states.split(",") if w.strip())
    except CalibrationError as e:
        return base.fail(str(e))
    out = missing = None
    if not args.observability:
        out, missing = base.output_path(args.output, default=src.with_name(src.stem + "-cal.yaml"),
                                        inputs=[("dataset", src)], force=args.force,
                                        suffixes=(".yaml", ".yml"), what="a YAML file path")
    sc = base.stored_scenario(src)
    if sc is not None:
        base.check_budget(estimate_calibrate(sc, len(parameter_names(groups)),
                                             state_count(sc.imu, groups)),
                          out, args, "calibrate a shorter run")
    try:
        record = read_record(src, groups)
    except CalibrationError as e:
        return base.fail(str(e))
    except OSError as e:
        return base.fail(f"dataset '{src}': cannot read it ({e.strerror or e})")
    sc = record.scenario
    truth = truth_values(sc.imu, sc.dt, sc.seed, groups)
    cal = calibrate(record, groups, observability_only=args.observability, truth=truth)
    if args.observability:
        if args.json:
            print(json.dumps({"parameters": [
                {"name": n, "unit": u, "prior": float(pr / s), "sigma": float(sg / s),
                 "ratio": float(sg / pr)}
                for n, u, s, pr, sg in zip(cal.names, cal.units, cal.scale, cal.prior,
                                           cal.sigma)]}))
        elif not args.quiet:
            print(f"observability of {len(cal.names)} parameters over {cal.duration:g} s of "
                  f"{cal.scheme} ({src}):")
            print(format_observability(cal))
        return base.EXIT_OK
    text = cal_yaml(cal, src.name)
    base.make_folders(missing)
    try:
        with args.guard.protected():
            with base.atomic_file(out) as tmp:
                Path(tmp).write_text(text)
    except BaseException as exc:
        return base.failed(exc, out, missing)
    if args.json:
        print(json.dumps(as_json(cal)))
    elif not args.quiet:
        print(f"calibrated {src}: {len(cal.names)} parameters over {cal.duration:g} s of "
              f"{cal.scheme} (velocity innovations {cal.velocity_rms * 1e3:.3g} mm/s rms)")
        print(format_table(cal))
        print(f"wrote {out}")
    sys.stdout.flush()
    return base.EXIT_OK
