"""Logged trajectories for ``trajectory: {file: PATH, frame: enu|ned}``: reading, unit
conversion and the checks that a smooth vehicle could have made the log.

Formats (docs/motion.md, "Logged trajectories"):

* CSV with one header row of names and units in brackets,
  ``t [s],lat [deg],lon [deg],h [m],heading [deg],pitch [deg],roll [deg]`` and optionally
  ``vE [m/s],vN [m/s],vU [m/s]``, in any order; any unit of the scenario vocabulary
  (``rins.config.units``) of the right kind (``lat [rad]``, ``t [min]``, ``vN [kn]``).
  With ``frame: ned`` the attitude columns are ``yaw, pitch, roll`` of a
  forward-right-down body in North-East-Down and the velocities ``vN, vE, vD``.
* HDF5 with the same names as 1-d datasets at the root, each with a ``units`` attribute;
  or a rins dataset (``/truth``: t, lat, lon, h, euler, v_n, in rins's frames).

The yaw, pitch and roll of a forward-right-down body in NED are rins's heading, pitch and
roll (docs/conventions.md: the same three rotations in the same order, yaw about down from
North towards East, pitch nose up, roll right side down), so ``frame: ned`` renames the
angles and turns vD into vU = -vD.

Checks, each a one-line ``ScenarioError`` on ``trajectory.file`` naming the file, the line
(CSV, the header being line 1) or row (HDF5, from 0) and the column: a missing file, a
column missing, unknown or without units, fewer than MIN_ROWS rows, a value that is not a
finite number, times not increasing, a gap (an interval above GAP_FACTOR times the median
one), a jump (a position step needing more than MAX_ACCEL, an attitude step needing more
than MAX_ANGULAR_ACCEL: what no ship, car or aircraft does between two rows), |lat| or
|pitch| of 89 deg or more.
"""
import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import earth as _earth
from ..exceptions import ScenarioError

MIN_ROWS = 6                 # a quintic spline needs six points
GAP_FACTOR = 2.0             # an interval longer than this times the median one is a gap
MAX_ACCEL = 100.0            # m/s^2 (about 10 g): beyond ships, cars and most aircraft
MAX_ANGULAR_ACCEL = 20.0     # rad/s^2: a fighter's roll acceleration is a few rad/s^2
MAX_ABS_ANGLE = math.radians(89.0)   # latitude (longitude) and pitch (Euler) singularities

KINDS = {"t": "time", "lat": "angle", "lon": "angle", "h": "length", "heading": "angle",
         "yaw": "angle", "pitch": "angle", "roll": "angle", "vE": "velocity",
         "vN": "velocity", "vU": "velocity", "vD": "velocity"}
FRAMES = {
    "enu": (("t", "lat", "lon", "h", "heading", "pitch", "roll"), ("vE", "vN", "vU")),
    "ned": (("t", "lat", "lon", "h", "yaw", "pitch", "roll"), ("vN", "vE", "vD")),
}
_HEADER = re.compile(r"^\s*([A-Za-z_]\w*)\s*(?:\[(.*)\])?\s*$")


@dataclass(frozen=True)
class TrajectoryLog:
    """A checked log in SI units, ENU and rins's body frame.

    path: the file; t (n,) [s] since the first row (t0 [s] its time in the file);
    lat0, lon0 [rad] the first row's position, dlat, dlon (n,) [rad] offsets from it,
    h (n,) [m]; heading (unwrapped: continuous through North), pitch, roll (n,) [rad],
    C_b^n = Rz(-heading) Rx(pitch) Ry(roll); v_n (n, 3) [m/s ENU] or None; where: how
    rows are named in messages ('line' for CSV, counted from the header's line 1, or
    'row' for HDF5, from 0) and the offset of the first data row."""
    path: str
    t: np.ndarray
    t0: float
    lat0: float
    lon0: float
    dlat: np.ndarray
    dlon: np.ndarray
    h: np.ndarray
    heading: np.ndarray
    pitch: np.ndarray
    roll: np.ndarray
    v_n: object
    where: tuple = ("line", 2)

    @property
    def span(self):
        """Time [s] from the first row to the last."""
        return float(self.t[-1])

    def row_name(self, i):
        """'line 12' / 'row 10' of data row i (0-based)."""
        return f"{self.where[0]} {i + self.where[1]}"


