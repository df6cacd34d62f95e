"""The baro-aided vertical channel (``navigation.vertical: baro``): a third-order damping
loop that feeds the difference between the computed and the barometric height back into
the height, the vertical velocity and an estimate of the vertical acceleration error.

The loop (Titterton & Weston, *Strapdown Inertial Navigation Technology*, 2nd ed., 2004,
Sec. 4.3.2, "the third-order baro-inertial loop"; Widnall & Sinha, "Optimizing the gains
of the baro-inertial vertical channel", J. Guidance and Control 3(2), 1980), with
dh = h_computed - h_baro:

    h'   = vU - k1 dh
    vU'  = ... - k2 dh - a
    a'   = k3 dh

The free channel's error obeys dh'' = 2 (g/R) dh (the height dependence of gravity, the
instability of the free channel); with the loop the error's characteristic polynomial is
s^3 + k1 s^2 + (k2 - 2 g/R) s + k3. The gains here put its three roots at -1/tau:

    k1 = 3 / tau,   k2 = 3 / tau^2 + 2 g / R,   k3 = 1 / tau^3

(tau = ``navigation.baro_time_constant``, 100 s by default: fast enough to hold the
channel, slow enough that the baro noise is averaged over ~tau). The loop runs at the baro
rate: after the mechanization has reached each baro epoch the corrections over the
epoch's interval T are applied (T << tau, so this is the continuous loop to O(T / tau)).
"""
import numpy as np

from ..core.earth import gravity, radii


class BaroLoop:
    """The loop's gains and its third state. earth: the parameter vector; lat [rad], h [m]
    where g/R is taken (the run's site); tau [s] the time constant; T [s] the baro epoch
    interval."""

    def __init__(self, earth, lat, h, tau, T):
        r_m, r_n = radii(earth, np.sin(lat))
        g = gravity(earth, np.sin(lat), h)
        R = np.sqrt(r_m * r_n) + h
        self.tau, self.T = float(tau), float(T)
        self.k1 = 3.0 / tau
        self.k2 = 3.0 / tau ** 2 + 2.0 * g / R
        self.k3 = 1.0 / tau ** 3
        self.accel = 0.0            # a [m/s^2]: the estimated vertical acceleration error

    def correct(self, state, h_baro, hist=None):
        """Apply one epoch's feedback to ``state`` (the kernels' state vector: vU at 6, h
        at 9) given the baro height h_baro [m]; ``hist`` (the N-sample kernel's history:
        previous vU at 8, previous h at 11) moves with it, so that its extrapolation does
        not see the correction as motion."""
        T = self.T
        dh = state[9] - h_baro
        d_h = -self.k1 * dh * T
        d_v = -(self.k2 * dh + self.accel) * T
        self.accel += self.k3 * dh * T
        state[9] += d_h
        state[6] += d_v
        if hist is not None:
            hist[11] += d_h
            hist[8] += d_v
