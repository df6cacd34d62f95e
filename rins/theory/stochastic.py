"""Covariance of the navigation errors under the stochastic sensor biases (linear theory).

Model: the static-base error model of Eq. (1) augmented with dlam
(``rins.theory.linear.F_augmented``; states ``[dVE, dVN, dL, phiE, phiN, phiU, dlam]`` in
m/s, m/s, rad, rad, rad, rad, rad; ENU) driven by the sensor errors resolved in n through
the turntable, ``eps^n = C_s^n(t) eps^s``, ``nabla^n = C_s^n(t) nabla^s`` (the paper's
input ``u = [nabla_E, nabla_N, 0, -eps^n]``, ``inputs_from_sensor_errors``), with
``C_s^n(t) = C_b^n Rz(alpha0 + omega_c t)``, and the biases the Gauss-Markov states of
``rins.sensors.processes.gm_components`` (one per axis, or three for the flicker-like
sum): b' = -b/T + w, E[w w] = 2 sigma^2 / T, starting from their steady variance, plus
the white noise (ARW, VRW) as white inputs. Vertical channel not modelled.

Two routes to P(t):

* ``method="rotating"`` (exact): the bias states resolved in b, beta = Rz(alpha) b, obey
  beta' = (omega_c [e_z x] - 1/T) beta + Rz w, which is time-invariant when the x and y
  axes have the same parameters (the usual scalar keys): then the whole system is
  linear time-invariant and P advances by the Van Loan discretisation
  ``expm([[-A, Q], [0, A^T]] h)`` over each output interval, exact for any h.
* ``method="stepped"``: the bias states in s, A(t) frozen at each step's midpoint
  (second order in omega_c h), any per-axis parameters; with small steps it is the
  brute-force check of the first (tests/theory/test_stochastic.py).
"""
import numpy as np
from scipy.linalg import expm

from ..earth import OMEGA_IE
from ..rotations import Rz
from .attitude import attitude_errors_from_phi
from .linear import F_augmented

N_NAV = 7


def _cross_z(w):
    return np.array([[0.0, -w, 0.0], [w, 0.0, 0.0], [0.0, 0.0, 0.0]])


def _layout(gyro, accel):
    """Bias-state blocks: [(sensor 0|1, component m, T (3,), sigma (3,))]."""
    blocks = []
    for s, comps in enumerate((gyro, accel)):
        n = max((len(c) for c in comps), default=0)
        for m in range(n):
            T = np.array([c[m][0] if m < len(c) else 1.0 for c in comps])
            sig = np.array([c[m][1] if m < len(c) else 0.0 for c in comps])
            blocks.append((s, m, T, sig))
    return blocks


def _system(lat, R, g, C_in, omega_rot, blocks, white_g, white_a, omega_ie):
    """(A, Qc, P0) with bias blocks entering through C_in (3x3: bias frame -> n);
    omega_rot: the rotation of the bias frame (rotating route) or 0."""
    n = N_NAV + 3 * len(blocks)
    A = np.zeros((n, n))
    Q = np.zeros((n, n))
    P0 = np.zeros((n, n))
    A[:N_NAV, :N_NAV] = F_augmented(lat, R, g, omega_ie)
    for j, (s, _, T, sig) in enumerate(blocks):
        b = slice(N_NAV + 3 * j, N_NAV + 3 * j + 3)
        if s == 0:
            A[3:6, b] = -C_in                        # d_omega = -eps^n
        else:
            A[0:2, b] = C_in[0:2]                    # d_f = +nabla^n (E, N)
        A[b, b] = omega_rot * _cross_z(1.0) - np.diag(1.0 / T)
        Q[b, b] = np.diag(2.0 * sig ** 2 / T)
        P0[b, b] = np.diag(sig ** 2)
    Q[3:6, 3:6] += C_in @ np.diag(np.asarray(white_g) ** 2) @ C_in.T
    Q[0:2, 0:2] += (C_in @ np.diag(np.asarray(white_a) ** 2) @ C_in.T)[0:2, 0:2]
    return A, Q, P0