def _fail(path, key, expected):
    # the file's name again at the end: the value of a long path is cut in the message
    raise ScenarioError(key, str(path), f"{expected} (in '{Path(path).name}')")


def column_factor(path, key, name, unit, kind):
    """SI factor of one column's unit (e.g. 'deg' -> pi/180), or a one-line error."""
    # imported here: rins.config imports this module (trajectory.file) and would be half
    # initialised when this one is imported first
    from ..config.units import parse_quantity
    if unit is None or not unit.strip():
        _fail(path, key, f"a unit for column '{name}' (write it in brackets: "
                         f"'{name} [{ {'time': 's', 'angle': 'deg', 'length': 'm'}.get(kind, 'm/s')}]')")
    try:
        return parse_quantity(f"1 {unit.strip()}", kind, key)
    except ScenarioError:
        _fail(path, key, f"a unit of {kind.replace('_', ' ')} for column '{name}', got "
                         f"'[{unit.strip()}]'")


def parse_header(path, key, cells, required, optional, kinds=None):
    """{name: (column index, SI factor)} of a CSV header row, checked against the names
    required and optional (a group of optional names comes all or none); kinds: units
    kinds of names beyond KINDS."""
    kinds = {**KINDS, **(kinds or {})}
    cols = {}
    allowed = tuple(required) + tuple(optional)
    for i, cell in enumerate(cells):
        m = _HEADER.match(cell)
        name = m.group(1) if m else cell.strip()
        if not m or name not in allowed:
            _fail(path, key, f"columns {', '.join(allowed[:len(required)])} (and optionally "
                             f"{', '.join(optional)}) with units in brackets; column {i + 1} "
                             f"is '{cell.strip()}'")
        if name in cols:
            _fail(path, key, f"each column once; '{name}' appears twice")
        cols[name] = (i, column_factor(path, key, name, m.group(2), kinds[name]))
    for name in required:
        if name not in cols:
            _fail(path, key, f"a column '{name}' (have {', '.join(cols) or 'none'})")
    given = [n for n in optional if n in cols]
    if given and len(given) != len(optional) and len(optional) == 3:
        _fail(path, key, f"all of {', '.join(optional)} or none (have {', '.join(given)})")
    return cols


#: rows converted to floats at a time: memory holds floats per row, never the text's cells
BLOCK_ROWS = 1 << 16


def read_csv_columns(path, key, required, optional, kinds=None):
    """The columns of a CSV file as SI float arrays {name: (n,)}, the header checked by
    ``parse_header``; a cell that is not a number names its line and column. The file is
    read in blocks of ``BLOCK_ROWS`` rows, each turned into floats at once (8 bytes a
    cell of the columns used); a UTF-8 byte-order mark is dropped; blank rows at the end
    are ignored."""
    try:
        f = open(path, newline="", encoding="utf-8-sig")
    except FileNotFoundError:
        _fail(path, key, "an existing file (no such file)")
    except OSError as exc:
        _fail(path, key, f"a readable text file ({exc.strerror or exc})")
    try:
        with f:
            return _csv_blocks(path, key, csv.reader(f), required, optional, kinds)
    except UnicodeDecodeError as exc:
        _fail(path, key, f"a readable text file ({exc})")
    except OSError as exc:
        _fail(path, key, f"a readable text file ({exc.strerror or exc})")


