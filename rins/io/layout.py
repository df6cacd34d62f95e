"""A user's record layout (``rins mechanize --layout FILE.yaml``, docs/motion.md "Layout
files"): which columns of a CSV (or which 1-d datasets of an HDF5 file) hold the time, the
gyro and accelerometer outputs and the table angles, in which units and body axes.

A layout file is a YAML mapping::

    time:  {column: time, unit: s}        # or {rate: 200 Hz}: rows at 0, 1/rate, ...
    gyro:  {columns: [gyro_x, gyro_y, gyro_z], unit: deg/s, kind: rate}   # rate | increment
    accel: {columns: [acc_x, acc_y, acc_z], unit: m/s^2, kind: rate}
    frame: frd                            # the columns' body axes (BODY_FRAMES)
    table: {columns: [enc_outer, enc_inner], unit: deg, max_rate: 50 deg/s}  # optional
    delimiter: ","                        # optional: one character, or "whitespace"
    comment: "#"                          # optional: lines starting with it are skipped
    header: true                          # optional: false = no header row, columns by
                                          #   number from 1
    skip_rows: 0                          # optional: lines before the header (or data)

Units go through the scenario unit vocabulary (``rins.config.units``: deg/h, mg, ug,
rad/s ...); a rate column is integrated over each sample by the trapezoid, an increment
column is the sample's increment ending at its row's time. ``read_layout`` checks the file
(one ``ScenarioError`` line naming the file, the key and what was expected);
``LayoutRecord`` reads the columns in blocks (``iter_blocks``), so a record of any length
is read in bounded memory.
"""
import math
from pathlib import Path

import numpy as np

from ..exceptions import ScenarioError

#: the built-in layouts of ``rins mechanize --layout`` (``rins.io.imu_record.LAYOUTS``)
BUILTIN = ("rins", "gnss-ins-sim", "psins", "csv", "hdf5")
KEYS = ("time", "gyro", "accel", "frame", "table", "delimiter", "comment", "header",
        "skip_rows")
_SUBKEYS = {"time": ("column", "unit", "rate"), "gyro": ("columns", "unit", "kind"),
            "accel": ("columns", "unit", "kind"), "table": ("columns", "unit", "max_rate")}
_KINDS = {("gyro", "rate"): "angular_rate", ("gyro", "increment"): "angle",
          ("accel", "rate"): "acceleration", ("accel", "increment"): "velocity"}
# a body axis letter -> its direction in rins's body frame (x right, y forward, z up)
_AXES = {"r": (1, 0, 0), "l": (-1, 0, 0), "f": (0, 1, 0), "b": (0, -1, 0),
         "u": (0, 0, 1), "d": (0, 0, -1)}
# navigation-style names of the body frames they are usually meant for
FRAME_ALIASES = {"enu": "rfu", "ned": "frd", "nwu": "flu"}


def _body_frames():
    """{name: M (3, 3)} of every right-handed frame named by its x, y, z axes (one letter
    of r/l, f/b, u/d each): v_rins = M @ v_columns (M's columns are the axes in rins's b)."""
    out = {}
    for x in _AXES:
        for y in _AXES:
            for z in _AXES:
                m = np.array([_AXES[x], _AXES[y], _AXES[z]], dtype=float).T
                if abs(np.linalg.det(m) - 1.0) < 1e-12:
                    out[x + y + z] = m
    return out


#: the 24 right-handed body frames by name (rfu is rins's own, frd gnss-ins-sim's)
BODY_FRAMES = _body_frames()
#: rows read and converted at a time
BLOCK_ROWS = 1 << 17
#: the table rate assumed when the layout or the scenario gives none [rad/s]
DEFAULT_MAX_TABLE_RATE = math.radians(400.0)


def is_layout_file(layout):
    """True when ``layout`` names a layout file rather than a built-in layout."""
    return layout is not None and str(layout) not in BUILTIN


