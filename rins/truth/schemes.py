"""Turntable rotation schemes as data: the gimbal angles of a scheme as functions of time.

Model (see ``docs/schemes.md``)
-------------------------------
A two-axis gimbal carries the IMU. The *outer* axis is fixed in the body frame b
along the unit vector ``outer_axis`` (b coordinates, default z); the *inner* axis
is fixed in the outer gimbal along ``inner_axis`` (default x); the IMU (frame s)
sits on the inner gimbal. With gimbal angles alpha (outer) and beta (inner) [rad]

    C_s_b(t) = R(outer_axis, alpha(t)) @ R(inner_axis, beta(t))

where ``R(u, a)`` is the right-handed *active* rotation by ``a`` about the unit
vector ``u`` (for u = z it is exactly ``rotations.Rz``, so a single-axis scheme
about z reproduces the project's ``C_s^b = Rz(alpha)``; s = b at alpha = beta = 0).
A positive angle turns counter-clockwise seen from the tip of the axis.

Schemes
-------
A :class:`Scheme` is a sequence of *moves* repeated with its period:

* rotation ``{'axis': 'outer'|'inner', 'angle': A [rad], 'rate': w [rad/s],
  'accel': a [rad/s^2]}`` (the sign of ``angle`` gives the direction; ``rate``
  and ``accel`` are positive magnitudes);
* dwell ``{'dwell': T [s]}``;
* continuous rotation ``{'axis': ..., 'rate': w [rad/s, signed], 'continuous': True}``,
  the special infinite move (it must be the only move): constant rate for all t,
  already spinning before t = 0.

Each finite rotation follows a smooth rate profile: a quintic "smootherstep" ramp
rate(t) = w S(t/ta), S(x) = 10x^3 - 15x^4 + 6x^5 (C2: rate, acceleration and
jerk-free joins, peak acceleration 1.875 w/ta, hence ta = 1.875 w/a), a plateau at
w, and the mirror-image ramp down. The two ramps cover w*ta of angle; a move
shorter than that lowers its peak rate to w' = sqrt(a |A| / 1.875) (ta = 1.875 w'/a,
no plateau) so that it still covers |A| exactly with peak acceleration a.
Angles, rates and accelerations are closed-form polynomials, vectorised over t.
The pattern is periodic for all t (negative t included): alpha(t + P) =
alpha(t) + net_alpha, where net_alpha is the sum of the period's outer rotations
(zero for all presets).

Turntable errors
----------------
``rins.truth.turntable.Turntable`` adds the hardware: encoder bias and white noise (the table
realises the scheme's angles exactly; the encoders read true + bias + noise),
the tilt of the inner axis from its nominal direction (axis non-orthogonality)
and the lever arm of the IMU from the rotation centre.

Units are SI throughout: s, rad, rad/s, rad/s^2, m, m/s^2.

One module of about 550 lines: the move model and every preset's sequence are read
together (each preset is checked against the profile code above it).
"""


from __future__ import annotations

import math
from numbers import Real

import numpy as np

from ..rotations import Rx, Ry, Rz, skew


RAMP_PEAK = 1.875                       # max of S'(x) = 30 x^2 (1 - x)^2, at x = 1/2

DEFAULT_RATE = math.radians(10.0)       # rad/s, indexing rate of the presets (10 deg/s)

DEFAULT_ACCEL = math.radians(10.0)      # rad/s^2 (10 deg/s^2)

DEFAULT_DWELL = 10.0                    # s, dwell of the indexing presets

_AXIS_INDEX = {"outer": 0, "inner": 1}

_AXIS_NAME = ("outer", "inner")


