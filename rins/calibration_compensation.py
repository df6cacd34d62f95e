"""The navigation computer's compensation of a calibrated IMU (``navigation.compensation:
CAL.yaml``, docs/calibration.md): the estimated deterministic errors removed from the
measured increments before they are mechanized; the truth keeps the simulated ones.

Per sample, x the measured increments (dtheta [rad], dv [m/s]), h the sample interval [s],
M = diag(scale_factor) + misalignment of each triad (``rins.sensors.model``'s model
inverted, its nonlinear terms taken at the measured increments, which leaves second-order
terms only)::

    dtheta_c = (I + M_g)^-1 [dtheta - eps h - (A_g/2)|dtheta| - G_g dv]
    dv_c     = (I + M_a)^-1 [dv - nabla h - (A_a/2)|dv| - K2 dv^2/h - l(dtheta_c)]

l the inner lever arms' term of ``rins.core.sensors.accel_calibration_terms`` (the
sample's mean rate, its change from the sample before), evaluated on the compensated
rates. Python layer, numpy over a chunk; the state (the previous sample's rate) carries
across chunks, so the calls go in sample order."""
import numpy as np


class Compensation:
    """The compensation of a calibrated ``imu`` (a ``rins.config.records.Imu``: the
    CAL.yaml's block, SI) at sample interval ``dt`` [s]; ``apply(dtheta, dv)`` in place."""

    def __init__(self, imu, dt):
        g, a = imu.gyro, imu.accel
        self.dt = float(dt)
        self.inv_g = np.linalg.inv(np.eye(3) + np.diag(g.scale_factor) + g.misalignment)
        self.inv_a = np.linalg.inv(np.eye(3) + np.diag(a.scale_factor) + a.misalignment)
        self.eps = np.asarray(g.bias, dtype=float)
        self.nabla = np.asarray(a.bias, dtype=float)
        self.half_asym_g = 0.5 * np.asarray(g.scale_factor_asymmetry, dtype=float)
        self.half_asym_a = 0.5 * np.asarray(a.scale_factor_asymmetry, dtype=float)
        self.G = np.asarray(g.g_sensitivity, dtype=float)
        self.K2 = np.asarray(a.quadratic, dtype=float)
        self.R = np.asarray(a.inner_lever_arm, dtype=float)
        self.lever = bool(self.R.any())
        self.w_prev = None

    def apply(self, dtheta, dv):
        """Compensate the measured increments (n, 3) of consecutive samples in place."""
        h = self.dt
        x = dtheta - self.eps * h - self.half_asym_g * np.abs(dtheta) - dv @ self.G.T
        dtheta[:] = x @ self.inv_g.T
        y = dv - self.nabla * h - self.half_asym_a * np.abs(dv) - self.K2 * dv * dv / h
        if self.lever:
            w = dtheta / h
            prev = w[:1] if self.w_prev is None else self.w_prev[None, :]
            dw = np.diff(np.vstack([prev, w]), axis=0)
            self.w_prev = w[-1].copy()
            ww = np.sum(w * w, axis=1)
            for i in range(3):
                r = self.R[i]
                # [omega (omega . r) - |omega|^2 r + d omega x r]_i
                y[:, i] -= (w[:, i] * (w @ r) - ww * r[i]) * h + np.cross(dw, r)[:, i]
        dv[:] = y @ self.inv_a.T