def _csv_blocks(path, key, reader, required, optional, kinds):
    header = next(reader, None)
    blank = None                      # the line of the first blank row not yet followed
    if header is not None and not any(c.strip() for c in header):
        blank = 1
    rows, blocks, cols, width, last = [], [], None, 0, 1
    for line, row in enumerate(reader, start=2):
        if not any(c.strip() for c in row):
            blank = blank or line
            continue
        if cols is None:
            if blank is not None or header is None:
                break                 # parse_header below names what is wrong
            cols = parse_header(path, key, header, required, optional, kinds)
            width = len(header)
        if blank is not None:
            _fail(path, key, f"{width} cells on every row; line {blank} has 0")
        if len(row) != width:
            _fail(path, key, f"{width} cells on every row; line {line} has {len(row)}")
        rows.append(row)
        last = line
        if len(rows) == BLOCK_ROWS:
            blocks.append(_floats(path, key, header, rows, cols, last - len(rows) + 1))
            rows = []
    if cols is None:
        if header is None or (blank == 1 and not rows):
            _fail(path, key, "a header row of names with units, such as 't [s],lat [deg],...' "
                             "(the file is empty)")
        cols = parse_header(path, key, header, required, optional, kinds)
    if rows:
        blocks.append(_floats(path, key, header, rows, cols, last - len(rows) + 1))
    data = np.concatenate(blocks) if blocks else np.empty((0, len(cols)))
    del blocks                        # a copy less at the peak
    return {name: data[:, j] * factor for j, (name, (_, factor)) in enumerate(cols.items())}


def _floats(path, key, header, rows, cols, first_line):
    """(len(rows), len(cols)) floats of the columns ``cols`` of text ``rows`` (the first on
    line ``first_line``); the line and column of a cell that is not a number."""
    idx = [i for i, _ in cols.values()]
    try:
        # numpy converts a well-formed block 10x faster than the loop below, which is
        # there to name the line and column of what it cannot read
        return np.array(rows, dtype=float)[:, idx]
    except ValueError:
        pass
    out = np.empty((len(rows), len(idx)))
    for r, row in enumerate(rows):            # a text column the log does not use, or
        for j, i in enumerate(idx):           # the cell numpy could not read
            try:
                out[r, j] = float(row[i])
            except ValueError:
                _fail(path, key, f"numbers; line {first_line + r}, column '{header[i].strip()}' "
                                 f"is '{row[i].strip()}'")
    return out


def _read_hdf5(path, key, frame):
    """The SI columns of an HDF5 log, read through the guarded reader (``rins.io.hdf5``:
    no external links, external storage or virtual datasets, no declared size beyond the
    file); its refusals as this module's one-line ScenarioError on ``key``."""
    from .hdf5 import HDF5FormatError, open_hdf5
    try:
        with open_hdf5(path) as h:
            return _hdf5_columns(h, path, key, frame)
    except HDF5FormatError as e:
        _fail(path, key, f"{e.expected} at {e.where or '/'}")


def _hdf5_columns(h, path, key, frame):
    required, optional = FRAMES[frame]
    f = h.file
    if "truth" in f and "format" in f.attrs:
        if frame != "enu":
            _fail(path, key, "frame: enu for a rins dataset (its /truth is ENU)")
        for name in ("t", "lat", "lon", "h", "euler"):
            if not h.has(f"/truth/{name}"):
                _fail(path, key, f"a rins dataset with /truth/{name}")
        n = h.dataset("/truth/t", "f8", (None,)).shape[0]
        e = h.read("/truth/euler", "f8", (n, 3))
        out = {"t": h.read("/truth/t", "f8", (n,)), "lat": h.read("/truth/lat", "f8", (n,)),
               "lon": h.read("/truth/lon", "f8", (n,)), "h": h.read("/truth/h", "f8", (n,)),
               "heading": e[:, 0], "pitch": e[:, 1], "roll": e[:, 2]}
        if h.has("/truth/v_n"):
            v = h.read("/truth/v_n", "f8", (n, 3))
            out.update(vE=v[:, 0], vN=v[:, 1], vU=v[:, 2])
        return out
    out = {}
    for name in required + optional:
        if not h.has("/" + name):
            if name in optional:
                continue
            _fail(path, key, f"a dataset '/{name}' (HDF5 logs hold t, lat, lon, h, "
                             f"{', '.join(required[4:])} with 'units' attributes)")
        ds = h.dataset("/" + name, "real")
        if ds.ndim != 1 and not (ds.ndim == 2 and 1 in ds.shape):
            h.fail(ds.name, f"a column of numbers (1-d), got shape {ds.shape}")
        unit = h.attr("/" + name, "units", "str", required=False)
        factor = column_factor(path, key, f"/{name}", unit, KINDS[name])
        out[name] = np.asarray(h.read(ds), dtype=float).ravel() * factor
    given = [n for n in optional if n in out]
    if given and len(given) != len(optional):
        _fail(path, key, f"all of {', '.join(optional)} or none (have {', '.join(given)})")
    lengths = {n: a.shape[0] for n, a in out.items()}
    if len(set(lengths.values())) > 1:
        _fail(path, key, f"datasets of one length (have {lengths})")
    return out


