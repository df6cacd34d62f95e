"""Recorded IMU streams for ``rins mechanize``: the import layouts, read into increments in
rins's body frame with the sample-0 convention, and the reference trajectory they carry.

Layouts (docs/motion.md, "Navigating a record"):

* ``rins``: a rins dataset written with ``rins run --imu``: ``/imu/dtheta``, ``/imu/dv``
  (sample k covers (t_{k-1}, t_k], sample 0 covers (-dt, 0]) and the scenario in its
  attributes; read by ``rins.mechanize`` itself (it rebuilds the run's truth).
* ``gnss-ins-sim``: a folder as gnss-ins-sim's ``sim.results(folder)`` writes it:
  ``time.csv`` (``time (sec)``), ``gyro-0.csv`` (``gyro_x (deg/s)`` ...), ``accel-0.csv``
  (``accel_x (m/s^2)`` ...), rates of a forward-right-down body; optionally the reference
  ``ref_pos.csv`` (``ref_pos_lat (deg)``, ``ref_pos_lon (deg)``, ``ref_pos_alt (m)``),
  ``ref_vel.csv`` (NED, m/s) and ``ref_att_euler.csv`` (``ref_Yaw (deg)``, ``ref_Pitch``,
  ``ref_Roll``: yaw, pitch, roll of the FRD body in NED, which are rins's heading, pitch
  and roll, docs/conventions.md). Units in parentheses, deg or rad.
* ``psins``: a folder with ``imu.txt`` (or ``imu.csv``) rows ``[wx wy wz ax ay az t]``,
  angle increments [rad] and velocity increments [m/s] of a right-forward-up body (rins's
  own b) ending at t [s], and optionally ``avp.txt`` rows ``[pitch roll yaw vE vN vU lat
  lon h t]`` [rad, m/s, rad, m, s] with PSINS's yaw counter-clockwise from North (rins's
  heading = -yaw). No header; commas or blanks.
* ``csv``: one CSV with a header of names and units in brackets: ``t [s]`` and either
  increments ``dtheta_x, dtheta_y, dtheta_z [rad], dv_x, dv_y, dv_z [m/s]`` or rates
  ``wx, wy, wz [deg/s], ax, ay, az [m/s^2]`` of rins's body (x right, y forward, z up),
  optionally a reference on the same rows: ``lat, lon, h, heading, pitch, roll`` (and
  ``vE, vN, vU``) as in a trajectory log (``rins.io.trajectory_file``).
* ``hdf5``: an HDF5 file with the ``csv`` layout's names as 1-d datasets, each with a
  ``units`` attribute, or with PSINS's arrays ``imu`` and ``avp`` (a MATLAB v7.3 .mat
  file saved from PSINS is one: MATLAB stores the arrays transposed, both orientations
  are read).
* a layout file (``--layout FILE.yaml``, ``rins.io.layout``): the user's own columns,
  units and body axes of a CSV or an HDF5 file, read in blocks (any length); a ``csv``
  record without reference columns is read the same way (``csv_stream_layout``).

Table angles: the ``csv`` layout's optional columns ``outer`` and ``inner`` (an angle unit
in brackets; ``inner`` only with ``outer``), the ``hdf5`` layout's datasets of the same
names, a layout file's ``table`` columns: the turntable's measured angles at the end of each
sample (the increments are then of the IMU frame s), in the scenario's convention
(docs/schemes.md), ``ImuRecord.angles``.

Rates are point values at the row times; the increment of sample k is their trapezoid
over (t_{k-1}, t_k] (error -dt^3/12 times the rate's second derivative per sample; over a
record it amounts to an attitude error of about dt^2/12 |d omega/dt|, docs/motion.md).
Sample 0 is the first row: it only primes the two-sample algorithms (a rate record's
sample 0 is its first rate times dt), and navigation starts at its time, t = 0.
Without table angles the increments and rates are of the body frame b = s (no
turntable), unless ``rins mechanize --scenario`` gives one (its commanded angles).

One module of ~540 lines: the built-in layouts share the checks of times, numbers, table
angles and the reference, and their writers (gnss-ins-sim, PSINS) sit beside the readers
they must match; a user's layout file is ``rins.io.layout``.
"""
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import ScenarioError
from .layout import trapezoid as _trapezoid
from .trajectory_file import FRAMES, check_log, column_factor, read_csv_columns

