"""The vehicle: ``StaticVehicle`` (at rest at the site) and ``MovingVehicle`` (a trajectory on
the Earth, WGS-84 or spherical model). Both give the body rates and the true state
at any time (the ``Vehicle`` protocol of ``rins.truth``).

A moving vehicle is described by plain dicts in SI units (angles in rad)::


    {"start": {"lat": .., "lon": .., "h": .., "speed": .., "heading": .., "pitch": .., "roll": ..},
     "transition": 2.0,                       # s, optional (default DEFAULT_TRANSITION)
     "segments": [
        {"type": "static", "duration": 60.0},
        {"type": "accelerate", "speed": 10.0, "duration": 30.0},
        {"type": "cruise", "duration": 120.0},
        {"type": "turn", "heading_change": 1.5708, "rate": 0.05},
        {"type": "turn", "heading_change": -0.5, "rate": 0.1, "bank": "flat",
         "climb": {"height_change": 8.0, "rate": 0.25}, "transition": 3.0},
        {"type": "climb", "height_change": 100.0, "rate": 2.0},
        {"type": "attitude", "pitch": 0.035, "roll": -0.05, "rate": 0.017},
     ],
     "ship_motion": {"roll": {"amplitude": 0.05, "period": 8.0, "phase": 0.0},
                     "heave": {"amplitude": 0.5, "period": 6.0}, ...}}

Frames and angles follow ``shared/CONVENTIONS.md``: n is local-level ENU, the body
frame b is x right, y forward, z up, and C_b^n = Rz(-psi) Rx(theta) Ry(gamma) with
heading psi, pitch theta, roll gamma (right side down positive).

Model (see docs/motion.md for the derivations):

* Three *commanded rates* drive the mean path: along-track acceleration
  s_dot, heading rate psi_dot and vertical rate h_dot. Each segment that changes
  one of them makes a smooth trapezoid of it,

      q(t) = c [S((t - T)/tau) - S((t - T - D)/tau)],
      S(x) = 6 x^5 - 15 x^4 + 10 x^3 on [0, 1] (quintic smootherstep), 0 / 1 outside,

  whose integral over the segment is exactly c D. The rates, their first two
  derivatives are zero at every segment boundary, so the joins are C2 in the
  rates, C3 in speed, heading and height (C4 in position). Any shaped segment
  may set its own "transition" (s).
* Speed s, heading psi_b (the course) and height h_b are closed-form integrals
  of the rates. The body points along the course: heading = psi_b, pitch =
  theta_b + atan(h_dot / s) during a climb (the flight-path angle), roll =
  gamma_b + atan(s psi_dot / g_ref) during a turn ("bank": "coordinated", the
  default; g_ref the normal gravity at the start point) or gamma_b ("bank":
  "flat": a car, a ship). A turn with "climb" shapes psi_dot and h_dot from the
  segment start, each at its own rate; it ends when the longer one does.
* theta_b, gamma_b are the body's own pitch and roll: the start values, changed
  only by "attitude" segments (two trapezoids of the same D, the larger change at
  "rate"), which turn the body and leave the velocity alone.
* Optional ship motion adds sinusoids A sin(2 pi t / T + phase) to roll, pitch,
  heading, and displacements surge (along the course), sway (to the right of
  the course), heave (up).
* Velocity v_n and its ENU time derivative a_n are closed form in t. Latitude
  and longitude come from integrating lat_dot = vN/(R_M + h), lon_dot = vE/((R_N
  + h) cos lat) on a node grid (8-point Gauss-Legendre per interval, nodes at
  every breakpoint of the rates) and between nodes by the same quadrature from
  the node (``Trajectory.state``) or by quintic Hermite interpolation (inside
  the IMU kernel, where ~1e-6 m is far more than enough).

Beyond the last segment the final motion holds (constant speed, heading and
height; ship motion goes on); before t = 0 the initial motion holds. The grid
spans [t_begin, t_end] (defaults -1 s and the end of the last segment).
"""


import math
from dataclasses import dataclass

import numpy as np

