"""The turntable: a rotation scheme (``rins.truth.schemes``) on a two-axis gimbal, with the
hardware's errors (encoders, axis non-orthogonality, lever arm).

C_s_b(t) = R(outer, alpha(t)) R(inner, beta(t)) (docs/conventions.md: for a single axis
about z, C_s^b = Rz(alpha); a positive rate turns the IMU counter-clockwise seen from
above, as in Eq. (11), and s = b when the angles are zero). ``from_config`` builds one
from the SI dict of a scenario's turntable block; ``kernel_tables`` lays its gimbal
motion out for the numba kernels of ``rins.core.gimbal``."""
from __future__ import annotations

import math
from numbers import Real

import numpy as np

from ..core.gimbal import (MT_CAX, MT_CRATE, MT_INNER, MT_NETA, MT_NETB, MT_P, MT_SIZE, MT_STA,
                           MT_STB, PR_COLS)
from ..rotations import quat_multiply
from .schemes import INDEXING_PRESETS, PRESET_AXES, PRESETS, Scheme, _number, _unit_axis, preset, rotation_about


def table_rates_s(u_out, u_in, beta, ad, bd, add=None, bdd=None):
    """(omega, omegadot) (N, 3) of s relative to b in s coordinates [rad/s, rad/s^2] of a
    gimbal with outer axis u_out and inner axis u_in (3,) at inner angle beta (N,) [rad],
    gimbal rates ad, bd (N,) [rad/s] and accelerations add, bdd (N,) [rad/s^2] (omegadot
    None without them): omega = ad R(u_in, beta)^T u_out + bd u_in and
    omegadot = add R^T u_out - ad bd u_in x (R^T u_out) + bdd u_in."""
    v = np.swapaxes(rotation_about(u_in, beta), -1, -2) @ u_out
    w = ad[..., None] * v + bd[..., None] * u_in
    if add is None:
        return w, None
    wd = add[..., None] * v - (ad * bd)[..., None] * np.cross(u_in, v) + bdd[..., None] * u_in
    return w, wd


def _pair(v, field):
    if isinstance(v, Real) and not isinstance(v, bool):
        v = (v, v)
    try:
        arr = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: got {v!r}, expected [outer, inner] in rad") from None
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{field}: got {v!r}, expected two finite values [outer, inner] (rad)")
    return arr


