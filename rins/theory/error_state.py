"""The error-state model for filters: F(t), G(t), Q of the 15-state INS error model.

State (``ErrorStateModel.names``), computed minus true, the signs of docs/conventions.md
and ``rins.theory.linear``:

    phi   [rad]   (3) misalignment E, N, U: C_n^{n'} = I - [phi x]
    dv    [m/s]   (3) velocity error E, N, U
    dL, dlam [rad], dh [m]  latitude, longitude, height error
    b_g   [rad/s] (3) gyro bias, IMU frame s (a gyro that reads too high has b_g > 0)
    b_a   [m/s^2] (3) accelerometer bias, IMU frame s
    ...   optional: first-order Gauss-Markov bias states (``Markov``, three per process),
          gyro and accelerometer scale-factor errors (three each, [-]), misalignments
          (the six off-diagonal terms of each triad's matrix M [rad], in the order of
          ``PAIRS``) and the gyros' g-sensitivity (the nine terms of G_g [rad/s per
          m/s^2], row-major): measured = (I + diag(sf) + M) true + G_g f + bias

Continuous model x' = F(t) x + G(t) w, E[w w^T] = Q delta(t - t'), with w = [gyro white
noise (s), accel white noise (s), bias random walks, Gauss-Markov drives]. On a moving
base with the IMU turned by the table (the reference trajectory: L, h, v^n, f^n, C_s^n and,
for scale factors, omega_is^s and f^s), with R_M, R_N of the Earth model at the true
latitude, omega_ie^n = [0, W cos L, W sin L], omega_en^n = [-vN/(R_M+h), vE/(R_N+h),
vE tan L/(R_N+h)]:

    phi' = -omega_in^n x phi + d(omega_in^n) - C_s^n (b_g + w_g + ...)
    dv'  =  f^n x phi + v^n x (2 d(omega_ie^n) + d(omega_en^n))
            - (2 omega_ie^n + omega_en^n) x dv + dg^n + C_s^n (b_a + w_a + ...)
    dL'  =  dvN/(R_M+h) - vN dh/(R_M+h)^2
    dlam' = dvE sec L/(R_N+h) + vE sec L tan L dL/(R_N+h) - vE sec L dh/(R_N+h)^2
    dh'  =  dvU

with d(omega_ie^n) = [0, -W sin L dL, W cos L dL], d(omega_en^n) its derivative in dv, dL,
dh, and dg^n = [0, 0, -(dg/dh) dh] (the height dependence of normal gravity, which makes
the free vertical channel unstable; its latitude dependence, ~5e-2 m/s^2/rad, and the
radii's, are second order and left out). ``vertical="fixed"`` (rins's
``navigation.vertical: fixed``, the channel held at the truth) zeroes the dvU and dh rows.

On a static base (v = 0, f^n = [0, 0, g]), sphere, h = 0, no biases, the phi, dvE, dvN,
dL, dlam block is the paper's Eq. (1) (``rins.theory.linear.F_matrix``, ``F_augmented``;
tests/theory/test_error_state.py). ``discretize`` is Van Loan's exact (Phi, Q_d) over a
step; ``propagate`` steps along a reference trajectory with F and G at mid-step.
``reference_trajectory`` evaluates the trajectory of a scenario from its exact truth, and
the measurement matrices of the aiding sensors are at the end.
"""
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm

from .. import earth as _earth
from ..core.earth import gravity, radii

BASE_NAMES = ("phiE", "phiN", "phiU", "dvE", "dvN", "dvU", "dL", "dlam", "dh",
              "bgx", "bgy", "bgz", "bax", "bay", "baz")
PHI, DV, POS, BG, BA = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 15)
#: (row, column) of the misalignment terms, the order of docs/scenario.md: xy, xz, yx, yz, zx, zy
PAIRS = ((0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1))
#: the axis labels of each kind of appended block
AXES = {3: tuple("xyz"), 6: ("xy", "xz", "yx", "yz", "zx", "zy"),
        9: ("xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz")}