KEY = "RECORD"
LAYOUTS = ("rins", "gnss-ins-sim", "psins", "csv", "hdf5")
# FRD (gnss-ins-sim's body) and NED to rins's right-forward-up and ENU: swap x, y and
# negate z (the same matrix for both, its own inverse)
P_SWAP = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


@dataclass
class ImuRecord:
    """A record in SI units: dt [s]; dtheta, dv (n + 1, 3) [rad, m/s] increments in the
    body frame (rins's b: x right, y forward, z up), sample 0 the priming sample ending
    at t = 0; reference: None or a ``rins.io.trajectory_file.TrajectoryLog`` at the
    record's times (its t from 0 at sample 0); path, layout; rates: True when the file
    held rates (integrated here by the trapezoidal rule); t0 [s]: the file's time of
    sample 0 (the reference's times are ``reference.t + reference.t0 - t0`` on the
    record's clock)."""
    path: str
    layout: str
    dt: float
    dtheta: np.ndarray
    dv: np.ndarray
    reference: object = None
    rates: bool = False
    t0: float = 0.0
    angles: np.ndarray = None
    stream: object = None

    @property
    def n(self):
        """Samples of the record (sample 0 included)."""
        return self.stream.n if self.stream is not None else self.dtheta.shape[0]

    def blocks(self, size=1 << 16):
        """(dtheta, dv, angles or None) of the samples in order, in blocks of at most
        ``size`` rows (a streamed record's as the file is read)."""
        if self.stream is not None:
            yield from self.stream.iter_blocks()
            return
        for a in range(0, self.n, size):
            yield (self.dtheta[a:a + size], self.dv[a:a + size],
                   None if self.angles is None else self.angles[a:a + size])


def _fail(path, expected):
    raise ScenarioError(KEY, str(path), f"{expected} (in '{Path(path).name}')")


#: the layouts named in the message of a file that fits none
FITS_NONE = ("a file that fits one of the built-in layouts (a rins dataset with /imu; a "
             "gnss-ins-sim or PSINS folder; a bracketed-unit CSV 't [s],wx [deg/s],...,az "
             "[m/s^2]' or 't [s],dtheta_x [rad],...,dv_z [m/s]'; an HDF5 file of those names), "
             "or describe its columns with --layout FILE.yaml (docs/motion.md)")


def detect_layout(path):
    """The layout of ``path``: a rins dataset, a gnss-ins-sim or PSINS folder, or a CSV."""
    p = Path(path)
    if p.is_dir():
        if (p / "gyro-0.csv").exists() or (p / "accel-0.csv").exists():
            return "gnss-ins-sim"
        if (p / "imu.txt").exists() or (p / "imu.csv").exists():
            return "psins"
        _fail(p, "a folder in the gnss-ins-sim layout (time.csv, gyro-0.csv, accel-0.csv) "
                 "or the PSINS one (imu.txt)")
    if not p.exists():
        _fail(p, "an existing file or folder (no such file)")
    if not p.is_file():
        _fail(p, "a regular file or a folder (this is a device, a FIFO or a socket)")
    import h5py
    # by content, not by name: a rins dataset named .dat is still one, and a CSV named .h5
    # is not (h5py.is_hdf5 reads the signature, also behind a MATLAB v7.3 user block)
    if h5py.is_hdf5(p):
        with _open(p) as h:
            # a rins dataset carries its format; mechanize says when /imu is missing
            return "rins" if "format" in h.file.attrs else "hdf5"
    if p.suffix.lower() in (".h5", ".hdf5", ".hdf", ".mat"):
        _fail(p, "an HDF5 file (its signature is missing: not HDF5, or a MATLAB file older "
                 "than v7.3, which is not HDF5: save it with -v7.3)")
    return "csv"