class Turntable:
    """The turntable hardware: a :class:`Scheme` on a two-axis gimbal, with errors.

    Parameters (SI):

    * ``scheme``: a Scheme (or a preset name);
    * ``outer_axis``: outer axis in b ('x', 'y', 'z', '-z', ... or a 3-vector; default 'z');
    * ``inner_axis``: nominal inner axis in the outer gimbal (default 'x');
    * ``encoder_bias`` (outer, inner) [rad]: constant encoder offsets;
    * ``encoder_noise`` (outer, inner) [rad]: standard deviation of white encoder
      noise, independent per sample (``encoder_readings``: one reading per IMU sample);
    * ``axis_misalignment`` (m1, m2) [rad]: tilt of the true inner axis from its
      nominal direction u_in: u_true = normalise(u_in + m1 e1 + m2 e2) with
      e1 = unit(u_out x u_in), e2 = u_in x e1. For z/x axes e1 = y, e2 = z:
      m2 tilts the inner axis towards the outer axis (the axes' angle is then
      90 deg - m2, the non-orthogonality), m1 turns it about the outer axis.
      To first order this is the rotation rho = m1 e2 - m2 e1 of the inner axis;
    * ``lever_arm`` [m]: IMU position relative to the rotation centre (the
      intersection of the axes), in the s frame;
    * ``seed`` / ``rng``: source of encoder noise (a numpy Generator is made
      from ``seed`` when ``rng`` is not given); successive calls draw new samples.

    True motion: C_s_b = R(u_out, alpha) R(u_true, beta), alpha, beta from the scheme.
    """

    def __init__(self, scheme, outer_axis="z", inner_axis="x", encoder_bias=(0.0, 0.0),
                 encoder_noise=(0.0, 0.0), axis_misalignment=(0.0, 0.0),
                 lever_arm=(0.0, 0.0, 0.0), seed=None, rng=None):
        if isinstance(scheme, str):
            scheme = preset(scheme)
        if not isinstance(scheme, Scheme):
            raise ValueError(f"scheme: got {scheme!r}, expected a Scheme or a preset name")
        self.scheme = scheme
        self.outer_axis = _unit_axis(outer_axis, "outer_axis")
        self.inner_axis = _unit_axis(inner_axis, "inner_axis")
        self.encoder_bias = _pair(encoder_bias, "encoder_bias")
        self.encoder_noise = _pair(encoder_noise, "encoder_noise")
        if np.any(self.encoder_noise < 0.0):
            raise ValueError(f"encoder_noise: got {encoder_noise!r}, expected values >= 0")
        self.axis_misalignment = _pair(axis_misalignment, "axis_misalignment")
        try:
            la = np.asarray(lever_arm, dtype=float)
        except (TypeError, ValueError):
            la = None
        if la is None or la.shape != (3,) or not np.all(np.isfinite(la)):
            raise ValueError(f"lever_arm: got {lever_arm!r}, expected three finite values [m]")
        self.lever_arm = la
        cross = np.cross(self.outer_axis, self.inner_axis)
        needs_inner = scheme.moves_inner or np.any(self.axis_misalignment != 0.0)
        if np.linalg.norm(cross) < 1e-9:
            if needs_inner:
                raise ValueError("inner_axis: parallel to outer_axis, but the scheme or the "
                                 "axis_misalignment uses the inner axis")
            self.inner_axis_true = self.inner_axis.copy()
        else:
            e1 = cross / np.linalg.norm(cross)
            e2 = np.cross(self.inner_axis, e1)
            m1, m2 = self.axis_misalignment
            if m1 == 0.0 and m2 == 0.0:
                self.inner_axis_true = self.inner_axis.copy()
            else:
                u = self.inner_axis + m1 * e1 + m2 * e2
                self.inner_axis_true = u / np.linalg.norm(u)
            self._e = (e1, e2)
        self.rng = rng if rng is not None else np.random.default_rng(seed)

    def __repr__(self):
        return (f"Turntable({self.scheme!r}, outer_axis={self.outer_axis.tolist()}, "
                f"inner_axis={self.inner_axis.tolist()})")

    # ------------------------------------------------------------ true motion
    def angles(self, t):
        """True gimbal angles (alpha, beta) [rad] (those of the scheme)."""
        return self.scheme.angles(t)

    def _C(self, alpha, beta, inner):
        A = rotation_about(self.outer_axis, alpha)
        if not self.scheme.moves_inner:        # beta == 0: R(inner, 0) = I
            return A
        return A @ rotation_about(inner, beta)

    def C_s_b(self, t):
        """TRUE DCM from s to b (N, 3, 3) at times t [s], with the tilted inner axis."""
        a, b = self.scheme.angles(t)
        return self._C(a, b, self.inner_axis_true)

    @staticmethod
    def _q_axis(u, angle):
        h = 0.5 * np.asarray(angle, dtype=float)
        return np.concatenate([np.cos(h)[..., None], np.sin(h)[..., None] * u], -1)

    def q_s_b(self, t):
        """TRUE quaternion of C_s_b (..., 4), scalar first (rotations.py convention).

        For a single-axis scheme about +z it equals ``rotations.quat_z(alpha)`` exactly.
        """
        a, b = self.scheme.angles(t)
        q = self._q_axis(self.outer_axis, a)
        if not self.scheme.moves_inner:
            return q
        return quat_multiply(q, self._q_axis(self.inner_axis_true, b))

    def q_s_b_measured(self, t, rng=None):
        """Quaternion of :meth:`C_s_b_measured` (nominal axes, encoder angles)."""
        return self.q_s_b_nominal(*self.measured_angles(t, rng))

    def q_s_b_nominal(self, alpha, beta):
        """Quaternion (..., 4) of C_s_b = R(u_out, alpha) R(u_in, beta) on the nominal axes:
        the turntable attitude the navigation computer forms from angles it reads (the
        encoders', or a record's) [rad]."""
        q = self._q_axis(self.outer_axis, alpha)
        if not self.scheme.moves_inner and self.encoder_bias[1] == 0.0 and \
                self.encoder_noise[1] == 0.0:
            return q
        return quat_multiply(q, self._q_axis(self.inner_axis, beta))

    def encoder_readings(self, t, k, seed):
        """Encoder readings (N, 2) [rad] (outer, inner) at IMU samples k (N,) ending at
        times t (N,) [s]: the scheme's angles at t + encoder_bias + white noise. The
        encoders are read at every IMU sample; the noise of sample k depends only on (seed,
        k) (a counter-based generator, ``_sample_normals``), so a run's output rows and its stored ``/imu/turntable_angles`` carry the same
        reading of a sample whatever order they are drawn in."""
        a, b = self.scheme.angles(np.asarray(t, dtype=float))
        out = np.column_stack([a + self.encoder_bias[0], b + self.encoder_bias[1]])
        if np.any(self.encoder_noise > 0.0):
            out += self.encoder_noise * _sample_normals(np.asarray(k, dtype=np.int64), seed)
        return out

    def omega_bs_s(self, t):
        """True angular rate of s relative to b, in s coordinates (N, 3) [rad/s].

        omega = alpha_dot R(u_in, beta)^T u_out + beta_dot u_in  (u_in the true inner axis).
        """
        a, b = self.scheme.angles(t)
        ad, bd = self.scheme.rates(t)
        return table_rates_s(self.outer_axis, self.inner_axis_true, b, ad, bd)[0]

    def omegadot_bs_s(self, t):
        """Time derivative of the s coordinates of omega_bs_s (N, 3) [rad/s^2].

        d/dt = alpha_ddot R^T u_out - alpha_dot beta_dot u_in x (R^T u_out) + beta_ddot u_in,
        R = R(u_in, beta). (Equal to the derivative in b resolved in s, since
        d/dt (C omega) = C (omega_dot + omega x omega).)
        """
        a, b = self.scheme.angles(t)
        ad, bd = self.scheme.rates(t)
        add, bdd = self.scheme.accels(t)
        return table_rates_s(self.outer_axis, self.inner_axis_true, b, ad, bd, add, bdd)[1]

    def lever_arm_accel_s(self, t):
        """Acceleration of the IMU point relative to the rotation centre, in s (N, 3) [m/s^2].

        omegadot x r + omega x (omega x r) with omega = omega_bs_s, r = lever_arm (s frame):
        the term the accelerometers add to the specific force at the rotation centre.
        Assumes a non-rotating body (b inertial); on a rotating body the total
        rate omega_is and its derivative replace omega_bs (cross terms appear).
        """
        t = np.asarray(t, dtype=float)
        r = self.lever_arm
        if not np.any(r):
            return np.zeros(t.shape + (3,))
        w = self.omega_bs_s(t)
        wd = self.omegadot_bs_s(t)
        return np.cross(wd, r) + np.cross(w, np.cross(w, r))

    # --------------------------------------------------------------- encoders
    def measured_angles(self, t, rng=None):
        """Encoder readings (alpha_m, beta_m) [rad] = true + encoder_bias + white noise.

        One independent noise sample per element of t and axis, drawn from ``rng``
        (default: the mechanism's own Generator); no draw when the noise is zero.
        """
        a, b = self.scheme.angles(t)
        out = [a + self.encoder_bias[0], b + self.encoder_bias[1]]
        g = self.rng if rng is None else rng
        for k in (0, 1):
            if self.encoder_noise[k] > 0.0:
                out[k] = out[k] + self.encoder_noise[k] * g.standard_normal(np.shape(a))
        return out[0], out[1]

    def C_s_b_measured(self, t, rng=None):
        """C_s_b from the nominal axes and the measured angles (N, 3, 3).

        What the navigation computer uses to recover the body attitude from the
        IMU attitude: C_b_n(computed) = C_s_n(computed) @ C_s_b_measured^T.
        """
        a, b = self.measured_angles(t, rng)
        A = rotation_about(self.outer_axis, a)
        if not self.scheme.moves_inner and self.encoder_bias[1] == 0.0 and \
                self.encoder_noise[1] == 0.0:
            return A
        return A @ rotation_about(self.inner_axis, b)


