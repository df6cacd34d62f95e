"""Coning and sculling coefficients of the N-sample attitude and velocity updates.

The tables the mechanization kernels read (``KTAB``) and the exact fractions they come
from (``CONING_COEFFS``; both defined beside the kernel, ``rins.core.strapdown_nsample``,
and named here), Miller's set and the asymptotic drift constants; the error theory of these algorithms (drift under classic coning, sculling error,
the sympy derivation of the optimal sets) is ``rins.theory.coning``, the derivations
docs/coning.md.

One attitude update spans T = N h (h the IMU sample interval) and uses the N gyro
increments theta_1 .. theta_N of that interval::

    phi = sum_i theta_i + sum_{i<j} k_ij theta_i x theta_j

and the velocity update the same k_ij on theta_i x v_j + v_i x theta_j (Ignagni 1998
duality). Families (the ``family`` argument of the kernel, ``FAMILIES``):

* 0 ``previous``: N = 1 plus the previous sample, phi = theta_1 + theta_0 x theta_1 / 12.
* 1 ``ignagni``: N = 1 .. 4 samples of the update only, Ignagni's (1990) optimal
  coefficients (N = 1: no correction).
"""
from fractions import Fraction as F

import numpy as np

# the kernel's own table and the exact fractions it is made of live beside the kernel:
# rins.core imports nothing above it
from ..core.strapdown_nsample import CONING_COEFFS, KTAB, MAX_NSUB  # noqa: F401

FAMILIES = {"previous": 0, "ignagni": 1}

# Miller (1983) three-sample algorithm, the 33/80, 57/80 set: exact to x^3 only
# under classic coning, so worse than Ignagni's N=3 (kept for comparison).
MILLER3 = {(0, 1): F(57, 80), (1, 2): F(57, 80), (0, 2): F(33, 80)}
PREVIOUS_COEFF = F(1, 12)          # theta_{k-1} x theta_k

# drift ~ -a^2 Omega (Omega T)^(2N) / C  (T = N h; previous family: T = h)
ASYMPTOTIC_C = {("ignagni", 1): 12, ("ignagni", 2): 960, ("ignagni", 3): 204120,
                ("ignagni", 4): 82575360, ("previous", 1): 60}


def coefficient_matrix(nsub, family="ignagni", coeffs=None):
    """(nsub, nsub) float array k[i, j] (i < j) of the N-sample algorithm."""
    if family == "previous":
        raise ValueError("the previous-sample family has one coefficient, PREVIOUS_COEFF")
    c = CONING_COEFFS[nsub] if coeffs is None else coeffs
    k = np.zeros((nsub, nsub))
    for (i, j), v in c.items():
        k[i, j] = float(v)
    return k


def separation_sums(coeffs, nsub):
    """K_m = sum_{j-i=m} k_ij, m = 1 .. nsub-1 (Fractions)."""
    K = [F(0)] * nsub
    for (i, j), v in coeffs.items():
        K[j - i] += v
    return K[1:]
