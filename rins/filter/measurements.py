"""Measurement models of the aiding sensors for the error-state filter (``rins.filter``).

Each model turns one epoch of an aiding stream (``/aiding/<sensor>``, ``rins.aiding``) and
the filter's navigation solution at that time into scalar rows (z, H, R): z the computed
minus measured value, H (n,) its sensitivity to the error state of
``rins.theory.error_state`` (phi, dv, dL, dlam, dh, biases, ...; computed minus true), R
its noise variance. Scalar rows suit sequential updates: every R here is diagonal.

Signs (docs/conventions.md): C_b^{n'} = (I - [phi x]) C_b^n, so a body-frame velocity
computed as C_{n'}^b v'^n is v^b + C_n^b dv - C_n^b [v x] phi.

Left out (a millimetre-level term for the antennas and errors of a car or ship): the GNSS
lever arm's sensitivity to phi (|l| |phi|). The baro bias and the odometer scale factor
are states of their own (``rins.filter.kalman.SENSOR_STATES``).
"""
from dataclasses import dataclass

import numpy as np

from ..earth import metres_per_radian
from ..theory.error_state import DV, PHI, skew


@dataclass
class NavFix:
    """The filter's solution at one epoch: lat [rad], lon [rad], h [m], v_n (3,) [m/s
    ENU], C_b_n (3, 3) body attitude, omega_eb_b (3,) [rad/s] body rate relative to the
    Earth (for the GNSS lever arm), earth (parameter vector)."""
    lat: float
    lon: float
    h: float
    v_n: np.ndarray
    C_b_n: np.ndarray
    omega_eb_b: np.ndarray
    earth: np.ndarray

    def metres(self):
        """(north, east) metres per radian of latitude and longitude here."""
        return metres_per_radian(self.earth, self.lat, self.h)


def _rows(z, cols, var, n):
    """[(z_i, H_i, R_i)] for states ``cols`` measured one each."""
    out = []
    for zi, c, r in zip(z, cols, var):
        H = np.zeros(n)
        H[c] = 1.0
        out.append((float(zi), H, float(r)))
    return out


def position_rows(fix, lat, lon, h, sigma_enu, n, offset_n=None, vertical=True):
    """A position fix (GNSS antenna or known position): z = computed - measured
    [dL, dlam, dh] in [rad, rad, m]; sigma_enu (3,) [m]; offset_n (3,) [m ENU] the
    antenna's offset from the navigation point; vertical False drops the height row
    (a held vertical channel)."""
    north_m, east_m = fix.metres()
    off = np.zeros(3) if offset_n is None else offset_n
    z = [fix.lat + off[1] / north_m - lat, fix.lon + off[0] / east_m - lon, fix.h + off[2] - h]
    var = [(sigma_enu[1] / north_m) ** 2, (sigma_enu[0] / east_m) ** 2, sigma_enu[2] ** 2]
    k = 3 if vertical else 2
    return _rows(z[:k], [6, 7, 8][:k], var[:k], n)


def velocity_rows(fix, v_n, sigma_enu, n, offset_velocity=None, vertical=True):
    """A velocity fix (GNSS velocity, ZUPT): z = computed - measured v^n [m/s ENU]."""
    v = fix.v_n if offset_velocity is None else fix.v_n + offset_velocity
    z = v - np.asarray(v_n)
    sig = np.broadcast_to(np.asarray(sigma_enu, float), 3)
    k = 3 if vertical else 2
    return _rows(z[:k], [3, 4, 5][:k], sig[:k] ** 2, n)


def gnss_rows(fix, block, i, cfg, n, vertical=True):
    """Position and velocity rows of GNSS epoch i of ``block`` (the /aiding/gnss arrays);
    cfg: its attributes (position_noise, velocity_noise, lever_arm)."""
    lever = np.asarray(cfg["lever_arm"], float)
    off = fix.C_b_n @ lever
    off_v = fix.C_b_n @ np.cross(fix.omega_eb_b, lever)
    return (position_rows(fix, block["lat"][i], block["lon"][i], block["h"][i],
                          cfg["position_noise"], n, off, vertical)
            + velocity_rows(fix, block["v_n"][i], cfg["velocity_noise"], n, off_v, vertical))


def zupt_rows(fix, block, i, cfg, n, vertical=True):
    """Zero-velocity update: z = computed v^n - measured (0 + noise)."""
    return velocity_rows(fix, block["v_n"][i], cfg["noise"], n, vertical=vertical)


def known_position_rows(fix, block, i, cfg, n, vertical=True):
    """Known-position fix at standstill."""
    return position_rows(fix, block["lat"][i], block["lon"][i], block["h"][i],
                         np.broadcast_to(np.asarray(cfg["noise"], float), 3), n,
                         vertical=vertical)


def baro_rows(fix, block, i, cfg, n, bias_state, bias_hat):
    """Barometric height: the reading is h + b + noise; with the estimate b_hat removed,
    z = h' - (reading - b_hat) = dh - (b - b_hat), the bias state being b - b_hat
    (index ``bias_state``)."""
    H = np.zeros(n)
    H[8] = 1.0
    H[bias_state] = -1.0
    return [(float(fix.h - (block["h"][i] - bias_hat)), H, float(cfg["noise"]) ** 2)]


def odometer_rows(fix, block, i, cfg, n, sf_state, sf_hat):
    """Forward speed: the reading is (1 + s) v_y + noise; with the estimate s_hat,
    z = (C_{n'}^b v'^n)_y - reading / (1 + s_hat) and H = e_y^T C_n^b [-[v x], I] on (phi,
    dv), -v_y / (1 + s_hat) ~ -v_y on the scale-factor state s - s_hat (index
    ``sf_state``)."""
    C_n_b = fix.C_b_n.T
    H = np.zeros(n)
    H[PHI] = -(C_n_b @ skew(fix.v_n))[1]
    H[DV] = C_n_b[1]
    speed = (C_n_b @ fix.v_n)[1]
    H[sf_state] = -speed
    var = (float(cfg["noise"]) / (1.0 + sf_hat)) ** 2
    return [(float(speed - block["speed"][i] / (1.0 + sf_hat)), H, var)]


ROWS = {"gnss": gnss_rows, "zupt": zupt_rows, "position": known_position_rows,
        "odometer": odometer_rows}