from .. import earth as _earth
from ..core.body_rates import body_rates
from ..core.vehicle import (GL8_W, GL8_X, SEG_C, SEG_KIND, SEG_PSI, SEG_T0, SEG_D, SEG_TAU,
                            SEGMENT_KINDS, SHIP_CHANNELS, TURN, TURN_CLIMB, ACCEL, _node_derivs,
                            _state_kernel, integrate_nodes)
from ..rotations import dcm_from_euler, quat_from_dcm

DEFAULT_TRANSITION = 2.0        # s

# the fields of each segment type in a description
_FIELDS = {"static": {"type", "duration", "transition"},      # no joins: transition unused
           "cruise": {"type", "duration", "transition"},
           "accelerate": {"type", "speed", "duration", "transition"},
           "turn": {"type", "heading_change", "rate", "transition", "bank", "climb"},
           "climb": {"type", "height_change", "rate", "transition"},
           "attitude": {"type", "pitch", "roll", "rate", "transition"}}

# a turn's bank: coordinated (banked so that the specific force stays in the body's
# symmetry plane) or flat (no roll: a car, a ship)
BANKS = {"coordinated": 1.0, "flat": 0.0}


def _bank(sg, where):
    """The SEG_BANK flag of a turn description sg (default coordinated)."""
    bank = sg.get("bank", "coordinated")
    if bank not in BANKS:
        raise ValueError(f"{where}: bank must be one of {sorted(BANKS)}, got {bank!r}")
    return BANKS[bank]