def _open(path):
    """The guarded ``HDF5File`` of ``path`` (``rins.io.hdf5``: no external links, external
    storage, virtual datasets or declared sizes beyond the file), its refusal as this
    module's one-line ScenarioError."""
    from .hdf5 import HDF5FormatError, open_hdf5
    try:
        return open_hdf5(path)
    except HDF5FormatError as e:
        _fail(path, f"{e.expected} at {e.where or '/'}")


def _check_times(path, t, where="line", first=2):
    if t.shape[0] < 2:
        _fail(path, f"a record of at least two samples (one update); got {t.shape[0]}")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        _fail(path, f"finite times; {where} {bad[0] + first} is {t[bad[0]]}")
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        i = bad[0] + 1
        _fail(path, f"increasing times; {where} {i + first}, t = {t[i]:.9g} s is not after "
                    f"{t[i - 1]:.9g} s")
    dt = float(np.median(d))
    bad = np.flatnonzero(np.abs(d - dt) > 1e-6 * dt + 1e-9)
    if bad.size:
        i = bad[0] + 1
        _fail(path, f"a constant sample interval ({dt:.9g} s); {where} {i + first} comes "
                    f"{d[i - 1]:.9g} s after the one before")
    # the mean interval: the rounding of each printed time averages out
    return float((t[-1] - t[0]) / (t.shape[0] - 1))


def _finite(path, name, a, where="line", first=2):
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        _fail(path, f"finite numbers; {where} {bad[0][0] + first}, column '{name}' is "
                    f"{a[tuple(bad[0])]}")


_PAREN = re.compile(r"^\s*([A-Za-z_]\w*)\s*\((.*)\)\s*$")


def _sim_csv(path, names, kind):
    """Columns of one gnss-ins-sim CSV (header 'name (unit)') as SI arrays."""
    if not path.exists():
        _fail(path, "an existing file (no such file; gnss-ins-sim writes it)")
    lines = path.read_text().splitlines()
    if not lines:
        _fail(path, "a header row such as 'gyro_x (deg/s),...' (the file is empty)")
    cells = lines[0].split(",")
    if len(cells) != len(names):
        _fail(path, f"columns {', '.join(names)}; the header has {len(cells)}")
    factors = []
    for cell, name in zip(cells, names):
        m = _PAREN.match(cell)
        if cell.strip() == name:
            column_factor(path, KEY, name, None, kind)      # the unit is missing
        if not m or m.group(1) != name:
            _fail(path, f"columns {', '.join(n + ' (unit)' for n in names)}; got "
                        f"'{cell.strip()}'")
        unit = {"sec": "s"}.get(m.group(2).strip(), m.group(2))
        factors.append(column_factor(path, KEY, cell.strip(), unit, kind))
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        _fail(path, f"numbers in every row ({' '.join(str(exc).split())})")
    if data.shape[1] != len(names):
        _fail(path, f"{len(names)} numbers a row; got {data.shape[1]}")
    _finite(path, names[0], data)
    return data * np.array(factors)


def read_gnss_ins_sim(folder):
    """``ImuRecord`` of a gnss-ins-sim results folder (module docstring)."""
    folder = Path(folder)
    t = _sim_csv(folder / "time.csv", ["time"], "time")[:, 0]
    dt = _check_times(folder / "time.csv", t)
    w = _sim_csv(folder / "gyro-0.csv", ["gyro_x", "gyro_y", "gyro_z"], "angular_rate")
    f = _sim_csv(folder / "accel-0.csv", ["accel_x", "accel_y", "accel_z"], "acceleration")
    for p, a in (("gyro-0.csv", w), ("accel-0.csv", f)):
        if a.shape[0] != t.shape[0]:
            _fail(folder / p, f"one row per row of time.csv ({t.shape[0]}); got {a.shape[0]}")
    w, f = w @ P_SWAP, f @ P_SWAP          # FRD -> right-forward-up (P is symmetric)
    ref = None
    if (folder / "ref_pos.csv").exists():
        pos = _sim_pos(folder / "ref_pos.csv")
        vel = _sim_csv(folder / "ref_vel.csv", ["ref_vel_x", "ref_vel_y", "ref_vel_z"],
                       "velocity")
        att = _sim_csv(folder / "ref_att_euler.csv", ["ref_Yaw", "ref_Pitch", "ref_Roll"],
                       "angle")
        cols = {"t": t, "lat": pos[:, 0], "lon": pos[:, 1], "h": pos[:, 2],
                "heading": att[:, 0], "pitch": att[:, 1], "roll": att[:, 2],
                "vE": vel[:, 1], "vN": vel[:, 0], "vU": -vel[:, 2]}
        ref = check_log(folder / "ref_pos.csv", KEY, cols)
    return ImuRecord(str(folder), "gnss-ins-sim", dt, _trapezoid(w, dt), _trapezoid(f, dt),
                     ref, rates=True, t0=float(t[0]))


