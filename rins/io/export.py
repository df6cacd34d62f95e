"""A rins dataset written out as CSV files (``rins export``, docs/export.md).

``export_dataset(path, folder, groups, layout)`` writes one folder:

* layout ``rins`` (the bracketed-unit CSV that ``trajectory.file`` and ``rins mechanize``
  read back, header ``t [s],lat [deg],...``):

  - ``truth.csv``, ``nav.csv``: ``t [s], lat [deg], lon [deg], h [m], heading [deg],
    pitch [deg], roll [deg], vE [m/s], vN [m/s], vU [m/s]`` (the body's trajectory,
    exactly the columns of a trajectory log, ENU);
  - ``truth-table.csv``, ``nav-table.csv``: ``t [s], outer [deg]`` (and ``inner [deg]``
    for a two-axis table) the gimbal angles, ``q_s_n_w, q_s_n_x, q_s_n_y, q_s_n_z [1]``
    the IMU attitude quaternion (scalar first);
  - ``truth-imu_errors.csv`` (with /truth, when the dataset has /truth/imu_errors):
    ``t [s], gyro_bias_x, gyro_bias_y, gyro_bias_z [rad/s], accel_bias_x, accel_bias_y,
    accel_bias_z [m/s^2]``, the true total biases in the IMU frame s (in both layouts);
  - ``error.csv``: ``t [s], phi_E, phi_N, phi_U [deg], dvE, dvN, dvU [m/s], dlat,
    dlon [deg], dh [m], dheading, dpitch, droll [deg], north, east, horizontal [m]``;
  - ``imu.csv``: ``t [s], dtheta_x, dtheta_y, dtheta_z [rad], dv_x, dv_y, dv_z [m/s]``,
    the measured increments in the IMU frame s (sample k ends at t), then
    ``outer [rad]`` and, for a two-axis table, ``inner [rad]`` from
    ``/imu/turntable_angles`` when the dataset has it;
  - ``aiding-NAME.csv`` for each stream of ``/aiding``: ``t [s]`` and its values, angles
    in deg, ``v_n`` as ``vE, vN, vU [m/s]``.

* layout ``gnss-ins-sim`` (the files of gnss-ins-sim's ``sim.results(folder)``, headed
  ``name (unit)``): ``time.csv`` (``time (sec)``), ``gyro-0.csv`` (``gyro_x (deg/s)``...)
  and ``accel-0.csv`` (``accel_x (m/s^2)``...) the mean rates dtheta/dt, dv/dt of each
  sample in a forward-right-down IMU frame, ``ref_pos.csv``, ``ref_vel.csv`` (NED),
  ``ref_att_euler.csv`` from /truth, ``pos-algo0_0.csv``, ``vel-algo0_0.csv`` (NED),
  ``att_euler-algo0_0.csv`` from /nav, ``gps_time.csv`` and ``gps-0.csv`` from the gnss
  stream; all on the rows of ``time.csv`` (gnss-ins-sim has one time base: a dataset
  whose /imu and /truth have other times is refused for that pair). The groups
  gnss-ins-sim has no file for (error, the other aiding streams) are written as in the
  ``rins`` layout beside them.

Both layouts write ``scenario.yaml`` (the dataset's stored scenario, as the run read it),
so that the folder describes itself. Every value is written with ``%.17g``: a value reads
back to the bits that were written (deg values are the radians times 180/pi, so they read
back in radians to within an ulp or two). The groups are read and written in blocks of
``BLOCK_ROWS`` rows (a 60 h 100 Hz /imu is 21.6 million rows: never a whole group as
text). The files are written in a temporary folder beside the output and moved into place
last; on any failure that folder is removed.
"""
import math
import os
import shutil
import tempfile
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..exceptions import DatasetFormatError, ScenarioError

