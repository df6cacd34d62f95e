"""What a command will need before it starts: memory, disk, files and time, from its
scenario alone, and the check against the limits the user sets.

A command that cannot fit is refused with one line before any work (``--max-memory``,
``--max-disk``, ``--max-time`` raise the limits). The figures come from a cost model per
command: a fixed part (the interpreter, the libraries, the loaded kernels: ``BASE_*``)
and parts proportional to what the command handles (IMU samples, output rows, aiding
epochs, runs), float64 throughout:

* memory: the process itself, the general generator's read-ahead blocks and the
  writer's blocks in flight (``STREAM_MEMORY``): the output streams to the file in
  blocks, so nothing grows with the run (``python -m tools.bench`` section 6 prints the
  peak RSS of 60 h at 1 and 10 Hz output and of 1000 h at 1 Hz). ``ROW_MEMORY`` is what a
  ``Result`` held whole (``simulate`` without a sink, ``rins validate``) costs per
  output row;
* disk: the output groups per row (``ROW_DISK``, uncompressed: an upper bound) and, with
  ``--imu``, four (n, 3) arrays and the time per IMU sample (``IMU_SAMPLE_DISK``);
* time: seconds per IMU sample, per output row, per filter update, at the speed of the
  machine the constants were measured on (``SECONDS``), scaled by this machine's speed
  as a short probe measures it now (``speed_factor``: a fixed mix of numpy and Python
  work, against its time on that machine, and the load average), with a warm numba
  cache (a cold one adds the compiling, ``docs/architecture.md``).

``python -m tools.estimates`` runs every command at three sizes and prints each estimate
against the measured peak RSS and wall time.
"""
import time
from dataclasses import dataclass

BASE_MEMORY = 250 * 2**20        # B: interpreter, libraries, kernels, chunk buffers
FILE_DISK = 512 * 2**10          # B: an HDF5 file's own: metadata, scales, the scenario
STREAM_MEMORY = 60 * 2**20       # B: output blocks being post-processed and encoded
# B: a record read in blocks beside the output blocks (rins mechanize; 24 h of a 200 Hz
# CSV peaks at 328 MiB, python -m tools.records_checks --case big)
RECORD_STREAM_MEMORY = 100 * 2**20
# the general path's read-ahead: three blocks of up to 2^18 samples of 9 channels
# (``rins.truth.general.READ_AHEAD_BLOCK``; a shorter run's blocks are as long as it)
READ_AHEAD_BLOCKS, READ_AHEAD_SAMPLES, READ_AHEAD_SAMPLE_BYTES = 3, 1 << 18, 9 * 8
# B per output row of a ``Result`` held whole: ``rins.simulation.RESULT_ROW_BYTES``, the
# library's own check, repeated (a test holds them equal) so that estimating imports no
# numba
ROW_MEMORY = (10 + 44 + 6 + 20) * 8
# B per output row: /truth, /nav, /error and /truth/imu_errors (6), uncompressed
ROW_DISK = (44 + 6) * 8
IMU_SAMPLE_DISK = (4 * 3 + 1) * 8   # B per IMU sample: dtheta_true, dv_true, dtheta, dv, t
# rins allan holds one channel at a time: its increments, overwritten by its phase
# (float64), and their finite mask (1 byte): a bound of 1.5 float64 a sample
ALLAN_COPIES = 1.5
# B per output row of the filter: /truth, /nav, /error as a run's, /sigma, /estimate,
# /nees and their temporaries, held whole until written
FILTER_ROW_MEMORY = (44 + 30 + 20) * 8 * 3
PLOT_ROW_MEMORY = 44 * 8 * 4     # B per row read for a figure, with matplotlib's copies
JOURNAL_RUN_DISK = 4096          # B per run file of a sweep's journal (a summary row)
FIGURE_DISK = 2**20              # B: a report (PNG, PDF, SVG or HTML) at most
FILTER_BASE_MEMORY = 80 * 2**20  # B: scipy, filterpy, the filter's matrices
EXPORT_CELL_DISK = 25            # B per exported value: '%.17g' is at most 24 characters
EXPORT_BLOCK_MEMORY = 64 * 2**20  # B: a block of rows as floats, Python floats and text

