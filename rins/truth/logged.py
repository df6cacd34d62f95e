"""A vehicle that follows a logged trajectory (``trajectory: {file: ...}``): the log
smoothed into a twice-differentiable path, the ``Vehicle`` protocol of ``rins.truth``.

The six channels of the log (``rins.io.trajectory_file.TrajectoryLog``: dlat, dlon [rad]
offsets from the first row, h [m], heading (unwrapped), pitch, roll [rad]) are each
interpolated by a quintic spline through the rows (``scipy.interpolate.make_interp_spline``,
k = 5, not-a-knot ends), C4 at its knots: position, velocity and acceleration are
continuous and so are the body rates omega_ib^b and f^b, which the general generator
(``ChebyshevTruth``) integrates exactly between the knots (they are its breakpoints).
With ``smoothing`` (``trajectory.smoothing``, a noisy log) the spline is a least-squares
quintic with knots that many seconds apart (``make_lsq_spline``) instead.
The spline in PPoly form feeds the kernels of ``rins.core.logged``: the states and the
rates are the same polynomial's values and derivatives, so the navigation of its exact
increments follows its states to the mechanization's own error.

Time 0 of the run is the file's first row; the first and last pieces extend by a few
samples beyond the file (sample 0 covers (-dt, 0]). The residual of the smoothed path
against the log at the log's rows (``residual``) is ~1e-9 m for an interpolating spline
(the rounding of the coordinates); against logged velocities it measures how consistent
the log is with itself.
"""
import math

import numpy as np
from scipy.interpolate import PPoly, make_interp_spline, make_lsq_spline

from .. import earth as _earth
from ..core.logged import DEG, N_CHANNELS, logged_body_rates, logged_states
from ..rotations import dcm_from_euler, quat_from_dcm