GROUPS = ("truth", "nav", "error", "imu", "aiding")
LAYOUTS = ("rins", "gnss-ins-sim")
BLOCK_ROWS = 1 << 14             # rows read and formatted at a time: a dataset chunk
#                                  (rins.dataset.CHUNK_ROWS); ~8 MB of text for /error
FLOAT_FORMAT = "%.17g"           # 17 significant digits: every float64 reads back exactly
DEG = 180.0 / math.pi
SCENARIO_FILE = "scenario.yaml"
LABELS = ("enu", "hpr", "quaternion", "gimbal", "xyz")   # rins.dataset.LABEL_DIMS: text
#: the widest text of one '%.17g' value and its comma: '-1.2345678901234567e-308,'
CELL_BYTES = 25


class ExportError(ScenarioError):
    """A bad export request (an option's value): one line, ``--groups: got 'foo', expected
    ...``, naming the option rather than a scenario key."""

    def __str__(self):
        from ..exceptions import short_repr
        return f"{self.key}: got {short_repr(self.value)}, expected {self.expected}"


@dataclass
class Column:
    """One column of a CSV file: its header cell, the dataset it comes from (a path in
    the HDF5 file), the component of the dataset's second axis (None for a 1-d dataset)
    and the factor applied (1: the value as stored)."""
    header: str
    source: str
    component: object = None
    factor: float = 1.0


@dataclass
class Table:
    """One CSV file of the export: its name in the folder, its columns and its rows."""
    name: str
    columns: list
    rows: int

    @property
    def cells(self):
        return self.rows * len(self.columns)


@dataclass
class Plan:
    """What ``write_export`` writes: the tables (each a CSV), the scenario text; groups:
    the groups exported; layout."""
    source: str
    tables: list
    scenario: str
    groups: tuple
    layout: str
    files: list = field(default_factory=list)

    @property
    def cells(self):
        return sum(t.cells for t in self.tables)

    @property
    def names(self):
        return [t.name for t in self.tables] + [SCENARIO_FILE]


def parse_groups(text):
    """The groups of ``--groups truth,nav,...`` (None: every group the dataset has);
    ExportError naming the unknown one."""
    if text is None:
        return None
    names = [g.strip() for g in str(text).split(",") if g.strip()]
    if not names:
        raise ExportError("--groups", text, f"names from {', '.join(GROUPS)} separated by "
                                              "commas")
    for g in names:
        if g not in GROUPS:
            raise ExportError("--groups", g, f"one of {', '.join(GROUPS)}")
    return tuple(dict.fromkeys(names))


def check_layout(layout):
    if layout not in LAYOUTS:
        raise ExportError("--layout", layout, f"one of {', '.join(LAYOUTS)}")
    return layout


def _two_axis(sc):
    """True when scenario ``sc``'s turntable has an inner angle a reader needs: a table
    that moves its inner axis (dual_axis_16, moves of the inner axis), an inner start
    angle or axis misalignment, or an inner encoder whose bias or noise makes its reading
    differ from 0 (the navigation used that reading)."""
    from ..truth.turntable import from_config
    tt = from_config(sc.turntable.config())
    return bool(tt.scheme.moves_inner or np.any(tt.axis_misalignment != 0.0)
                or sc.turntable.encoder_bias[1] != 0.0 or sc.turntable.encoder_noise[1] != 0.0)


def _rows(h, group):
    return h.dataset(f"{group}/t", "f8", (None,)).shape[0]


def _state_tables(h, g, inner):
    """truth.csv / nav.csv and truth-table.csv / nav-table.csv of group ``g``."""
    n = _rows(h, f"/{g}")
    p = f"/{g}"
    for k, shape in (("lat", (n,)), ("lon", (n,)), ("h", (n,)), ("euler", (n, 3)),
                     ("v_n", (n, 3)), ("q_s_n", (n, 4)), ("turntable_angles", (n, 2))):
        h.dataset(f"{p}/{k}", "f8", shape)
    traj = [Column("t [s]", f"{p}/t"), Column("lat [deg]", f"{p}/lat", None, DEG),
            Column("lon [deg]", f"{p}/lon", None, DEG), Column("h [m]", f"{p}/h"),
            Column("heading [deg]", f"{p}/euler", 0, DEG),
            Column("pitch [deg]", f"{p}/euler", 1, DEG),
            Column("roll [deg]", f"{p}/euler", 2, DEG),
            Column("vE [m/s]", f"{p}/v_n", 0), Column("vN [m/s]", f"{p}/v_n", 1),
            Column("vU [m/s]", f"{p}/v_n", 2)]
    table = [Column("t [s]", f"{p}/t"), Column("outer [deg]", f"{p}/turntable_angles", 0, DEG)]
    if inner:
        table.append(Column("inner [deg]", f"{p}/turntable_angles", 1, DEG))
    table += [Column(f"q_s_n_{c} [1]", f"{p}/q_s_n", i) for i, c in enumerate("wxyz")]
    return [Table(f"{g}.csv", traj, n), Table(f"{g}-table.csv", table, n)]