#: seconds per unit on the reference machine (the 2-core machine of ``tools.estimates``)
SECONDS = {
    "start": 0.75,                # interpreter, imports, the kernels from the cache, exit
    "general_start": 0.44,        # the truth generator of a moving vehicle or stepped table
    "sweep_start": 0.94,          # the workers started, each loading the kernels
    "sweep_run": 0.16,            # a run's set-up, summary row and journal file
    "static_sample": 1.1e-7,      # increments, sensors, mechanization of a static base
    "general_sample": 2.5e-7,     # a moving vehicle or a stepped table: the generator too
    "imu_sample": 1.25e-7,        # one stored IMU sample (--imu), deflated
    "row": 3.1e-6,                # one output row: errors, HDF5, deflate
    "allan_start": 1.2,           # scipy.stats and allantools, the fit and its intervals
    "allan_sample": 9.4e-8,       # one sample of the stationary record, made and stored
    "allan_row": 7.8e-8,          # one sample of the 6 channels over the taus of a decade
    "allan_read": 1.0e-7,         # one sample of the 6 channels read from a dataset
    "filter_start": 1.56,         # scipy, filterpy, the error-state model
    "filter_sample": 1.25e-5,     # one IMU sample re-mechanized, covariance steps
    "filter_update": 6.25e-5,     # one scalar measurement update
    "mechanize_start": 0.62,      # the record read and the truth rebuilt
    "mechanize_sample": 1.9e-7,   # one recorded sample read and navigated
    "plot_row": 1.25e-5,          # one row read and drawn
    "plot": 1.25,                 # matplotlib's import and the figure's save
    "export_cell": 5.5e-7,        # one value read, scaled and written as '%.17g' text
}
#: the probe's seconds on the reference machine (``speed_factor``)
PROBE_REFERENCE_S = 0.004


@dataclass(frozen=True)
class Estimate:
    """What a command needs at most: memory [B] (the peak resident memory of each of its
    ``processes``), disk [B] written, files written, seconds of wall time on this
    machine (warm numba cache)."""
    memory: float
    disk: float = 0.0
    files: int = 1
    seconds: float = 0.0
    processes: int = 1

    @property
    def total_memory(self):
        """[B] of all its processes together."""
        return self.memory * self.processes

    def __str__(self):
        return (f"{format_bytes(self.total_memory)} of memory, {format_bytes(self.disk)} on "
                f"disk in {self.files} file(s), {format_seconds(self.seconds)}")


def speed_factor(_cache={}):
    """How much slower than the reference machine, quiet, this machine runs now (1: as
    fast; 2: half as fast), measured once per process: the fastest of five runs of a
    fixed mix of numpy and Python work (~4 ms on the reference machine) against the
    reference's, times ``load_factor`` for the other processes of the moment."""
    if "f" not in _cache:
        import numpy as np
        x = np.linspace(0.0, 1.0, 200_000)
        times = []
        for _ in range(6):
            t0 = time.perf_counter()
            s = 0.0
            for i in range(20_000):
                s += i * 0.5
            np.sin(x).sum()
            np.cumsum(x)
            times.append(time.perf_counter() - t0)
        _cache["f"] = min(times[1:]) / PROBE_REFERENCE_S * load_factor()
    return _cache["f"]


def load_factor():
    """How much slower than on a quiet machine a command runs now: sqrt((load + 1) /
    cores), at least 1, from the 1-minute load average (the probe's fastest run does not
    see the other processes; the measured slow-down at load 5 on 2 cores was 1.6-2.2x,
    which this gives as 1.7)."""
    import os
    try:
        load = os.getloadavg()[0]
    except OSError:                 # no load average on this platform
        return 1.0
    return max(1.0, ((load + 1.0) / (os.cpu_count() or 1)) ** 0.5)


