"""Closed-form ideal IMU output of a static vehicle (numba kernel): exact angle and velocity increments in the IMU frame s.

A real IMU delivers, per sample k covering (t_{k-1}, t_k] with t_k = k dt,

    dtheta_k = integral of omega_is^s dt      [rad]
    dv_k     = integral of f^s dt             [m/s]

(not rates sampled at points). For a static vehicle with the IMU turning about
its z axis at omega_c from alpha0,

    C_n_s(t)      = Rz(-alpha(t)) C_n_b,        alpha(t) = alpha0 + omega_c t
    omega_is^s(t) = Rz(-alpha(t)) w_b + [0, 0, omega_c],   w_b = C_n_b omega_ie_n
    f^s(t)        = Rz(-alpha(t)) f_b,                     f_b = C_n_b f_n

and the integrals are closed form: with alpha_m the angle at mid-interval and
sigma = 2 sin(omega_c dt / 2) / omega_c (sigma = dt when omega_c = 0),

    integral cos(alpha) = sigma cos(alpha_m),  integral sin(alpha) = sigma sin(alpha_m).

Sample 0 covers (-dt, 0]: the IMU runs before navigation starts, so the
mechanization's two-sample algorithms have a previous sample at t = 0.
"""


import math

from numba import njit


RESYNC = 256   # samples between exact evaluations of the phase


# fastmath given, not left out: see the fastmath rule in rins/core/__init__.py; nogil: a
# threaded run measures the next chunk while the caller post-processes (rins.simulation)
@njit(cache=True, nogil=True, error_model="numpy", fastmath=False)
def static_rotating_increments(k_first, dt, alpha0, omega_c, w_b, f_b, dtheta, dv):
    """Fill ``dtheta``, ``dv`` (n, 3) with the exact increments of samples k_first..k_first+n-1.

    dt [s]; alpha0 [rad], omega_c [rad/s] turntable; w_b [rad/s], f_b [m/s^2]
    Earth rate and specific force in body axes (constant for a static vehicle).

    cos/sin of the mid-interval angle are advanced by a rotation recurrence and
    recomputed exactly at every sample index that is a multiple of RESYNC (the
    recurrence then drifts by < 1e-13 relative); a chunk that starts between
    two such indices replays the recurrence from the last one, so the values do
    not depend on where chunks start.
    """
    n = dtheta.shape[0]
    h = 0.5 * omega_c * dt
    sigma = dt * (math.sin(h) / h if abs(h) > 1e-8 else 1.0 - h * h / 6.0)
    wz = (w_b[2] + omega_c) * dt
    fz = f_b[2] * dt
    step = omega_c * dt
    cD = math.cos(step)
    sD = math.sin(step)
    k_sync = k_first - k_first % RESYNC
    am = alpha0 + step * (k_sync - 0.5)
    c = math.cos(am)
    s = math.sin(am)
    for k in range(k_sync, k_first):
        c, s = c * cD - s * sD, s * cD + c * sD
    for i in range(n):
        k = k_first + i
        if i > 0:
            if k % RESYNC == 0:
                # the phase is recomputed from k, not accumulated, so that its
                # error does not grow with the run length
                am = alpha0 + step * (k - 0.5)
                c = math.cos(am)
                s = math.sin(am)
            else:
                c, s = c * cD - s * sD, s * cD + c * sD
        dtheta[i, 0] = sigma * (c * w_b[0] + s * w_b[1])
        dtheta[i, 1] = sigma * (-s * w_b[0] + c * w_b[1])
        dtheta[i, 2] = wz
        dv[i, 0] = sigma * (c * f_b[0] + s * f_b[1])
        dv[i, 1] = sigma * (-s * f_b[0] + c * f_b[1])
        dv[i, 2] = fz