class Layout:
    """A checked layout file: time (column name or None, SI factor), rate [Hz] or None;
    gyro, accel: (column names, SI factor, 'rate' | 'increment'); M: the frame's matrix;
    table: (column names, SI factor) or None; max_rate [rad/s] or None; delimiter (None:
    whitespace), comment, header (bool), skip_rows; path: the layout file."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    @property
    def columns(self):
        """Every column the layout reads, in the order of the blocks' columns."""
        cols = ([self.time[0]] if self.time[0] is not None else []) + list(self.gyro[0]) \
            + list(self.accel[0])
        return cols + (list(self.table[0]) if self.table else [])


def read_layout(path):
    """The ``Layout`` of the YAML layout file ``path`` (module docstring); ScenarioError
    (one line naming the file and the key) for anything else."""
    import yaml
    name = Path(path).name

    def bad(key, value, expected):
        raise ScenarioError(f"--layout {name}: {key}", value, expected)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("--layout", str(path), "one of the built-in layouts "
                            f"{', '.join(BUILTIN)} or an existing layout file (.yaml)") \
            from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError("--layout", str(path), f"a readable YAML text file ({exc})") \
            from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        raise ScenarioError("--layout", str(path), f"a YAML mapping{where}") from None
    if not isinstance(raw, dict):
        raise ScenarioError("--layout", str(path), "a YAML mapping of "
                            + ", ".join(KEYS))
    for k in raw:
        if k not in KEYS:
            bad(k, raw[k], f"a key of {', '.join(KEYS)} (unknown key '{k}')")
    for k in ("gyro", "accel"):
        if k not in raw:
            bad(k, None, "a mapping {columns: [x, y, z], unit: ..., kind: rate|increment}")
    if "time" not in raw:
        bad("time", None, "{column: NAME, unit: s} or {rate: 200 Hz}")
    from ..config.units import parse_quantity
    sub = {}
    for k, allowed in _SUBKEYS.items():
        if k not in raw:
            continue
        v = raw[k]
        if not isinstance(v, dict):
            bad(k, v, f"a mapping of {', '.join(allowed)}")
        for s in v:
            if s not in allowed:
                bad(f"{k}.{s}", v[s], f"a key of {k}: {', '.join(allowed)} (unknown key)")
        sub[k] = v

    def unit(key, kind, value):
        if not isinstance(value, str) or not value.strip():
            bad(key, value, f"a unit of {kind.replace('_', ' ')} (e.g. "
                            f"{ {'angular_rate': 'deg/s', 'angle': 'rad', 'acceleration': 'm/s^2', 'velocity': 'm/s', 'time': 's'}[kind]})")
        try:
            return parse_quantity(f"1 {value.strip()}", kind, f"--layout {name}: {key}")
        except ScenarioError:
            bad(key, value, f"a unit of {kind.replace('_', ' ')}")

    def column_names(key, value, n):
        if not isinstance(value, list) or len(value) not in n or \
                not all(isinstance(c, (str, int)) and not isinstance(c, bool) for c in value):
            bad(key, value, f"a list of {' or '.join(map(str, n))} column names")
        return [str(c) for c in value]
    t = sub["time"]
    if ("column" in t) == ("rate" in t):
        bad("time", t, "either {column: NAME, unit: s} or {rate: 200 Hz}")
    if "rate" in t:
        rate = parse_quantity(t["rate"], "frequency", f"--layout {name}: time.rate")
        if not rate > 0:
            bad("time.rate", t["rate"], "a positive frequency")
        time = (None, 1.0)
    else:
        rate = None
        time = (column_names("time.column", [t["column"]], (1,))[0],
                unit("time.unit", "time", t.get("unit", "s")))
    groups = {}
    for k in ("gyro", "accel"):
        g = sub[k]
        kind = g.get("kind", "rate")
        if kind not in ("rate", "increment"):
            bad(f"{k}.kind", kind, "rate or increment")
        if "columns" not in g:
            bad(f"{k}.columns", None, "a list of 3 column names (x, y, z of the frame)")
        groups[k] = (column_names(f"{k}.columns", g["columns"], (3,)),
                     unit(f"{k}.unit", _KINDS[k, kind], g.get("unit")), kind)
    frame = raw.get("frame", "rfu")
    fname = FRAME_ALIASES.get(frame, frame) if isinstance(frame, str) else frame
    if fname not in BODY_FRAMES:
        bad("frame", frame, "a body frame named by its x, y, z axes, one of r/l, f/b, u/d "
                            "each, right-handed (rfu: rins's x right, y forward, z up; frd: "
                            "forward, right, down; flu ...), or enu, ned, nwu")
    table = max_rate = None
    if "table" in sub:
        tb = sub["table"]
        if "columns" not in tb:
            bad("table.columns", None, "a list of 1 or 2 column names (outer, inner)")
        table = (column_names("table.columns", tb["columns"], (1, 2)),
                 unit("table.unit", "angle", tb.get("unit")))
        if "max_rate" in tb:
            max_rate = parse_quantity(tb["max_rate"], "angular_rate",
                                      f"--layout {name}: table.max_rate")
            if not max_rate > 0:
                bad("table.max_rate", tb["max_rate"], "a positive angular rate")
    delim = raw.get("delimiter", ",")
    if delim == "whitespace":
        delim = None
    elif not isinstance(delim, str) or len(delim) != 1 or delim in "\r\n\"":
        bad("delimiter", delim, "one character (e.g. ',', ';', '\\t') or 'whitespace'")
    comment = raw.get("comment", "#")
    if comment is not None and (not isinstance(comment, str) or len(comment) != 1):
        bad("comment", comment, "one character (e.g. '#', '%') or null")
    header = raw.get("header", True)
    if not isinstance(header, bool):
        bad("header", header, "true (the first row names the columns) or false (columns "
                              "by number from 1)")
    skip = raw.get("skip_rows", 0)
    if isinstance(skip, bool) or not isinstance(skip, int) or skip < 0:
        bad("skip_rows", skip, "a whole number >= 0 of lines before the header")
    cols = ([time[0]] if time[0] else []) + groups["gyro"][0] + groups["accel"][0] + \
        (table[0] if table else [])
    if len(set(cols)) != len(cols):
        dup = next(c for c in cols if cols.count(c) > 1)
        bad("columns", dup, "each column once (it is named twice)")
    if not header:
        for c in cols:
            if not (c.isdigit() and int(c) >= 1):
                bad("columns", c, "column numbers from 1 (the layout says header: false)")
    return Layout(path=str(path), name=name, time=time, rate=rate, gyro=groups["gyro"],
                  accel=groups["accel"], frame=fname, M=BODY_FRAMES[fname], table=table,
                  max_rate=max_rate, delimiter=delim, comment=comment, header=header,
                  skip_rows=skip)


