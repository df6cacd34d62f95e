"""Earth models: radii of curvature, normal gravity and Earth rate.

Two models share one parameter vector so that a single numba kernel serves both:

* ``wgs84``: the WGS-84 ellipsoid with Somigliana normal gravity and its
  second-order height correction (the model of the C reference in
  ``shared/limit``).
* ``spherical``: a sphere of radius R with constant gravity g, i.e. the model of
  the paper's Eq. (1) (R_M = R_N = R, g independent of position).

Parameter vector ``earth`` (float64[8], SI units)::

    [a, e2, omega_ie, g_e, k_s, gh1, gh2, gh3]

    a        equatorial radius [m]
    e2       first eccentricity squared [-]
    omega_ie Earth rotation rate [rad/s]
    g_e      normal gravity at the equator [m/s^2]
    k_s      Somigliana constant [-]: g0(L) = g_e (1 + k_s sin^2 L) / sqrt(1 - e2 sin^2 L)
    gh1, gh2, gh3  height correction: g = g0 (1 - (gh1 + gh2 sin^2 L) h + gh3 h^2)

For the spherical model e2 = k_s = gh* = 0, a = R and g_e = g, which reduces every
formula below to the constant-radius, constant-gravity case exactly.

Gravity here is the magnitude of the normal gravity vector (gravitation plus
centrifugal), which points along -Up of the local ENU frame.
"""
import math

import numpy as np

from .core import earth as _kernels

OMEGA_IE = 7.292115e-5          # rad/s, WGS-84 Earth rotation rate
A_WGS84 = 6378137.0             # m
F_WGS84 = 1.0 / 298.257223563
E2_WGS84 = F_WGS84 * (2.0 - F_WGS84)
GM_WGS84 = 3.986004418e14       # m^3/s^2
GE_WGS84 = 9.7803253359         # m/s^2, normal gravity at the equator
GP_WGS84 = 9.8321849378         # m/s^2, normal gravity at the poles
G0 = 9.80665                    # m/s^2, standard gravity (datasheet 'g')


def wgs84():
    """Parameter vector of the WGS-84 model (see module docstring)."""
    a, f = A_WGS84, F_WGS84
    b = a * (1.0 - f)
    k_s = b * GP_WGS84 / (a * GE_WGS84) - 1.0
    m = OMEGA_IE ** 2 * a ** 2 * b / GM_WGS84
    gh1 = 2.0 / a * (1.0 + f + m)
    gh2 = 2.0 / a * (-2.0 * f)
    gh3 = 3.0 / a ** 2
    return np.array([a, E2_WGS84, OMEGA_IE, GE_WGS84, k_s, gh1, gh2, gh3])


def spherical(radius=A_WGS84, gravity=G0, omega_ie=OMEGA_IE):
    """Parameter vector of a sphere of ``radius`` [m] with constant ``gravity`` [m/s^2]."""
    return np.array([radius, 0.0, omega_ie, gravity, 0.0, 0.0, 0.0, 0.0])


def from_scenario(earth_cfg):
    """Parameter vector for a scenario's ``earth`` block (a ``rins.config.records.Earth``)."""
    if earth_cfg.model == "wgs84":
        return wgs84()
    return spherical(earth_cfg.radius, earth_cfg.gravity)


def radii(earth, sin_lat):
    """Meridian and prime-vertical radii of curvature (R_M, R_N) [m] at sin(latitude):
    the kernels' formula (``rins.core.earth.radii_w``) run as Python on scalars, since
    the Python layer calls it a few times a run (compiled for those calls, the kernel
    took 0.1-0.2 s of a cold start, ``python -m tools.cold_start``)."""
    r_m, r_n, _ = _kernels.radii_w.py_func(earth, sin_lat)
    return r_m, r_n


def gravity(earth, sin_lat, height):
    """Magnitude of normal gravity [m/s^2] at sin(latitude) and ``height`` [m]: the
    kernel ``rins.core.earth.gravity`` run as Python on scalars (see ``radii``)."""
    return _kernels.gravity.py_func(earth, sin_lat, height)


def radii_array(earth, sin_lat):
    """``radii`` for arrays of sin(latitude): (R_M, R_N) [m]."""
    w = 1.0 - earth[1] * np.square(sin_lat)
    isq = 1.0 / np.sqrt(w)
    return earth[0] * (1.0 - earth[1]) * isq ** 3, earth[0] * isq


def omega_ie_n(earth, lat):
    """Earth rate in the ENU frame [rad/s] at latitude ``lat`` [rad] (array-friendly)."""
    lat = np.asarray(lat, dtype=float)
    z = np.zeros_like(lat)
    return np.stack([z, earth[2] * np.cos(lat), earth[2] * np.sin(lat)], axis=-1)


def gravity_n(earth, lat, height):
    """Normal gravity vector g^n in ENU [m/s^2] (points down: [0, 0, -g])."""
    lat = np.asarray(lat, dtype=float)
    g = np.vectorize(lambda s, h: gravity(earth, s, h))(np.sin(lat), height)
    z = np.zeros_like(g)
    return np.stack([z, z, -g], axis=-1)


def metres_per_radian(earth, lat, height):
    """(north, east) metres per radian of latitude and longitude at ``lat``, ``height``."""
    r_m, r_n = radii(earth, math.sin(lat))
    return r_m + height, (r_n + height) * math.cos(lat)