@dataclass(frozen=True)
class StaticVehicle:
    """A vehicle at rest on the Earth.

    lat, lon [rad], height [m], C_b_n (3, 3) body-to-ENU DCM, and the Earth
    parameter vector ``earth`` (see ``rins.earth``).
    """
    lat: float
    lon: float
    height: float
    C_b_n: np.ndarray
    earth: np.ndarray

    @classmethod
    def from_scenario(cls, sc):
        """Static vehicle of a validated ``rins.config.Scenario``."""
        C = dcm_from_euler(sc.attitude.heading, sc.attitude.pitch, sc.attitude.roll)
        return cls(sc.site.latitude, sc.site.longitude, sc.site.height, C,
                   _earth.from_scenario(sc.earth))

    @property
    def omega_ie_n(self):
        """Earth rate in ENU [rad/s]."""
        return _earth.omega_ie_n(self.earth, self.lat)

    @property
    def f_n(self):
        """Specific force in ENU [m/s^2]: minus normal gravity."""
        g = _earth.gravity(self.earth, np.sin(self.lat), self.height)
        return np.array([0.0, 0.0, g])

    def position(self, t):
        """(lat [rad], lon [rad], h [m]) arrays at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        return (np.full_like(t, self.lat), np.full_like(t, self.lon),
                np.full_like(t, self.height))

    def velocity_n(self, t):
        """Ground velocity in ENU [m/s] at times ``t``: zero."""
        return np.zeros(np.shape(t) + (3,))

    # ------------------------------------------------------ the Vehicle protocol
    is_moving = False
    breakpoints = np.zeros(0)
    max_frequency = 0.0
    t_begin, t_end = -math.inf, math.inf

    def body_rates(self, ts, out):
        """omega_ib^b [rad/s] into out[:, 0:3] and f^b [m/s^2] into out[:, 3:6] at the
        times ts (n,) [s]: the Earth rate and the reaction to gravity, in b."""
        C_n_b = self.C_b_n.T
        out[:, :3] = C_n_b @ self.omega_ie_n
        out[:, 3:] = C_n_b @ self.f_n

    def navigation_states(self, t):
        """The true state at times t (N,) [s] in the quantities the navigation computes:
        lat, lon [rad], dlat, dlon [rad] (offsets from the site: zero), h [m], v_n (N, 3)
        [m/s ENU], q_b_n (N, 4)."""
        n = t.shape[0]
        lat, lon, h = self.position(t)
        return {"lat": lat, "lon": lon, "dlat": np.zeros(n), "dlon": np.zeros(n), "h": h,
                "v_n": self.velocity_n(t),
                "q_b_n": np.array(np.broadcast_to(quat_from_dcm(self.C_b_n), (n, 4)))}


def _num(d, key, where, default=None, positive=False, nonneg=False):
    if key not in d:
        if default is None:
            raise ValueError(f"{where}: missing {key!r}")
        return float(default)
    x = float(d[key])
    if not math.isfinite(x):
        raise ValueError(f"{where}: {key!r} must be finite, got {x}")
    if positive and not x > 0:
        raise ValueError(f"{where}: {key!r} must be > 0, got {x}")
    if nonneg and x < 0:
        raise ValueError(f"{where}: {key!r} must be >= 0, got {x}")
    return x


class MovingVehicle:
    """Truth trajectory from a description dict (module docstring; SI units, rad).

    earth: Earth parameter vector (``rins.earth``, default WGS-84).
    t_begin, t_end: time span [s] of the position grid (state(t) is defined on
    it); t_end defaults to the end of the last segment, beyond which the final
    motion holds. max_step [s]: largest grid step of the position integration.

    Attributes: duration [s] (end of the last segment), segments (normalised
    dicts with t0, t1 and the smoothing actually used), breakpoints (sorted times
    where the rates are not analytic), lat0, lon0, h0, g_ref [m/s^2] (gravity of
    the bank angle), max_frequency [rad/s] (fastest time scale of the motion).
    """

    def __init__(self, description, earth=None, t_begin=-1.0, t_end=None, max_step=10.0):
        self.earth = np.ascontiguousarray(_earth.wgs84() if earth is None else earth, dtype=float)
        self.description = description
        st = description.get("start", {})
        where = "start"
        self.lat0 = _num(st, "lat", where)
        self.lon0 = _num(st, "lon", where)
        self.h0 = _num(st, "h", where, 0.0)
        speed = _num(st, "speed", where, 0.0)
        heading0 = _num(st, "heading", where, 0.0)
        pitch0 = _num(st, "pitch", where, 0.0)
        roll0 = _num(st, "roll", where, 0.0)
        if abs(self.lat0) >= math.radians(89.0):
            raise ValueError("start: |lat| must be below 89 deg (longitude is singular at the poles)")
        tau_default = _num(description, "transition", "description", DEFAULT_TRANSITION,
                           positive=True)
        self.g_ref = float(_earth.gravity(self.earth, math.sin(self.lat0), self.h0))
        segs = description.get("segments") or [{"type": "cruise" if speed else "static",
                                               "duration": 1.0}]
        rows, self.segments, bps = [], [], {0.0}
        t, s, psi, h = 0.0, speed, heading0, self.h0
        theta, gamma = pitch0, roll0
        freqs = []
        for i, sg in enumerate(segs):
            where = f"segment {i}"
            kind = sg.get("type")
            if kind not in SEGMENT_KINDS:
                raise ValueError(f"{where}: type must be one of {sorted(SEGMENT_KINDS)}, got {kind!r}")
            unknown = sorted(set(sg) - _FIELDS[kind])
            if unknown:
                raise ValueError(f"{where}: unknown field {unknown[0]!r} of a {kind} segment "
                                 f"(have {sorted(_FIELDS[kind])})")
            tau = _num(sg, "transition", where, tau_default, positive=True)
            c, D = 0.0, 0.0
            # the second shaped rate (a turn's climb, an attitude segment's roll) and the bank
            c2, tau2, D2, bank = 0.0, 0.0, 0.0, 1.0
            code = SEGMENT_KINDS[kind]
            if kind in ("static", "cruise"):
                dur = _num(sg, "duration", where, positive=True)
                if kind == "static" and s != 0.0:
                    raise ValueError(f"{where}: static needs speed 0 (it is {s} m/s); "
                                     "decelerate first")
                tau = 0.0
            elif kind == "accelerate":
                dur = _num(sg, "duration", where, positive=True)
                tau = min(tau, 0.5 * dur)
                D = dur - tau
                c = (_num(sg, "speed", where) - s) / D
            elif kind == "attitude":
                # pitch and roll reach their commanded values together: the larger change
                # at the rate, the other slower
                rate = _num(sg, "rate", where, positive=True)
                pitch_to = _num(sg, "pitch", where, theta)
                roll_to = _num(sg, "roll", where, gamma)
                if not abs(pitch_to) < 0.5 * math.pi:
                    raise ValueError(f"{where}: pitch must be strictly between -90 and 90 deg")
                D = max(abs(pitch_to - theta), abs(roll_to - gamma)) / rate
                if D == 0.0:
                    raise ValueError(f"{where}: an attitude segment must change the pitch or "
                                     "the roll")
                tau = min(tau, D)
                c, c2, tau2, D2 = (pitch_to - theta) / D, (roll_to - gamma) / D, tau, D
                dur = D + tau
                freqs += [abs(c), abs(c2)]
            else:
                # a turn changes the heading, a climb the height, at a signed peak rate
                name = "heading_change" if kind == "turn" else "height_change"
                change = _num(sg, name, where)
                rate = _num(sg, "rate", where, positive=True)
                D = abs(change) / rate
                if D == 0.0:
                    raise ValueError(f"{where}: {name} must not be 0")
                tau = min(tau, D)
                c = math.copysign(rate, change)
                dur = D + tau
                if kind == "turn":
                    freqs.append(abs(c))
                    bank = _bank(sg, where)
                    if "climb" in sg:
                        # a climb beside the turn, from the segment start, at its own rate
                        code = TURN_CLIMB
                        cl, w2 = sg["climb"], where + ".climb"
                        if not isinstance(cl, dict):
                            raise ValueError(f"{w2}: a dict {{height_change, rate}}")
                        if set(cl) - {"height_change", "rate"}:
                            raise ValueError(f"{w2}: unknown field "
                                             f"{sorted(set(cl) - {'height_change', 'rate'})[0]!r}")
                        change2 = _num(cl, "height_change", w2)
                        rate2 = _num(cl, "rate", w2, positive=True)
                        D2 = abs(change2) / rate2
                        if D2 == 0.0:
                            raise ValueError(f"{w2}: height_change must not be 0")
                        tau2 = min(_num(sg, "transition", where, tau_default), D2)
                        c2 = math.copysign(rate2, change2)
                        dur = max(dur, D2 + tau2)
            if tau > 0:
                freqs.append(4.0 / tau)
            if tau2 > 0 and code == TURN_CLIMB:
                freqs.append(4.0 / tau2)
            rows.append([t, code, c, tau if tau > 0 else 1.0, D, s, psi, h, t + dur,
                         math.sin(psi), math.cos(psi), c2, tau2 if tau2 > 0 else 1.0, D2,
                         theta, gamma, bank])
            self.segments.append(dict(sg, t0=t, t1=t + dur, transition=tau, rate_peak=c,
                                      plateau=D - tau if tau else dur))
            if tau > 0:
                # the segment's end is added below as t + dur (= the next T0), not
                # as t + D + tau, which may differ from it by an ulp
                bps.update([t, t + tau, t + D])
            if code == TURN_CLIMB:
                # the shorter of the two rates ends inside the segment
                bps.update([t + tau2, t + D2])
                if D + tau < D2 + tau2:
                    bps.add(t + D + tau)
                elif D2 + tau2 < D + tau:
                    bps.add(t + D2 + tau2)
            if kind == "accelerate":
                s += c * D
            elif kind == "turn":
                psi += c * D
                h += c2 * D2
            elif kind == "climb":
                h += c * D
            elif kind == "attitude":
                theta += c * D
                gamma += c2 * D2
            t += dur
            bps.add(t)
        self.duration = t
        self.final = {"speed": s, "heading": psi, "h": h, "pitch": theta, "roll": gamma}
        self._seg = np.ascontiguousarray(rows, dtype=float)

        ship = np.zeros((6, 3))
        sm = description.get("ship_motion") or {}
        for name in sm:
            if name not in SHIP_CHANNELS:
                raise ValueError(f"ship_motion: unknown channel {name!r} (have {SHIP_CHANNELS})")
        for i, name in enumerate(SHIP_CHANNELS):
            if name in sm:
                where = f"ship_motion.{name}"
                A = _num(sm[name], "amplitude", where, nonneg=True)
                T = _num(sm[name], "period", where, positive=True)
                ship[i] = [A, 2.0 * math.pi / T, _num(sm[name], "phase", where, 0.0)]
        self._ship = ship
        # fastest frequency [rad/s] of the motion, from which the generators choose their
        # quadrature: ship motion, turn rates, the pitch and roll rates of attitude
        # segments (collected above), and 4 / transition time (the k-th derivative of the
        # smootherstep grows like (k / tau)^k up to its degree; 4 / tau reproduces the
        # measured convergence, docs/motion.md)
        freqs += [ship[i, 1] for i in range(6) if ship[i, 0] > 0]
        self.max_frequency = max(freqs, default=0.0)
        self._par = np.array([self.lat0, self.lon0, self.h0, pitch0, roll0, self.g_ref])

        self.t_begin = float(t_begin)
        self.t_end = float(self.duration if t_end is None else t_end)
        if not self.t_begin <= 0.0 < self.t_end:
            raise ValueError("need t_begin <= 0 < t_end")
        b = sorted(bps)
        # merge breakpoints closer than 1e-9 s (a plateau of zero length): a sliver
        # that thin is no use to the quadratures and only divides by ~0
        self.breakpoints = np.array([x for i, x in enumerate(b) if i == 0 or x - b[i - 1] > 1e-9])
        self._build_grid(float(max_step))

    # ------------------------------------------------------------ position
    def _piece_step(self, a, b, max_step):
        """Grid step for the piece (a, b) between breakpoints.

        Sized for the quintic Hermite interpolant of the position (error ~ H^6
        |x^(6)| / 46080), which the quadratures and the IMU kernel use for the
        latitude inside an interval: 0.3 / omega where surge, sway or a turn move
        the velocity at omega, and tau / 8 inside the transitions of speed and
        heading, where the smootherstep's fourth derivative (up to 360 / tau^4)
        dominates. The 8-point rule of the node integration is then exact to
        rounding as well.
        """
        om = 0.0
        for i in (3, 4):
            if self._ship[i, 0] > 0:
                om = max(om, self._ship[i, 1])
        j = max(int(np.searchsorted(self._seg[:, SEG_T0], 0.5 * (a + b), side="right") - 1), 0)
        Hs = max_step
        kind = int(self._seg[j, SEG_KIND])
        if kind in (TURN, TURN_CLIMB):
            om = max(om, abs(self._seg[j, SEG_C]))
        if kind in (TURN, TURN_CLIMB, ACCEL):
            T0, tau, D = self._seg[j, SEG_T0], self._seg[j, SEG_TAU], self._seg[j, SEG_D]
            x = 0.5 * (a + b) - T0
            if x < tau or x > D:
                Hs = min(Hs, 0.125 * tau)
        return Hs if om == 0.0 else min(Hs, 0.3 / om)

    def _build_grid(self, max_step):
        cuts = [x for x in self.breakpoints if self.t_begin < x < self.t_end]
        cuts = sorted(set([self.t_begin, self.t_end] + cuts))
        nodes = [np.array([cuts[0]])]
        for a, b in zip(cuts[:-1], cuts[1:]):
            n = max(1, int(math.ceil((b - a) / self._piece_step(a, b, max_step) - 1e-9)))
            nodes.append(a + (b - a) * np.arange(1, n + 1) / n)
            nodes[-1][-1] = b
        tn = np.concatenate(nodes)
        i0 = int(np.flatnonzero(tn == 0.0)[0])
        # initial offset: the ship's surge/sway displacement at t = 0 (the mean path
        # starts at the given position)
        X = self._ship[3, 0] * math.sin(self._ship[3, 2])
        Yw = self._ship[4, 0] * math.sin(self._ship[4, 2])
        psi0 = self._seg[0, SEG_PSI]
        dE = X * math.sin(psi0) + Yw * math.cos(psi0)
        dN = X * math.cos(psi0) - Yw * math.sin(psi0)
        h_start = self.h0 + self._ship[5, 0] * math.sin(self._ship[5, 2])
        north, east = _earth.metres_per_radian(self.earth, self.lat0, h_start)
        N = tn.shape[0]
        Y, F, Fd = np.zeros((N, 2)), np.zeros((N, 2)), np.zeros((N, 2))
        for part in (slice(i0, N), slice(i0, None, -1)):
            tp = np.ascontiguousarray(tn[part])
            Yp, Fp, Fdp = np.zeros((tp.shape[0], 2)), np.zeros((tp.shape[0], 2)), np.zeros((tp.shape[0], 2))
            Yp[0] = [dN / north, dE / east]
            if tp.shape[0] > 1:
                integrate_nodes(tp, self._seg, self._ship, self._par, self.earth,
                                GL8_X, GL8_W, Yp, Fp, Fdp)
            else:
                d = _node_derivs(tp[0], Yp[0, 0], Yp[0, 1], self._seg, self._ship, self._par, self.earth)
                Fp[0], Fdp[0] = d[:2], d[2:]
            Y[part], F[part], Fd[part] = Yp, Fp, Fdp
        self._tn, self._Y, self._F, self._Fd = tn, Y, F, Fd

    @property
    def grid(self):
        """Position nodes: (t (N,), [dlat, dlon] (N, 2) and their first, second derivatives)."""
        return self._tn, self._Y, self._F, self._Fd

    # ------------------------------------------------------ the Vehicle protocol
    is_moving = True

    def body_rates(self, ts, out):
        """omega_ib^b [rad/s] into out[:, 0:3] and f^b [m/s^2] into out[:, 3:6] at the
        times ts (n,) [s] (the numba kernel ``rins.core.body_rates.body_rates``)."""
        body_rates(ts, *self.kernel_args(), out)

    def navigation_states(self, t):
        """The true state at times t (N,) [s] in the quantities the navigation computes:
        lat, lon [rad], dlat, dlon [rad] (offsets from the start), h [m], v_n (N, 3)
        [m/s ENU], q_b_n (N, 4)."""
        st = self.state(t)
        return {"lat": st["lat"], "lon": st["lon"], "dlat": st["dlat"], "dlon": st["dlon"],
                "h": st["h"], "v_n": st["v_n"], "q_b_n": quat_from_dcm(st["C_b_n"])}

    def kernel_args(self):
        """Arrays for the numba kernels: (seg, ship, par, earth, tn, Y, F, Fd)."""
        return (self._seg, self._ship, self._par, self.earth, self._tn, self._Y, self._F, self._Fd)

    # --------------------------------------------------------------- state
    def state(self, t, exact_position=True):
        """Truth at times t [s] (scalar or 1-d array, within [t_begin, t_end]).

        Returns a dict of arrays over t: t, lat, lon [rad], dlat, dlon [rad]
        (offsets from the start lat0, lon0), h [m], v_n (N, 3) [m/s ENU], a_n
        (N, 3) [m/s^2] (d v_n/dt of the ENU components), C_b_n (N, 3, 3),
        omega_nb_b (N, 3) [rad/s], euler (N, 3) heading, pitch, roll [rad] (heading
        not wrapped) and euler_rates (N, 3) [rad/s]. exact_position=False
        interpolates latitude and longitude (quintic Hermite, ~1e-6 m) instead of
        integrating from the nearest node (~1e-10 m).
        """
        ts = np.atleast_1d(np.asarray(t, dtype=float)).ravel()
        span = 1e-9 * max(1.0, abs(self.t_end))
        if ts.size and (ts.min() < self.t_begin - span or ts.max() > self.t_end + span):
            raise ValueError(f"t outside the trajectory span [{self.t_begin}, {self.t_end}] s")
        n = ts.shape[0]
        pos, v, a = np.empty((n, 2)), np.empty((n, 3)), np.empty((n, 3))
        h, C, w = np.empty(n), np.empty((n, 3, 3)), np.empty((n, 3))
        eul, euld = np.empty((n, 3)), np.empty((n, 3))
        _state_kernel(np.ascontiguousarray(ts), self._tn, self._Y, self._F, self._Fd,
                      self._seg, self._ship, self._par, self.earth, GL8_X, GL8_W,
                      bool(exact_position), pos, v, a, h, C, w, eul, euld)
        return {"t": ts, "lat": self.lat0 + pos[:, 0], "lon": self.lon0 + pos[:, 1],
                "dlat": pos[:, 0], "dlon": pos[:, 1], "h": h, "v_n": v, "a_n": a,
                "C_b_n": C, "omega_nb_b": w, "euler": eul, "euler_rates": euld}