def _error_table(h):
    p = "/error"
    n = _rows(h, p)
    for k in ("phi", "dv", "euler"):
        h.dataset(f"{p}/{k}", "f8", (n, 3))
    for k in ("dlat", "dlon", "dh", "north", "east", "horizontal"):
        h.dataset(f"{p}/{k}", "f8", (n,))
    cols = [Column("t [s]", f"{p}/t")]
    cols += [Column(f"phi_{c} [deg]", f"{p}/phi", i, DEG) for i, c in enumerate("ENU")]
    cols += [Column(f"dv{c} [m/s]", f"{p}/dv", i) for i, c in enumerate("ENU")]
    cols += [Column("dlat [deg]", f"{p}/dlat", None, DEG),
             Column("dlon [deg]", f"{p}/dlon", None, DEG), Column("dh [m]", f"{p}/dh")]
    cols += [Column(f"d{c} [deg]", f"{p}/euler", i, DEG)
             for i, c in enumerate(("heading", "pitch", "roll"))]
    cols += [Column(f"{c} [m]", f"{p}/{c}") for c in ("north", "east", "horizontal")]
    return Table("error.csv", cols, n)


def _imu_table(h, inner):
    p = "/imu"
    n = _rows(h, p)
    for k in ("dtheta", "dv"):
        h.dataset(f"{p}/{k}", "f8", (n, 3))
    cols = [Column("t [s]", f"{p}/t")]
    cols += [Column(f"dtheta_{c} [rad]", f"{p}/dtheta", i) for i, c in enumerate("xyz")]
    cols += [Column(f"dv_{c} [m/s]", f"{p}/dv", i) for i, c in enumerate("xyz")]
    if h.has(f"{p}/turntable_angles"):
        h.dataset(f"{p}/turntable_angles", "f8", (n, 2))
        cols.append(Column("outer [rad]", f"{p}/turntable_angles", 0))
        if inner:
            cols.append(Column("inner [rad]", f"{p}/turntable_angles", 1))
    return Table("imu.csv", cols, n)


def _imu_errors_table(h):
    """truth-imu_errors.csv: the true biases of /truth/imu_errors on /truth/t."""
    p = "/truth/imu_errors"
    n = _rows(h, "/truth")
    for k in ("gyro_bias", "accel_bias"):
        h.dataset(f"{p}/{k}", "f8", (n, 3))
    cols = [Column("t [s]", "/truth/t")]
    cols += [Column(f"gyro_bias_{c} [rad/s]", f"{p}/gyro_bias", i) for i, c in enumerate("xyz")]
    cols += [Column(f"accel_bias_{c} [m/s^2]", f"{p}/accel_bias", i)
             for i, c in enumerate("xyz")]
    return Table("truth-imu_errors.csv", cols, n)


