"""Compare the /error, /truth, /nav (and /imu) datasets of two rins files byte for byte.

    .venv/bin/python -m tools.compare_datasets BEFORE.h5 AFTER.h5

Prints one line per dataset that differs (with its largest absolute difference) and a
verdict; exits 1 when anything differs. This is how a refactoring shows that it changed
no result: run each shipped scenario before and after, and compare.
"""
import sys

import h5py
import numpy as np

GROUPS = ("error", "truth", "nav", "imu")


def _datasets(f, group):
    out = {}
    if group in f:
        f[group].visititems(lambda name, obj: out.__setitem__(name, obj[()])
                            if isinstance(obj, h5py.Dataset) else None)
    return out


def compare(a, b):
    """(number of datasets compared, list of difference lines)."""
    diffs, n = [], 0
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        for g in GROUPS:
            da, db = _datasets(fa, g), _datasets(fb, g)
            for k in sorted(set(da) ^ set(db)):
                diffs.append(f"/{g}/{k}: in one file only")
            for k in sorted(set(da) & set(db)):
                n += 1
                x, y = da[k], db[k]
                if x.shape != y.shape or x.dtype != y.dtype:
                    diffs.append(f"/{g}/{k}: shape or type differs ({x.shape} {x.dtype} vs "
                                 f"{y.shape} {y.dtype})")
                elif x.dtype.kind == "O":
                    # variable-length strings (the axis labels) read as object arrays,
                    # whose bytes are pointers: compare the values
                    if x.tolist() != y.tolist():
                        diffs.append(f"/{g}/{k}: differs ({x.tolist()} vs {y.tolist()})")
                elif x.tobytes() != y.tobytes():
                    d = np.max(np.abs(x.astype(float) - y.astype(float)))
                    diffs.append(f"/{g}/{k}: differs, max |difference| {d:.3g}")
    return n, diffs


def main(argv=None):
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    n, diffs = compare(*args)
    for line in diffs:
        print(line)
    print(f"{args[0]} vs {args[1]}: {'IDENTICAL' if not diffs else f'{len(diffs)} differences'} "
          f"({n} datasets compared byte for byte)")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
