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
from ..truth.turntable import table_rates_s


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

    def lever_dv(self, k, c, ang, before, after):
        """The lever-arm term (c, 3) [m/s] of samples k .. k + c - 1, integrated over each
        sample: the commanded motion's (the scheme's angles, rates and accelerations,
        Simpson's rule over the sample), or from the record's angles (before: those of up
        to two samples before k, after: of the sample after, or None) by central
        differences at the sample ends and the trapezoid between them; the first and last
        samples' missing neighbours extrapolated linearly."""
        dt, tt = self.dt, self.tt
        if self.kept is None:
            t1 = (k + np.arange(c)) * dt
            out = np.zeros((c, 3))
            for wgt, t in ((1.0, t1 - dt), (4.0, t1 - 0.5 * dt), (1.0, t1)):
                a, b = tt.scheme.angles(t)
                ad, bd = tt.scheme.rates(t)
                add, bdd = tt.scheme.accels(t)
                out += wgt * lever_arm_accel(tt, np.column_stack([a, b]),
                                             np.column_stack([ad, bd]),
                                             np.column_stack([add, bdd]), self.inner)
            return out * (dt / 6.0)
        A = np.vstack([x for x in (before, ang, after) if x is not None])
        nb = 0 if before is None else before.shape[0]
        if A.shape[0] < 2:
            return np.zeros((c, 3))
        while nb < 2:
            A = np.vstack([2.0 * A[0] - A[1], A])
            nb += 1
        if after is None:
            A = np.vstack([A, 2.0 * A[-1] - A[-2]])
        # rows: samples k - 2 .. k + c; steps wrapped to a turn (encoders that wrap)
        d = np.angle(np.exp(1j * np.diff(A, axis=0)))
        rate = (d[1:] + d[:-1]) / (2.0 * dt)            # samples k - 1 .. k + c - 1
        acc = (d[1:] - d[:-1]) / dt ** 2
        a = lever_arm_accel(tt, A[1:-1], rate, acc, self.inner)
        return 0.5 * (a[1:] + a[:-1]) * dt

    def q_s_b(self, ang):
        """C_s^b (N, 4) on the nominal axes from angles (N, 2) [rad], the inner one only
        when used (``Turntable.q_s_b_nominal``)."""
        q = self.tt._q_axis(self.tt.outer_axis, ang[:, 0])
        return quat_multiply(q, self.tt._q_axis(self.tt.inner_axis, ang[:, 1])) \
            if self.inner else q


class SequentialSamples:
    """The record's samples served in order (``take(c)``: the next c samples), whatever
    the blocks it is read in; the table angles handed to ``table.keep`` as they pass.
    lever: the table's lever-arm term is removed from each sample's dv
    (``RecordTable.lever_dv``; one sample is read ahead for it)."""

    def __init__(self, rec, table, lever=False):
        self.it, self.table, self.lever = rec.blocks(), table, lever
        self.parts, self.have, self.k = [], 0, 0
        self.done = False
        self.before = None          # the angles of the two samples before the next

    def take(self, c):
        while self.have < c + 1 and not self.done:
            try:
                blk = next(self.it)
            except StopIteration:
                self.done = True
                break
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
        if self.lever:
            after = rest[2][:1] if self.have and rest[2] is not None else None
            dv = dv - self.table.lever_dv(self.k, c, ang, self.before, after)
            if ang is not None:
                self.before = ang[-2:] if self.before is None else \
                    np.vstack([self.before, ang])[-2:]
        if self.table is not None:
            self.table.keep(self.k, ang)
        self.k += c
        return np.ascontiguousarray(th), np.ascontiguousarray(dv), ang


def lever_arm_accel(tt, ang, rate, accel, inner):
    """The acceleration (N, 3) [m/s^2] of the IMU point relative to the rotation centre, in
    s, that the navigation computer knows: omegadot x r + omega x (omega x r) on the
    nominal axes of the ``Turntable`` tt, from table angles, rates and accelerations (N,
    2) [rad, rad/s, rad/s^2] (outer, inner; the inner ones used when ``inner``); r its
    lever_arm (s frame). omega = alpha_dot R(u_in, beta)^T u_out + beta_dot u_in, its rate
    as ``Turntable.omegadot_bs_s``."""
    n = ang.shape[0]
    zero = np.zeros(n)
    w, wd = table_rates_s(tt.outer_axis, tt.inner_axis, ang[:, 1] if inner else zero,
                          rate[:, 0], rate[:, 1] if inner else zero,
                          accel[:, 0], accel[:, 1] if inner else zero)
    r = tt.lever_arm
    return np.cross(wd, r) + np.cross(w, np.cross(w, r))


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
