"""``rins filter DATASET.h5 [-o ESTIMATE.h5] [--aiding gnss,zupt,...] [--states NAMES]
[--force] [-q]``: the
closed-loop Kalman filter of a dataset's IMU and aiding streams (``rins.filter.run_filter``,
docs/filter.md).

The output defaults to the dataset's name with ``-filter.h5``. Exit 0; 2 (one line) for
bad input (the dataset, the options, the output path); 1 for a failed write; 128 + n for
a signal. The estimate is written atomically.
"""
from pathlib import Path

from . import base


def add_arguments(p):
    p.add_argument("dataset", help="HDF5 dataset written by `rins run --imu` with aiding")
    base.add_output_args(p, "ESTIMATE.h5", "the dataset's name with -filter.h5")
    base.add_budget_args(p)
    p.add_argument("--aiding", default=None, metavar="NAMES",
                   help="comma-separated streams to fuse: gnss, baro, odometer, zupt, "
                        "position (default: every stream in the file)")
    p.add_argument("--states", default="", metavar="NAMES",
                   help="further error states, comma-separated: scale_factor (both), "
                        "gyro_scale_factor, accel_scale_factor, misalignment (both), "
                        "gyro_misalignment, accel_misalignment, g_sensitivity "
                        "(default: none)")


def main(args):
    import numpy as np
    from ..dataset import DatasetFormatError
    from ..filter.kalman import run_filter
    from ..filter.output import write_estimate
    from ..report import check_finite
    src = Path(args.dataset)
    if not src.is_file():
        return base.fail(f"dataset '{args.dataset}': no such file")
    out, missing = base.output_path(args.output, default=src.with_name(src.stem + "-filter.h5"),
                                    inputs=[("dataset", src)], force=args.force)
    aiding = None
    if args.aiding is not None:
        aiding = [s.strip() for s in args.aiding.split(",") if s.strip()]
        if not aiding:
            return base.fail(f"--aiding: got '{args.aiding}', expected names such as gnss,zupt")
    from ..filter.kalman import FilterOptions, parse_states
    try:
        states = parse_states(w.strip() for w in args.states.split(",") if w.strip())
    except ValueError as e:
        return base.fail(str(e))
    est = _estimate(src)
    if est is not None:
        base.check_budget(est, out, args, "filter a shorter dataset")
    guard = args.guard
    try:
        result = run_filter(src, aiding, FilterOptions(states=states),
                            progress=not args.quiet, protect=guard.protected)
    except (DatasetFormatError, OSError) as e:
        msg = str(e) if isinstance(e, DatasetFormatError) else \
            f"dataset '{src}': cannot read it ({e.strerror or e})"
        return base.fail(msg)
    base.make_folders(missing)
    try:
        check_finite(result.t, {"nav": result.nav, "error": result.error,
                                "sigma": result.sigma, "estimate": result.estimate,
                                "nees": {"nees": result.nees}}, "the filter")
        with guard.protected():
            write_estimate(out, result, force=args.force, before_commit=guard.raise_if_received,
                           dataset=src)
    except BaseException as exc:
        return base.failed(exc, out, missing)
    if not args.quiet:
        e = result.error
        s = result.sigma
        print(f"filtered {src} with {', '.join(result.aiding)} "
              f"({sum(result.updates.values())} scalar updates)")
        print(f"  final horizontal error {e['horizontal'][-1]:.4g} m, heading (phi_U) "
              f"{np.degrees(e['phi'][-1, 2]) * 60:.4g} arcmin (1-sigma "
              f"{np.degrees(s['phi'][-1, 2]) * 60:.4g} arcmin)")
        print(f"  mean NEES {np.mean(result.nees[1:]):.3g} ({result.dof} states)")
        learned = result.learned()
        print("  sigma below half its prior: " + (", ".join(f"{k} {a}" for k, a in learned)
                                                  or "no sensor error state"))
        for sensor, rec in result.innovation.items():
            if rec["nis"].shape[0]:
                # per scalar: a consistent filter gives 1
                print(f"  {sensor}: mean NIS per scalar update "
                      f"{rec['nis'].sum() / rec['dof'].sum():.3g} over "
                      f"{rec['nis'].shape[0]} epochs")
        print(f"wrote {out}")
    return base.EXIT_OK


# scalar rows of one epoch of each aiding sensor
ROWS = {"gnss": 6, "baro": 1, "odometer": 1, "zupt": 3, "position": 3}


def _estimate(src):
    """The ``resources.Estimate`` of filtering ``src``, from its stored scenario; None when
    the file cannot tell (the filter's reader then says why, in one line)."""
    from .resources import estimate_filter
    sc = base.stored_scenario(src)
    if sc is None:
        return None
    rate = sum(sc.aiding[s].rate * ROWS[s] for s in sc.aiding.sensors) if sc.aiding else 0.0
    return estimate_filter(sc, rate)