def _aiding_tables(h):
    out = []
    top = h.group("/aiding")
    for sensor in top:
        p = f"/aiding/{sensor}"
        h.group(p)
        n = _rows(h, p)
        cols = [Column("t [s]", f"{p}/t")]
        # the values in the order of the stream's table (lat, lon, h, v_n), then any other
        from ..aiding.models import STREAM_META
        stored = [k for k in h.group(p) if k != "t" and k not in LABELS]
        order = [k for k in STREAM_META.get(sensor, {}) if k in stored]
        for k in order + sorted(set(stored) - set(order)):
            ds = h.dataset(f"{p}/{k}", "f8")
            unit = h.attr(f"{p}/{k}", "units", "str", required=False) or "1"
            factor, shown = (DEG, "deg") if unit == "rad" else (1.0, unit)
            if ds.ndim == 1 and ds.shape[0] == n:
                cols.append(Column(f"{k} [{shown}]", f"{p}/{k}", None, factor))
            elif ds.ndim == 2 and ds.shape == (n, 3) and k == "v_n":
                cols += [Column(f"v{c} [{shown}]", f"{p}/{k}", i, factor)
                         for i, c in enumerate("ENU")]
            elif ds.ndim == 2 and ds.shape[0] == n:
                cols += [Column(f"{k}_{i} [{shown}]", f"{p}/{k}", i, factor)
                         for i in range(ds.shape[1])]
            else:
                h.fail(f"{p}/{k}", f"rows of {p}/t ({n}), got shape {ds.shape}")
        out.append(Table(f"aiding-{sensor}.csv", cols, n))
    return out


# gnss-ins-sim's names (gnss_ins_sim/sim/ins_data_manager.py: each Sim_data's legend and
# output units; sim_data.py: 'legend (unit)' headers, files 'name.csv' or 'name-key.csv'
# with key the run index, and 'algo0_0' for the first algorithm's first run)
_SIM_RATE = {"/imu/dtheta": ("gyro-0.csv", "gyro", "deg/s", DEG),
             "/imu/dv": ("accel-0.csv", "accel", "m/s^2", 1.0)}


def _frd(source, name, unit, factor):
    """(x, y, z) columns of a forward-right-down frame from rins's right-forward-up
    (x right, y forward, z up): x_frd = y, y_frd = x, z_frd = -z."""
    return [Column(f"{name}_x ({unit})", source, 1, factor),
            Column(f"{name}_y ({unit})", source, 0, factor),
            Column(f"{name}_z ({unit})", source, 2, -factor)]


def _ned(source, names, unit, factor=1.0):
    """North, East, Down columns of an ENU dataset."""
    return [Column(f"{names[0]} ({unit})", source, 1, factor),
            Column(f"{names[1]} ({unit})", source, 0, factor),
            Column(f"{names[2]} ({unit})", source, 2, -factor)]


def _sim_tables(h, groups, dt, inner):
    """The tables of the gnss-ins-sim layout (module docstring) and the groups left for
    the rins layout."""
    times = []
    if "imu" in groups:
        times.append("/imu")
    times += [f"/{g}" for g in ("truth", "nav") if g in groups]
    if len(times) > 1:
        base = times[0]
        n = _rows(h, base)
        for other in times[1:]:
            m = _rows(h, other)
            same = m == n and all(np.array_equal(h.read(f"{base}/t", "f8", (n,), np.s_[a:a + BLOCK_ROWS]),
                                                  h.read(f"{other}/t", "f8", (m,), np.s_[a:a + BLOCK_ROWS]))
                                  for a in range(0, n, BLOCK_ROWS))
            if not same:
                raise ExportError("--layout", "gnss-ins-sim",
                                    f"groups on one time base (gnss-ins-sim writes gyro, accel, "
                                    f"ref_* and the algorithm's outputs on the rows of "
                                    f"time.csv); {base} has {n} rows, {other} {m} at other "
                                    "times: export --groups imu and --groups truth,nav to two "
                                    "folders, or run with output.rate equal to imu_rate")
    tables, rest = [], []
    if times:
        n = _rows(h, times[0])
        tables.append(Table("time.csv", [Column("time (sec)", f"{times[0]}/t")], n))
    if "imu" in groups:
        n = _rows(h, "/imu")
        for k in ("dtheta", "dv"):
            h.dataset(f"/imu/{k}", "f8", (n, 3))
        for src, (fname, name, unit, factor) in _SIM_RATE.items():
            tables.append(Table(fname, _frd(src, name, unit, factor / dt), n))
    for g, prefix, key, pos_names, vel_names, att_names in (
            ("truth", "ref_", "", ("ref_pos_lat", "ref_pos_lon", "ref_pos_alt"),
             ("ref_vel_x", "ref_vel_y", "ref_vel_z"), ("ref_Yaw", "ref_Pitch", "ref_Roll")),
            ("nav", "", "-algo0_0", ("pos_lat", "pos_lon", "pos_alt"),
             ("vel_x", "vel_y", "vel_z"), ("Yaw", "Pitch", "Roll"))):
        if g not in groups:
            continue
        p = f"/{g}"
        n = _rows(h, p)
        _state_tables(h, g, inner)          # the layout's datasets checked
        tables.append(Table(f"{prefix}pos{key}.csv",
                            [Column(f"{pos_names[0]} (deg)", f"{p}/lat", None, DEG),
                             Column(f"{pos_names[1]} (deg)", f"{p}/lon", None, DEG),
                             Column(f"{pos_names[2]} (m)", f"{p}/h")], n))
        tables.append(Table(f"{prefix}vel{key}.csv", _ned(f"{p}/v_n", vel_names, "m/s"), n))
        tables.append(Table(f"{prefix}att_euler{key}.csv",
                            [Column(f"{a} (deg)", f"{p}/euler", i, DEG)
                             for i, a in enumerate(att_names)], n))
    for g in groups:
        if g not in ("imu", "truth", "nav", "aiding"):
            rest.append(g)
    if "aiding" in groups:
        for sensor in h.group("/aiding"):
            if sensor != "gnss":
                rest.append(f"aiding/{sensor}")
                continue
            p = "/aiding/gnss"
            n = _rows(h, p)
            for k, shape in (("lat", (n,)), ("lon", (n,)), ("h", (n,)), ("v_n", (n, 3))):
                h.dataset(f"{p}/{k}", "f8", shape)
            tables.append(Table("gps_time.csv", [Column("gps_time (sec)", f"{p}/t")], n))
            tables.append(Table("gps-0.csv", [
                Column("gps_lat (deg)", f"{p}/lat", None, DEG),
                Column("gps_lon (deg)", f"{p}/lon", None, DEG),
                Column("gps_alt (m)", f"{p}/h")] + _ned(f"{p}/v_n", ("gps_vN", "gps_vE",
                                                                      "gps_vD"), "m/s"), n))
    return tables, rest