def _sim_pos(path):
    """ref_pos.csv: latitude, longitude (angles), altitude (a length)."""
    lines = path.read_text().splitlines()
    cells = lines[0].split(",") if lines else []
    names = ["ref_pos_lat", "ref_pos_lon", "ref_pos_alt"]
    if len(cells) != 3:
        _fail(path, f"columns {', '.join(names)}")
    out = []
    for i, kind in enumerate(("angle", "angle", "length")):
        m = _PAREN.match(cells[i])
        if not m or m.group(1) != names[i]:
            _fail(path, f"columns {', '.join(n + ' (unit)' for n in names)}; got "
                        f"'{cells[i].strip()}'")
        out.append(column_factor(path, KEY, cells[i].strip(), m.group(2), kind))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    _finite(path, names[0], data)
    return data * np.array(out)


def _numbers(path, width):
    """A numbers-only text file (commas or blanks) of ``width`` columns."""
    try:
        text = path.read_text().replace(",", " ")
        data = np.array([[float(x) for x in line.split()] for line in text.splitlines()
                         if line.strip() and not line.lstrip().startswith(("%", "#"))])
    except ValueError as exc:
        _fail(path, f"numbers only, {width} a row ({exc})")
    if data.ndim != 2 or data.shape[1] != width:
        _fail(path, f"{width} numbers a row (PSINS layout); got "
                    f"{data.shape[1] if data.ndim == 2 else 0}")
    return data


def read_psins(folder):
    """``ImuRecord`` of a PSINS folder: imu.txt [wx wy wz ax ay az t] increments, and the
    reference avp.txt [pitch roll yaw vE vN vU lat lon h t] at some of the imu times."""
    folder = Path(folder)
    p = folder / "imu.txt" if (folder / "imu.txt").exists() else folder / "imu.csv"
    imu = _numbers(p, 7)
    q = next((folder / n for n in ("avp.txt", "avp.csv") if (folder / n).exists()), None)
    return _psins(folder, p, imu, q, None if q is None else _numbers(q, 10))


def _psins(path, p, imu, q, avp):
    """``ImuRecord`` of PSINS arrays imu (n, 7) (from p) and avp (m, 10) or None (from q)."""
    _finite(p, "imu", imu, "row", 1)
    t = imu[:, 6]
    dt = _check_times(p, t, "row", 1)
    ref = None
    if avp is not None:
        # the reference at the imu times (to a microsecond): rows of avp elsewhere
        # (PSINS's avp0 before the first sample) are left out
        k = np.rint((avp[:, 9] - t[0]) / dt)
        on = (np.abs(avp[:, 9] - (t[0] + k * dt)) < 1e-6) & (k >= 0)
        avp = avp[on]
        cols = {"t": avp[:, 9], "lat": avp[:, 6], "lon": avp[:, 7], "h": avp[:, 8],
                "heading": -avp[:, 2], "pitch": avp[:, 0], "roll": avp[:, 1],
                "vE": avp[:, 3], "vN": avp[:, 4], "vU": avp[:, 5]}
        ref = check_log(q, KEY, cols, ("row", 1))
    return ImuRecord(str(path), "psins", dt, np.ascontiguousarray(imu[:, 0:3]),
                     np.ascontiguousarray(imu[:, 3:6]), ref, t0=float(t[0]))


_INCREMENTS = ("dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z")
_RATES = ("wx", "wy", "wz", "ax", "ay", "az")
_TABLE = ("outer", "inner")