def van_loan_block(A, Q, h, scale):
    """Van Loan's matrix [[-A, Q], [0, A^T]] h (2n, 2n) of x' = A x + w, E[w w] = Q, over
    h, in scaled states x = scale * x~; its exponential E gives ``van_loan_result``."""
    n = A.shape[0]
    As = A * (1.0 / scale)[:, None] * scale[None, :]
    Qs = Q / np.outer(scale, scale)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -As
    M[:n, n:] = Qs
    M[n:, n:] = As.T
    M *= h
    return M


def van_loan_result(E):
    """(Phi, Qd) from the exponential E of ``van_loan_block``."""
    n = E.shape[0] // 2
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    return Phi, 0.5 * (Qd + Qd.T)


def _van_loan(A, Q, h, scale):
    """(Phi, Qd) of x' = A x + w, E[w w] = Q, over h, in scaled states x = scale * x~."""
    return van_loan_result(expm(van_loan_block(A, Q, h, scale)))


def _scales(lat, R, g, blocks, n):
    s = np.ones(n)
    s[0:2] = np.sqrt(g * R)
    for j, (_, _, _, sig) in enumerate(blocks):
        s[N_NAV + 3 * j:N_NAV + 3 * j + 3] = max(float(np.max(sig)), 1e-30)
    return s


def covariance(lat, R, g, C_b_n, omega_c, alpha0, gyro, accel, t, white_g=(0, 0, 0),
               white_a=(0, 0, 0), omega_ie=OMEGA_IE, method="auto", step=None):
    """P(t) (len(t), 7, 7) of the navigation states, t increasing from 0 [s].

    gyro, accel: per axis the [(T_m, sigma_m)] Gauss-Markov components of the bias
    [rad/s, m/s^2] (``rins.sensors.processes.gm_components``); white_g, white_a (3,) the
    white densities [rad/sqrt(s), m/s/sqrt(s)]; C_b_n (3, 3) the body attitude; omega_c
    [rad/s], alpha0 [rad] the table about z. method: "rotating" (exact, x and y axes
    alike), "stepped" (midpoint steps of ``step`` s, default period / 64 or 60 s), "auto"
    (rotating when it applies)."""
    t = np.asarray(t, dtype=float)
    blocks = _layout(gyro, accel)
    alike = all(b[2][0] == b[2][1] and b[3][0] == b[3][1] for b in blocks) and \
        white_g[0] == white_g[1] and white_a[0] == white_a[1]
    if method == "auto":
        method = "rotating" if alike else "stepped"
    if method == "rotating" and not alike:
        raise ValueError("the rotating route needs equal x and y parameters")
    n = N_NAV + 3 * len(blocks)
    R0 = Rz(alpha0)
    if method == "rotating":
        A, Q, P0 = _system(lat, R, g, C_b_n, omega_c, blocks, white_g, white_a, omega_ie)
        T0 = np.eye(n)                              # beta(0) = Rz(alpha0) b(0)
        for j in range(len(blocks)):
            b = slice(N_NAV + 3 * j, N_NAV + 3 * j + 3)
            T0[b, b] = R0
        P = T0 @ P0 @ T0.T
        scale = _scales(lat, R, g, blocks, n)
        # steps of at most 600 s and 2 T: the Van Loan matrix holds -A, whose e^(h/T)
        # must stay far from overflow
        h_max = min([600.0] + [2.0 * float(np.min(b[2])) for b in blocks])
        out = np.empty((t.size, N_NAV, N_NAV))
        cache = {}
        tc, Ps = 0.0, P / np.outer(scale, scale)
        for i, ti in enumerate(t):
            while tc < ti - 1e-9:
                h = min(h_max, ti - tc)
                key = round(h, 9)
                if key not in cache:
                    cache[key] = _van_loan(A, Q, h, scale)
                Phi, Qd = cache[key]
                Ps = Phi @ Ps @ Phi.T + Qd
                tc += h
            out[i] = (Ps * np.outer(scale, scale))[:N_NAV, :N_NAV]
        return out
    if step is None:
        step = 2 * np.pi / abs(omega_c) / 64 if omega_c else 60.0
    step = min([step] + [2.0 * float(np.min(b[2])) for b in blocks])
    scale = _scales(lat, R, g, blocks, n)
    _, _, P0 = _system(lat, R, g, C_b_n, 0.0, blocks, white_g, white_a, omega_ie)
    Ps = P0 / np.outer(scale, scale)
    out = np.empty((t.size, N_NAV, N_NAV))
    tc = 0.0
    for i, ti in enumerate(t):
        while tc < ti - 1e-9:
            h = min(step, ti - tc)
            C = C_b_n @ Rz(alpha0 + omega_c * (tc + 0.5 * h))
            A, Q, _ = _system(lat, R, g, C, 0.0, blocks, white_g, white_a, omega_ie)
            Phi, Qd = _van_loan(A, Q, h, scale)
            Ps = Phi @ Ps @ Phi.T + Qd
            tc += h
        out[i] = (Ps * np.outer(scale, scale))[:N_NAV, :N_NAV]
    return out


