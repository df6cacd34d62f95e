"""``rins filter DATASET.h5 [-o ESTIMATE.h5] [--aiding gnss,zupt,...] [--states NAMES]
[--align [static|gnss|auto]] [--align-time TIME] [--align-speed SPEED] [--force] [-q]``: the
closed-loop Kalman filter of a dataset's IMU and aiding streams (``rins.filter.run_filter``,
docs/filter.md).

The output defaults to the dataset's name with ``-filter.h5``. Exit 0; 2 (one line) for
bad input (the dataset, the options, the output path); 1 for a failed write; 128 + n for
a signal. The estimate is written atomically.
"""
from pathlib import Path

from . import base


ALIGN_TIME, ALIGN_SPEED = "60 s", "2 m/s"       # FilterOptions' defaults, as typed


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
    p.add_argument("--align", nargs="?", const="auto", default="none", metavar="MODE",
                   help="start from the measurements, not the truth: static (coarse "
                        "levelling and gyrocompassing at a standstill, then the filter), "
                        "gnss (heading from the GNSS course at a moving start), auto "
                        "(the default of a bare --align: static at a standstill, else gnss)")
    p.add_argument("--align-time", default=ALIGN_TIME, metavar="TIME",
                   help="the static coarse alignment's averaging time (default 60 s)")
    p.add_argument("--align-speed", default=ALIGN_SPEED, metavar="SPEED",
                   help="the least GNSS horizontal speed for the course (default 2 m/s)")


def main(args):
    import numpy as np
    from ..dataset import DatasetFormatError
    from ..filter.alignment import AlignmentError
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
    from ..filter.kalman import parse_states
    try:
        states = parse_states(w.strip() for w in args.states.split(",") if w.strip())
    except ValueError as e:
        return base.fail(str(e))
    from ..filter.alignment import MODES
    if args.align not in MODES:
        return base.fail(f"--align: got '{args.align}', expected one of {', '.join(MODES)} "
                         "(a bare --align goes after the dataset)")
    from ..config.units import parse_quantity
    align_time = parse_quantity(args.align_time, "time", "--align-time")
    align_speed = parse_quantity(args.align_speed, "velocity", "--align-speed")
    # the stored scenario's filter: block gives the rest; what the command line says wins
    overrides = {}
    if args.states:
        overrides["states"] = states
    if args.align != "none":
        overrides["alignment"] = args.align
    if args.align_time != ALIGN_TIME:
        overrides["alignment_time"] = align_time
    if args.align_speed != ALIGN_SPEED:
        overrides["alignment_speed"] = align_speed
    est = _estimate(src)
    if est is not None:
        base.check_budget(est, out, args, "filter a shorter dataset")
    guard = args.guard
    try:
        result = run_filter(src, aiding, None, progress=not args.quiet,
                            protect=guard.protected, overrides=overrides)
    except (DatasetFormatError, AlignmentError, OSError) as e:
        msg = f"dataset '{src}': cannot read it ({e.strerror or e})" \
            if isinstance(e, OSError) else str(e)
        return base.fail(msg)
    base.make_folders(missing)
    try:
        nees = {} if result.nees is None else {"nees": result.nees}
        check_finite(result.t, {"nav": result.nav, "error": result.error,
                                "sigma": result.sigma, "estimate": result.estimate,
                                "nees": nees}, "the filter")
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
        if result.alignment:
            print(_alignment_line(result.alignment))
        if e:
            print(f"  final horizontal error {e['horizontal'][-1]:.4g} m, heading (phi_U) "
                  f"{np.degrees(e['phi'][-1, 2]) * 60:.4g} arcmin (1-sigma "
                  f"{np.degrees(s['phi'][-1, 2]) * 60:.4g} arcmin)")
            # from the filter's start: the rows of an alignment's window hold its start
            j = 1 + int(round(result.alignment["t"] / (result.t[1] - result.t[0]))) \
                if result.alignment and result.t.shape[0] > 1 else 1
            print(f"  mean NEES {np.mean(result.nees[j:]):.3g} ({result.dof} states"
                  + (f", from t = {result.t[min(j, result.t.shape[0] - 1)]:g} s)"
                     if j > 1 else ")"))
        else:
            print(f"  no /truth: final heading 1-sigma {np.degrees(s['phi'][-1, 2]) * 60:.4g} "
                  f"arcmin, horizontal 1-sigma "
                  f"{np.hypot(s['north'][-1], s['east'][-1]):.4g} m")
        z = result.bias_errors()
        if z is not None:
            # against the dataset's /truth/imu_errors: |z| < 3 on a consistent filter
            print("  final bias error / sigma: gyro " +
                  " ".join(f"{v:+.2f}" for v in z["gyro_bias"][-1]) + ", accel " +
                  " ".join(f"{v:+.2f}" for v in z["accel_bias"][-1]) + " (x y z)")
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


def _alignment_line(rep):
    """The summary's lines of an aligned start (``FilterResult.alignment``), in arcsec
    (level) and arcmin (heading)."""
    import numpy as np
    sec, mins = np.degrees(1.0) * 3600, np.degrees(1.0) * 60
    hd, p, r = np.degrees(rep["euler"])
    out = (f"  {rep['mode']} alignment over {rep['window']:g} s, the filter from "
           f"t = {rep['t']:g} s: heading {hd:.4f} deg, pitch {p:.4f} deg, roll {r:.4f} deg\n"
           f"    1-sigma (prior) level {rep['sigma'][0] * sec:.3g}, {rep['sigma'][1] * sec:.3g}"
           f" arcsec, heading {rep['sigma'][2] * mins:.3g} arcmin; closed-form bound "
           f"{rep['bound'][0] * sec:.3g}, {rep['bound'][1] * sec:.3g} arcsec, "
           f"{rep['bound'][2] * mins:.3g} arcmin")
    if "error" in rep:
        e = rep["error"]
        out += (f"\n    coarse error against the truth: level {e[0] * sec:.3g}, "
                f"{e[1] * sec:.3g} arcsec, heading {e[2] * mins:.3g} arcmin")
    return out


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
