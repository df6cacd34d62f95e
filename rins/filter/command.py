"""``rins filter DATASET.h5 -o ESTIMATE.h5 [--aiding gnss,zupt,...] [--force]``: the
command behind ``rins.filter.run_filter`` (one-line errors, exit 2; atomic output)."""
import sys
from pathlib import Path

EXIT_USAGE = 2


def add_parser(sub):
    """The ``filter`` subcommand's options on the CLI's subparsers ``sub``."""
    p = sub.add_parser("filter", help="closed-loop Kalman filter of a dataset's IMU and "
                                      "aiding streams")
    p.add_argument("dataset", help="HDF5 dataset written by `rins run --imu` with aiding")
    p.add_argument("-o", "--output", help="ESTIMATE.h5 (default: the dataset's name with "
                                          "-filter.h5)")
    p.add_argument("--aiding", default=None, metavar="NAMES",
                   help="comma-separated streams to fuse: gnss, baro, odometer, zupt, "
                        "position (default: every stream in the file)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar, no summary")
    return p


def _fail(msg):
    print(f"rins: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


def cmd_filter(args):
    import numpy as np
    from ..dataset import DatasetFormatError, OutputExists, check_writable
    from .kalman import run_filter
    from .output import write_estimate
    src = Path(args.dataset)
    if not src.is_file():
        return _fail(f"dataset '{args.dataset}': no such file")
    out = Path(args.output) if args.output else src.with_name(src.stem + "-filter.h5")
    if args.output is not None and not args.output.strip():
        return _fail("--output: got '', expected an HDF5 file path")
    if out.exists() and out.resolve() == src.resolve():
        return _fail(f"output '{out}' is the dataset itself; choose another -o")
    try:
        check_writable(out, args.force)
    except OutputExists:
        return _fail(f"output '{out}' exists; pass --force to overwrite it")
    aiding = None
    if args.aiding is not None:
        aiding = [s.strip() for s in args.aiding.split(",") if s.strip()]
        if not aiding:
            return _fail(f"--aiding: got '{args.aiding}', expected names such as gnss,zupt")
    try:
        result = run_filter(src, aiding, progress=not args.quiet,
                            protect=args.guard.protected)
    except (DatasetFormatError, OSError) as e:
        msg = str(e) if isinstance(e, DatasetFormatError) else \
            f"dataset '{src}': cannot read it ({e.strerror or e})"
        return _fail(msg)
    with args.guard.protected():
        write_estimate(out, result, force=args.force, before_commit=args.guard.raise_if_received,
                       dataset=src)
    if not args.quiet:
        e = result.error
        s = result.sigma
        print(f"filtered {src} with {', '.join(result.aiding)} "
              f"({sum(result.updates.values())} scalar updates)")
        print(f"  final horizontal error {e['horizontal'][-1]:.4g} m, heading (phi_U) "
              f"{np.degrees(e['phi'][-1, 2]) * 60:.4g} arcmin (1-sigma "
              f"{np.degrees(s['phi'][-1, 2]) * 60:.4g})")
        print(f"  mean NEES {np.mean(result.nees[1:]):.3g} ({result.dof} states)")
        print(f"wrote {out}")
    return 0