class LoggedVehicle:
    """The ``Vehicle`` of a ``TrajectoryLog`` (SI, ENU, rins's body frame).

    log: the checked log; earth: Earth parameter vector (``rins.earth``); margin [s]: how
    far beyond the file the end pieces extend (the generators need a sample or two
    before t = 0 and after the end); smoothing [s]: 0 for the spline through the rows,
    else the knot spacing of a least-squares quintic spline (a noisy log: the residual
    is then the noise the spline leaves out). Attributes: lat0, lon0 [rad], h0 [m]; x, coef (the
    PPoly breaks and coefficients, ``rins.core.logged``); residual (dict, see
    ``residual``)."""

    is_moving = True

    def __init__(self, log, earth=None, margin=0.05, smoothing=0.0):
        self.log = log
        self.earth = np.ascontiguousarray(_earth.wgs84() if earth is None else earth,
                                          dtype=float)
        self.lat0, self.lon0, self.h0 = log.lat0, log.lon0, float(log.h[0])
        y = np.column_stack([log.dlat, log.dlon, log.h, log.heading, log.pitch, log.roll])
        if smoothing > 0:
            spline = make_lsq_spline(log.t, y, _knots(log.t, smoothing), k=DEG)
        else:
            spline = make_interp_spline(log.t, y, k=DEG)
        pps = [PPoly.from_spline((spline.t, spline.c[:, i], DEG)) for i in range(N_CHANNELS)]
        x = pps[0].x
        # pp.c: (DEG + 1, intervals); the knots of zero length (the spline's repeated end
        # knots) carry no piece
        keep = np.diff(x) > 0
        self.x = np.ascontiguousarray(np.concatenate([x[:-1][keep], x[-1:]]))
        self.coef = np.ascontiguousarray(np.stack([pp.c[:, keep] for pp in pps], 0)
                                         .transpose(2, 0, 1))
        assert self.coef.shape[1:] == (N_CHANNELS, DEG + 1)
        self.breakpoints = self.x[1:-1].copy()
        self.t_begin = -float(margin)
        self.t_end = log.span + float(margin)
        dts = np.diff(log.t)
        # the fastest time scale of a piecewise quintic through rows dt apart: 1 / dt
        # (sizes the integrator's fits; its tail tests decide)
        self.max_frequency = float(1.0 / np.min(dts))
        self.residual = self._residual()

    def body_rates(self, ts, out):
        """omega_ib^b [rad/s] into out[:, 0:3] and f^b [m/s^2] into out[:, 3:6] at ts (n,) [s]."""
        logged_body_rates(np.ascontiguousarray(ts, dtype=float), self.x, self.coef,
                          self.lat0, self.earth, out)

    def state(self, t):
        """dict over t (N,) [s]: dlat, dlon [rad], h [m], v_n, a_n (N, 3) [m/s, m/s^2 ENU],
        euler, euler_rates (N, 3) heading, pitch, roll [rad, rad/s] (heading unwrapped)."""
        ts = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=float)).ravel())
        n = ts.shape[0]
        pos, v, a, e, ed = (np.empty((n, 3)) for _ in range(5))
        logged_states(ts, self.x, self.coef, self.lat0, self.earth, pos, v, a, e, ed)
        return {"dlat": pos[:, 0], "dlon": pos[:, 1], "h": pos[:, 2], "v_n": v, "a_n": a,
                "euler": e, "euler_rates": ed}

    def navigation_states(self, t):
        """lat, lon, dlat, dlon [rad], h [m], v_n (N, 3) [m/s ENU], q_b_n (N, 4) at t (N,)."""
        st = self.state(t)
        e = st["euler"]
        return {"lat": self.lat0 + st["dlat"], "lon": self.lon0 + st["dlon"],
                "dlat": st["dlat"], "dlon": st["dlon"], "h": st["h"], "v_n": st["v_n"],
                "q_b_n": quat_from_dcm(dcm_from_euler(e[:, 0], e[:, 1], e[:, 2]))}

    def _residual(self):
        """The smoothed path against the log at the log's rows: max horizontal [m],
        height [m], attitude [rad] (largest of heading, pitch, roll) and, when the log
        has velocities, velocity [m/s] (largest ENU component) differences, with the
        rows (indices) where they peak."""
        log = self.log
        st = self.state(log.t)
        lat = self.lat0 + log.dlat
        r_m, r_n = _earth.radii_array(self.earth, np.sin(lat))
        north = (st["dlat"] - log.dlat) * (r_m + log.h)
        east = (st["dlon"] - log.dlon) * (r_n + log.h) * np.cos(lat)
        hor = np.hypot(north, east)
        att = np.abs(st["euler"] - np.column_stack([log.heading, log.pitch, log.roll])).max(1)
        dh = st["h"] - log.h
        res = {"rows": int(log.t.shape[0]), "span": log.span,
               "horizontal": float(hor.max()), "horizontal_row": int(hor.argmax()),
               "horizontal_rms": float(np.sqrt(np.mean(hor ** 2))),
               "height": float(np.abs(dh).max()), "height_rms": float(np.sqrt(np.mean(dh ** 2))),
               "attitude": float(att.max()), "attitude_row": int(att.argmax())}
        if log.v_n is not None:
            dv = np.abs(st["v_n"] - log.v_n).max(1)
            res["velocity"] = float(dv.max())
            res["velocity_row"] = int(dv.argmax())
        return res


def _knots(t, spacing):
    """Knot vector of a quintic least-squares spline on the times t [s]: interior knots
    every ``spacing`` seconds (none closer than half of it to the ends), the ends
    repeated DEG + 1 times."""
    inner = np.arange(t[0] + spacing, t[-1] - 0.5 * spacing, spacing)
    return np.concatenate([np.full(DEG + 1, t[0]), inner, np.full(DEG + 1, t[-1])])


def format_residual(path, res):
    """One line for ``rins run``: the smoothed path against the log."""
    text = (f"trajectory file '{path}': {res['rows']} rows over {res['span']:.6g} s; the "
            f"smoothed path is within {res['horizontal']:.3g} m horizontally (rms "
            f"{res['horizontal_rms']:.3g} m), "
            f"{res['height']:.3g} m in height and {math.degrees(res['attitude']) * 3600:.3g} "
            "arcsec in attitude of the log")
    if "velocity" in res:
        text += f", {res['velocity']:.3g} m/s of its velocities"
    return text