def _unit_axis(spec, field="axis"):
    """Unit 3-vector from 'x', 'y', 'z', '-x', ... or a 3-sequence (normalised)."""
    if isinstance(spec, str):
        s = spec.strip().lower()
        sign = -1.0 if s.startswith("-") else 1.0
        s = s.lstrip("+-")
        if s not in ("x", "y", "z"):
            raise ValueError(f"{field}: got {spec!r}, expected 'x', 'y', 'z' (optionally "
                             "signed) or a 3-vector")
        v = np.zeros(3)
        v["xyz".index(s)] = sign
        return v
    try:
        v = np.asarray(spec, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: got {spec!r}, expected 'x', 'y', 'z' or a 3-vector") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) == 0.0:
        raise ValueError(f"{field}: got {spec!r}, expected a finite nonzero 3-vector")
    return v / np.linalg.norm(v)


def rotation_about(axis, angle):
    """Active rotation matrices R(axis, angle) (..., 3, 3); axis unit 3-vector, angle [rad].

    For the coordinate axes +x, +y, +z this is exactly ``rotations.Rx/Ry/Rz``
    (no rounding from the Rodrigues formula); otherwise
    R = cos(a) I + sin(a) [u x] + (1 - cos(a)) u u^T.
    """
    u = np.asarray(axis, dtype=float)
    a = np.asarray(angle, dtype=float)
    for k, R in enumerate((Rx, Ry, Rz)):
        e = np.zeros(3)
        e[k] = 1.0
        if np.array_equal(u, e):
            return R(a)
    c = np.cos(a)[..., None, None]
    s = np.sin(a)[..., None, None]
    return c * np.eye(3) + s * skew(u) + (1.0 - c) * np.outer(u, u)


# the smootherstep of rins.core.smootherstep over arrays, for the angles stored as truth;
# the kernels' scalar version groups the products differently (x^4 as (x x)(x x) there,
# x ** 4 here), and these keep the stored angles bit-identical to earlier versions
def _S(x):
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def _I(x):          # integral of S from 0 to x
    return x ** 4 * (2.5 + x * (-3.0 + x))


def _dS(x):         # S'(x)
    return 30.0 * x * x * (1.0 - x) ** 2


def _profile(A, rate, accel):
    """(signed peak rate w [rad/s], ramp time ta [s], plateau tp [s]) covering angle A [rad]."""
    aA = abs(A)
    ta = RAMP_PEAK * rate / accel
    if aA >= rate * ta:
        w, tp = rate, (aA - rate * ta) / rate
    else:
        w = math.sqrt(accel * aA / RAMP_PEAK)
        ta, tp = RAMP_PEAK * w / accel, 0.0
    return math.copysign(w, A), ta, tp


def _number(d, key, where, positive=False, nonzero=False, nonneg=False):
    if key not in d:
        raise ValueError(f"{where}: missing '{key}'")
    v = d[key]
    if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(float(v)):
        raise ValueError(f"{where}.{key}: got {v!r}, expected a finite number (SI units)")
    v = float(v)
    if positive and not v > 0.0:
        raise ValueError(f"{where}.{key}: got {v!r}, expected a positive number")
    if nonzero and v == 0.0:
        raise ValueError(f"{where}.{key}: got {v!r}, expected a nonzero number")
    if nonneg and v < 0.0:
        raise ValueError(f"{where}.{key}: got {v!r}, expected a number >= 0")
    return v


def _normalise_move(m, i):
    where = f"moves[{i}]"
    if not isinstance(m, dict):
        raise ValueError(f"{where}: got {m!r}, expected a dict (rotation, dwell or continuous)")
    if "dwell" in m:
        extra = set(m) - {"dwell"}
        if extra:
            raise ValueError(f"{where}: a dwell takes only 'dwell', got also {sorted(extra)}")
        return {"dwell": _number(m, "dwell", where, nonneg=True)}
    axis = m.get("axis")
    if axis not in _AXIS_INDEX:
        raise ValueError(f"{where}.axis: got {axis!r}, expected 'outer' or 'inner'")
    if m.get("continuous", False):
        extra = set(m) - {"axis", "rate", "continuous"}
        if extra:
            raise ValueError(f"{where}: a continuous move takes axis, rate, continuous; "
                             f"got also {sorted(extra)}")
        return {"axis": axis, "rate": _number(m, "rate", where), "continuous": True}
    extra = set(m) - {"axis", "angle", "rate", "accel", "continuous"}
    if extra:
        raise ValueError(f"{where}: unknown keys {sorted(extra)} (a rotation takes axis, "
                         "angle, rate, accel)")
    return {"axis": axis, "angle": _number(m, "angle", where, nonzero=True),
            "rate": _number(m, "rate", where, positive=True),
            "accel": _number(m, "accel", where, positive=True)}


class Scheme:
    """A turntable rotation scheme: gimbal angles (alpha, beta) [rad] as functions of t [s].

    ``Scheme(moves, start=(alpha0, beta0), name=None)``; ``moves`` is a list of
    move dicts (module docstring), ``start`` the gimbal angles [rad] at t = 0.
    Immutable. Attributes:

    * ``period`` [s]: duration of one repetition (``inf`` for ``none`` and
      continuous schemes);
    * ``modulation_period`` [s]: time after which C_s^b repeats (``period`` for
      finite schemes, 2 pi/|rate| for continuous rotation, inf for none);
    * ``net_angles`` (rad, rad): change of (alpha, beta) over one period;
    * ``moves`` (tuple of dicts), ``start``, ``name``,
      ``segments``: tuple of (t_start [s], duration [s], move) within a period.
    """

    __slots__ = ("_moves", "_start", "_name", "_period", "_cont", "_seg", "_net", "_frozen")

    def __init__(self, moves=(), start=(0.0, 0.0), name=None):
        moves = tuple(_normalise_move(m, i) for i, m in enumerate(moves))
        try:
            start = tuple(float(x) for x in start)
        except TypeError:
            raise ValueError(f"start: got {start!r}, expected (alpha0, beta0) [rad]") from None
        if len(start) != 2 or not all(math.isfinite(x) for x in start):
            raise ValueError(f"start: got {start!r}, expected two finite angles [rad]")
        cont = [m for m in moves if m.get("continuous")]
        if cont and len(moves) != 1:
            raise ValueError("moves: a continuous move must be the only move of a scheme")
        moves = tuple(m for m in moves if m.get("dwell", 1.0) > 0.0)   # drop zero dwells
        self._moves, self._start, self._name = moves, start, name
        self._cont = cont[0] if cont else None
        net = [0.0, 0.0]
        if self._cont is not None or not moves:
            self._period = math.inf
            self._seg = None
        else:
            t0, dur, kind, ax, A, w, ta, tp, a0 = [], [], [], [], [], [], [], [], []
            t, ang = 0.0, list(start)
            for m in moves:
                t0.append(t)
                a0.append(tuple(ang))
                if "dwell" in m:
                    d = m["dwell"]
                    kind.append(0); ax.append(0); A.append(0.0); w.append(0.0)
                    ta.append(1.0); tp.append(d)
                else:
                    wi, tai, tpi = _profile(m["angle"], m["rate"], m["accel"])
                    d = 2.0 * tai + tpi
                    k = _AXIS_INDEX[m["axis"]]
                    kind.append(1); ax.append(k); A.append(m["angle"]); w.append(wi)
                    ta.append(tai); tp.append(tpi)
                    ang[k] += m["angle"]
                    net[k] += m["angle"]
                dur.append(d)
                t += d
            self._period = t
            arr = lambda x, dt=float: np.array(x, dtype=dt)
            self._seg = dict(t0=arr(t0), dur=arr(dur), kind=arr(kind, int), axis=arr(ax, int),
                             A=arr(A), w=arr(w), ta=arr(ta), tp=arr(tp), a0=arr(a0))
            for v in self._seg.values():
                v.setflags(write=False)
        self._net = tuple(net)
        self._frozen = True

    def __setattr__(self, key, value):
        if getattr(self, "_frozen", False):
            raise AttributeError("Scheme is immutable")
        object.__setattr__(self, key, value)

    def __repr__(self):
        return (f"Scheme(name={self._name!r}, moves={len(self._moves)}, "
                f"period={self._period:.6g} s, start={self._start})")

    # ------------------------------------------------------------ properties
    period = property(lambda self: self._period, doc="Period of the move sequence [s].")
    start = property(lambda self: self._start, doc="(alpha0, beta0) [rad] at t = 0.")
    name = property(lambda self: self._name)
    moves = property(lambda self: tuple(dict(m) for m in self._moves))
    net_angles = property(lambda self: self._net,
                          doc="Change of (alpha, beta) [rad] over one period.")

    @property
    def is_continuous(self):
        return self._cont is not None

    @property
    def moves_inner(self):
        """True when beta is not identically zero (the inner axis is used)."""
        if self._start[1] != 0.0:
            return True
        return any(m.get("axis") == "inner" for m in self._moves)

    @property
    def modulation_period(self):
        """Time [s] after which C_s^b(t) repeats."""
        if self._cont is not None:
            r = self._cont["rate"]
            return 2.0 * math.pi / abs(r) if r != 0.0 else math.inf
        return self._period

    @property
    def profile(self):
        """The move table of one period, read-only arrays over the moves: t0 [s] (start
        within the period), dur [s], kind (0 dwell, 1 rotation), axis (0 outer, 1 inner),
        A [rad] (angle), w [rad/s] (signed peak rate), ta [s] (ramp), tp [s] (plateau),
        a0 (n, 2) [rad] (gimbal angles at the move's start); None for none/continuous."""
        return self._seg

    @property
    def segments(self):
        if self._seg is None:
            return ()
        s = self._seg
        return tuple((float(s["t0"][i]), float(s["dur"][i]), dict(self._moves[i]))
                     for i in range(len(self._moves)))

    def breakpoints(self, t_start, t_end):
        """Sorted times [s] in [t_start, t_end] where the angle profiles change polynomial
        piece (ramp, plateau and dwell boundaries), repeated over the periods.

        Quadrature of the rates must not straddle them: the profiles are only C2 there.
        """
        if self._seg is None:
            return np.zeros(0)
        s, P = self._seg, self._period
        rot = s["kind"] == 1                 # a dwell is one polynomial piece: no inner points
        ta, tp, t0 = s["ta"][rot], s["tp"][rot], s["t0"][rot]
        base = np.concatenate([s["t0"], t0 + ta, t0 + ta + tp, s["t0"] + s["dur"]])
        base = np.unique(np.mod(base, P))
        k0 = math.floor(t_start / P) - 1
        k1 = math.ceil(t_end / P) + 1
        allb = (base[None, :] + P * np.arange(k0, k1 + 1)[:, None]).ravel()
        return np.unique(allb[(allb >= t_start) & (allb <= t_end)])

    def continuous_parameters(self):
        """(alpha0 [rad], omega_c [rad/s]) when alpha = alpha0 + omega_c t and beta = 0.

        This is what the closed-form increment kernel (``imu.static_rotating_increments``)
        takes; raises ValueError for schemes that are not constant-rate about the outer axis.
        """
        if self._start[1] != 0.0:
            raise ValueError("scheme has a nonzero inner angle")
        if not self._moves:
            return self._start[0], 0.0
        if self._cont is not None and self._cont["axis"] == "outer":
            return self._start[0], self._cont["rate"]
        raise ValueError(f"scheme {self._name!r} is not a constant-rate outer-axis rotation")

    # ------------------------------------------------------------ evaluation
    def _eval(self, t, order):
        t = np.asarray(t, dtype=float)
        a = np.full(t.shape, self._start[0]) if order == 0 else np.zeros(t.shape)
        b = np.full(t.shape, self._start[1]) if order == 0 else np.zeros(t.shape)
        out = [a, b]
        if self._cont is not None:
            k = _AXIS_INDEX[self._cont["axis"]]
            r = self._cont["rate"]
            if order == 0:
                out[k] = self._start[k] + r * t
            elif order == 1:
                out[k] = np.full(t.shape, r)
            return out[0], out[1]
        if self._seg is None:
            return out[0], out[1]
        s, P = self._seg, self._period
        n = np.floor(t / P)
        tau = t - n * P
        i = np.clip(np.searchsorted(s["t0"], tau, side="right") - 1, 0, len(s["t0"]) - 1)
        dur, ta, tp, w, A = s["dur"][i], s["ta"][i], s["tp"][i], s["w"][i], s["A"][i]
        u = np.clip(tau - s["t0"][i], 0.0, dur)
        up = u < ta                      # ramp up
        down = u > ta + tp               # ramp down
        x = np.where(up, u / ta, np.where(down, (dur - u) / ta, 0.0))
        x = np.clip(x, 0.0, 1.0)
        if order == 0:
            th = np.where(up, w * ta * _I(x),
                          np.where(down, A - w * ta * _I(x), w * (0.5 * ta + (u - ta))))
        elif order == 1:
            th = np.where(up | down, w * _S(x), w)
        else:
            th = np.where(up, w * _dS(x) / ta, np.where(down, -w * _dS(x) / ta, 0.0))
        rot = s["kind"][i] == 1
        for k in (0, 1):
            mine = rot & (s["axis"][i] == k)
            if order == 0:
                out[k] = s["a0"][i, k] + n * self._net[k] + np.where(mine, th, 0.0)
            else:
                out[k] = np.where(mine, th, 0.0)
        return out[0], out[1]

    def angles(self, t):
        """Gimbal angles (alpha, beta) [rad] at times t [s] (arrays shaped like t)."""
        return self._eval(t, 0)

    def rates(self, t):
        """Gimbal rates (alpha_dot, beta_dot) [rad/s] at times t [s]."""
        return self._eval(t, 1)

    def accels(self, t):
        """Gimbal angular accelerations (alpha_ddot, beta_ddot) [rad/s^2] at times t [s]."""
        return self._eval(t, 2)


def _rot(axis, angle, rate, accel):
    return {"axis": axis, "angle": angle, "rate": rate, "accel": accel}


def _with_dwells(angles_axes, rate, accel, dwell):
    moves = []
    for axis, ang in angles_axes:
        moves.append(_rot(axis, ang, rate, accel))
        if dwell > 0.0:
            moves.append({"dwell": dwell})
    return moves


_PI = math.pi

# outer-axis angles of the single-axis indexing presets (docs/schemes.md)
FOUR_POSITION = (_PI, -_PI / 2, -_PI, _PI / 2)            # 0 -> 180 -> 90 -> -90 -> 0

EIGHT_POSITION = FOUR_POSITION + (-_PI / 2, -_PI, _PI / 2, _PI)   # -> -90 -> -270 -> -180 -> 0

# 16 x 180 deg: O I O I | O I O I | I O I O | I O I O with signs ++++ ---- ++++ ----
DUAL_AXIS_16 = tuple(zip(("outer", "inner") * 4 + ("inner", "outer") * 4,
                         (1, 1, 1, 1, -1, -1, -1, -1, 1, 1, 1, 1, -1, -1, -1, -1)))

# PSINS' "improved-16" (demos/test_RSINS_2_axis.m, turns about IMU axes
# z+ x- z+ x- x- z+ x- z+ x+ z- x+ z- z- x+ z- x+) on the gimbal: an IMU-x turn is an
# inner move of the same sign, an IMU-z turn an outer move, its sign flipped while the
# inner angle is 180 deg (docs/schemes.md)
DUAL_AXIS_16_PSINS = (("outer", 1), ("inner", -1), ("outer", -1), ("inner", -1),
                      ("inner", -1), ("outer", -1), ("inner", -1), ("outer", 1),
                      ("inner", 1), ("outer", 1), ("inner", 1), ("outer", -1),
                      ("outer", -1), ("inner", 1), ("outer", 1), ("inner", 1))


# PSINS' 19-position systematic-calibration sequence (demos/test_system_calibration_19pos.m:
# 18 turns of 90 deg about the IMU's own axes, y+ y+ y+ y- y- y- z+ x+ x+ x+ x- x- x- z+ z+
# z- z- z-) on a gimbal with outer axis y (in b) and inner axis z: at beta = 0 an IMU-y turn
# is an outer move, at beta = 90 deg an IMU-x turn is an outer move of the same sign
# (Rz(90) Rx(d) = Ry(d) Rz(90)), and at alpha = 0 an IMU-z turn is an inner move
CALIBRATION_19 = (("outer", 1), ("outer", 1), ("outer", 1), ("outer", -1), ("outer", -1),
                  ("outer", -1), ("inner", 1), ("outer", 1), ("outer", 1), ("outer", 1),
                  ("outer", -1), ("outer", -1), ("outer", -1), ("inner", 1), ("inner", 1),
                  ("inner", -1), ("inner", -1), ("inner", -1))

#: the gimbal axes (outer in b, inner in the outer gimbal) a preset's moves are written for
PRESET_AXES = {"calibration_19": ("y", "z")}

CALIBRATION_DWELL = 20.0                # s, PSINS' hold before and after each turn
CALIBRATION_FIRST_DWELL = 70.0          # s, PSINS' hold before and after the first turn


def _calibration_moves(rate, accel, dwell, first_dwell):
    """The moves of ``calibration_19``: PSINS holds each position ``dwell`` before and after
    its turn (``first_dwell`` around the first), so the holds between turns add up."""
    holds = [first_dwell] + [first_dwell + dwell] + [2.0 * dwell] * 16 + [dwell]
    moves = []
    for k, (axis, sign) in enumerate(CALIBRATION_19):
        if holds[k] > 0.0:
            moves.append({"dwell": holds[k]})
        moves.append(_rot(axis, sign * 0.5 * _PI, rate, accel))
    if holds[-1] > 0.0:
        moves.append({"dwell": holds[-1]})
    return moves


def _params(name, params, allowed):
    extra = set(params) - set(allowed)
    if extra:
        raise ValueError(f"scheme {name!r}: unknown parameters {sorted(extra)} "
                         f"(accepted: {sorted(allowed)})")
    out = {}
    for k, default in allowed.items():
        if k in params:
            out[k] = _number(params, k, f"scheme {name!r}")
        else:
            if default is None:
                raise ValueError(f"scheme {name!r}: missing parameter '{k}'")
            out[k] = default
    for k in ("accel",):
        if k in out and not out[k] > 0.0:
            raise ValueError(f"{k}: got {out[k]!r}, expected a positive angular acceleration")
    if "dwell" in out and out["dwell"] < 0.0:
        raise ValueError(f"dwell: got {out['dwell']!r}, expected a duration >= 0")
    if name != "continuous" and "rate" in out and not out["rate"] > 0.0:
        raise ValueError(f"rate: got {out['rate']!r}, expected a positive angular rate")
    return out


def preset(name, **params):
    """A named :class:`Scheme`. Parameters (SI) and their defaults:

    * ``none``: start_angle=0 -- alpha = start_angle, beta = 0;
    * ``continuous``: rate [rad/s, signed, required, nonzero], start_angle=0;
    * ``reversing``: +angle then -angle (default 2 pi) about the outer axis, each
      followed by ``dwell`` (default 0); rate, accel;
    * ``four_position``: outer rotations +180, -90, -180, +90 deg, a dwell after
      each (positions 180, 90, 270, 0 deg; alpha stays in [-90, 180] deg, net
      rotation zero); rate, accel, dwell (default 10 s);
    * ``eight_position``: four_position followed by -90, -180, +90, +180 deg
      (positions 270, 90, 180, 0: the reversed order, each 180-deg flip through the
      other half circle), which also cancels the rotation-phase terms;
    * ``dual_axis_16``: sixteen 180-deg rotations, outer/inner alternating in the
      first eight, inner/outer in the last eight, signs ++++----++++----, a dwell
      after each; rate, accel, dwell;
    * ``dual_axis_16_psins``: the "improved-16" sequence of the PSINS toolbox on the
      gimbal (O+ I- O- I- I- O- I- O+ I+ O+ I+ O- O- I+ O+ I+, 180 deg each, a dwell
      after each): the same cancellation over a period, half the peak heading swing
      of a z scale-factor error within it; rate, accel, dwell;
    * ``calibration_19``: PSINS' 19-position systematic-calibration sequence, 18 turns of
      90 deg about the IMU's y, x and z axes (``CALIBRATION_19``) on a gimbal with outer
      axis y and inner axis z (``PRESET_AXES``), each position held ``dwell`` (default
      20 s) before and after its turn, the first ``first_dwell`` (default 70 s); rate,
      accel, dwell, first_dwell.

    ``rate`` [rad/s] (default 10 deg/s), ``accel`` [rad/s^2] (default 10 deg/s^2),
    ``dwell`` [s], ``start_angle`` [rad] (outer angle at t = 0) apply where listed.
    See docs/schemes.md for the sequences and what each cancels.
    """
    base = {"rate": DEFAULT_RATE, "accel": DEFAULT_ACCEL, "start_angle": 0.0}
    if name == "none":
        p = _params(name, params, {"start_angle": 0.0})
        return Scheme([], (p["start_angle"], 0.0), name)
    if name == "continuous":
        p = _params(name, params, {"rate": None, "start_angle": 0.0})
        if p["rate"] == 0.0:
            raise ValueError("rate: got 0.0, expected a nonzero angular rate for scheme "
                             "'continuous' (use scheme 'none' for a fixed table)")
        return Scheme([{"axis": "outer", "rate": p["rate"], "continuous": True}],
                      (p["start_angle"], 0.0), name)
    if name == "reversing":
        p = _params(name, params, dict(base, dwell=0.0, angle=2.0 * _PI))
        if p["angle"] == 0.0:
            raise ValueError("angle: expected a nonzero reversal angle")
        seq = [("outer", p["angle"]), ("outer", -p["angle"])]
    elif name in ("four_position", "eight_position"):
        p = _params(name, params, dict(base, dwell=DEFAULT_DWELL))
        seq = [("outer", a) for a in (FOUR_POSITION if name == "four_position"
                                      else EIGHT_POSITION)]
    elif name == "calibration_19":
        p = _params(name, params, dict(base, dwell=CALIBRATION_DWELL,
                                       first_dwell=CALIBRATION_FIRST_DWELL))
        if p["first_dwell"] < 0.0:
            raise ValueError(f"first_dwell: got {p['first_dwell']!r}, expected a duration >= 0")
        return Scheme(_calibration_moves(p["rate"], p["accel"], p["dwell"], p["first_dwell"]),
                      (p["start_angle"], 0.0), name)
    elif name in ("dual_axis_16", "dual_axis_16_psins"):
        p = _params(name, params, dict(base, dwell=DEFAULT_DWELL))
        seq = [(ax, sg * _PI) for ax, sg in
               (DUAL_AXIS_16 if name == "dual_axis_16" else DUAL_AXIS_16_PSINS)]
    else:
        raise ValueError(f"scheme: got {name!r}, expected one of {sorted(PRESETS)} or 'moves'")
    return Scheme(_with_dwells(seq, p["rate"], p["accel"], p["dwell"]),
                  (p["start_angle"], 0.0), name)


#: the presets that index the table through a sequence of moves (rate, accel, dwell apply)
INDEXING_PRESETS = ("reversing", "four_position", "eight_position", "dual_axis_16",
                    "dual_axis_16_psins", "calibration_19")
#: every preset name; a custom sequence is the scheme 'moves'
PRESETS = ("none", "continuous") + INDEXING_PRESETS