def _csv_header(path):
    """(header cells, group of the increments or rates, kinds) of the rins CSV layout,
    or the one-line message of a file that fits no built-in layout."""
    with open(path, encoding="utf-8", errors="replace") as f:
        header = f.readline()
    names = [re.split(r"\s*\[", c.strip())[0] for c in header.split(",")]
    if "[" not in header or not ({"wx", "dtheta_x"} & set(names)):
        # not the bracketed-unit CSV at all (e.g. 'time,gyro_x,...'): say what is read
        _fail(path, f"{FITS_NONE}; its header is '{' '.join(header.split())[:120]}'")
    group = _RATES if "wx" in names else _INCREMENTS
    kinds = dict(zip(_INCREMENTS, ["angle"] * 3 + ["velocity"] * 3))
    kinds.update(zip(_RATES, ["angular_rate"] * 3 + ["acceleration"] * 3))
    kinds.update(outer="angle", inner="angle")
    return header.lstrip("\ufeff").rstrip("\r\n").split(","), group, kinds


def read_csv_record(path):
    """``ImuRecord`` of the rins CSV import layout (module docstring)."""
    path = Path(path)
    _, group, kinds = _csv_header(path)
    ref_req, ref_opt = FRAMES["enu"]
    cols = read_csv_columns(path, KEY, ("t",) + group,
                            tuple(ref_req[1:]) + tuple(ref_opt) + _TABLE, kinds)
    return _columns_record(path, "csv", cols, group)


def csv_stream_layout(path):
    """The ``rins.io.layout.Layout`` of a rins-layout CSV without reference columns (its
    header checked as ``read_csv_record`` checks it), so that it is read in blocks; None
    for one with a reference (read whole: the reference is needed at the output rows)."""
    from .layout import BODY_FRAMES, Layout
    from .trajectory_file import parse_header
    path = Path(path)
    cells, group, kinds = _csv_header(path)
    ref_req, ref_opt = FRAMES["enu"]
    cols = parse_header(path, KEY, cells, ("t",) + group,
                        tuple(ref_req[1:]) + tuple(ref_opt) + _TABLE, kinds)
    if any(n in cols for n in tuple(ref_req[1:]) + tuple(ref_opt)):
        return None
    if "inner" in cols and "outer" not in cols:
        _fail(path, "a column 'outer' with 'inner' (the inner angle alone has no table)")
    cell = {n: cells[i].strip() for n, (i, _) in cols.items()}
    kind = "rate" if group is _RATES else "increment"

    def grp(names):
        return ([cell[n] for n in names], np.array([cols[n][1] for n in names]), kind)
    table = [n for n in _TABLE if n in cols]
    return Layout(path=str(path), name=path.name, time=(cell["t"], cols["t"][1]), rate=None,
                  gyro=grp(group[:3]), accel=grp(group[3:]), frame="rfu",
                  M=BODY_FRAMES["rfu"], max_rate=None, delimiter=",", comment=None,
                  header=True, skip_rows=0,
                  table=([cell[n] for n in table], np.array([cols[n][1] for n in table]))
                  if table else None)


def _columns_record(path, layout, cols, group):
    """``ImuRecord`` of SI columns {t, the increments or rates of ``group``, optionally a
    reference's}."""
    ref_req, ref_opt = FRAMES["enu"]
    t = cols["t"]
    for name in group:
        _finite(path, name, cols[name])
    dt = _check_times(path, t)
    a = np.column_stack([cols[n] for n in group[:3]])
    b = np.column_stack([cols[n] for n in group[3:]])
    rates = group is _RATES
    if rates:
        a, b = _trapezoid(a, dt), _trapezoid(b, dt)
    ref = None
    if all(n in cols for n in ref_req[1:]):
        ref = check_log(path, KEY, {n: cols[n] for n in ref_req + ref_opt if n in cols})
    elif any(n in cols for n in ref_req[1:]):
        _fail(path, f"all of {', '.join(ref_req[1:])} for a reference, or none")
    angles = None
    if "inner" in cols and "outer" not in cols:
        _fail(path, "a column 'outer' with 'inner' (the inner angle alone has no table)")
    if "outer" in cols:
        angles = np.zeros((t.shape[0], 2))
        for j, name in enumerate(_TABLE):
            if name in cols:
                _finite(path, name, cols[name])
                angles[:, j] = cols[name]
    return ImuRecord(str(path), layout, dt, a, b, ref, rates, float(t[0]), angles)