def read_trajectory(path, frame="enu", key="trajectory.file", jumps=True):
    """The checked ``TrajectoryLog`` of the file at ``path`` (CSV, or HDF5 by its
    extension .h5/.hdf5/.hdf), ``frame`` 'enu' or 'ned'; errors are one-line
    ``ScenarioError``s on ``key``; jumps: check for jumps (not for a log that is
    smoothed: its noise would read as jumps, and a step shows in its residual)."""
    path = Path(path)
    if not path.is_file():
        _fail(path, key, "an existing file (no such file)" if not path.exists() else
              "a file, not a folder")
    hdf5 = path.suffix.lower() in (".h5", ".hdf5", ".hdf")
    if hdf5:
        cols = _read_hdf5(path, key, frame)
        where = ("row", 0)
    else:
        cols = read_csv_columns(path, key, *FRAMES[frame])
        where = ("line", 2)
    if frame == "ned":
        cols["heading"] = cols.pop("yaw")
        if "vD" in cols:
            cols["vU"] = -cols.pop("vD")
    return check_log(path, key, cols, where, jumps)


def check_log(path, key, cols, where=("line", 2), jumps=True):
    """``TrajectoryLog`` of SI ENU columns {t, lat, lon, h, heading, pitch, roll[, vE, vN,
    vU]}, after the checks of the module docstring (the jumps only with ``jumps``)."""
    def at(i, name):
        return f"{where[0]} {i + where[1]}, column '{name}'"
    t = cols["t"]
    n = t.shape[0]
    if n < MIN_ROWS:
        _fail(path, key, f"at least {MIN_ROWS} rows (a quintic spline through them); "
                         f"got {n}")
    for name, a in cols.items():
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            _fail(path, key, f"finite numbers; {at(bad[0], name)} is {a[bad[0]]}")
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        i = bad[0] + 1
        _fail(path, key, f"increasing times; {at(i, 't')} is {t[i]:.9g} s, not after "
                         f"{t[i - 1]:.9g} s")
    med = float(np.median(dt))
    bad = np.flatnonzero(dt > GAP_FACTOR * med)
    if bad.size:
        i = bad[0] + 1
        _fail(path, key, f"rows without gaps; {at(i, 't')}: {dt[i - 1]:.6g} s after the row "
                         f"before, more than {GAP_FACTOR:g} times the median interval "
                         f"{med:.6g} s")
    for name in ("lat", "pitch"):
        bad = np.flatnonzero(np.abs(cols[name]) >= MAX_ABS_ANGLE)
        if bad.size:
            _fail(path, key, f"|{name}| below 89 deg; {at(bad[0], name)} is "
                             f"{math.degrees(cols[name][bad[0]]):.6g} deg")
    lat0, lon0 = float(cols["lat"][0]), float(cols["lon"][0])
    dlat, dlon = cols["lat"] - lat0, cols["lon"] - lon0
    # a longitude that crosses the antimeridian is continuous, not a jump of 2 pi
    dlon = np.unwrap(dlon)
    heading = np.unwrap(cols["heading"])
    e = _earth.wgs84()
    r_m, r_n = _earth.radii_array(e, np.sin(cols["lat"]))
    north = dlat * (r_m + cols["h"])
    east = dlon * (r_n + cols["h"]) * np.cos(cols["lat"])
    if jumps:
        for names, series, limit, unit in (
                (("lat", "lon"), (north, east), MAX_ACCEL, "m/s^2"),
                (("h",), (cols["h"],), MAX_ACCEL, "m/s^2"),
                (("heading",), (heading,), MAX_ANGULAR_ACCEL, "rad/s^2"),
                (("pitch",), (cols["pitch"],), MAX_ANGULAR_ACCEL, "rad/s^2"),
                (("roll",), (cols["roll"],), MAX_ANGULAR_ACCEL, "rad/s^2")):
            for name, y in zip(names, series):
                # second divided difference: the acceleration the step needs
                acc = 2.0 * np.diff(np.diff(y) / dt) / (dt[1:] + dt[:-1])
                worst = int(np.argmax(np.abs(acc)))
                if abs(acc[worst]) > limit:
                    # the row of the largest second difference: a lone step's own row
                    i = worst + 1
                    _fail(path, key, f"a path a vehicle can follow; a jump at {at(i, name)}: "
                                     f"{abs(acc[worst]):.3g} {unit} between rows, above "
                                     f"{limit:g} {unit}")
    v_n = None
    if "vE" in cols:
        v_n = np.column_stack([cols["vE"], cols["vN"], cols["vU"]])
    return TrajectoryLog(str(path), t - t[0], float(t[0]), lat0, lon0, dlat, dlon,
                         cols["h"], heading, cols["pitch"], cols["roll"], v_n, where)


