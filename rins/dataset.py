"""HDF5 datasets: layout, streaming atomic writing, reading (docs/dataset.md).

One module of some 930 lines on purpose: the layout tables, the streaming writer with its
encoder threads and the readers of both format versions describe one file format and
change together.

Layout (every dataset has ``units``, ``frame`` and ``description`` attributes)::

    /                     attrs: scenario (YAML text of the run), rins_version,
                          seed, name, format ("rins-dataset 2"), conventions
    /truth/t              [s]             output times (the group's dimension scale)
    /truth/lat, lon       [rad]           geodetic latitude, longitude
    /truth/h              [m]             height
    /truth/v_n            [m/s]  ENU      (N, 3) ground velocity
    /truth/q_s_n          [-]    s->n     (N, 4) IMU attitude quaternion, scalar first
    /truth/euler          [rad]  b->n     (N, 3) body heading, pitch, roll
    /truth/turntable_angle [rad] s->b     alpha, C_s^b = Rz(alpha) (single axis about z)
    /truth/turntable_angles [rad] s->b    (N, 2) outer, inner gimbal angles
    /truth/imu_errors/gyro_bias, accel_bias  [rad/s], [m/s^2]  s  (N, 3) the total bias
                          that corrupted the sample ending at each row's time (constant +
                          turn-on + Markov/flicker states + random walk; dimension scale
                          /truth/t); the deterministic terms as the group's attributes,
                          each with its units in ``<name>_units`` (a run's dataset: not
                          one ``rins mechanize`` writes from a record)
    /nav/...              the same for the computed solution
    /error/t              [s]
    /error/phi            [rad]  ENU      (N, 3) misalignment, C_n^{n'} = I - [phi x]
    /error/dv             [m/s]  ENU      (N, 3) computed minus true velocity
    /error/dlat, dlon     [rad]           computed minus true latitude, longitude
    /error/dh             [m]
    /error/euler          [rad]           (N, 3) heading, pitch, roll errors of the body
    /error/north, east, horizontal [m]    position error on the ground
    /imu/t                [s]             end time of each sample (sample 0 ends at t = 0)
    /imu/dtheta_true, dv_true, dtheta, dv  [rad], [m/s]  s  (n+1, 3) full-rate increments,
                          ideal and as measured (only with output.imu or --imu)
    /imu/turntable_angles [rad]  s->b     (n+1, 2) outer, inner angles as the encoders read
                          them at the end of each sample (true + encoder bias + noise;
                          inner 0 for a one-axis table); written with /imu when the
                          scenario has a turntable (``has_turntable``); the angles
                          ``rins mechanize`` reports the body attitude through
    /trajectory_log/t, dlat, dlon, h, heading, pitch, roll [s], [rad], [m]  (L,) and
                          v_n (L, 3) [m/s ENU]: the logged trajectory of trajectory.file as
                          the run read and checked it (attrs path, frame, t0, lat0, lon0);
                          filter and mechanize rebuild the truth from it, never from the file

Reading goes through the guarded reader ``rins.io.hdf5`` (``open_dataset``): no external
links, external storage, virtual datasets or declared sizes beyond the file, every
dataset checked (float64, its group's rows, the layout's widths) before it is used.

Format 2 (this writer) adds to format 1, which ``read_dataset`` still reads:

* netCDF-4 dimensions: in each group ``t`` is the dimension scale of every dataset's
  first axis, and the label coordinates ``enu`` (E, N, U), ``hpr`` (heading, pitch,
  roll), ``quaternion`` (w, x, y, z), ``gimbal`` (outer, inner) and, in /imu, ``xyz``
  those of the second, so that ``xarray.open_dataset(path, engine="h5netcdf",
  group="error")`` has t as its coordinate;
* every dataset chunked (CHUNK_ROWS rows, one column a chunk) and compressed, shuffle +
  deflate level 1 (``gzip``: in every HDF5 build, so MATLAB, Julia and netCDF-C read it
  too);
* streaming: the rows arrive in blocks (``DatasetWriter.sink``, ``imu_sink``) and are
  shuffled and deflated as whole chunks on ENCODERS threads and stored in order by a
  writer thread (zlib releases the GIL, so this runs beside the simulation), so memory
  holds a few chunks whatever the run's length or output rate.

The file is written to a temporary name in the target folder and renamed when
complete, so a crash, an error or an interrupt never leaves a partial dataset under
the real name (the temporary file is removed, its HDF5 objects closed first); an
existing file is only replaced when ``force`` is given.

It is one module of ~930 lines on purpose: the layout, the chunk encoder, the writer
threads and the reader are one file format, changed together.
"""
import io
import os
import queue
import struct
import tempfile
import threading
import zlib
from pathlib import Path

import h5py
import numpy as np

from . import __version__
from .exceptions import MAX_MEMORY, check_memory
from .exceptions import DatasetFormatError  # noqa: F401 - defined there, raised here

FORMAT = "rins-dataset 2"
FORMAT_V1 = "rins-dataset 1"
READABLE_FORMATS = (FORMAT_V1, FORMAT)
CONVENTIONS = ("ENU navigation frame; body x right, y forward, z up; C_b^n = Rz(-heading) "
               "Rx(pitch) Ry(roll); C_s^b = Rz(turntable_angle); phi: C_n^{n'} = I - [phi x]; "
               "errors are computed minus true")

CHUNK_ROWS = 16384   # rows per chunk, every group (simulation.POST_BLOCK: a block a chunk)
DEFLATE_LEVEL = 1    # levels 4-6 save 2-3 % more at 1.3-1.6x the time (docs/dataset.md)
SAMPLE_BYTES = 2048  # bytes of a byte plane deflated to see whether the plane pays
STORE_GAIN = 0.85    # a plane whose sample deflates to more than this is stored as it is
MAX_PENDING = 64     # chunks queued for the writer thread before a sink waits
ENCODERS = min(2, os.cpu_count() or 1)   # threads that shuffle and deflate chunks

