"""Guarded reading of HDF5 files that rins did not just write: one gate for every reader.

An HDF5 file can make the program that reads it open other files or devices, and it can
declare far more than it holds. Every reader of rins (``rins.read_dataset``, ``rins
filter``, ``rins mechanize``, ``rins plot``, the SWEEP.h5 reader, HDF5 trajectory logs and
IMU records) opens a file through ``open_hdf5``, which checks the whole file before any
data is read and refuses:

* anything but a regular file (a FIFO would block, a device never end) or an HDF5 one;
* **external links** (an object of another file) and user-defined links, anywhere in the
  file; **soft links** that dangle or loop (a soft link to an object of the file itself is
  followed as HDF5 does);
* datasets with **external raw storage** (``H5Pset_external``: their bytes in another file,
  such as /etc/passwd or /dev/urandom), **virtual datasets** (their bytes mapped from
  other files), filters other than shuffle, fletcher32, deflate and lzf (a filter HDF5
  would look for as a plugin), more than one compressing filter;
* a **declared size** the file cannot hold: a dataset's shape times its item size beyond
  MAX_EXPANSION times the bytes stored for it (deflate shrinks by at most 1032:1, lzf
  less; unallocated chunks read as the fill value), plus SLACK_BYTES. So a 1.2 MB file
  that declares 4e8 rows is refused when opened, before a reader allocates anything.

The readers then ask for each object by path through the ``HDF5File`` accessors
(``group``, ``dataset``, ``read``, ``attr``), which check its kind, dtype and shape (a
reader also checks the sizes against the stored scenario where there is one) and turn
what h5py raises while reading (a damaged chunk) into the same error. Every refusal is an
``HDF5FormatError``: one line naming the file, the path inside it and what was expected,
a ``DatasetFormatError`` (so a ``ValueError``) that the commands print as ``rins: error:``.
Nothing of another file is ever read, so nothing of it can reach an output or a message.
"""
import os
import stat
from pathlib import Path

import numpy as np

from ..exceptions import DatasetFormatError, short_repr

MAX_EXPANSION = 1100        # declared bytes per stored byte (deflate's limit is 1032)
SLACK_BYTES = 1 << 16       # small datasets may be declared without storage (fill value)
MAX_ATTR_BYTES = 16 << 20   # an attribute larger than this is not one rins wrote
# filters HDF5 has built in (or h5py, lzf) whose expansion MAX_EXPANSION bounds
_FILTERS = {1: "deflate", 2: "shuffle", 3: "fletcher32", 32000: "lzf"}
_COMPRESSING = {1, 32000}
_KINDS = {"f8": "f", "float": "f", "real": "fiu", "int": "iu", "str": "SUO"}
_KIND_NAMES = {"f8": "64-bit floating-point numbers", "float": "floating-point numbers",
               "real": "numbers", "int": "integers", "str": "text"}


class HDF5FormatError(DatasetFormatError):
    """An HDF5 file rins will not read as it stands: ``str(e)`` is one line, ``'FILE'
    /path/inside: expected WHAT``. Attributes file, where (the path inside the file, with
    ``@name`` for an attribute), expected."""

    def __init__(self, file, where, expected):
        super().__init__(file, where, expected)
        self.file, self.where, self.expected = str(file), where, expected

    def __str__(self):
        where = f" {self.where}" if self.where else ""
        return " ".join(f"'{self.file}'{where}: expected {self.expected}".split())


def _reason(exc):
    """One line of what h5py or HDF5 said (their messages span lines)."""
    return " ".join(str(getattr(exc, "strerror", None) or exc).split())[:200] or \
        type(exc).__name__


def open_hdf5(path):
    """The checked ``HDF5File`` of ``path`` (module docstring), to be used as a context
    manager; HDF5FormatError if the file or anything in it is refused."""
    return HDF5File(path)