def _seconds(**parts):
    """Seconds on this machine of ``SECONDS[name] * count`` summed, with the start."""
    return speed_factor() * (SECONDS["start"] + sum(SECONDS[k] * n for k, n in parts.items()))


def _general(sc):
    return sc.trajectory.moving or not sc.turntable.closed_form


def estimate(sc, store_imu=False, streaming=True):
    """(memory [B], disk [B]) a run of scenario ``sc`` needs at most; ``streaming``: the
    output goes to a file as it is made (``rins run``), else it is held whole."""
    e = estimate_run(sc, store_imu, streaming)
    return e.memory, e.disk


def estimate_run(sc, store_imu=False, streaming=True):
    """The ``Estimate`` of ``rins run`` (``streaming``) or of ``simulate`` held whole."""
    general = _general(sc)
    read_ahead = READ_AHEAD_BLOCKS * min(sc.n_steps + 1, READ_AHEAD_SAMPLES) * \
        READ_AHEAD_SAMPLE_BYTES
    memory = BASE_MEMORY + (read_ahead if general else 0) + (
        STREAM_MEMORY if streaming else sc.n_out * ROW_MEMORY)
    disk = FILE_DISK + sc.n_out * ROW_DISK + (
        (sc.n_steps + 1) * IMU_SAMPLE_DISK if store_imu else 0)
    sample = "general_sample" if general else "static_sample"
    seconds = _seconds(**{sample: sc.n_steps, "row": sc.n_out, "general_start": general,
                          "imu_sample": sc.n_steps if store_imu else 0})
    return Estimate(memory, disk if streaming else 0.0, 1 if streaming else 0, seconds)


def estimate_validate(sc):
    """``rins validate``: the run held whole, then the theory and the fits over its rows."""
    e = estimate_run(sc, streaming=False)
    return Estimate(e.memory + sc.n_out * 20 * 8 * 4, 0.0, 0, e.seconds)


def _decades(n):
    import math
    return max(1.0, math.log10(max(n, 4) / 4))


def estimate_allan(sc, duration):
    """``rins allan`` of a stationary record of ``duration`` [s]: its samples made (kept per
    channel in a temporary folder, 48 B a sample), then analysed one channel at a time
    over every tau (``rins.sensors.allan``)."""
    n = int(round(duration / sc.dt))
    memory = BASE_MEMORY + ALLAN_COPIES * (n + 1) * 8
    return Estimate(memory, 0.0, 0, _seconds(allan_start=1, allan_sample=n,
                                             allan_row=n * _decades(n)))


def estimate_allan_record(n, held=0, read=False):
    """``rins allan`` of a record of ``n`` samples: ``held`` bytes already in memory (the
    increments a record reader returns; 0 for a dataset, read per channel), ``read``:
    read from a dataset's /imu."""
    memory = BASE_MEMORY + held + ALLAN_COPIES * (n + 1) * 8
    return Estimate(memory, 0.0, 0, _seconds(allan_start=1, allan_row=n * _decades(n),
                                             allan_read=n if read else 0))


def estimate_filter(sc, updates_per_s):
    """``rins filter`` of a dataset of scenario ``sc`` fusing ``updates_per_s`` scalar
    updates a second."""
    memory = BASE_MEMORY + FILTER_BASE_MEMORY + sc.n_out * FILTER_ROW_MEMORY
    disk = FILE_DISK + sc.n_out * (ROW_DISK + 30 * 8)
    return Estimate(memory, disk, 1, _seconds(filter_start=1, filter_sample=sc.n_steps,
                                              row=sc.n_out,
                                              filter_update=updates_per_s * sc.duration))


def estimate_mechanize(sc):
    """``rins mechanize`` of a record of scenario ``sc``'s length, streamed to the file."""
    memory = BASE_MEMORY + RECORD_STREAM_MEMORY
    return Estimate(memory, FILE_DISK + sc.n_out * ROW_DISK, 1,
                    _seconds(mechanize_start=1, mechanize_sample=sc.n_steps, row=sc.n_out))