def write_csv(path, t, lat, lon, h, euler, v_n=None):
    """Write a log in the CSV format read here (ENU; t [s], lat, lon, heading, pitch,
    roll [deg], h [m], velocities [m/s]), every value to 17 significant digits so that
    it reads back to the same bits (the round-trip test, tools/logged_round_trip.py)."""
    cols = [("t [s]", t), ("lat [deg]", np.degrees(lat)), ("lon [deg]", np.degrees(lon)),
            ("h [m]", h), ("heading [deg]", np.degrees(euler[:, 0])),
            ("pitch [deg]", np.degrees(euler[:, 1])), ("roll [deg]", np.degrees(euler[:, 2]))]
    if v_n is not None:
        cols += [("vE [m/s]", v_n[:, 0]), ("vN [m/s]", v_n[:, 1]), ("vU [m/s]", v_n[:, 2])]
    data = np.column_stack([c[1] for c in cols])
    np.savetxt(path, data, delimiter=",", header=",".join(c[0] for c in cols), comments="",
               fmt="%.17g")


def scenario_log(r, source, read_log=None):
    """The trajectory block of a scenario with ``trajectory.file``: reads
    trajectory.file and trajectory.frame through the scenario reader ``r``, refuses the
    sections a file replaces (site, attitude: the file's first row is the start) and
    returns a ``ScenarioLog``. A relative
    path is taken from the scenario file's folder (the working folder for a string).
    read_log: None to read the file; else a callable ``(path, frame, jumps) ->
    TrajectoryLog`` gives the log and the path (as the text writes it) is not looked at
    (a dataset's stored copy: ``rins.dataset.stored_log_reader``)."""
    written = r("trajectory.file")
    frame = r("trajectory.frame") if r.has("trajectory.frame") else "enu"
    # (speed, segments and ship motion are refused when set, by apply_log: the effective
    # text holds their defaults)
    for k in ("site", "attitude"):
        if r.has(k):
            raise ScenarioError(k, r.raw[k], "nothing with trajectory.file (the file's first row "
                                         "is the start position and attitude, its rows the "
                                         "motion)")
    smoothing = r("trajectory.smoothing") if r.has("trajectory.smoothing") else 0.0
    if read_log is not None:
        p = written
        log = read_log(written, frame, not smoothing)
    else:
        p = Path(written).expanduser()
        if not p.is_absolute() and source and source != "<string>" and Path(source).exists():
            p = Path(source).resolve().parent / p
        p = p.resolve()
        # the effective text (Scenario.text, stored in datasets) names the file by its
        # resolved path (a dataset holds the log itself: /trajectory_log)
        r.effective["trajectory"]["file"] = str(p)
        log = read_trajectory(p, frame, jumps=not smoothing)
    step = float(np.median(np.diff(log.t)))
    if smoothing and not 2.0 * step <= smoothing <= 0.5 * log.span:
        r.fail("trajectory.smoothing", f"0 s, or a knot spacing from two row intervals "
                                       f"({2 * step:.6g} s) to half the file's span "
                                       f"({0.5 * log.span:.6g} s)")
    return ScenarioLog(str(p), frame, log, smoothing)