def skew(v):
    """[v x] (3, 3)."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


@dataclass(frozen=True)
class Markov:
    """A first-order Gauss-Markov bias process on each axis, b' = -b / tau + w, steady
    standard deviation sigma (3,) [rad/s or m/s^2], correlation time tau (3,) [s];
    q = 2 sigma^2 / tau. Adds three states."""
    sigma: np.ndarray
    tau: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "sigma", np.broadcast_to(np.asarray(self.sigma, float), 3))
        object.__setattr__(self, "tau", np.broadcast_to(np.asarray(self.tau, float), 3))
        if np.any(self.tau <= 0):
            raise ValueError(f"Markov: tau must be > 0, got {self.tau}")


@dataclass(frozen=True)
class NavPoint:
    """The reference trajectory at one time: lat [rad], h [m], v_n (3,) [m/s ENU], f_n (3,)
    [m/s^2 ENU], C_s_n (3, 3); omega_is_s, f_s (3,) (IMU rate and specific force in s)
    for the scale-factor, misalignment and g-sensitivity states."""
    lat: float
    h: float
    v_n: np.ndarray
    f_n: np.ndarray
    C_s_n: np.ndarray
    omega_is_s: np.ndarray = None
    f_s: np.ndarray = None


@dataclass(frozen=True)
class ErrorStateModel:
    """The 15-state model and its augmentations (see the module docstring).

    earth: the parameter vector of ``rins.earth`` (wgs84 or spherical); vertical: 'free' or
    'fixed'; gyro_noise (3,) ARW [rad/sqrt(s)], accel_noise (3,) VRW [m/s/sqrt(s)];
    gyro_bias_rw, accel_bias_rw (3,) random walk of the constant-bias states
    [rad/s/sqrt(s), m/s^2/sqrt(s)]; gyro_markov, accel_markov: ``Markov`` processes whose
    states are appended (each enters like the bias); gyro_scale_factor,
    accel_scale_factor: append three constant scale-factor states each;
    gyro_misalignment, accel_misalignment: six constant misalignment states each
    (``PAIRS``); g_sensitivity: the nine constant terms of the gyros' G_g."""
    earth: np.ndarray = field(default_factory=_earth.wgs84)
    vertical: str = "free"
    gyro_noise: np.ndarray = (0.0, 0.0, 0.0)
    accel_noise: np.ndarray = (0.0, 0.0, 0.0)
    gyro_bias_rw: np.ndarray = (0.0, 0.0, 0.0)
    accel_bias_rw: np.ndarray = (0.0, 0.0, 0.0)
    gyro_markov: tuple = ()
    accel_markov: tuple = ()
    gyro_scale_factor: bool = False
    accel_scale_factor: bool = False
    gyro_misalignment: bool = False
    accel_misalignment: bool = False
    g_sensitivity: bool = False

    def __post_init__(self):
        if self.vertical not in ("free", "fixed"):
            raise ValueError(f"vertical: got {self.vertical!r}, expected 'free' or 'fixed'")
        for k in ("gyro_noise", "accel_noise", "gyro_bias_rw", "accel_bias_rw"):
            object.__setattr__(self, k, np.broadcast_to(np.asarray(getattr(self, k), float), 3))
        object.__setattr__(self, "earth", np.asarray(self.earth, float))

    # ---- the state and noise layout ----------------------------------------------------
    @property
    def blocks(self):
        """[(name, slice)] of the appended state blocks, in order."""
        out, i = [], 15
        for j, _ in enumerate(self.gyro_markov):
            out.append((f"gyro_markov{j}", slice(i, i + 3)))
            i += 3
        for j, _ in enumerate(self.accel_markov):
            out.append((f"accel_markov{j}", slice(i, i + 3)))
            i += 3
        if self.gyro_scale_factor:
            out.append(("gyro_scale_factor", slice(i, i + 3)))
            i += 3
        if self.accel_scale_factor:
            out.append(("accel_scale_factor", slice(i, i + 3)))
            i += 3
        for name, width in (("gyro_misalignment", 6), ("accel_misalignment", 6),
                            ("g_sensitivity", 9)):
            if getattr(self, name):
                out.append((name, slice(i, i + width)))
                i += width
        return out

    @property
    def n(self):
        """Number of states."""
        return 15 + sum(s.stop - s.start for _, s in self.blocks)

    @property
    def names(self):
        out = list(BASE_NAMES)
        for name, s in self.blocks:
            out += [f"{name}_{a}" for a in AXES[s.stop - s.start]]
        return tuple(out)

    @property
    def noise_names(self):
        """Names of the columns of G (the white-noise inputs w)."""
        out = [f"w_g{a}" for a in "xyz"] + [f"w_a{a}" for a in "xyz"]
        out += [f"w_bg{a}" for a in "xyz"] + [f"w_ba{a}" for a in "xyz"]
        for name, _ in self.blocks:
            if "markov" in name:
                out += [f"w_{name}_{a}" for a in "xyz"]
        return tuple(out)

    # ---- the continuous model ----------------------------------------------------------
    def F(self, p):
        """System matrix F (n, n) at the reference point ``p`` (a ``NavPoint``)."""
        F = np.zeros((self.n, self.n))
        e = self.earth
        W = e[2]
        L, h = float(p.lat), float(p.h)
        vE, vN, vU = p.v_n
        sL, cL = np.sin(L), np.cos(L)
        tL = sL / cL
        r_m, r_n = radii(e, sL)
        Rm, Rn = r_m + h, r_n + h
        w_ie = np.array([0.0, W * cL, W * sL])
        w_en = np.array([-vN / Rm, vE / Rn, vE * tL / Rn])
        w_in = w_ie + w_en
        # d(omega_ie^n), d(omega_en^n) in dv and in [dL, dlam, dh]
        M_ie = np.array([[0.0, 0.0, 0.0], [-W * sL, 0.0, 0.0], [W * cL, 0.0, 0.0]])
        M_env = np.array([[0.0, -1.0 / Rm, 0.0], [1.0 / Rn, 0.0, 0.0], [tL / Rn, 0.0, 0.0]])
        M_enp = np.array([[0.0, 0.0, vN / Rm ** 2], [0.0, 0.0, -vE / Rn ** 2],
                          [vE / (Rn * cL ** 2), 0.0, -vE * tL / Rn ** 2]])
        V = skew(p.v_n)
        C = np.asarray(p.C_s_n, float)
        F[PHI, PHI] = -skew(w_in)
        F[PHI, DV] = M_env
        F[PHI, POS] = M_ie + M_enp
        F[DV, PHI] = skew(p.f_n)
        F[DV, DV] = V @ M_env - skew(2.0 * w_ie + w_en)
        F[DV, POS] = V @ (2.0 * M_ie + M_enp)
        F[5, 8] += -self.dg_dh(L, h)
        F[6, 4] = 1.0 / Rm
        F[6, 8] = -vN / Rm ** 2
        F[7, 3] = 1.0 / (Rn * cL)
        F[7, 6] = vE * tL / (Rn * cL)
        F[7, 8] = -vE / (Rn ** 2 * cL)
        F[8, 5] = 1.0
        F[PHI, BG] = -C
        F[DV, BA] = C
        for (name, s), proc in zip(self.blocks, list(self.gyro_markov) + list(self.accel_markov)):
            F[s, s] = -np.diag(1.0 / proc.tau)
            if name.startswith("gyro"):
                F[PHI, s] = -C
            else:
                F[DV, s] = C
        for name, s in self.blocks:
            if name == "gyro_scale_factor":
                F[PHI, s] = -C * np.asarray(p.omega_is_s, float)     # C diag(omega)
            elif name == "accel_scale_factor":
                F[DV, s] = C * np.asarray(p.f_s, float)
            elif name.endswith("_misalignment"):
                # d(omega)_i = M[i, j] omega_j: the column of term (i, j) is C[:, i] omega_j
                gyro = name == "gyro_misalignment"
                u = np.asarray(p.omega_is_s if gyro else p.f_s, float)
                rows, sign = (PHI, -1.0) if gyro else (DV, 1.0)
                for k, (r, c) in enumerate(PAIRS):
                    F[rows, s.start + k] = sign * C[:, r] * u[c]
            elif name == "g_sensitivity":
                f = np.asarray(p.f_s, float)
                for r in range(3):
                    for c in range(3):
                        F[PHI, s.start + 3 * r + c] = -C[:, r] * f[c]
        if self.vertical == "fixed":
            F[5, :] = 0.0
            F[8, :] = 0.0
        return F

    def G(self, p):
        """Noise input matrix G (n, m) at ``p``: gyro and accelerometer white noise through
        -C_s^n and +C_s^n, the random walks and the Gauss-Markov drives through I."""
        G = np.zeros((self.n, len(self.noise_names)))
        C = np.asarray(p.C_s_n, float)
        G[PHI, 0:3] = -C
        G[DV, 3:6] = C
        G[BG, 6:9] = np.eye(3)
        G[BA, 9:12] = np.eye(3)
        col = 12
        for name, s in self.blocks:
            if "markov" in name:
                G[s, col:col + 3] = np.eye(3)
                col += 3
        if self.vertical == "fixed":
            G[5, :] = 0.0
            G[8, :] = 0.0
        return G

    def Q(self):
        """Power spectral densities of w (diagonal, m x m)."""
        q = [self.gyro_noise ** 2, self.accel_noise ** 2, self.gyro_bias_rw ** 2,
             self.accel_bias_rw ** 2]
        for proc in list(self.gyro_markov) + list(self.accel_markov):
            q.append(2.0 * proc.sigma ** 2 / proc.tau)
        return np.diag(np.concatenate(q))

    def dg_dh(self, lat, h, step=1.0):
        """d|g|/dh [1/s^2] of the normal gravity at (lat, h) (central difference; exact for
        the quadratic height correction)."""
        s = np.sin(lat)
        return (gravity(self.earth, s, h + step) - gravity(self.earth, s, h - step)) / (2 * step)

    def P0(self, attitude=0.0, velocity=0.0, position=0.0, gyro_bias=0.0, accel_bias=0.0,
           p=None):
        """A diagonal initial covariance from 1-sigma values: attitude (3,) [rad], velocity
        (3,) [m/s], position (3,) E, N, U [m] (converted at ``p``'s latitude and height),
        biases (3,); the Markov states at their steady sigma, scale factors 0 (set by hand)."""
        P = np.zeros((self.n, self.n))
        d = np.zeros(self.n)
        d[PHI] = np.broadcast_to(attitude, 3)
        d[DV] = np.broadcast_to(velocity, 3)
        pos = np.broadcast_to(np.asarray(position, float), 3)
        if p is not None:
            r_m, r_n = radii(self.earth, np.sin(p.lat))
            d[6] = pos[1] / (r_m + p.h)
            d[7] = pos[0] / ((r_n + p.h) * np.cos(p.lat))
        d[8] = pos[2]
        d[BG] = np.broadcast_to(gyro_bias, 3)
        d[BA] = np.broadcast_to(accel_bias, 3)
        for (name, s), proc in zip(self.blocks, list(self.gyro_markov) + list(self.accel_markov)):
            d[s] = proc.sigma
        np.fill_diagonal(P, d ** 2)
        return P

    @classmethod
    def from_scenario(cls, sc, markov=True, scale_factors=False, states=()):
        """The model of a scenario's IMU: its Earth model and vertical channel, white noise,
        bias random walk and, with ``markov``, the Gauss-Markov processes of its bias
        instability (one per axis for ``bias_model: gauss_markov``, the three of
        ``flicker``; ``rins.sensors.processes.gm_components``); ``states``: names of the
        appended constant blocks (``gyro_scale_factor``, ``accel_scale_factor``,
        ``gyro_misalignment``, ``accel_misalignment``, ``g_sensitivity``)."""
        from ..sensors.processes import gm_components
        procs = {}
        for name in ("gyro", "accel"):
            s = getattr(sc.imu, name)
            comps = []
            if markov:
                per_axis = [gm_components(s.bias_model, float(B), float(T))
                            for B, T in zip(s.bias_instability, s.bias_correlation_time)]
                for j in range(max(len(c) for c in per_axis)):
                    sig = [c[j][1] if len(c) > j else 0.0 for c in per_axis]
                    tau = [c[j][0] if len(c) > j else 1.0 for c in per_axis]
                    comps.append(Markov(sig, tau))
            procs[name] = tuple(comps)
        # the baro-damped channel (navigation.vertical: baro) is the free one plus a loop
        # a filter replaces by its baro updates
        vertical = "fixed" if sc.navigation.vertical == "fixed" else "free"
        return cls(earth=_earth.from_scenario(sc.earth), vertical=vertical,
                   gyro_noise=sc.imu.gyro.noise, accel_noise=sc.imu.accel.noise,
                   gyro_bias_rw=sc.imu.gyro.bias_random_walk,
                   accel_bias_rw=sc.imu.accel.bias_random_walk,
                   gyro_markov=procs["gyro"], accel_markov=procs["accel"],
                   gyro_scale_factor=scale_factors or "gyro_scale_factor" in states,
                   accel_scale_factor=scale_factors or "accel_scale_factor" in states,
                   gyro_misalignment="gyro_misalignment" in states,
                   accel_misalignment="accel_misalignment" in states,
                   g_sensitivity="g_sensitivity" in states)