def plan_export(path, groups=None, layout="rins"):
    """Check the dataset at ``path`` (a rins dataset, through the guarded reader
    ``rins.dataset.open_dataset``) and the request, and return the ``Plan`` of its export;
    nothing is written. groups: a tuple of ``GROUPS`` (None: every one the dataset has);
    layout: one of ``LAYOUTS``. DatasetFormatError (not a rins dataset, a damaged one, a
    group asked for that the dataset lacks) or ExportError (an unknown group or layout, a gnss-ins-sim export of groups on
    different times),
    each one line."""
    from ..dataset import open_dataset
    check_layout(layout)
    if groups is not None:
        groups = parse_groups(",".join(groups)) if not isinstance(groups, str) else \
            parse_groups(groups)
    src = Path(path)
    if not src.is_file():
        raise DatasetFormatError(f"'{path}': " + ("no such file" if not src.exists() else
                                                  "not a file"))
    with open_dataset(src) as h:
        have = [g for g in GROUPS if h.has(f"/{g}")]
        if groups is None:
            groups = tuple(have)
        for g in groups:
            if g not in have:
                why = " (the run did not store the IMU: rins run --imu)" if g == "imu" else \
                    " (the scenario had no aiding block)" if g == "aiding" else ""
                raise DatasetFormatError(f"'{path}': no group /{g}{why}; it has "
                                         f"{', '.join('/' + x for x in have) or 'none of them'}")
        text = h.attr("/", "scenario", "str")
        from ..dataset import stored_scenario
        try:
            sc = stored_scenario(h)
        except ScenarioError as e:
            raise DatasetFormatError(f"'{path}': its stored scenario does not read "
                                     f"({e})") from None
        inner = _two_axis(sc)
        dt = sc.dt
        tables, rest = [], list(groups)
        if layout == "gnss-ins-sim":
            tables, rest = _sim_tables(h, groups, dt, inner)
        for g in rest:
            if g in ("truth", "nav"):
                tables += _state_tables(h, g, inner)
            elif g == "error":
                tables.append(_error_table(h))
            elif g == "imu":
                tables.append(_imu_table(h, inner))
            elif g == "aiding":
                tables += _aiding_tables(h)
            elif g.startswith("aiding/"):
                tables += [t for t in _aiding_tables(h)
                           if t.name == f"aiding-{g.split('/', 1)[1]}.csv"]
        if "truth" in groups and h.has("/truth/imu_errors"):
            tables.append(_imu_errors_table(h))
    return Plan(str(src), tables, text, tuple(groups), layout)


