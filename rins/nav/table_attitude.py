"""The table attitude of an imported record (``rins.mechanize``; docs/motion.md,
"Rotating-IMU records"): the angles a record's body attitude is reported through (its
own or the scheme's commanded ones), the record's samples served in order as they are
read, and the check of the angles' steps against the table's maximum rate."""
import math
from pathlib import Path

import numpy as np

from ..exceptions import ScenarioError
from ..io.imu_record import KEY
from ..rotations import quat_multiply


class RecordTable:
    """The turntable of a record: the attitude C_s^b it reports the body through, from the
    record's angles (source 'record') or the scheme's commanded ones ('commanded').
    tt: the scenario's ``Turntable`` (its axes); inner: the inner angle is used (a
    two-axis record or table). ``at(k)``: the angles (N, 2) [rad] of samples k; a
    record's are those of the output samples, kept as the samples are read (``keep``)."""

    def __init__(self, tt, source, dt, every, n_out, inner):
        self.tt, self.source, self.dt, self.every = tt, source, dt, every
        self.inner = inner
        self.kept = np.zeros((n_out, 2)) if source == "record" else None

    def keep(self, k, ang):
        """Samples k .. k + len(ang) - 1 read: keep the angles of the output samples."""
        if self.kept is None or ang is None:
            return
        e = self.every
        first = -(-k // e) * e
        rows = np.arange(first, k + ang.shape[0], e)
        self.kept[rows // e] = ang[rows - k]

    def at(self, k):
        if self.kept is not None:
            return self.kept[k // self.every]
        a, b = self.tt.angles(k * self.dt)
        return np.column_stack([a, b])

    def q_s_b(self, ang):
        tt = self.tt
        q = tt._q_axis(tt.outer_axis, ang[:, 0])
        if not self.inner:
            return q
        return quat_multiply(q, tt._q_axis(tt.inner_axis, ang[:, 1]))


class SequentialSamples:
    """The record's samples served in order (``take(c)``: the next c samples), whatever
    the blocks it is read in; the table angles handed to ``table.keep`` as they pass."""

    def __init__(self, rec, table):
        self.it, self.table = rec.blocks(), table
        self.parts, self.have, self.k = [], 0, 0

    def take(self, c):
        while self.have < c:
            blk = next(self.it)
            self.parts.append(blk)
            self.have += blk[0].shape[0]
        out = []
        for j in range(3):
            if self.parts[0][j] is None:
                out.append(None)
                continue
            a = np.concatenate([p[j] for p in self.parts]) if len(self.parts) > 1 \
                else self.parts[0][j]
            out.append(a)
        th, dv, ang = (None if a is None else a[:c] for a in out)
        rest = tuple(None if a is None else a[c:] for a in out)
        self.have -= c
        self.parts = [rest] if self.have else []
        if self.table is not None:
            self.table.keep(self.k, ang)
        self.k += c
        return np.ascontiguousarray(th), np.ascontiguousarray(dv), ang



def peak_rate(tt):
    """The fastest rate [rad/s] of a ``Turntable``'s scheme (0 for none)."""
    sch = tt.scheme
    if sch.is_continuous:
        return abs(sch.moves[0]["rate"])
    return max((abs(m.get("rate", 0.0)) for m in sch.moves), default=0.0)


def check_table_steps(path, angles, dt, max_rate, noise, names=("outer", "inner")):
    """A record's table angles step at most max_rate dt (+ 6 sqrt(2) sigma of the
    encoders' noise) between samples, modulo a turn (ScenarioError, one line)."""
    step = np.abs(np.angle(np.exp(1j * np.diff(angles, axis=0))))
    limit = max_rate * dt + 6.0 * math.sqrt(2.0) * np.asarray(noise)
    over = np.argwhere(step > limit + 1e-12)
    if over.size:
        i, j = over[0]
        raise ScenarioError(KEY, str(path), f"table angles that step at most max_rate dt = "
                            f"{math.degrees(limit[j]):.6g} deg a sample (max_rate "
                            f"{math.degrees(max_rate):.6g} deg/s); column '{names[j]}' steps "
                            f"{math.degrees(step[i, j]):.6g} deg from sample {i} to {i + 1} "
                            f"(in '{Path(path).name}')")
