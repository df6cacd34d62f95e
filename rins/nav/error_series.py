"""Navigation errors of the computed solution against the truth.

Definitions (docs/conventions.md):

* phi [rad], ENU: the small rotation from the true n frame to the computed one,
  C_n^{n'} = I - [phi x]. From the IMU attitudes, C_{n'}^n = C_s^n (C_s^{n'})^T
  = exp([phi x]), i.e. phi = rotvec(q_s_n_true * conj(q_s_n_computed)).
* dv = v_computed - v_true, ENU [m/s]; dlat, dlon [rad], dh [m] computed minus true.
* Body attitude errors: heading, pitch, roll of C_b^{n'} = C_s^{n'} C_b^s(alpha)
  minus those of the true C_b^n, wrapped to (-pi, pi]. At level attitude the
  heading error equals +phi_U (with C_b^n = Rz(-psi) Rx Ry, a rotation of the
  computed frame by +phi_U about Up increases the heading read in it), and
  the heading error is what the plots label "heading error"; phi_U is labelled
  phi_U.
"""
import numpy as np

from .. import earth as _earth
from ..rotations import euler_from_quat, quat_conj, quat_multiply, rotvec_from_quat


def wrap_angle(a):
    """Wrap angles [rad] to (-pi, pi]."""
    return -np.mod(np.pi - np.asarray(a), 2.0 * np.pi) + np.pi


def attitude_error(q_s_n_true, q_s_n_nav):
    """phi (N, 3) [rad, ENU] from true and computed IMU attitude quaternions (N, 4)."""
    return rotvec_from_quat(quat_multiply(q_s_n_true, quat_conj(q_s_n_nav)))


def euler_angles(q_b_n):
    """(N, 3) heading, pitch, roll [rad] of body attitude quaternions (N, 4)."""
    return np.stack(euler_from_quat(q_b_n), -1)


def euler_error(q_b_n_true, q_b_n_nav, e_t=None, e_n=None):
    """(N, 3) heading, pitch, roll errors [rad], computed minus true, wrapped; e_t, e_n:
    the ``euler_angles`` of the two when the caller has them already (the same bits)."""
    e_t = euler_angles(q_b_n_true) if e_t is None else e_t
    e_n = euler_angles(q_b_n_nav) if e_n is None else e_n
    return wrap_angle(e_n - e_t)


def navigation_errors(truth, nav, earth, lat0, lon0, euler=(None, None)):
    """Error time series of ``nav`` against ``truth`` (dicts of arrays at the same times).

    Both carry ``q_s_n`` (N, 4), ``v_n`` (N, 3), ``dlat``, ``dlon`` [rad] as offsets
    from (lat0, lon0), ``h`` [m] and ``q_b_n`` (N, 4). Offsets are differenced
    directly so the sub-millimetre errors of an exact run keep their precision.
    Returns a dict with phi, dv, dlat, dlon, dh, euler (heading, pitch, roll),
    and north/east/horizontal position errors [m]. euler: the ``euler_angles`` of truth's
    and nav's q_b_n when the caller has them (``rins.simulation``: 0.035 s of a 60 h run).
    """
    dlat = nav["dlat"] - truth["dlat"]
    dlon = nav["dlon"] - truth["dlon"]
    # the longitude difference wrapped, where it needs it (a solution that drifted across
    # the antimeridian is a small error, not 2 pi); elsewhere untouched, so that an exact
    # run keeps its 1e-12 rad differences to the last bit
    far = np.abs(dlon) > np.pi
    if far.any():
        dlon = np.where(far, wrap_angle(dlon), dlon)
    lat = lat0 + truth["dlat"]
    r_m, r_n = _earth.radii_array(earth, np.sin(lat))
    north = dlat * (r_m + truth["h"])
    east = dlon * (r_n + truth["h"]) * np.cos(lat)
    return {
        "phi": attitude_error(truth["q_s_n"], nav["q_s_n"]),
        "dv": nav["v_n"] - truth["v_n"],
        "dlat": dlat,
        "dlon": dlon,
        "dh": nav["h"] - truth["h"],
        "euler": euler_error(truth["q_b_n"], nav["q_b_n"], *euler),
        "north": north,
        "east": east,
        "horizontal": np.hypot(north, east),
    }