# SplitMix64 (Steele, Lea and Flood 2014; Java's SplittableRandom): its finaliser over a
# counter is a counter-based generator, so the noise of any sample is drawn directly,
# vectorised, without the draws of the samples before it (numpy's generators are streams)
_MIX1, _MIX2 = np.uint64(0xBF58476D1CE4E5B9), np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def _mix(x):
    x = (x ^ (x >> np.uint64(30))) * _MIX1
    x = (x ^ (x >> np.uint64(27))) * _MIX2
    return x ^ (x >> np.uint64(31))


def _sample_normals(k, seed):
    """Standard normals (N, 2) of samples k (N,), independent between samples and axes, a
    function of (seed, k) alone: two SplitMix64 uniforms of the counter 2 k, 2 k + 1 in
    the stream of the seed, turned into two normals by Box and Muller's transform."""
    with np.errstate(over="ignore"):
        key = _mix(np.array([int(seed) % 2**64], dtype=np.uint64) * _GOLDEN + np.uint64(3))
        c = np.asarray(k, dtype=np.int64).astype(np.uint64) * np.uint64(2)
        u1 = (_mix(key + (c + np.uint64(1)) * _GOLDEN) >> np.uint64(11)) * 2.0 ** -53
        u2 = (_mix(key + (c + np.uint64(2)) * _GOLDEN) >> np.uint64(11)) * 2.0 ** -53
    r = np.sqrt(-2.0 * np.log1p(-u1))          # 1 - u1 in (0, 1]: log finite
    return np.column_stack([r * np.cos(2.0 * np.pi * u2), r * np.sin(2.0 * np.pi * u2)])