def read_hdf5_record(path):
    """``ImuRecord`` of an HDF5 file (or a MATLAB v7.3 .mat, which is HDF5): PSINS's
    arrays ``imu`` (n, 7) and ``avp`` (m, 10) (either orientation: MATLAB stores them
    transposed), or the CSV layout's names as 1-d datasets with ``units`` attributes."""
    from .hdf5 import HDF5FormatError
    path = Path(path)
    try:
        return _read_hdf5_record(path)
    except HDF5FormatError as e:
        _fail(path, f"{e.expected} at {e.where or '/'}")


def _read_hdf5_record(path):
    import h5py
    from .trajectory_file import column_factor
    with _open(path) as h:
        f = h.file
        if "imu" in f and isinstance(f["imu"], h5py.Dataset):
            def table(name, width):
                a = np.asarray(h.read("/" + name, "real", (None, None)), dtype=float)
                if a.ndim == 2 and a.shape[1] != width and a.shape[0] == width:
                    a = a.T
                if a.ndim != 2 or a.shape[1] != width:
                    _fail(path, f"a dataset '/{name}' of {width} columns (PSINS layout); "
                                f"got shape {a.shape}")
                return a
            return _psins(path, path, table("imu", 7), path,
                          table("avp", 10) if "avp" in f else None)
        group = _RATES if "wx" in f else _INCREMENTS
        kinds = dict(zip(_INCREMENTS, ["angle"] * 3 + ["velocity"] * 3))
        kinds.update(zip(_RATES, ["angular_rate"] * 3 + ["acceleration"] * 3))
        from .trajectory_file import KINDS
        kinds = {**KINDS, **kinds}
        ref_req, ref_opt = FRAMES["enu"]
        cols = {}
        kinds.update(outer="angle", inner="angle")
        for name in ("t",) + group + tuple(ref_req[1:]) + tuple(ref_opt) + _TABLE:
            if name not in f:
                if name in ("t",) + group:
                    _fail(path, f"a dataset '/{name}' (HDF5 records hold t and "
                                f"{', '.join(group)} with 'units' attributes, or PSINS's "
                                "imu and avp)")
                continue
            ds = h.dataset("/" + name, "real")
            if ds.ndim != 1 and not (ds.ndim == 2 and 1 in ds.shape):
                h.fail(ds.name, f"a column of numbers (1-d), got shape {ds.shape}")
            unit = h.attr("/" + name, "units", "str", required=False)
            cols[name] = (np.asarray(h.read(ds), dtype=float).ravel()
                          * column_factor(path, KEY, f"/{name}", unit, kinds[name]))
    if len({a.shape[0] for a in cols.values()}) > 1:
        _fail(path, "datasets of one length")
    return _columns_record(path, "hdf5", cols, group)


def read_record(path, layout=None, stream=False):
    """The ``ImuRecord`` of a gnss-ins-sim or PSINS folder or a CSV (``layout`` None:
    detected; a layout file's path: read through it, ``rins.io.layout``); rins datasets
    are read by ``rins.mechanize``. stream: a layout file's record is checked but not
    held (``ImuRecord.blocks`` reads it again in blocks; dtheta and dv are None)."""
    from .layout import is_layout_file
    if is_layout_file(layout):
        return read_layout_record(path, layout, stream=stream)
    layout = layout or detect_layout(path)
    if layout == "gnss-ins-sim":
        rec = read_gnss_ins_sim(path)
    elif layout == "psins":
        rec = read_psins(path)
    elif layout == "csv":
        if not Path(path).is_file():
            _fail(path, "an existing file (no such file)")
        rec = read_csv_record(path)
    elif layout == "hdf5":
        rec = read_hdf5_record(path)
    else:
        raise ValueError(f"layout {layout!r} is read by rins.mechanize")
    return rec


