"""Coning and sculling drift of each mechanization family: measured, exact, published.

    .venv/bin/python -m tools.coning_table        (from the repository root)

Classic coning (half-angle 1e-3 rad) and sculling (3e-4 rad, 1 m/s^2) at Omega h = 2 pi/24,
h = 0.01 s, 1200 s of motion, through the N-sample kernel
(rins.core.strapdown_nsample.mechanize_nsample); exact and published values from
rins.theory.coning. The same case as tests/nav/test_coning.py (which asserts the
measurement within 5 % of the published value), defined here on its own.
"""
import numpy as np

from rins.nav.coning import FAMILIES
from rins.theory import coning as C
from rins.theory.coning import measured_coning_drift, measured_sculling_error

H = 0.01                     # IMU sample interval [s]
P = 24                       # samples per coning/sculling period: Omega h = 2 pi / 24
N_PERIODS = 5000             # 1200 s of motion
A_CONE = 1e-3                # half-cone angle [rad]
A_SCUL, B_SCUL = 3e-4, 1.0   # sculling angle [rad] and acceleration [m/s^2]
OMEGA = 2.0 * np.pi / (P * H)


def main():
    print(f"{'algorithm':<10}{'coning meas':>14}{'exact':>14}{'published':>14}{'m/p':>7}"
          f"{'sculling meas':>16}{'exact':>14}{'published':>14}{'m/p':>7}")
    for name, (fam, nsub) in zip(C.ALGORITHM_IDS, C.ALGORITHMS):
        family = FAMILIES[fam]
        cm = measured_coning_drift(A_CONE, OMEGA, H, P, N_PERIODS, nsub, family)[0]
        ce = C.coning_drift_exact(A_CONE, OMEGA, H, nsub, fam)
        cp = C.coning_drift_asymptotic(A_CONE, OMEGA, H, nsub, fam)
        sm = measured_sculling_error(A_SCUL, B_SCUL, OMEGA, H, P, N_PERIODS, nsub, family)
        se = C.sculling_error_exact(A_SCUL, B_SCUL, OMEGA, H, nsub, fam)
        sp = C.sculling_error_asymptotic(A_SCUL, B_SCUL, OMEGA, H, nsub, fam)
        print(f"{name:<10}{cm:>14.5e}{float(ce):>14.5e}{cp:>14.5e}{cm / cp:>7.3f}"
              f"{sm:>16.5e}{float(se):>14.5e}{sp:>14.5e}{sm / sp:>7.3f}")


if __name__ == "__main__":
    main()