class HDF5File:
    """An HDF5 file opened read-only after the checks of the module docstring. ``file``:
    the h5py File (only checked objects may be read from it: use the accessors)."""

    def __init__(self, path):
        import h5py
        self.path = str(path)
        try:
            st = os.stat(path)
        except FileNotFoundError:
            self.fail("", "an existing file (no such file)")
        except OSError as e:
            self.fail("", f"a readable file ({_reason(e)})")
        if stat.S_ISDIR(st.st_mode):
            self.fail("", "an HDF5 file, not a folder")
        if not stat.S_ISREG(st.st_mode):
            self.fail("", "a regular HDF5 file (not a FIFO, socket or device)")
        try:
            self.file = h5py.File(path, "r")
        except OSError as e:
            self.fail("", f"an HDF5 file (it cannot be read as HDF5: {_reason(e)})")
        try:
            self._check_tree()
        except BaseException:
            self.file.close()
            raise

    # ------------------------------------------------------------------ the whole file
    def _check_tree(self):
        import h5py
        problems = []

        def visit(name, link):
            where = "/" + name
            if isinstance(link, h5py.ExternalLink):
                problems.append((where, "no external links (this is a link to an object "
                                        "of another file; rins reads only what a file "
                                        "holds)"))
            elif isinstance(link, h5py.SoftLink):
                try:
                    target = self.file.get(name)
                except Exception:        # noqa: BLE001 - HDF5: too many links (a loop)
                    target = None
                if target is None:
                    problems.append((where, f"a soft link to an object of the file; its "
                                            f"target {short_repr(link.path)} dangles or "
                                            "loops"))
            elif isinstance(link, h5py.HardLink):
                obj = self.file.get(name)
                if isinstance(obj, h5py.Dataset):
                    msg = self._storage_problem(obj)
                    if msg:
                        problems.append((where, msg))
            else:
                problems.append((where, "hard or soft links only (a user-defined link)"))
            return problems[0] if problems else None

        try:
            self.file.visititems_links(visit)
        except HDF5FormatError:
            raise
        except Exception as e:           # noqa: BLE001 - an unreadable link table
            if not problems:
                self.fail("/", f"a readable HDF5 structure ({_reason(e)})")
        if problems:
            self.fail(*problems[0])

    @staticmethod
    def _storage_problem(ds):
        """Why the dataset ``ds`` is refused (module docstring), or None."""
        import h5py
        dcpl = ds.id.get_create_plist()
        layout = dcpl.get_layout()
        if layout == h5py.h5d.VIRTUAL or ds.is_virtual:
            return "data stored in the file (this is a virtual dataset, mapped from other files)"
        if dcpl.get_external_count() > 0:
            return "data stored in the file (this dataset's bytes are in an external file)"
        compressing = 0
        for i in range(dcpl.get_nfilters()):
            code = dcpl.get_filter(i)[0]
            if code not in _FILTERS:
                return (f"the filters {', '.join(_FILTERS.values())} (got filter {code})")
            compressing += code in _COMPRESSING
        if compressing > 1:
            return "at most one compressing filter (deflate or lzf)"
        declared = int(np.prod(ds.shape, dtype=object) if ds.shape else 1) * ds.dtype.itemsize
        if declared > SLACK_BYTES:
            stored = ds.id.get_storage_size()
            if declared > MAX_EXPANSION * stored + SLACK_BYTES:
                return (f"a size the file holds: shape {ds.shape} of {ds.dtype.itemsize}-byte "
                        f"values declares {declared} bytes, {stored} are stored")
        return None

    # ------------------------------------------------------------------ accessors
    def fail(self, where, expected):
        """Raise the one-line HDF5FormatError of this file."""
        raise HDF5FormatError(self.path, where, expected)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def close(self):
        f = getattr(self, "file", None)
        if f is not None:
            self.file = None
            f.close()

    def has(self, path):
        """True when ``path`` names an object of the file."""
        try:
            return path in self.file
        except Exception:                # noqa: BLE001 - a name HDF5 cannot parse
            return False

    def _member(self, path, kind, required):
        """The h5py object at ``path``, a 'group' or a 'dataset' as ``kind`` says (None
        when absent and not ``required``)."""
        import h5py
        if not self.has(path):
            if not required:
                return None
            self.fail(path, f"a {kind} (it is missing)")
        obj = self.file[path]
        want, other = (h5py.Group, "dataset") if kind == "group" else (h5py.Dataset, "group")
        if not isinstance(obj, want):
            self.fail(path, f"a {kind} (it is a {other})")
        return obj

    def group(self, path, required=True):
        """The h5py Group at ``path`` (None when absent and not ``required``)."""
        return self._member(path, "group", required)

    def dataset(self, path, kind="float", shape=None, required=True):
        """The h5py Dataset at ``path``, checked: ``kind`` one of 'f8' (float64, as rins
        writes), 'float' (any floating point), 'real' (integers or floats), 'int', 'str'
        (text), or None (any);
        ``shape`` a tuple of sizes with None for any size (None: any shape). None when
        absent and not ``required``."""
        ds = self._member(path, "dataset", required)
        if ds is not None:
            self.check(ds, kind, shape)
        return ds

    def check(self, ds, kind="float", shape=None):
        """Check an h5py Dataset's dtype and shape as ``dataset`` does."""
        import h5py
        dt = ds.dtype
        if kind is not None:
            ok = dt.kind in _KINDS[kind] and (dt.kind != "O" or h5py.check_string_dtype(dt))
            ok = ok and (kind != "f8" or dt.itemsize == 8)
            if not ok or dt.subdtype is not None or dt.names is not None:
                self.fail(ds.name, f"{_KIND_NAMES[kind]}, got values of type {dt}")
        if shape is not None:
            if len(ds.shape) != len(shape) or any(
                    s is not None and s != n for s, n in zip(shape, ds.shape)):
                want = "(" + ", ".join("N" if s is None else str(s) for s in shape) + \
                    ("," if len(shape) == 1 else "") + ")"
                self.fail(ds.name, f"shape {want}, got {ds.shape}")
        return ds

    def read(self, path_or_ds, kind="float", shape=None, sel=()):
        """The values of a dataset (a path, checked by ``dataset``, or a checked h5py
        Dataset), whole or the selection ``sel``; numbers as they are stored, text as
        str. What HDF5 raises while reading (a damaged chunk) is one line."""
        ds = path_or_ds if not isinstance(path_or_ds, str) else \
            self.dataset(path_or_ds, kind, shape)
        try:
            a = ds[sel]
        except Exception as e:           # noqa: BLE001 - h5py: OSError, ValueError, ...
            self.fail(ds.name, f"readable data ({_reason(e)})")
        if isinstance(a, np.ndarray) and a.dtype.kind in "SO":
            a = np.array([x.decode("utf-8", "replace") if isinstance(x, bytes) else str(x)
                          for x in a.ravel()], dtype=str).reshape(a.shape)
        return a

    def attrs(self, path="/"):
        """{name: value} of the attributes of the object at ``path`` (text as str)."""
        obj = self.file[path]
        out = {}
        for name in obj.attrs:
            out[name] = self.attr(path, name)
        return out

    def attr(self, path, name, kind=None, required=True, default=None):
        """The attribute ``name`` of the object at ``path``: text decoded to str; kind
        'str' (a text), 'float' / 'int' (a number or an array of them), None (any)."""
        obj = self.file[path]
        where = f"{path.rstrip('/')}@{name}" if path != "/" else f"/@{name}"
        try:
            if name not in obj.attrs:
                if required:
                    self.fail(where, "an attribute (it is missing)")
                return default
            try:
                size = obj.attrs.get_id(name).get_storage_size()
            except Exception:            # noqa: BLE001 - h5py raises for an empty one (0)
                size = 0
            if size > MAX_ATTR_BYTES:
                self.fail(where, f"an attribute of at most {MAX_ATTR_BYTES >> 20} MiB")
            v = obj.attrs[name]
        except HDF5FormatError:
            raise
        except Exception as e:           # noqa: BLE001
            self.fail(where, f"a readable attribute ({_reason(e)})")
        if isinstance(v, bytes):
            v = v.decode("utf-8", "replace")
        elif isinstance(v, np.ndarray) and v.dtype.kind in "SO" and v.ndim == 0:
            v = v[()]
            v = v.decode("utf-8", "replace") if isinstance(v, bytes) else v
        if kind == "str" and not isinstance(v, str):
            self.fail(where, f"text, got {short_repr(v)}")
        if kind in ("float", "int"):
            a = np.asarray(v)
            if a.dtype.kind not in ("fiu" if kind == "float" else "iu") or a.dtype.names:
                self.fail(where, f"{_KIND_NAMES[kind]}, got {short_repr(v)}")
        return v


def refuse(path, where, expected):
    """Raise the one-line HDF5FormatError of ``path``."""
    raise HDF5FormatError(Path(path), where, expected)