# ---- discrete form -------------------------------------------------------------------
def discretize(F, G, Q, dt):
    """Van Loan: (Phi, Q_d) of x' = F x + G w, E[w w^T] = Q delta, over a step dt [s] with
    F, G constant: Phi = exp(F dt), Q_d = int_0^dt Phi(s) G Q G^T Phi(s)^T ds, both from
    one matrix exponential of [[-F, G Q G^T], [0, F^T]] dt. In a loop, hold BLAS to one
    thread (``threadpoolctl.threadpool_limits(1)``, as ``propagate`` does): its threads
    make a small exponential 100 times slower."""
    n = F.shape[0]
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -F
    M[:n, n:] = G @ Q @ G.T
    M[n:, n:] = F.T
    E = expm(M * dt)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    return Phi, 0.5 * (Qd + Qd.T)


def propagate(model, points, dt, x0, P0=None):
    """Step the model along a reference trajectory: ``points`` are the ``NavPoint`` at the
    middle of each step of dt [s] (F and G held at mid-step over it: second order in dt).
    Returns the states (k + 1, n) at the step ends, and the covariances (k + 1, n, n) when
    ``P0`` is given (P_{k+1} = Phi P_k Phi^T + Q_d)."""
    from threadpoolctl import threadpool_limits
    x = np.array(x0, float)
    xs = [x.copy()]
    Ps = None if P0 is None else [np.array(P0, float)]
    Q = model.Q()
    # BLAS threads on 15x15 matrices cost 100x (7.8 ms vs 64 us an expm, 2 cores)
    with threadpool_limits(1, user_api="blas"):
        for p in points:
            F = model.F(p)
            if P0 is None:
                x = expm(F * dt) @ x
            else:
                Phi, Qd = discretize(F, model.G(p), Q, dt)
                x = Phi @ x
                Ps.append(Phi @ Ps[-1] @ Phi.T + Qd)
            xs.append(x.copy())
    return np.array(xs), (None if Ps is None else np.array(Ps))