_STATE_META = {
    "t": ("s", "-", "time since the start of navigation"),
    "lat": ("rad", "-", "geodetic latitude"),
    "lon": ("rad", "-", "longitude"),
    "h": ("m", "-", "height above the ellipsoid (sphere)"),
    "v_n": ("m/s", "n (ENU)", "ground velocity, columns E, N, U"),
    "q_s_n": ("1", "s->n", "IMU attitude quaternion q_s^n, scalar first"),
    "euler": ("rad", "b->n", "body heading (from North to East), pitch (nose up), roll (right down)"),
    "turntable_angle": ("rad", "s->b", "outer turntable angle alpha (C_s^b = Rz(alpha) for a "
                                       "single axis about z)"),
    "turntable_angles": ("rad", "s->b", "gimbal angles (outer alpha, inner beta): C_s^b = "
                                        "R(outer, alpha) R(inner, beta)"),
}
_ERROR_META = {
    "t": ("s", "-", "time since the start of navigation"),
    "phi": ("rad", "n (ENU)", "misalignment phi E, N, U: rotation from true n to computed n"),
    "dv": ("m/s", "n (ENU)", "velocity error E, N, U, computed minus true"),
    "dlat": ("rad", "-", "latitude error, computed minus true"),
    "dlon": ("rad", "-", "longitude error, computed minus true"),
    "dh": ("m", "-", "height error, computed minus true"),
    "euler": ("rad", "b->n", "body heading, pitch, roll errors, computed minus true"),
    "north": ("m", "n (ENU)", "north position error"),
    "east": ("m", "n (ENU)", "east position error"),
    "horizontal": ("m", "n (ENU)", "horizontal position error, hypot(north, east)"),
}
_IMU_META = {
    "t": ("s", "-", "end time of each sample; sample k covers (t-dt, t]"),
    "dtheta_true": ("rad", "s", "ideal angle increments, integral of omega_is^s"),
    "dv_true": ("m/s", "s", "ideal velocity increments, integral of f^s"),
    "dtheta": ("rad", "s", "measured angle increments (sensor errors applied)"),
    "dv": ("m/s", "s", "measured velocity increments (sensor errors applied)"),
    "turntable_angles": ("rad", "s->b", "gimbal angles (outer, inner) as the encoders read "
                                        "them at the end of each sample"),
}
# /trajectory_log: the checked log of trajectory.file (rins.io.trajectory_file.TrajectoryLog),
# SI, ENU and rins's body frame, the rows of the file; what rins filter / mechanize rebuild
# the run's truth from (a dataset never sends them back to the file it names)
_LOG_META = {
    "t": ("s", "-", "time of each row since the log's first row (time 0 of the run)"),
    "dlat": ("rad", "-", "latitude offset from the first row's latitude (attribute lat0)"),
    "dlon": ("rad", "-", "longitude offset from the first row's longitude (attribute lon0), "
                         "unwrapped"),
    "h": ("m", "-", "height above the ellipsoid (sphere)"),
    "heading": ("rad", "b->n", "body heading (from North to East), unwrapped"),
    "pitch": ("rad", "b->n", "body pitch (nose up)"),
    "roll": ("rad", "b->n", "body roll (right down)"),
    "v_n": ("m/s", "n (ENU)", "logged ground velocity, columns E, N, U (when the log has it)"),
}
LOG_NAMES = ("t", "dlat", "dlon", "h", "heading", "pitch", "roll")
# the label dimensions (netCDF coordinate variables of strings) of the second axes
LABEL_DIMS = {
    "enu": (("E", "N", "U"), "n (ENU)", "ENU components"),
    "hpr": (("heading", "pitch", "roll"), "b->n", "Euler angles: heading, pitch, roll"),
    "quaternion": (("w", "x", "y", "z"), "-", "quaternion components, scalar (w) first"),
    "gimbal": (("outer", "inner"), "s->b", "gimbal axes: outer (alpha), inner (beta)"),
    "xyz": (("x", "y", "z"), "s", "IMU frame axes"),
}
_SECOND_DIM = {"v_n": "enu", "q_s_n": "quaternion", "euler": "hpr", "turntable_angles": "gimbal",
               "phi": "enu", "dv": "enu"}
STATE_NAMES = ("lat", "lon", "h", "v_n", "q_s_n", "euler", "turntable_angle", "turntable_angles")
ERROR_NAMES = ("phi", "dv", "dlat", "dlon", "dh", "euler", "north", "east", "horizontal")
IMU_NAMES = ("dtheta_true", "dv_true", "dtheta", "dv")
# /truth/imu_errors: the true sensor biases at the output rows (rins.sensors.imu_errors)
IMU_ERRORS = "/truth/imu_errors"
IMU_ERROR_NAMES = ("gyro_bias", "accel_bias")
_IMU_ERROR_META = {
    "gyro_bias": ("rad/s", "s", "total gyro bias x, y, z that corrupted the sample ending at "
                                "the row's time: constant + turn-on + Markov/flicker states + "
                                "random walk (the states' mean over that sample)"),
    "accel_bias": ("m/s^2", "s", "total accelerometer bias x, y, z that corrupted the sample "
                                 "ending at the row's time: constant + turn-on + "
                                 "Markov/flicker states + random walk (the states' mean over "
                                 "that sample)"),
}
_WIDTH = {"v_n": 3, "q_s_n": 4, "euler": 3, "turntable_angles": 2, "phi": 3, "dv": 3}


