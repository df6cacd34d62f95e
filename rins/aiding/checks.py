"""What a filter may fuse: aiding streams read back from a file checked before use, and
the floor below which no measurement noise is taken.

A dataset's ``/aiding/<sensor>`` group (docs/dataset.md) is written by ``rins run``, but a
filter reads whatever file it is given: a stream whose times run backwards, repeat, fall
between IMU samples or are NaN would be fused at the wrong epochs without a word (a fix
fused a second late is metres off), a value of the wrong shape mis-indexed, a NaN fix
turned into a NaN estimate. ``check_streams`` refuses each of these with one line naming
the file, the stream and what was expected.

Noises: a 1-sigma noise of zero (or one that squares to zero, 1e-200 m) makes a filter's
innovation covariance singular where the state is known exactly (the held vertical
channel); ``MIN_NOISE`` is the named floor, far below any real sensor (a nanometre, a
nanometre per second) and far above what float64 squares to zero. ``rins.config.aiding``
refuses a scenario below it; ``check_streams`` a file's attributes below it.
"""
import numpy as np

from .models import NOISE_ATTRS, STREAM_META

#: the smallest 1-sigma measurement noise taken, per unit of NOISE_ATTRS: 1e-9 m, 1e-9 m/s
MIN_NOISE = {"m": 1e-9, "m/s": 1e-9}
#: the noise attributes of each sensor and the unit of their floor
NOISE_FLOOR_UNITS = {sensor: {k: u.split()[0] for k, u in attrs.items() if "noise" in k}
                     for sensor, attrs in NOISE_ATTRS.items()}


def noise_floor(sensor, attr):
    """The floor of noise attribute ``attr`` of ``sensor`` (``MIN_NOISE``)."""
    return MIN_NOISE[NOISE_FLOOR_UNITS[sensor][attr]]


def check_streams(streams, dt, duration, where):
    """Refuse (``rins.dataset.DatasetFormatError``, one line) aiding streams a filter cannot
    fuse as they are. streams: {sensor: ({name: array}, {attribute: value})} as read from
    ``/aiding/<sensor>``; dt [s] the IMU sample interval and duration [s] the run's, of
    the file's scenario; where: the file, for the message. Checked: at least one epoch;
    times finite, strictly increasing, within (0, duration] and on the IMU sample grid;
    every value of ``STREAM_META`` present, of shape (epochs,) or (epochs, 3), float and
    finite; every noise attribute finite and at least its floor."""
    from ..exceptions import DatasetFormatError

    def fail(path, expected, got):
        raise DatasetFormatError(f"'{where}': /aiding/{path}: expected {expected}, got {got}")

    for sensor, (data, attrs) in streams.items():
        t = np.asarray(data.get("t", np.empty(0)))
        if t.ndim != 1 or t.shape[0] == 0 or t.dtype.kind != "f":
            fail(f"{sensor}/t", "a non-empty float array of epoch times [s]",
                 f"shape {t.shape} of {t.dtype}")
        if not np.all(np.isfinite(t)):
            fail(f"{sensor}/t", "finite times", f"a non-finite time at row "
                 f"{int(np.argmax(~np.isfinite(t)))}")
        steps = np.diff(t)
        if steps.size and not np.all(steps > 0):
            row = int(np.argmax(~(steps > 0))) + 1
            fail(f"{sensor}/t", "strictly increasing times", f"{t[row]:.9g} s at row {row} "
                 f"after {t[row - 1]:.9g} s")
        if not (t[0] > 0 and t[-1] <= duration * (1 + 1e-12)):
            fail(f"{sensor}/t", f"times within (0, {duration:g}] s (the run)",
                 f"{t[0]:.9g} .. {t[-1]:.9g} s")
        k = t / dt
        off = np.abs(k - np.rint(k))
        if np.any(off > 1e-6):
            row = int(np.argmax(off > 1e-6))
            fail(f"{sensor}/t", f"epochs on the IMU sample grid ({dt:g} s)",
                 f"{t[row]:.9g} s at row {row}")
        for name in STREAM_META[sensor]:
            if name not in data:
                fail(f"{sensor}/{name}", "the stream's values", "nothing")
            v = np.asarray(data[name])
            width = 3 if name == "v_n" else None
            want = (t.shape[0],) if width is None else (t.shape[0], width)
            if v.shape != want or v.dtype.kind != "f":
                fail(f"{sensor}/{name}", f"float values of shape {want}",
                     f"shape {v.shape} of {v.dtype}")
            if not np.all(np.isfinite(v)):
                row = int(np.argmax(~np.isfinite(v).reshape(v.shape[0], -1).all(axis=1)))
                fail(f"{sensor}/{name}", "finite values", f"a non-finite value at t = "
                     f"{t[row]:.6g} s (row {row})")
        for attr in NOISE_FLOOR_UNITS[sensor]:
            value = np.asarray(attrs.get(attr, np.nan), dtype=float)
            floor = noise_floor(sensor, attr)
            if value.size not in (1, 3) or not np.all(np.isfinite(value)) or \
                    not np.all(value >= floor):
                fail(f"{sensor} attribute {attr}", f"a finite 1-sigma noise >= {floor:g} "
                     f"{NOISE_FLOOR_UNITS[sensor][attr]} (1 or 3 of them)",
                     np.array2string(value, precision=6) if value.size < 10 else
                     f"{value.size} values")
    return None
