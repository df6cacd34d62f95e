"""The closed-form truth of a static vehicle on a turntable turning about z at a constant
rate (or not at all) with an ideal mechanism: the fast path.

Per sample k over (t_{k-1}, t_k], dtheta_k and dv_k are the exact integrals of
omega_is^s and f^s (the kernel ``rins.core.static_imu.static_rotating_increments``, its
formulas in that module's docstring); sample 0 covers (-dt, 0]."""
import numpy as np

from ..core.static_imu import static_rotating_increments
from ..rotations import Rz, quat_from_dcm, quat_multiply, quat_z


class StaticRotatingIMU:
    """Exact increments of an IMU on a turntable on a static vehicle.

    ``vehicle`` is a ``rins.truth.vehicle.StaticVehicle``; ``alpha0`` [rad] and
    ``omega_c`` [rad/s] the turntable; ``dt`` [s] the sample interval.
    """

    def __init__(self, vehicle, alpha0, omega_c, dt):
        self.dt = float(dt)
        self.alpha0 = float(alpha0)
        self.omega_c = float(omega_c)
        C_n_b = vehicle.C_b_n.T
        self.w_b = np.ascontiguousarray(C_n_b @ vehicle.omega_ie_n)
        self.f_b = np.ascontiguousarray(C_n_b @ vehicle.f_n)

    def increments(self, k_first, dtheta, dv):
        """Fill preallocated (n, 3) arrays with samples k_first, ..., k_first + n - 1."""
        static_rotating_increments(k_first, self.dt, self.alpha0, self.omega_c,
                                   self.w_b, self.f_b, dtheta, dv)

    def rates(self, t):
        """omega_is^s(t) [rad/s] and f^s(t) [m/s^2] at times t (..., ) -> (..., 3) each.

        Point values from the rotation matrices, for checking the increments by
        quadrature (an independent route to the closed form above).
        """
        a = self.alpha0 + self.omega_c * np.asarray(t, dtype=float)
        C_b_s = np.swapaxes(Rz(a), -1, -2)
        w = C_b_s @ self.w_b + np.array([0.0, 0.0, self.omega_c])
        f = C_b_s @ self.f_b
        return w, f


class ClosedFormTruth:
    """Static vehicle, turntable none/continuous about z, ideal mechanism: the ``Truth``
    protocol of ``rins.truth`` by closed form.

    vehicle: a ``StaticVehicle``; alpha0 [rad] the table angle at t = 0, omega_c [rad/s]
    its rate; dt [s]. ``closed_form`` is the ``StaticRotatingIMU`` whose parameters the
    batched kernel of ``rins.montecarlo`` takes."""

    def __init__(self, vehicle, alpha0, omega_c, dt):
        self.vehicle = vehicle
        self.alpha0, self.omega_c = alpha0, omega_c
        self.imu = StaticRotatingIMU(vehicle, alpha0, omega_c, dt)
        self.closed_form = self.imu
        self.q_b_n = quat_from_dcm(vehicle.C_b_n)

    def configure(self, threads=2, read_ahead=True):
        """Nothing to configure: the closed form runs in the caller's thread."""

    def increments(self, k_first, dtheta, dv):
        self.imu.increments(k_first, dtheta, dv)

    def lever_arm_increments(self, k_first, n):
        return None

    def states(self, t):
        n = t.shape[0]
        alpha = self.alpha0 + self.omega_c * t
        lat, lon, h = self.vehicle.position(t)
        q_b = np.broadcast_to(self.q_b_n, (n, 4))
        q_sb = quat_z(alpha)
        return {"lat": lat, "lon": lon, "dlat": np.zeros(n), "dlon": np.zeros(n), "h": h,
                "v_n": self.vehicle.velocity_n(t), "q_s_n": quat_multiply(q_b, q_sb),
                "q_b_n": np.array(q_b), "turntable_angles": np.column_stack([alpha, np.zeros(n)]),
                "q_s_b_measured": q_sb}