def has_turntable(tt):
    """True when the IMU is not fixed to the body: a scheme other than none, a fixed
    table angle or encoder errors (a ``TurntableConfig``)."""
    return bool(tt.scheme != "none" or tt.start_angle != 0.0 or tt.encoder_bias.any()
                or tt.encoder_noise.any())


def table_encoders(sc):
    """None for a scenario without a turntable, else readings(k_first, n) -> (n, 2) [rad]:
    the encoders' readings at samples k_first .. k_first + n - 1, the ones the run's
    navigation reads at its output rows (``rins.truth.turntable.Turntable.encoder_readings``;
    a closed-form truth has no encoder errors, its angles are the scheme's)."""
    if not has_turntable(sc.turntable):
        return None
    from .truth.turntable import from_config
    tt = from_config(sc.turntable.config())
    every, dt = sc.output_every, sc.dt
    step = every * dt

    def readings(k_first, n):
        k = np.arange(k_first, k_first + n)
        # an output row's time as the run's rows compute it (row j at j * step), so
        # that the angles of the output samples are the bits its navigation used
        t = np.where(k % every == 0, (k // every) * step, k * dt)
        return tt.encoder_readings(t, k, sc.seed)
    return readings


class OutputExists(FileExistsError):
    """The output file exists and overwriting was not asked for."""


def share(tmp):
    """Give the temporary file ``tmp`` the permissions a new file gets under the umask
    (mkstemp's 0600 would survive the rename that publishes it)."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)


def check_writable(path, force=False):
    """Raise OutputExists if ``path`` exists and not ``force``; create parent folders."""
    path = Path(path)
    if path.exists() and not force:
        raise OutputExists(f"output '{path}' exists; pass force=True to overwrite it")
    path.parent.mkdir(parents=True, exist_ok=True)


def _label(ds, meta):
    units, frame, desc = meta
    ds.attrs["units"] = units
    ds.attrs["frame"] = frame
    ds.attrs["description"] = desc
    return ds


def _attach_labels(g, ds, dim, scales):
    """Attach the label coordinate ``dim`` (LABEL_DIMS) of group ``g`` to the second axis
    of ``ds``, creating it on first use (``scales``: those made so far, by name)."""
    if dim not in scales:
        labels, frame, desc = LABEL_DIMS[dim]
        lab = g.create_dataset(dim, data=np.array(labels, dtype=object),
                               dtype=h5py.string_dtype(), track_times=False)
        _label(lab, ("1", frame, desc))
        lab.make_scale(dim)
        scales[dim] = lab
    ds.dims[1].attach_scale(scales[dim])


def encode_chunk(rows, chunk_shape, level=DEFLATE_LEVEL):
    """The stored bytes of one chunk of float64 ``rows`` under the filters shuffle then
    deflate: what HDF5's own filters would store, but faster. After the shuffle a chunk
    is eight byte planes (least significant first); the low mantissa planes of
    measured-looking doubles are random and deflate does not shrink them, so a plane
    whose first SAMPLE_BYTES deflate by less than STORE_GAIN goes into the stream as
    deflate *stored* blocks (a copy), the others are deflated. Any inflate (HDF5's
    deflate filter) reads the result: one zlib stream, its Adler-32 over the whole
    chunk. An edge chunk is padded with the fill value 0 to the whole chunk, as HDF5
    stores it."""
    a = np.ascontiguousarray(rows, dtype="<f8")
    if a.shape != chunk_shape:
        full = np.zeros(chunk_shape, dtype="<f8")
        full[:a.shape[0]] = a
        a = full
    n = a.size
    raw = np.ascontiguousarray(a.reshape(-1).view(np.uint8).reshape(n, 8).T).reshape(-1)
    if n < 2 * SAMPLE_BYTES:
        return zlib.compress(raw, level)
    co = zlib.compressobj(level, zlib.DEFLATED, -15)      # raw deflate blocks
    out = [b"\x78\x01"]                                   # zlib header: deflate, 32 KiB
    for p in range(8):
        plane = raw[p * n:(p + 1) * n]
        sample = plane[:SAMPLE_BYTES]
        if len(zlib.compress(sample, level)) > STORE_GAIN * SAMPLE_BYTES:
            # byte-align and forget the window, then copy the plane as stored blocks
            out.append(co.flush(zlib.Z_FULL_FLUSH))
            for i in range(0, n, 65535):
                b = plane[i:i + 65535]
                out.append(struct.pack("<BHH", 0, b.size, 0xFFFF ^ b.size))
                out.append(b.data)
        else:
            out.append(co.compress(plane))
    out.append(co.flush(zlib.Z_FINISH))                   # the final block
    out.append(struct.pack(">I", zlib.adler32(raw)))
    return b"".join(out)


class _ChunkWriter:
    """Encodes chunks on ENCODERS threads (zlib releases the GIL: they run beside the
    simulation) and stores them from one writer thread in the order given, so that two
    runs of a scenario give the same bytes. Its first error is raised in the caller's
    thread at the next ``put`` or at ``close``; after an error or ``abort`` nothing
    more is written."""

    def __init__(self, level=DEFLATE_LEVEL):
        from concurrent.futures import ThreadPoolExecutor
        self.level = level
        self.pool = ThreadPoolExecutor(ENCODERS, thread_name_prefix="rins-dataset-encoder")
        self.q = queue.Queue(maxsize=MAX_PENDING)
        self.error = None
        self.stopped = False
        self.thread = threading.Thread(target=self._run, name="rins-dataset-writer", daemon=True)
        self.thread.start()

    def _run(self):
        while True:
            job = self.q.get()
            if job is None:
                return
            if self.error is not None or self.stopped:
                job[2].cancel()
                continue
            ds, offset, encoded = job
            try:
                ds.id.write_direct_chunk(offset, encoded.result())
            except OSError as e:
                # HDF5's message spans lines (time, file, offsets): the system's reason
                reason = os.strerror(e.errno) if e.errno else " ".join(str(e).split())
                self.error = OSError(e.errno, reason)
            except BaseException as e:          # noqa: B036 - handed to the caller's thread
                self.error = e

    def raise_error(self):
        if self.error is not None:
            raise self.error

    def put(self, ds, offset, rows):
        self.raise_error()
        encoded = self.pool.submit(encode_chunk, rows, ds.chunks, self.level)
        self.q.put((ds, offset, encoded))

    def close(self):
        """Wait until every chunk is stored; raise the first error, if any."""
        if self.thread.is_alive():
            self.q.put(None)
            self.thread.join()
        self.pool.shutdown(wait=True)
        self.raise_error()

    def abort(self):
        """Stop writing; wait for the threads (the chunks in hand at most)."""
        self.stopped = True
        try:
            while True:
                job = self.q.get_nowait()
                if job is not None:
                    job[2].cancel()
        except queue.Empty:
            pass
        try:
            if self.thread.is_alive():
                self.q.put(None)
                self.thread.join()
        finally:
            self.pool.shutdown(wait=True, cancel_futures=True)


class _Column:
    """One dataset filled in row order from pieces of any length, stored whole chunks at
    a time. ``copy``: the pieces are the caller's reused buffers (the IMU sink)."""

    def __init__(self, ds, writer, copy):
        self.ds, self.writer, self.copy = ds, writer, copy
        self.n, self.cr = ds.shape[0], ds.chunks[0]
        self.tail = ds.shape[1:]
        self.zeros = (0,) * len(self.tail)
        self.split = ds.ndim == 2 and ds.chunks[1] == 1     # a chunk per column
        self.row = 0              # first row not yet handed to the writer
        self.buf, self.fill = None, 0

    def append(self, a):
        m = a.shape[0]
        if self.row + self.fill + m > self.n:
            raise ValueError(f"{self.ds.name}: {self.row + self.fill + m} rows, the dataset "
                             f"has {self.n}")
        i = 0
        while i < m:
            take = min(self.cr - self.fill, m - i)
            whole = take == self.cr or self.row + take == self.n
            if self.fill == 0 and whole:
                piece = a[i:i + take]
                self._emit(np.array(piece) if self.copy else piece)
            else:
                if self.buf is None:
                    self.buf = np.empty((self.cr,) + self.tail)
                self.buf[self.fill:self.fill + take] = a[i:i + take]
                self.fill += take
                if self.fill == self.cr or self.row + self.fill == self.n:
                    self._emit(self.buf[:self.fill])
                    self.buf, self.fill = None, 0
            i += take

    def _emit(self, rows):
        if self.split:
            for j in range(self.tail[0]):
                self.writer.put(self.ds, (self.row, j), rows[:, j:j + 1])
        else:
            self.writer.put(self.ds, (self.row,) + self.zeros, rows)
        self.row += rows.shape[0]

    def flush(self):
        if self.fill:
            self._emit(self.buf[:self.fill])
            self.buf, self.fill = None, 0

    @property
    def complete(self):
        return self.row == self.n


class DatasetWriter:
    """Context manager writing one rins dataset atomically, as the run streams it.

    Usage::

        with DatasetWriter(path, scenario, force=False, imu=True) as w:
            result = simulate(scenario, sink=w.sink, imu_sink=w.imu_sink)

    (or ``w.write_result(simulate(scenario))`` for a ``Result`` held whole). On leaving
    the block without an exception the file is completed (``finish``) and renamed to
    ``path``; with one, the temporary file is closed and removed.

    ``imu``: also create /imu and accept full-rate chunks through ``imu_sink``.
    ``memory``: build the file in memory and write its bytes at the end, in plain
    writes, for a small file written in one go (``rins filter``'s estimate): a full disk
    is then one OSError of those writes, where HDF5's own writes fail as RuntimeErrors
    and a file closed after them can bring the process down.
    ``before_commit``: called after the file is complete and before the rename; what it
    raises removes the temporary file and leaves ``path`` as it was (``rins run`` passes
    its signal guard's check).
    """

    before_commit = None

    def __init__(self, path, scenario, *, force=False, imu=False, memory=False):
        self.path = Path(path)
        self.scenario = scenario
        self.force = force
        self.imu = imu
        self._memory = io.BytesIO() if memory else None
        self._tmp = None
        self._f = None
        self._writer = None
        self._cols = {}
        self._finished = False
        self._table = None

    def __enter__(self):
        check_writable(self.path, self.force)
        fd, tmp = tempfile.mkstemp(prefix=self.path.name + ".", suffix=".tmp",
                                   dir=self.path.parent)
        os.close(fd)
        self._tmp = Path(tmp)
        try:
            self._f = h5py.File(self._tmp if self._memory is None else self._memory, "w",
                                track_order=False)
            self._layout()
            self._writer = _ChunkWriter()
            for key, ds in self._datasets:
                self._cols[key] = _Column(ds, self._writer, copy=key[0] == "imu")
            del self._datasets
        except BaseException:
            self._discard()
            raise
        return self

    def _layout(self):
        sc = self.scenario
        a = self._f.attrs
        a["format"] = FORMAT
        a["rins_version"] = __version__
        a["name"] = sc.name
        a["seed"] = int(sc.seed)
        a["scenario"] = sc.text
        a["conventions"] = CONVENTIONS
        # a logged trajectory (trajectory.file): the smoothed path against the log, SI
        for k, v in sc.trajectory.residual:
            a[f"trajectory_residual_{k}"] = v
        self._datasets = []
        n_out = sc.n_out
        groups = [("truth", STATE_NAMES, _STATE_META), ("nav", STATE_NAMES, _STATE_META),
                  ("error", ERROR_NAMES, _ERROR_META)]
        if self.imu:
            self._table = table_encoders(sc)
            groups.append(("imu", IMU_NAMES + (("turntable_angles",) if self._table
                                                else ()), _IMU_META))
        for gname, names, meta in groups:
            g = self._f.create_group(gname, track_order=False)
            n = sc.n_steps + 1 if gname == "imu" else n_out
            t = self._new(g, "t", n, (), meta["t"])
            t.make_scale("t")
            scales = {}
            for name in names:
                dim = _SECOND_DIM.get(name)
                tail = (_WIDTH[name],) if name in _WIDTH else ()
                if gname == "imu" and name in IMU_NAMES:
                    dim, tail = "xyz", (3,)
                ds = self._new(g, name, n, tail, meta[name])
                ds.dims[0].attach_scale(t)
                if dim is not None:
                    _attach_labels(g, ds, dim, scales)
                self._datasets.append(((gname, name), ds))
            self._datasets.append(((gname, "t"), t))
        self._imu_errors_layout(sc)
        if sc.aiding is not None:
            self._aiding_layout(sc.aiding)
        if getattr(sc.trajectory, "log", None) is not None:
            self._log_layout(sc.trajectory.log, sc.trajectory.frame)

    def _log_layout(self, log, frame):
        """/trajectory_log: the logged trajectory the run followed, as read and checked
        (``TrajectoryLog``), whole; attributes path (the scenario's trajectory.file),
        frame (the file's), t0 [s] (the file's time of its first row), lat0, lon0 [rad],
        rows_named and first_row (how messages name its rows)."""
        series = {k: (getattr(log, k), _LOG_META[k], None) for k in LOG_NAMES[1:]}
        if log.v_n is not None:
            series["v_n"] = (log.v_n, _LOG_META["v_n"], "enu")
        g = self.add_group("trajectory_log", np.asarray(log.t, dtype=float), series)
        _label(g["t"], _LOG_META["t"])
        a = g.attrs
        a["path"], a["frame"] = log.path, frame
        a["t0"], a["lat0"], a["lon0"] = float(log.t0), float(log.lat0), float(log.lon0)
        a["t0_units"], a["lat0_units"], a["lon0_units"] = "s", "rad", "rad"
        a["rows_named"], a["first_row"] = log.where[0], int(log.where[1])

    def _aiding_layout(self, aiding):
        """/aiding/<sensor>: t and the values, grown as the streams come (their lengths
        are known only once outages and standstill are applied); the sensor's errors as
        attributes, each with its units in ``<name>_units``."""
        from .aiding import NOISE_ATTRS, STREAM_META
        top = self._f.create_group("aiding", track_order=False)
        self._aiding = {}
        for sensor in aiding.sensors:
            g = top.create_group(sensor, track_order=False)
            cfg = aiding[sensor]
            for name, units in NOISE_ATTRS[sensor].items():
                g.attrs[name] = np.asarray(getattr(cfg, name), dtype=float)
                g.attrs[name + "_units"] = units
            t = g.create_dataset("t", shape=(0,), maxshape=(None,), dtype="<f8",
                                 chunks=(CHUNK_ROWS,), shuffle=True, compression="gzip",
                                 compression_opts=DEFLATE_LEVEL, track_times=False)
            _label(t, ("s", "-", f"{sensor} measurement times (IMU sample times)"))
            t.make_scale("t")
            cols = {"t": t}
            for name, meta in STREAM_META[sensor].items():
                tail = (3,) if name == "v_n" else ()
                ds = g.create_dataset(name, shape=(0,) + tail, maxshape=(None,) + tail,
                                      dtype="<f8", chunks=(CHUNK_ROWS,) + tail, shuffle=True,
                                      compression="gzip", compression_opts=DEFLATE_LEVEL,
                                      track_times=False)
                _label(ds, meta)
                ds.dims[0].attach_scale(t)
                if tail:
                    _attach_labels(g, ds, "enu", {})
                cols[name] = ds
            self._aiding[sensor] = cols

    def aiding_sink(self, sensor, block):
        """Append one block of an aiding stream (``rins.aiding.streams``) to
        /aiding/<sensor> (in the caller's thread: the streams are small)."""
        cols = self._aiding[sensor]
        n0 = cols["t"].shape[0]
        m = block["t"].shape[0]
        for name, ds in cols.items():
            ds.resize(n0 + m, axis=0)
            ds[n0:n0 + m] = block[name]

    @staticmethod
    def _new(g, name, n, tail, meta):
        # one column a chunk: a column of zeros (dvU of a held vertical channel) or of
        # constants costs nothing, and a noisy one's random planes are stored, not
        # deflated (0.50 vs 0.74 s of CPU and 29.1 vs 32.7 MiB at 60 h / 1 Hz)
        chunks = (min(n, CHUNK_ROWS),) + (1,) * len(tail)
        ds = g.create_dataset(name, shape=(n,) + tail, dtype="<f8", chunks=chunks,
                              shuffle=True, compression="gzip", compression_opts=DEFLATE_LEVEL,
                              track_times=False)
        return _label(ds, meta)

    def _imu_errors_layout(self, sc):
        """/truth/imu_errors: gyro_bias, accel_bias (N, 3) on /truth/t, the deterministic
        terms of the scenario's IMU (``rins.sensors.imu_errors.attributes``: the model's
        set-up, its turn-on draws) as attributes beside ``<name>_units``. Made with the
        layout, before any chunk is stored, so that two runs give the same bytes; removed
        by ``finish`` when no block brought rows for it (a record's navigation, a filter's
        estimate)."""
        from .sensors import SensorModel
        from .sensors.imu_errors import attributes
        self._imu_error_attrs = attrs = attributes(sc.imu, SensorModel(sc.imu, sc.dt, sc.seed))
        g = self._f["truth"].create_group("imu_errors", track_order=False)
        g.attrs["description"] = ("true sensor errors at the output rows: the total biases "
                                  "that corrupted the sample ending at each row's time "
                                  "(datasets), the deterministic terms (attributes)")
        for name, (value, units) in attrs.items():
            g.attrs[name] = np.asarray(value, dtype=float)
            g.attrs[name + "_units"] = units
        t = self._f["truth/t"]
        scales = {}
        for name in IMU_ERROR_NAMES:
            ds = self._new(g, name, t.shape[0], (3,), _IMU_ERROR_META[name])
            ds.dims[0].attach_scale(t)
            _attach_labels(g, ds, "xyz", scales)
            self._datasets.append((("imu_errors", name), ds))

    def sink(self, block):
        """Store one ``rins.simulation.OutputBlock`` (rows in order, from row 0); a run's
        blocks carry the true sensor biases (``imu_errors``), which go to
        /truth/imu_errors, created with the first block."""
        cols = self._cols
        for gname, d in (("truth", block.truth), ("nav", block.nav), ("error", block.error)):
            cols[gname, "t"].append(block.t)
            for name in (STATE_NAMES if gname != "error" else ERROR_NAMES):
                cols[gname, name].append(d[name])
        if block.imu_errors is not None:
            if block.start == 0 and block.imu_error_attrs is not None:
                for name, (value, _) in block.imu_error_attrs.items():
                    if not np.array_equal(value, self._imu_error_attrs[name][0]):
                        raise ValueError(f"{IMU_ERRORS}: attribute {name} of the run "
                                         "differs from the scenario's")
            for name in IMU_ERROR_NAMES:
                cols["imu_errors", name].append(block.imu_errors[name])

    def imu_sink(self, k_first, dtheta_true, dv_true, dtheta, dv):
        """Store one chunk of full-rate increments (samples k_first, k_first + 1, ...)."""
        cols = self._cols
        if cols["imu", "t"].row + cols["imu", "t"].fill != k_first:
            raise ValueError(f"/imu: samples from {k_first}, expected from "
                             f"{cols['imu', 't'].row + cols['imu', 't'].fill}")
        n = dtheta.shape[0]
        cols["imu", "t"].append(np.arange(k_first, k_first + n) * self.scenario.dt)
        for name, a in zip(IMU_NAMES, (dtheta_true, dv_true, dtheta, dv)):
            cols["imu", name].append(a)
        if self._table:
            cols["imu", "turntable_angles"].append(self._table(k_first, n))

    def add_group(self, gname, t, series):
        """A further output-rate group written whole (e.g. ``rins filter``'s /sigma): t
        [s] as its dimension scale and ``series`` {name: (array (N,) or (N, k), (units,
        frame, description), label dimension or None)}, chunked and compressed as the
        other groups."""
        g = self._f.create_group(gname, track_order=False)
        n = t.shape[0]
        ts = self._new(g, "t", n, (), _STATE_META["t"])
        ts[:] = t
        ts.make_scale("t")
        scales = {}
        for name, (a, meta, dim) in series.items():
            a = np.asarray(a, dtype=float)
            ds = self._new(g, name, n, a.shape[1:], meta)
            ds[:] = a
            ds.dims[0].attach_scale(ts)
            if dim is not None:
                _attach_labels(g, ds, dim, scales)
        return g

    def write_result(self, result):
        """Store the output-rate groups /truth (with /truth/imu_errors when the Result
        has them), /nav and /error of a whole ``Result`` (and its aiding streams)."""
        from .simulation import OutputBlock
        if result.rows is not None:
            raise ValueError("this Result holds only the summary rows of a streamed run; "
                             "its output went to the sink it was run with")
        imu = getattr(result, "imu_errors", None)
        for a in range(0, result.t.shape[0], CHUNK_ROWS):
            s = slice(a, a + CHUNK_ROWS)
            self.sink(OutputBlock(a, result.t[s], {k: v[s] for k, v in result.truth.items()},
                                  {k: v[s] for k, v in result.nav.items()},
                                  {k: v[s] for k, v in result.error.items()},
                                  None if imu is None else {k: v[s] for k, v in imu.items()},
                                  getattr(result, "imu_error_attrs", None)))
        for sensor, block in (result.aiding or {}).items():
            self.aiding_sink(sensor, block)

    def finish(self):
        """Store what is buffered and wait for the writer thread; raise if a dataset is
        not complete (the file is then not renamed). Called by ``__exit__`` if need be."""
        if self._finished:
            return
        for col in self._cols.values():
            col.flush()
        self._writer.close()
        fed = [self._cols[k].row for k in self._cols if k[0] == "imu_errors"]
        if fed and not any(fed):        # no sensor truth came: the group is not written
            t = self._f["truth/t"]
            for k in [k for k in self._cols if k[0] == "imu_errors"]:
                # t's list of the datasets it scales must not name removed ones
                self._cols.pop(k).ds.dims[0].detach_scale(t)
            del self._f["truth/imu_errors"]
        short = [f"{c.ds.name} ({c.row} of {c.n} rows)" for c in self._cols.values()
                 if not c.complete]
        if short:
            raise RuntimeError("incomplete dataset, not written: " + ", ".join(short))
        self._finished = True

    def _close(self, quiet=False):
        self._cols = {}
        if self._f is not None:
            f, self._f = self._f, None
            try:
                f.close()
                if self._memory is not None and not quiet:
                    with open(self._tmp, "wb") as out:       # OSError on a full disk
                        out.write(self._memory.getbuffer())
            except Exception:
                # discarding: a close that cannot flush (full disk) must not hide the
                # error that ended the run; the file goes anyway
                if not quiet:
                    raise

    def _discard(self):
        """Stop the writer thread, close the file, remove it (each step even if the one
        before it is interrupted)."""
        try:
            if self._writer is not None:
                self._writer.abort()
        finally:
            try:
                self._close(quiet=True)
            finally:
                if self._tmp is not None:
                    self._tmp.unlink(missing_ok=True)

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            self._discard()
            return False
        try:
            self.finish()
            self._close()
        except BaseException:
            self._discard()
            raise
        try:
            if self.path.exists() and not self.force:   # appeared while we ran
                raise OutputExists(f"output '{self.path}' appeared during the run; not replaced")
            share(self._tmp)
            if self.before_commit is not None:
                self.before_commit()                    # e.g. a signal received meanwhile
        except BaseException:
            self._tmp.unlink(missing_ok=True)
            raise
        os.replace(self._tmp, self.path)
        return False


def write_dataset(path, result, *, force=False):
    """Write a ``Result`` (without /imu) atomically to ``path``."""
    with DatasetWriter(path, result.scenario, force=force) as w:
        w.write_result(result)


def dataset_format(f, path="dataset"):
    """The format attribute of an open rins dataset ``f`` (an h5py File or a
    ``rins.io.hdf5.HDF5File``); DatasetFormatError (one line naming the file and the
    attribute) if it is missing or not one this rins reads."""
    from .io.hdf5 import HDF5File
    if isinstance(f, HDF5File):
        fmt = f.attr("/", "format", required=False)
    else:
        fmt = f.attrs.get("format")
    if isinstance(fmt, bytes):
        fmt = fmt.decode("utf-8", "replace")
    if fmt is None:
        raise DatasetFormatError(f"'{path}': no 'format' attribute at '/'; not a rins dataset")
    if not isinstance(fmt, str) or fmt not in READABLE_FORMATS:
        from .exceptions import short_repr
        raise DatasetFormatError(f"'{path}': attribute /format is {short_repr(fmt)}, expected "
                                 f"one of {', '.join(READABLE_FORMATS)} (a newer rins wrote "
                                 "it?)")
    return fmt


def open_dataset(path):
    """The rins dataset at ``path`` opened through the guarded reader
    (``rins.io.hdf5.open_hdf5``: no external links, external storage or virtual datasets,
    no declared size beyond what the file holds) with its format checked: an
    ``HDF5File``, to be closed (a context manager)."""
    from .io.hdf5 import open_hdf5
    h = open_hdf5(path)
    try:
        dataset_format(h, path)
    except BaseException:
        h.close()
        raise
    return h


# the groups of output-rate or sample-rate rows: every dataset's first axis is t's
_ROW_GROUPS = ("truth", "nav", "error", "imu", "sigma", "estimate", "nees", "trajectory_log")
_TAILS = {**{k: (w,) for k, w in _WIDTH.items()}, **{k: (3,) for k in IMU_NAMES}}
_REQUIRED = {"/truth": ("t",) + STATE_NAMES, "/nav": ("t",) + STATE_NAMES,
             "/error": ("t",) + ERROR_NAMES, "/imu": ("t",) + IMU_NAMES}
# subgroups on their parent's t (no t of their own): path -> the width of every dataset
_ROW_SUBGROUPS = {IMU_ERRORS: (3,)}


def read_dataset(path, groups=None, max_memory=MAX_MEMORY):
    """Read a rins dataset (format 1 or 2) into nested dicts of numpy arrays, one per
    group (attributes under 'attrs'); the label coordinates of format 2 (enu, hpr, ...)
    are left out, so both formats read the same. groups: the groups to read (default
    all). Raises DatasetFormatError (one line naming the file and the path inside it)
    for a file of another format, a file the guarded reader refuses
    (``rins.io.hdf5``) and groups or datasets not of the layout (float64 rows, each
    group's datasets as long as its ``t``, the widths of the layout); ResourceLimit
    before reading when the datasets' declared sizes add up to more than
    ``max_memory`` [B] (a 60 h run at 1 Hz holds about 0.1 GiB)."""
    out = {}
    with open_dataset(path) as h:
        out["attrs"] = h.attrs("/")
        names = [g for g in h.file if groups is None or g in groups]
        check_memory(f"reading '{path}'", sum(_declared_bytes(h.file[g]) for g in names),
                     max_memory, "read fewer groups (read_dataset(path, groups=[...]))")
        for gname in names:
            out[gname] = _read_group(h, "/" + gname)
    return out


def _declared_bytes(obj):
    """Bytes the datasets under ``obj`` (an h5py Group or Dataset) declare, whole, but
    the label coordinates (not read)."""
    if isinstance(obj, h5py.Dataset):
        return obj.size * obj.dtype.itemsize
    total = [0]

    def add(name, item):
        if isinstance(item, h5py.Dataset) and name.rsplit("/", 1)[-1] not in LABEL_DIMS:
            total[0] += item.size * item.dtype.itemsize
    obj.visititems(add)
    return total[0]


def _read_group(h, path, parent_rows=None):
    """{name: array} of a group, subgroups (/aiding/<sensor>, /truth/imu_errors) as nested
    dicts with their attributes under 'attrs'; label coordinates left out; each dataset
    checked (float64, its first axis as long as the group's t -- a subgroup without one,
    /truth/imu_errors, its parent's -- the layout's width)."""
    import h5py
    g = h.group(path)
    name = path.rsplit("/", 1)[-1]
    rows = name in _ROW_GROUPS or path.startswith("/aiding/")
    n = None
    if rows and "t" in g:
        n = h.dataset(path + "/t", "f8", (None,)).shape[0]
    if path in _ROW_SUBGROUPS and parent_rows is not None:
        out = {k: h.read(f"{path}/{k}", "f8", (parent_rows,) + _ROW_SUBGROUPS[path])
               for k in g if k not in LABEL_DIMS}
        return out
    for k in _REQUIRED.get(path, ()):
        h.dataset(f"{path}/{k}", "f8")           # the layout's datasets are all there
    out = {}
    for k in g:
        sub = f"{path}/{k}"
        if isinstance(g[k], h5py.Group):
            out[k] = _read_group(h, sub, n)
            out[k]["attrs"] = h.attrs(sub)
        elif k not in LABEL_DIMS:
            shape = None
            if n is not None:
                tail = _TAILS.get(k) if name in ("truth", "nav", "error", "imu") else None
                ds = h.dataset(sub, "f8")
                shape = (n,) + (tail if tail is not None else (None,) * (ds.ndim - 1))
                if ds.ndim not in (1, 2):
                    h.fail(sub, f"rows of t (1 or 2 axes), got shape {ds.shape}")
            out[k] = h.read(sub, "f8" if rows else None, shape)
    return out


def read_trajectory_log(h, jumps=False):
    """The ``TrajectoryLog`` stored in /trajectory_log of the open dataset ``h`` (an
    ``HDF5File``; docs/dataset.md), or None when the dataset holds none. Checked as
    ``rins.io.trajectory_file`` checks a log (finite, increasing times, no gap, |lat| and
    |pitch| below 89 deg) with errors naming the dataset and the group."""
    from .io.trajectory_file import MIN_ROWS, TrajectoryLog, check_log
    g = h.group("/trajectory_log", required=False)
    if g is None:
        return None
    p = "/trajectory_log"
    n = h.dataset(p + "/t", "f8", (None,)).shape[0]
    if n < MIN_ROWS:
        h.fail(p + "/t", f"at least {MIN_ROWS} rows, got {n}")
    cols = {k: h.read(f"{p}/{k}", "f8", (n,)) for k in LOG_NAMES}
    v_n = h.read(p + "/v_n", "f8", (n, 3)) if h.has(p + "/v_n") else None
    a = {k: h.attr(p, k, "float") for k in ("t0", "lat0", "lon0")}
    for k, v in a.items():
        if np.ndim(v) != 0 or not np.isfinite(v):
            h.fail(f"{p}@{k}", f"a finite number, got {v!r}")
    where = (h.attr(p, "rows_named", "str"), h.attr(p, "first_row", "int"))
    if where[0] not in ("line", "row") or np.ndim(where[1]) != 0:
        h.fail(f"{p}@rows_named", "'line' or 'row' and an integer first_row")
    log = TrajectoryLog(h.attr(p, "path", "str"), cols["t"], float(a["t0"]), float(a["lat0"]),
                        float(a["lon0"]), cols["dlat"], cols["dlon"], cols["h"],
                        cols["heading"], cols["pitch"], cols["roll"], v_n,
                        (where[0], int(where[1])))
    # the checks of a log read from its file, on the rows as absolute positions (the jumps
    # when the scenario asks for them: not for a smoothed log)
    check = {"t": log.t, "lat": log.lat0 + log.dlat, "lon": log.lon0 + log.dlon, "h": log.h,
             "heading": log.heading, "pitch": log.pitch, "roll": log.roll}
    if v_n is not None:
        check.update(vE=v_n[:, 0], vN=v_n[:, 1], vU=v_n[:, 2])
    if log.t[0] != 0.0:
        h.fail(p + "/t", f"times from 0 s (the log's first row), got {log.t[0]!r}")
    check_log(f"{h.path}:{p}", "trajectory.file", check, ("row", 0), jumps=jumps)
    return log


def stored_log_reader(h):
    """The ``read_log`` of ``rins.config.parse_scenario`` for a scenario stored in the open
    dataset ``h``: its logged trajectory (``trajectory.file``) is the copy in
    /trajectory_log, never the file the scenario names (which is not even looked at). A
    dataset without the copy (written before it was stored) is refused with one line, as
    is an override of trajectory.file or trajectory.frame."""
    from .exceptions import short_repr

    def read(path, frame, jumps):
        log = read_trajectory_log(h, jumps)
        if log is None:
            h.fail("/trajectory_log", f"the stored copy of the log its scenario names "
                                      f"(trajectory.file {short_repr(str(path))}); rins does "
                                      "not re-read a file a dataset names: run the scenario "
                                      "again with this rins to store the log in the dataset")
        stored_frame = h.attr("/trajectory_log", "frame", "str")
        if str(path) != log.path or frame != stored_frame:
            h.fail("/trajectory_log", f"the stored log's own trajectory.file and frame "
                                      f"({short_repr(log.path)}, {stored_frame}); a dataset's "
                                      "log cannot be replaced by an override")
        return log
    return read


def stored_scenario(h, overrides=(), text=None):
    """The ``Scenario`` stored in the open dataset ``h`` (``open_dataset``; ``text``: its
    YAML as the caller changed it), with ``key=value`` overrides; a logged trajectory
    comes from the dataset's own copy (``stored_log_reader``)."""
    from .config import parse_scenario
    if text is None:
        text = h.attr("/", "scenario", "str")
    return parse_scenario(text, overrides, source=h.path, read_log=stored_log_reader(h))
