"""Earth model kernels: radii of curvature and normal gravity at a point (numba).

The parameter vector ``earth`` (float64[8], SI) is described in ``rins.earth``, which
builds it and holds the array versions of these formulas for the Python layer."""
import math

from numba import njit


@njit(cache=True, nogil=True, inline="always")
def radii_w(earth, sin_lat):
    """(R_M, R_N) [m] at sin(latitude) and w = 1 - e2 sin^2 L, which their latitude
    derivatives divide by (dR_N/dL = R_N e2 sin L cos L / w, dR_M/dL = 3 R_M e2 sin L
    cos L / w)."""
    w = 1.0 - earth[1] * sin_lat * sin_lat
    isq = 1.0 / math.sqrt(w)
    r_n = earth[0] * isq
    r_m = earth[0] * (1.0 - earth[1]) * isq * isq * isq
    return r_m, r_n, w


# fastmath given, not left out: see the fastmath rule in rins/core/__init__.py
@njit(cache=True, fastmath=False)
def radii(earth, sin_lat):
    """Meridian and prime-vertical radii of curvature (R_M, R_N) [m] at sin(latitude)."""
    r_m, r_n, _ = radii_w(earth, sin_lat)
    return r_m, r_n


@njit(cache=True, fastmath=False)
def gravity(earth, sin_lat, height):
    """Magnitude of normal gravity [m/s^2] at sin(latitude) and ``height`` [m]."""
    s2 = sin_lat * sin_lat
    g0 = earth[3] * (1.0 + earth[4] * s2) / math.sqrt(1.0 - earth[1] * s2)
    return g0 * (1.0 - (earth[5] + earth[6] * s2) * height + earth[7] * height * height)