def held_log_reader(scenario, overrides=()):
    """The ``read_log`` of ``rins.config.parse_scenario`` that gives the log ``scenario``
    holds (``TrajectoryConfig.log``: not read again, so a dataset's stored copy stays the
    copy), or None (read the file) when it holds none or an override changes a
    ``trajectory`` key."""
    held = scenario.trajectory.log
    if held is None or any(str(o).split("=", 1)[0].strip().startswith("trajectory")
                           for o in overrides):
        return None
    return lambda path, frame, jumps: held


@dataclass(frozen=True)
class ScenarioLog:
    """What ``scenario_log`` read: the resolved path, the frame, the ``TrajectoryLog``, the
    smoothing [s] (0: none)."""
    path: str
    frame: str
    log: TrajectoryLog
    smoothing: float = 0.0

    @property
    def site(self):
        """The ``Site`` of the file's first row."""
        from ..config.records import Site
        return Site(self.log.lat0, self.log.lon0, float(self.log.h[0]))

    @property
    def attitude(self):
        """The ``Attitude`` of the file's first row."""
        from ..config.records import Attitude
        lg = self.log
        return Attitude(float(lg.heading[0]), float(lg.pitch[0]), float(lg.roll[0]))


def apply_log(r, trajectory, logged, earth_cfg, duration):
    """``trajectory`` (a ``TrajectoryConfig``) with the file of ``logged`` (a
    ``ScenarioLog``; None: ``trajectory`` as it is) and its residual; refuses the motion keys a file replaces when they
    are set (speed, segments, ship motion amplitudes) and a duration beyond the file's
    span (the run may end before the log does, never after)."""
    if logged is None:
        return trajectory
    import dataclasses
    from .. import earth as _earth
    # here, not above: the spline's scipy.interpolate costs ~0.45 s of every start-up
    from ..truth.logged import LoggedVehicle
    path, frame, log = logged.path, logged.frame, logged.log
    if trajectory.speed:
        r.fail("trajectory.speed", "0 m/s with trajectory.file (the file gives the motion)")
    if trajectory.segments:
        r.fail("trajectory.segments", "no segments with trajectory.file (the file gives the "
                                      "motion)")
    if trajectory.ship_motion:
        name = trajectory.ship_motion[0][0]
        r.fail(f"trajectory.ship_motion.{name}.amplitude", "no ship motion with "
                                                           "trajectory.file (the file gives "
                                                           "the motion)")
    if duration > log.span * (1.0 + 1e-12):
        r.fail("duration", f"at most the span of trajectory.file ({log.span:.9g} s from its "
                           "first row to its last)")
    vehicle = LoggedVehicle(log, _earth.from_scenario(earth_cfg), smoothing=logged.smoothing)
    return dataclasses.replace(trajectory, file=path, frame=frame, smoothing=logged.smoothing,
                               residual=tuple(vehicle.residual.items()), log=log)
