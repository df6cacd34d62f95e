"""Hostile HDF5 files for the tests of the guarded reader (``rins.io.hdf5``): a copy of a
good file with one object replaced by an external link, external storage, a virtual
dataset, a soft-link loop, nothing, integers, another shape or a huge declared size, and
the checks every refusal must pass (one ``rins: error:`` line naming the class, exit 2,
no traceback, no output left, the input byte-identical, nothing of the other file in the
message or an output)."""
import hashlib
import shutil

import h5py
import numpy as np

# the other file's bytes: whatever rins would read from it carries this text
SECRET = b"TOPSECRET-"
HUGE_ROWS = 400_000_000            # the 1.2 MB file declaring 4e8 rows

# class -> a phrase its one-line refusal carries
CLASSES = {
    "external link": "external link",
    "external storage": "external file",
    "virtual dataset": "virtual dataset",
    "soft-link loop": "dangles or loops",
    "missing": "missing",
    "wrong dtype": "got values of type",
    "wrong shape": "shape",
    "huge declared size": "size the file holds",
}
SECURITY = ("external link", "external storage", "virtual dataset")


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def secret_files(folder, shape):
    """secret.bin (SECRET repeated, enough bytes for a float64 array of ``shape``) and
    secret.h5 (/x of ``shape``, float64 values read from secret.bin)."""
    n = int(np.prod(shape)) * 8
    raw = (SECRET * (n // len(SECRET) + 1))[:n]
    (folder / "secret.bin").write_bytes(raw)
    with h5py.File(folder / "secret.h5", "w") as f:
        f["x"] = np.frombuffer(raw, dtype="<f8").reshape(shape)
        f["x"].attrs["units"] = "rad"
    return folder / "secret.bin", folder / "secret.h5"


def make_hostile(src, dst, cls, path, text=False):
    """Copy ``src`` to ``dst`` with the dataset at ``path`` replaced as ``cls`` says
    (CLASSES; wrong dtype: integers, or text with ``text``); the other files (secret.bin,
    secret.h5) beside ``dst``."""
    shutil.copyfile(src, dst)
    with h5py.File(dst, "a") as f:
        ds = f[path]
        shape, data = ds.shape, ds[()]
        attrs = {k: v for k, v in ds.attrs.items() if k != "DIMENSION_LIST"}
        bin_, h5 = secret_files(dst.parent, shape)
        del f[path]
        if cls == "external link":
            f[path] = h5py.ExternalLink(str(h5), "/x")
        elif cls == "external storage":
            f.create_dataset(path, shape=shape, dtype="<f8",
                             external=[(str(bin_), 0, int(np.prod(shape)) * 8)])
        elif cls == "virtual dataset":
            layout = h5py.VirtualLayout(shape=shape, dtype="<f8")
            layout[...] = h5py.VirtualSource(str(h5), "x", shape=shape)
            f.create_virtual_dataset(path, layout)
        elif cls == "soft-link loop":
            f[path] = h5py.SoftLink(path + "_loop")
            f[path + "_loop"] = h5py.SoftLink(path)
        elif cls == "missing":
            pass
        elif cls == "wrong dtype":
            f[path] = (np.array([str(x) for x in np.ravel(data)], dtype=object) if text
                       else np.round(data).astype(np.int64))
        elif cls == "wrong shape":
            f[path] = np.asarray(data)[: max(1, shape[0] // 2)]
        elif cls == "huge declared size":
            tail = shape[1:]
            f.create_dataset(path, shape=(HUGE_ROWS,) + tail, dtype="<f8",
                             chunks=(16384,) + (1,) * len(tail))
        else:
            raise ValueError(cls)
        if isinstance(f.get(path, getlink=True), h5py.HardLink):
            for k, v in attrs.items():
                f[path].attrs[k] = v
    return dst


def assert_refused(status, err, cls, folder, inputs, out=None, phrase=None):
    """Exit 2, exactly one ``rins: error:`` line naming the class, no traceback, the
    inputs byte-identical ({path: digest}), ``out`` not written, nothing left in
    ``folder`` but the inputs and the other files, nothing of the other file quoted."""
    assert status == 2, (status, err)
    assert "Traceback" not in err and "Exception ignored" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rins: error: "), err
    assert (phrase or CLASSES[cls]) in lines[0], lines[0]
    assert SECRET.decode() not in err and "TOPSECRET"[:6] not in err, err
    for p, d in inputs.items():
        assert digest(p) == d, p
    if out is not None:
        assert not out.exists(), out
    keep = {p.name for p in inputs} | {"secret.bin", "secret.h5"}
    left = sorted(p.name for p in folder.iterdir() if p.name not in keep)
    assert left == [], left
    return lines[0]


def base_dataset(folder):
    """A short run with /imu and aiding streams (``rins run`` of filter-static.yaml over
    60 s, in this process): the good file the hostile ones are made from."""
    from rins.cli import main
    from tests.helpers import SCENARIOS
    out = folder / "base.h5"
    assert main(["run", str(SCENARIOS / "filter-static.yaml"), "--set", "duration=60 s",
                 "-o", str(out), "-q"]) == 0
    return out
