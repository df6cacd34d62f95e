"""``rins plot DATASET.h5 [-o REPORT.png|.pdf|.svg|.html] [--force]``: the figures of a
dataset written by ``rins run``, ``rins mechanize`` or ``rins filter``, or of a SWEEP.h5
(``rins.plot``, ``rins.sweep.plot``).

The report defaults to the dataset's name with ``.png``. Exit 0; 2 (one line) for bad
input (the dataset, the output path); 1 for a failed write. Written atomically.
"""
from pathlib import Path

from . import base


def add_arguments(p):
    p.add_argument("dataset", help="HDF5 dataset written by rins run")
    p.add_argument("-o", "--output", help="report file: .png, .pdf, .svg or .html "
                                          "(default: the dataset's name with .png)")
    p.add_argument("--force", action="store_true", help="overwrite an existing report")
    base.add_quiet_arg(p, "no 'wrote' line")
    base.add_budget_args(p)


def main(args):
    from ..plot import SUFFIXES, write_report
    src = Path(args.dataset)
    if not src.is_file():
        what = "a folder" if src.is_dir() else "no such file" if not src.exists() else \
            "not a regular file"
        return base.fail(f"dataset '{args.dataset}': {what}")
    out, missing = base.output_path(args.output, default=src.with_suffix(".png"),
                                    inputs=[("dataset", src)], force=args.force,
                                    suffixes=SUFFIXES, what="a report file path")
    sc = base.stored_scenario(src)
    if sc is not None:
        from .resources import estimate_plot
        base.check_budget(estimate_plot(sc.n_out), out, args, "plot a shorter dataset")
    base.make_folders(missing)
    try:
        with args.guard.protected():
            path = write_report(src, out, force=args.force)
    except ValueError as exc:       # a file that is not a dataset rins plot can read
        base.remove_folders(missing)
        return base.fail(str(exc))
    except BaseException as exc:
        return base.failed(exc, out, missing)
    if not args.quiet:
        print(f"wrote {path}")
    return base.EXIT_OK