def read_layout_record(path, layout_path, stream=False, max_rate=None, noise=(0.0, 0.0)):
    """``ImuRecord`` of the CSV or HDF5 file ``path`` through the layout file
    ``layout_path`` (``rins.io.layout``; or a ``Layout``), checked in one pass; stream: not held (see
    ``read_record``). max_rate [rad/s], noise (2,) [rad]: the table's, for the check of
    the angle steps (the layout's ``table.max_rate`` first)."""
    from .layout import Layout, LayoutRecord, read_layout
    lay = layout_path if isinstance(layout_path, Layout) else read_layout(layout_path)
    p = Path(path)
    if not p.is_file():
        _fail(p, "an existing file (no such file)")
    src = LayoutRecord(p, lay, lambda expected: _fail(p, expected))
    src.scan(max_rate=max_rate, noise=noise)
    rec = ImuRecord(str(p), lay.path, src.dt, None, None, None,
                    rates=lay.gyro[2] == "rate", t0=src.t0, stream=src)
    rec.has_angles = lay.table is not None
    if not stream:
        parts = list(src.iter_blocks())
        rec.dtheta = np.concatenate([b[0] for b in parts])
        rec.dv = np.concatenate([b[1] for b in parts])
        if lay.table is not None:
            rec.angles = np.concatenate([b[2] for b in parts])
        rec.stream = None
    return rec


def write_gnss_ins_sim(folder, t, omega_ib_b, f_b, lat, lon, h, euler, v_n):
    """Write a record in gnss-ins-sim's results layout (``read_gnss_ins_sim`` reads it):
    t (n,) [s]; point rates omega_ib^b [rad/s] and f^b [m/s^2] (n, 3) of rins's body
    (x right, y forward, z up), turned into the forward-right-down body, gyro in deg/s;
    the reference lat, lon [rad], h [m], euler (n, 3) heading, pitch, roll [rad] and
    v_n (n, 3) [m/s ENU], written as ref_pos (deg), ref_att_euler (deg) and ref_vel (NED).
    Values to 17 significant digits (they read back to the same bits)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)

    def put(name, header, data):
        np.savetxt(folder / name, data, delimiter=",", header=header, comments="",
                   fmt="%.17g")
    put("time.csv", "time (sec)", np.asarray(t, dtype=float)[:, None])
    put("gyro-0.csv", "gyro_x (deg/s),gyro_y (deg/s),gyro_z (deg/s)",
        np.degrees(omega_ib_b @ P_SWAP))
    put("accel-0.csv", "accel_x (m/s^2),accel_y (m/s^2),accel_z (m/s^2)", f_b @ P_SWAP)
    put("ref_pos.csv", "ref_pos_lat (deg),ref_pos_lon (deg),ref_pos_alt (m)",
        np.column_stack([np.degrees(lat), np.degrees(lon), h]))
    put("ref_vel.csv", "ref_vel_x (m/s),ref_vel_y (m/s),ref_vel_z (m/s)", v_n @ P_SWAP)
    put("ref_att_euler.csv", "ref_Yaw (deg),ref_Pitch (deg),ref_Roll (deg)",
        np.degrees(euler))


def write_psins(folder, t, dtheta, dv, avp_t=None, lat=None, lon=None, h=None, euler=None,
                v_n=None):
    """Write a record in the PSINS layout (``read_psins`` reads it): imu.txt rows
    [wx wy wz ax ay az t] of increments dtheta [rad], dv [m/s] (n, 3) of rins's body (which
    is PSINS's right-forward-up) ending at t (n,) [s]; with avp_t, avp.txt rows [pitch roll
    yaw vE vN vU lat lon h t] (yaw = -heading: PSINS counts it counter-clockwise)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    np.savetxt(folder / "imu.txt", np.column_stack([dtheta, dv, t]), fmt="%.17g")
    if avp_t is not None:
        np.savetxt(folder / "avp.txt", np.column_stack([euler[:, 1], euler[:, 2], -euler[:, 0],
                                                        v_n, lat, lon, h, avp_t]), fmt="%.17g")