class LayoutRecord:
    """The record at ``path`` read through a ``Layout``: checked in one pass over the file
    (``scan``: the columns present, numbers, times increasing at a constant interval,
    table steps within the maximum rate), then read again block by block
    (``iter_blocks``) as SI increments in rins's body frame.

    After ``scan``: n (rows), t0 [s] (the file's time of the first row), dt [s]."""

    def __init__(self, path, layout, fail):
        self.path, self.layout, self._fail = Path(path), layout, fail
        self.hdf5 = _is_hdf5(self.path)
        self.n = self.t0 = self.dt = None
        self.max_rate = layout.max_rate

    # ------------------------------------------------------------- raw columns
    def _raw_blocks(self):
        """Blocks (m, len(columns)) of the layout's columns as floats in the file's units,
        with the line number of each block's first row."""
        if self.hdf5:
            yield from self._hdf5_blocks()
            return
        import pandas as pd
        lay = self.layout
        names, hline = self._header()
        idx = [names.index(c) for c in lay.columns]
        skip = hline + 1 if lay.header else hline
        first = skip + 1
        try:
            reader = pd.read_csv(self.path, sep=lay.delimiter if lay.delimiter else r"\s+",
                                 comment=lay.comment, header=None, skiprows=skip,
                                 usecols=idx, chunksize=BLOCK_ROWS, engine="c",
                                 skip_blank_lines=True, encoding="utf-8-sig")
            line = first
            for chunk in reader:
                a = chunk.reindex(columns=idx)
                numeric = pd.api.types.is_numeric_dtype
                if not all(numeric(d) for d in a.dtypes):
                    for j, c in zip(idx, lay.columns):
                        col = a[j]
                        if not numeric(col.dtype):
                            v = pd.to_numeric(col, errors="coerce")
                            i = int(np.flatnonzero(v.isna() & col.notna())[0])
                            self._fail(f"numbers in column '{c}'; line {line + i} has "
                                       f"'{col.iloc[i]}'")
                arr = a.to_numpy(dtype=float)
                yield line, arr
                line += arr.shape[0]
        except ScenarioError:
            raise
        except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
            self._fail(f"a table of {len(names)} columns separated by "
                       f"{repr(lay.delimiter) if lay.delimiter else 'blanks'} "
                       f"({' '.join(str(exc).split())[:200]})")

    def _header(self):
        """The column names of the file (the header row's cells, stripped; or 1, 2, ...)
        and the index of the line they come from (the first that is neither skipped, blank
        nor a comment)."""
        lay = self.layout
        try:
            f = open(self.path, encoding="utf-8-sig", newline="")
        except OSError as exc:
            self._fail(f"a readable text file ({exc.strerror or exc})")
        with f:
            row = None
            for i, line in enumerate(f):
                if i < lay.skip_rows:
                    continue
                if not line.strip() or (lay.comment and line.lstrip().startswith(lay.comment)):
                    continue
                row, hline = line.rstrip("\r\n"), i
                break
        if row is None:
            self._fail("a header row and data (the file has no rows)")
        cells = [c.strip() for c in (row.split(lay.delimiter) if lay.delimiter
                                     else row.split())]
        names = cells if lay.header else [str(i + 1) for i in range(len(cells))]
        for key, cols in (("time.column", [lay.time[0]] if lay.time[0] else []),
                          ("gyro.columns", lay.gyro[0]), ("accel.columns", lay.accel[0]),
                          ("table.columns", lay.table[0] if lay.table else [])):
            for c in cols:
                if c not in names:
                    have = ", ".join(f"'{n}'" for n in names[:12])
                    self._fail(f"a column '{c}' ({lay.name} {key}); the "
                               f"{'header has' if lay.header else 'rows have columns'} "
                               f"{have}{' ...' if len(names) > 12 else ''}")
        return names, hline

    def _hdf5_blocks(self):
        from .hdf5 import HDF5FormatError, open_hdf5
        lay = self.layout
        try:
            with open_hdf5(self.path) as h:
                ds = []
                for c in lay.columns:
                    if "/" + c.lstrip("/") not in h.file:
                        self._fail(f"a dataset '/{c.lstrip('/')}' ({lay.name})")
                    d = h.dataset("/" + c.lstrip("/"), "real")
                    if d.ndim != 1:
                        h.fail(d.name, f"a column of numbers (1-d), got shape {d.shape}")
                    ds.append(d)
                n = {d.shape[0] for d in ds}
                if len(n) > 1:
                    self._fail(f"datasets of one length ({lay.name}); got {sorted(n)}")
                n = n.pop()
                for a in range(0, n, BLOCK_ROWS):
                    yield a + 1, np.column_stack([np.asarray(h.read(d, sel=np.s_[a:a + BLOCK_ROWS]),
                                                             dtype=float) for d in ds])
        except HDF5FormatError as e:
            self._fail(f"{e.expected} at {e.where or '/'}")

    # --------------------------------------------------------------- checks
    def scan(self, max_rate=None, noise=(0.0, 0.0)):
        """Check the whole file once (module docstring); max_rate [rad/s] of the table
        when the layout gives none (the scenario's), noise (2,) [rad] the encoders'
        standard deviation allowed on top of it."""
        lay = self.layout
        self.max_rate = lay.max_rate or max_rate or DEFAULT_MAX_TABLE_RATE
        n = 0
        t_last = a_last = None
        dt = None if lay.rate is None else 1.0 / lay.rate
        gi = 1 if lay.time[0] else 0
        for line, raw in self._raw_blocks():
            bad = np.argwhere(~np.isfinite(raw))
            if bad.size:
                i, j = bad[0]
                self._fail(f"finite numbers; line {line + i}, column '{lay.columns[j]}' is "
                           f"{raw[i, j]}")
            if n == 0 and raw.shape[0]:
                self.first = raw[0].copy()
            if lay.time[0]:
                t = raw[:, 0] * lay.time[1]
                tt = t if t_last is None else np.concatenate([[t_last], t])
                d = np.diff(tt)
                off = 0 if t_last is None else 1
                nb = np.flatnonzero(d <= 0)
                if nb.size:
                    i = nb[0] + 1 - off
                    self._fail(f"increasing times; line {line + i}, t = {tt[nb[0] + 1]:.9g} "
                               f"is not after {tt[nb[0]]:.9g} (column '{lay.time[0]}')")
                if dt is None and d.size:
                    dt = float(np.median(d))
                if d.size:
                    nb = np.flatnonzero(np.abs(d - dt) > 1e-6 * dt + 1e-9)
                    if nb.size:
                        i = nb[0] + 1 - off
                        self._fail(f"a constant sample interval ({dt:.9g} s) in column "
                                   f"'{lay.time[0]}'; line {line + i} comes {d[nb[0]]:.9g} s "
                                   "after the one before")
                if n == 0:
                    self.t0 = float(t[0])
                t_last = float(t[-1])
            if lay.table:
                a = raw[:, gi + 6:] * lay.table[1]
                aa = a if a_last is None else np.vstack([a_last, a])
                a_last = a[-1:].copy()
                if aa.shape[0] > 1 and dt is not None:
                    self._check_steps(aa, line - (0 if n == 0 else 1), dt, noise)
            n += raw.shape[0]
        if n < 2:
            self._fail(f"a record of at least two samples (one update); got {n}")
        if self.t0 is None:
            self.t0 = 0.0
        if lay.time[0]:
            # the mean interval: the rounding of each printed time averages out
            dt = (t_last - self.t0) / (n - 1)
        self.n, self.dt = n, dt
        return self

    def _check_steps(self, a, line, dt, noise):
        lay = self.layout
        step = np.abs(np.angle(np.exp(1j * np.diff(a, axis=0))))     # wrapped to [0, pi]
        limit = self.max_rate * dt + 6.0 * math.sqrt(2.0) * np.asarray(noise)[:a.shape[1]]
        over = np.argwhere(step > limit + 1e-12)
        if over.size:
            i, j = over[0]
            self._fail(f"table angles that step at most max_rate dt = "
                       f"{math.degrees(limit[j]):.6g} deg a sample (max_rate "
                       f"{math.degrees(self.max_rate):.6g} deg/s); column "
                       f"'{lay.table[0][j]}' steps {math.degrees(step[i, j]):.6g} deg at "
                       f"line {line + i + 1}")

    # ------------------------------------------------------------- reading
    def iter_blocks(self):
        """(dtheta (m, 3) [rad], dv (m, 3) [m/s], angles (m, 2) [rad] or None) of the rows
        in order, in rins's body frame; sample 0 the first row (a rate's: rate times dt)."""
        lay, dt = self.layout, self.dt
        gi = 1 if lay.time[0] else 0
        M = lay.M
        prev = None
        for _, raw in self._raw_blocks():
            w = raw[:, gi:gi + 3] * lay.gyro[1] @ M.T
            f = raw[:, gi + 3:gi + 6] * lay.accel[1] @ M.T
            th = trapezoid(w, dt, prev[0] if prev else None) if lay.gyro[2] == "rate" else w
            dv = trapezoid(f, dt, prev[1] if prev else None) if lay.accel[2] == "rate" else f
            prev = (w[-1].copy(), f[-1].copy())
            ang = None
            if lay.table:
                ang = np.zeros((raw.shape[0], 2))
                ang[:, :raw.shape[1] - gi - 6] = raw[:, gi + 6:] * lay.table[1]
            yield np.ascontiguousarray(th), np.ascontiguousarray(dv), ang


def trapezoid(w, dt, before=None):
    """Increments (n, 3) of point rates w (n, 3) at the row times: the trapezoid with the
    row before (``before``, the last row of the previous block of a streamed record), or
    for the first row of a record (None) w_0 dt."""
    out = np.empty_like(w)
    out[0] = w[0] * dt if before is None else 0.5 * (w[0] + before) * dt
    out[1:] = 0.5 * (w[1:] + w[:-1]) * dt
    return out


def _is_hdf5(path):
    import h5py
    try:
        return Path(path).is_file() and h5py.is_hdf5(path)
    except OSError:
        return False