# ---- the reference trajectory of a scenario ------------------------------------------
def reference_trajectory(sc, t, step=1e-3):
    """``NavPoint`` list of scenario ``sc`` at times t [s], from its exact truth
    (``rins.simulation.build_truth``): L, h, v^n, C_s^n from the states, f^n from the
    ground velocity's rate (central difference over +-step) as
    f^n = v^n' + (2 omega_ie^n + omega_en^n) x v^n - g^n, omega_is^s from the attitude's."""
    from ..rotations import dcm_from_quat
    from ..simulation import build_truth
    truth, earth = build_truth(sc)
    t = np.asarray(t, float)
    st = truth.states(t)
    lo, hi = truth.states(t - step), truth.states(t + step)
    vdot = (hi["v_n"] - lo["v_n"]) / (2 * step)
    C = dcm_from_quat(st["q_s_n"])
    Cdot = (dcm_from_quat(hi["q_s_n"]) - dcm_from_quat(lo["q_s_n"])) / (2 * step)
    out = []
    W = earth[2]
    for i in range(t.shape[0]):
        L, h, v = float(st["lat"][i]), float(st["h"][i]), st["v_n"][i]
        r_m, r_n = radii(earth, np.sin(L))
        w_ie = np.array([0.0, W * np.cos(L), W * np.sin(L)])
        w_en = np.array([-v[1] / (r_m + h), v[0] / (r_n + h), v[0] * np.tan(L) / (r_n + h)])
        g_n = np.array([0.0, 0.0, -gravity(earth, np.sin(L), h)])
        f_n = vdot[i] + np.cross(2 * w_ie + w_en, v) - g_n
        Ci = C[i]
        # C_s^n' = C_s^n [omega_ns^s x]  and  omega_is^s = omega_ns^s + C_n^s omega_in^n
        W_ns = Ci.T @ Cdot[i]
        w_ns = np.array([W_ns[2, 1], W_ns[0, 2], W_ns[1, 0]])
        out.append(NavPoint(L, h, v.copy(), f_n, Ci, w_ns + Ci.T @ (w_ie + w_en), Ci.T @ f_n))
    return out


