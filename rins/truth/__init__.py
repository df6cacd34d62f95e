"""The truth of a run: the vehicle, the turntable that turns the IMU on it, and the exact
ideal increments of every IMU sample.

* ``vehicle``: ``StaticVehicle`` and ``MovingVehicle`` (the ``Vehicle`` protocol below);
* ``schemes``: rotation schemes as data (the gimbal angles over time), the presets;
* ``turntable``: ``Turntable``, a scheme on a two-axis gimbal with encoder errors, axis
  non-orthogonality and lever arm; ``from_config`` builds one from a scenario block;
* ``closed_form``: ``ClosedFormTruth``, a static vehicle on a none/continuous-z table
  (the fast path, closed-form increments);
* ``general``: ``ChebyshevTruth``, any vehicle on any table (point rates integrated
  exactly by piecewise Chebyshev interpolation, ``rins.numerics.chebyshev``).

Both generators follow the ``Truth`` protocol, which is all ``rins.simulation`` uses.
Their numba kernels are in ``rins.core`` (vehicle, body_rates, gimbal, static_imu).
"""
from typing import Optional, Protocol

import numpy as np


class Vehicle(Protocol):
    """What a truth generator needs of a vehicle (SI units, ENU navigation frame)."""

    #: True when the vehicle moves (the position changes, the n frame turns with it)
    is_moving: bool
    #: times [s] where the body rates are not analytic (segment joins)
    breakpoints: np.ndarray
    #: fastest frequency of the motion [rad/s] (0 for a static vehicle)
    max_frequency: float
    #: span [s] on which the vehicle is defined (-inf, inf for a static one)
    t_begin: float
    t_end: float

    def body_rates(self, ts: np.ndarray, out: np.ndarray) -> None:
        """omega_ib^b [rad/s] into out[:, 0:3], f^b [m/s^2] into out[:, 3:6] at ts (n,)."""

    def navigation_states(self, t: np.ndarray) -> dict:
        """lat, lon, dlat, dlon [rad], h [m], v_n (N, 3) [m/s], q_b_n (N, 4) at t (N,)."""


class Truth(Protocol):
    """What ``rins.simulation.simulate`` needs of a truth generator."""

    #: a ``StaticRotatingIMU`` when the closed form applies (the batched Monte Carlo
    #: kernel takes its parameters), else None
    closed_form: Optional[object]
    #: the vehicle (a ``Vehicle``) whose motion the IMU feels
    vehicle: Vehicle

    def configure(self, threads: int = 2, read_ahead: bool = True) -> None:
        """Threads the generator may use and whether it reads ahead in the background."""

    def increments(self, k_first: int, dtheta: np.ndarray, dv: np.ndarray) -> None:
        """Ideal increments [rad, m/s] (n, 3) of samples k_first .. k_first + n - 1 in the
        IMU frame s; sample k covers (t_{k-1}, t_k], sample 0 covers (-dt, 0]."""

    def lever_arm_increments(self, k_first: int, n: int) -> Optional[np.ndarray]:
        """Integral [m/s] (n, 3) of the lever-arm specific force over the samples, or None."""

    def states(self, t: np.ndarray) -> dict:
        """True states at output times t (N,): the vehicle's navigation_states plus q_s_n,
        turntable_angles (N, 2) [rad] and q_s_b_measured (the encoders' reading)."""