def _format(block):
    """The CSV text of a (rows, columns) float block, '%.17g' each value."""
    rows, cols = block.shape
    line = ",".join([FLOAT_FORMAT] * cols) + "\n"
    # one "%" over the whole block: 1.5x faster than a format per row (0.32 against 0.47 s
    # for 65536 rows of 7 values)
    return (line * rows) % tuple(block.ravel().tolist())


def _write_table(h, table, out, protect, check):
    with open(out, "w", encoding="utf-8", newline="") as f:
        f.write(",".join(c.header for c in table.columns) + "\n")
        for a in range(0, table.rows, BLOCK_ROWS):
            b = min(a + BLOCK_ROWS, table.rows)
            cache = {}
            with protect():
                for c in table.columns:
                    if c.source not in cache:
                        cache[c.source] = h.read(c.source, "f8", None, np.s_[a:b])
            block = np.empty((b - a, len(table.columns)))
            for j, c in enumerate(table.columns):
                v = cache[c.source]
                v = v if c.component is None else v[:, c.component]
                block[:, j] = v if c.factor == 1.0 else v * c.factor
            del cache
            f.write(_format(block))
            if check is not None:
                check()


def write_export(plan, folder, *, protect=None, check=None, progress=None):
    """Write ``plan`` into ``folder`` (a path whose parent exists; the folder itself may
    exist, then the plan's files replace those of the same names, others are left): every
    file is written in a temporary folder beside ``folder`` and moved into place at the
    end (a new folder by one rename); on any failure the temporary folder is removed and
    ``folder`` is as it was. protect: a context-manager factory around each HDF5 read and
    the moves (the signal guard's ``protected``); check: called after each block (the
    guard's ``check``); progress: called with the cells written so far."""
    from ..dataset import open_dataset
    protect = protect or nullcontext
    folder = Path(folder)
    stage = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".tmp", dir=folder.parent))
    try:
        with open_dataset(plan.source) as h:
            for table in plan.tables:
                _write_table(h, table, stage / table.name, protect, check)
        with open(stage / SCENARIO_FILE, "w", encoding="utf-8") as f:
            f.write(plan.scenario if plan.scenario.endswith("\n") else plan.scenario + "\n")
        if check is not None:
            check()
        with protect():
            if not folder.exists():
                # mkdtemp's 0700 would survive the rename: the umask's permissions instead
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(stage, 0o777 & ~umask)
                os.rename(stage, folder)
            else:
                for name in plan.names:
                    os.replace(stage / name, folder / name)
                stage.rmdir()
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    return [folder / n for n in plan.names]


def check_folder(folder, force=False):
    """Refuse (ExportError on ``-o``) an output folder that cannot take the export: a
    path that is not a folder, an existing non-empty folder without ``force``."""
    p = Path(folder)
    if p.is_symlink() or (p.exists() and not p.is_dir()):
        raise ExportError("-o", str(folder), "a folder (this is a file or a link)")
    if p.is_dir() and any(p.iterdir()) and not force:
        raise ExportError("-o", str(folder), "a new or empty folder (it holds files; pass "
                                                "force to write into it)")
    if not p.parent.is_dir():
        raise ExportError("-o", str(folder), "a folder whose parent exists")


def export_dataset(path, folder, groups=None, layout="rins", *, force=False):
    """Export the rins dataset at ``path`` into ``folder`` as CSV files (module docstring):
    groups a tuple of ``GROUPS`` or 'truth,nav' text (None: every group it has), layout
    'rins' or 'gnss-ins-sim'; an existing non-empty folder only with ``force``. Returns
    the paths written."""
    check_folder(folder, force)
    plan = plan_export(path, groups, layout)
    return write_export(plan, folder)