def state_from_errors(error, biases=None, n=15):
    """The state vectors (N, n) of a run's error series (``Result.error`` or /error of a
    dataset): phi, dv, dlat, dlon, dh; then ``biases`` (b_g, b_a, ... in state order,
    held constant) if given, else zeros."""
    N = error["phi"].shape[0]
    x = np.zeros((N, n))
    x[:, PHI] = error["phi"]
    x[:, DV] = error["dv"]
    x[:, 6] = error["dlat"]
    x[:, 7] = error["dlon"]
    x[:, 8] = error["dh"]
    if biases is not None:
        b = np.asarray(biases, float)
        x[:, 9:9 + b.shape[0]] = b
    return x


# ---- measurement matrices of the aiding sensors (rins.aiding, docs/dataset.md) --------
def H_position(n):
    """Position fix (GNSS, known position): z = [dL, dlam, dh] (computed minus measured) ->
    H (3, n)."""
    H = np.zeros((3, n))
    H[:, POS] = np.eye(3)
    return H


def H_velocity(n):
    """Velocity fix (GNSS velocity, zero-velocity update): z = dv^n -> H (3, n)."""
    H = np.zeros((3, n))
    H[:, DV] = np.eye(3)
    return H


def H_height(n):
    """Barometric height: z = dh -> H (1, n) (a baro bias, if estimated, is a state the
    caller appends)."""
    H = np.zeros((1, n))
    H[0, 8] = 1.0
    return H
