"""What a run will need before it starts: memory and disk, from the scenario alone.

A run that cannot fit is refused with one line before any work (``rins run
--max-memory``, ``--max-disk`` raise the limits). The figures are upper bounds built
from what is stored per output row and per IMU sample (float64 throughout):

* memory: the process itself (Python, numpy, numba, h5py, the loaded kernels: about
  ``BASE_MEMORY``), the general generator's read-ahead blocks and the writer's blocks in
  flight (``STREAM_MEMORY``): the output streams to the file in blocks, so nothing grows
  with the run (60 h at 10 Hz output and 1000 h at 1 Hz peak at 240-244 MB,
  ``python -m tools.bench`` section 6). ``ROW_MEMORY`` is what a ``Result`` held whole
  (``simulate`` without a sink, from Python) costs per output row;
* disk: the output groups per row (``ROW_DISK``, uncompressed: an upper bound) and, with
  ``--imu``, four (n, 3) arrays and the time per IMU sample (``IMU_SAMPLE_DISK``).

``tools/bench.py`` measures the real peak of the 60 h paper run against these.
"""
BASE_MEMORY = 300 * 2**20        # B: interpreter, libraries, kernels, chunk buffers
STREAM_MEMORY = 100 * 2**20      # B: output blocks being post-processed and encoded
READ_AHEAD_MEMORY = 80 * 2**20   # B: three 2^18-sample blocks of 9 channels (general path)
# B per output row held in memory: the mechanization's rows (10), truth, nav and error
# series (15 + 15 + 14) and the post-processing's temporaries
ROW_MEMORY = (10 + 44 + 20) * 8
ROW_DISK = 44 * 8                # B per output row: /truth, /nav, /error, uncompressed
IMU_SAMPLE_DISK = (4 * 3 + 1) * 8   # B per IMU sample: dtheta_true, dv_true, dtheta, dv, t


def estimate(sc, store_imu=False, streaming=True):
    """(memory [B], disk [B]) a run of scenario ``sc`` needs at most; ``streaming``: the
    output goes to a file as it is made (``rins run``), else it is held whole."""
    general = sc.trajectory.moving or not sc.turntable.closed_form
    memory = BASE_MEMORY + (READ_AHEAD_MEMORY if general else 0) + (
        STREAM_MEMORY if streaming else sc.n_out * ROW_MEMORY)
    disk = sc.n_out * ROW_DISK + ((sc.n_steps + 1) * IMU_SAMPLE_DISK if store_imu else 0)
    return memory, disk


def format_bytes(n):
    """'1.2 GiB' style text of a byte count."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} B"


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