def heading_row(heading, pitch, roll):
    """Row r with heading error = r @ phi (the body heading error, linear in phi)."""
    return np.array([attitude_errors_from_phi(np.eye(3)[k], heading, pitch, roll)[0]
                     for k in range(3)])


#: s: the correlation time of a Gauss-Markov component that stands for a random constant
#: (the turn-on bias with ``turn_on=True``): e^(-t/T) = 1 - 1e-7 at 28 h
RANDOM_CONSTANT_T = 1e12


def covariance_for_scenario(sc, t, method="auto", turn_on=False):
    """Standard deviations of the latitude error [rad] and the body heading error [rad] at
    times t, and P, for a static scenario with a none/continuous table about z: the
    bias-instability and white terms of its IMU (random walks and the deterministic terms
    are not in it). turn_on: also the turn-on biases, random constants in the s frame (a
    Gauss-Markov component of T = RANDOM_CONSTANT_T and their 1-sigma per axis)."""
    from .. import earth as _earth
    from ..sensors.processes import gm_components
    from .attitude import C_b_n_from_euler
    if sc.earth.model == "spherical":
        R, g = sc.earth.radius, sc.earth.gravity
    else:
        lat = sc.site.latitude
        r_m, r_n = _earth.radii_array(_earth.wgs84(), np.sin(lat))
        R = float(np.sqrt(r_m * r_n))
        g = float(_earth.gravity(_earth.wgs84(), float(np.sin(lat)), 0.0))
    att = sc.attitude
    C = C_b_n_from_euler(att.heading, att.pitch, att.roll)
    comps = [[gm_components(s.bias_model, s.bias_instability[j], s.bias_correlation_time[j])
              for j in range(3)] for s in (sc.imu.gyro, sc.imu.accel)]
    if turn_on:
        for c, s in zip(comps, (sc.imu.gyro, sc.imu.accel)):
            for j in range(3):
                if s.turn_on_bias[j] > 0:
                    c[j] = list(c[j]) + [(RANDOM_CONSTANT_T, float(s.turn_on_bias[j]))]
    omega_c = sc.turntable.rate if sc.turntable.scheme == "continuous" else 0.0
    P = covariance(sc.site.latitude, R, g, C, omega_c, sc.turntable.start_angle, comps[0],
                   comps[1], t, sc.imu.gyro.noise, sc.imu.accel.noise, method=method)
    r = heading_row(att.heading, att.pitch, att.roll)
    return {"dL": np.sqrt(P[:, 2, 2]),
            "heading": np.sqrt(np.einsum("i,tij,j->t", r, P[:, 3:6, 3:6], r)), "P": P}
