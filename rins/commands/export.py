"""``rins export DATASET.h5 -o FOLDER [--groups truth,nav,error,imu,aiding] [--layout
rins|gnss-ins-sim] [--force] [-q]``: a rins dataset as CSV files
(``rins.io.export.export_dataset``; docs/export.md).

Before any work: the output folder (``base.output_folder``: a new or empty folder, or any
folder with ``--force``), the dataset and the groups asked for (read through the guarded
reader), and the disk and time the export needs (``resources.estimate_export``). Exit 0;
2 (one line, nothing written) for bad input (not a rins dataset, an unknown group or
layout, a group the dataset lacks, an output folder that exists and is not empty); 1 for
a failed write; 128 + n for a signal. The files are written in a temporary folder beside
the output and moved into place last; on any failure nothing is left.
"""
from . import base


def add_arguments(p):
    p.add_argument("dataset", help="HDF5 dataset written by rins (rins run, rins mechanize)")
    p.add_argument("-o", "--output", required=True, help="the folder of the CSV files")
    p.add_argument("--groups", default=None, metavar="NAMES",
                   help="comma-separated groups: truth, nav, error, imu, aiding (default: "
                        "every one the dataset has)")
    p.add_argument("--layout", default="rins", metavar="LAYOUT",
                   help="rins (bracketed-unit CSV, read back by trajectory.file and rins "
                        "mechanize; default) or gnss-ins-sim (its results folder)")
    p.add_argument("--force", action="store_true",
                   help="write into an existing folder that holds files (files of the same "
                        "names are replaced)")
    p.add_argument("-q", "--quiet", action="store_true", help="no summary")
    base.add_budget_args(p)


def main(args):
    from pathlib import Path

    from ..exceptions import DatasetFormatError
    from ..io.export import check_layout, parse_groups, plan_export, write_export
    from .resources import estimate_export
    src = Path(args.dataset)
    out, missing = base.output_folder(args.output, inputs=[("dataset", src)], force=args.force)
    check_layout(args.layout)
    groups = parse_groups(args.groups)
    try:
        plan = plan_export(src, groups, args.layout)
    except DatasetFormatError as e:
        return base.fail(str(e))
    except OSError as e:
        return base.fail(f"dataset '{src}': cannot read it ({e.strerror or e})")
    for name in plan.names:
        # only regular files are replaced (never the input, a folder, a link or a device):
        # checked for every file before the first is moved into place
        if base._same_file(out / name, src):
            return base.fail(f"output '{out / name}' is the dataset itself; choose another -o")
        if (out / name).is_symlink() or ((out / name).exists() and not (out / name).is_file()):
            return base.fail(f"output '{out / name}' exists and is not a regular file; rins "
                             "replaces only regular files: choose another -o")
    base.check_budget(estimate_export(plan.cells, len(plan.names)), out, args,
                      "export fewer groups (--groups)")
    guard = args.guard
    base.make_folders(missing)
    try:
        written = write_export(plan, out, protect=guard.protected, check=guard.check)
    except BaseException as exc:
        if isinstance(exc, DatasetFormatError):      # a chunk that does not read
            base.remove_folders(missing)
            return base.fail(str(exc))
        return base.failed(exc, out, missing)
    if not args.quiet:
        print(f"exported {', '.join(plan.groups) or 'no group'} of {src} "
              f"({plan.cells} values, {args.layout} layout) into {out}/: "
              f"{', '.join(p.name for p in written)}")
    return base.EXIT_OK