_CONFIG_KEYS = {"scheme", "rate", "accel", "dwell", "angle", "start_angle", "axis",
                "outer_axis", "inner_axis", "encoder_bias", "encoder_noise",
                "axis_misalignment", "lever_arm", "moves", "seed"}


_PRESET_KEYS = {"none": {"start_angle"}, "continuous": {"rate", "start_angle"},
                **{name: {"rate", "accel", "dwell", "start_angle"} for name in INDEXING_PRESETS},
                "reversing": {"rate", "accel", "dwell", "angle", "start_angle"},
                "moves": {"start_angle"}}


def from_config(d):
    """Turntable from a plain dict (SI values), e.g. the scenario's ``turntable`` block.

    Keys: scheme (a preset name or 'moves'; default 'none'), rate [rad/s],
    accel [rad/s^2], dwell [s], angle [rad] (reversing), start_angle [rad],
    outer_axis / axis (alias; 'x', 'y', 'z' or a 3-vector), inner_axis,
    encoder_bias, encoder_noise, axis_misalignment ([outer, inner] rad),
    lever_arm [m] (s frame), moves (list of move dicts, with scheme 'moves'), seed.
    Raises ValueError naming the offending field.
    """
    if not isinstance(d, dict):
        raise ValueError(f"turntable: got {d!r}, expected a mapping")
    unknown = set(d) - _CONFIG_KEYS
    if unknown:
        raise ValueError(f"turntable: unknown keys {sorted(unknown)}")
    name = d.get("scheme", "moves" if "moves" in d else "none")
    if name not in _PRESET_KEYS:
        raise ValueError(f"scheme: got {name!r}, expected one of {sorted(PRESETS)} or 'moves'")
    # parameters that exist but do not apply to the chosen scheme are ignored, so that a
    # scenario override such as scheme=none works on a block that also sets a rate
    if "moves" in d and name != "moves":
        raise ValueError(f"moves: given with scheme {name!r}; use scheme 'moves' for a "
                         "custom sequence")
    params = {k: d[k] for k in ("rate", "accel", "dwell", "angle", "start_angle")
              if k in d and k in _PRESET_KEYS[name]}
    if name == "moves":
        moves = d.get("moves")
        if not isinstance(moves, (list, tuple)) or not moves:
            raise ValueError(f"moves: got {moves!r}, expected a non-empty list of moves")
        start = _number(params, "start_angle", "turntable") if "start_angle" in params else 0.0
        scheme = Scheme(moves, (start, 0.0), "moves")
    else:
        scheme = preset(name, **params)
    outer = d.get("outer_axis", d.get("axis", "z"))
    if "axis" in d and "outer_axis" in d and \
            not np.allclose(_unit_axis(d["axis"], "axis"),
                            _unit_axis(d["outer_axis"], "outer_axis")):
        raise ValueError(f"axis: {d['axis']!r} disagrees with outer_axis {d['outer_axis']!r}")
    if name in PRESET_AXES:
        # the preset's moves are turns about the IMU's own axes on these gimbal axes only
        want = PRESET_AXES[name]
        got = (outer, d.get("inner_axis", "x"))
        if not all(np.allclose(_unit_axis(g, f), _unit_axis(w, f)) for g, w, f in
                   zip(got, want, ("axis", "inner_axis"))):
            raise ValueError(f"turntable.axis, turntable.inner_axis: got {got[0]!r}, {got[1]!r} "
                             f"for scheme {name}, expected axis {want[0]!r} and inner_axis "
                             f"{want[1]!r} (its turns about the IMU's x, y and z)")
    seed = d.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        raise ValueError(f"seed: got {seed!r}, expected an integer")
    return Turntable(scheme, outer_axis=outer, inner_axis=d.get("inner_axis", "x"),
                     encoder_bias=d.get("encoder_bias", (0.0, 0.0)),
                     encoder_noise=d.get("encoder_noise", (0.0, 0.0)),
                     axis_misalignment=d.get("axis_misalignment", (0.0, 0.0)),
                     lever_arm=d.get("lever_arm", (0.0, 0.0, 0.0)), seed=seed)