def estimate_export(cells, files):
    """``rins export`` of ``cells`` values into ``files`` CSV files, streamed in blocks."""
    return Estimate(BASE_MEMORY + EXPORT_BLOCK_MEMORY, cells * EXPORT_CELL_DISK, files,
                    _seconds(export_cell=cells))


def estimate_plot(rows):
    """``rins plot`` of a dataset of ``rows`` output rows."""
    return Estimate(BASE_MEMORY + rows * PLOT_ROW_MEMORY, FIGURE_DISK, 1,
                    speed_factor() * (SECONDS["start"] + SECONDS["plot"]
                                      + SECONDS["plot_row"] * rows))


def estimate_sweep(sc, runs, series, workers):
    """``rins sweep`` of ``runs`` runs of scenario ``sc`` (its sweep block) on ``workers``
    local processes: each worker holds one run whole, the journal a file a run."""
    run = estimate_run(sc, streaming=False)
    per_run_disk = JOURNAL_RUN_DISK + (sc.n_out * 20 * 8 if series else 0)
    disk = FILE_DISK + runs * per_run_disk * 2      # the journal, then SWEEP.h5
    start = speed_factor() * SECONDS["start"]
    seconds = speed_factor() * (SECONDS["start"] + SECONDS["sweep_start"]) + \
        (run.seconds - start + speed_factor() * SECONDS["sweep_run"]) * \
        -(-runs // max(workers, 1))
    return Estimate(run.memory, disk, runs + 3, seconds, processes=1 + workers)


def format_bytes(n):
    """'1.2 GiB' style text of a byte count."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} B"


def format_seconds(s):
    """'1.5 h' style text of a duration in seconds."""
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if s >= size:
            return f"{s / size:.3g} {unit}"
    return f"{s:.2g} s"


def parse_bytes(text, option):
    """Bytes of a size such as '4 GiB', '500 MB', '2e9' (bytes); ValueError naming the
    option otherwise."""
    import re
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*([KMGT]i?B|B)?\s*", text or "")
    if not m:
        raise ValueError(f"{option}: got {text!r}, expected a size such as '8 GiB' or '500 MB'")
    value = float(m.group(1))
    unit = m.group(2) or "B"
    scale = {"B": 1, "KB": 1e3, "MB": 1e6, "GB": 1e9, "TB": 1e12,
             "KiB": 2**10, "MiB": 2**20, "GiB": 2**30, "TiB": 2**40}[unit]
    return value * scale


# rins calibrate: the increments and attitude held whole, the Jacobians of one chunk; its
# time is the covariance step of each 0.1 s block, cubic in the states (a 1100 s run at
# 100 Hz with 45 states took 3.4 s, python -m tools.calibration_checks prints the 1 h ones)
CALIBRATE_SAMPLE_BYTES = 3 * 48 + 32            # dtheta, dv (read, copied), q_s_i
CALIBRATE_CHUNK_BYTES = 6 * 16384 * 3 * 8       # per parameter: Jg, Ja and their products
CALIBRATE_BLOCK_SECONDS = 0.1                   # rins.calibration.BLOCK_SECONDS
CALIBRATE_SECONDS_PER_STATE3 = 3e-9             # s per block per (state count)^3


def estimate_calibrate(sc, n_params, n_states):
    """``rins calibrate`` of a dataset of scenario ``sc`` estimating ``n_params``
    parameters with ``n_states`` filter states in all."""
    n = sc.n_steps + 1
    memory = BASE_MEMORY + n * CALIBRATE_SAMPLE_BYTES + n_params * CALIBRATE_CHUNK_BYTES
    blocks = sc.duration / CALIBRATE_BLOCK_SECONDS
    seconds = 1.0 + blocks * n_states ** 3 * CALIBRATE_SECONDS_PER_STATE3
    return Estimate(memory, 4096.0, 0, seconds)