def kernel_tables(mech):
    """(prof (n, PR_COLS), meta (MT_SIZE,), axes (3, 3) = [u_out, u_in_true, lever_arm])
    of a ``Turntable``, SI units, for the kernels of ``rins.core.gimbal``."""
    sch = mech.scheme
    meta = np.zeros(MT_SIZE)
    meta[MT_STA], meta[MT_STB] = sch.start
    meta[MT_NETA], meta[MT_NETB] = sch.net_angles
    meta[MT_CAX] = -1.0
    meta[MT_INNER] = 1.0 if sch.moves_inner else 0.0
    prof = np.zeros((0, PR_COLS))
    if sch.is_continuous:
        mv = sch.moves[0]
        meta[MT_CAX] = 0.0 if mv["axis"] == "outer" else 1.0
        meta[MT_CRATE] = mv["rate"]
        meta[MT_P] = math.inf
    elif sch.profile is None:
        meta[MT_P] = math.inf
    else:
        s = sch.profile
        prof = np.column_stack([s["t0"], s["dur"], s["kind"], s["axis"], s["A"], s["w"],
                                s["ta"], s["tp"], s["a0"][:, 0], s["a0"][:, 1]]).astype(float)
        meta[MT_P] = sch.period
    axes = np.vstack([mech.outer_axis, mech.inner_axis_true, mech.lever_arm]).astype(float)
    return np.ascontiguousarray(prof), meta, axes
