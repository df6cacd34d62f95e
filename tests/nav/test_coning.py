"""Coning/sculling algorithm families and mid-interval Earth terms (coefficients
rins.nav.coning, error theory rins.theory.coning, kernel rins.core.strapdown_nsample).

Independent routes: the increments and the true attitude come from closed
forms of the motion (rins.theory.coning.coning_increments / coning_quat,
sculling_increments, B J1(A)); the kernel only sees increments; the
predictions come from the algorithm's coefficients (exact mpmath closed form
and the published asymptotic constants C_N, themselves re-derived by sympy).
"""
import numpy as np
import pytest

from rins import earth as E
from rins.config import load_scenario
from rins.core.strapdown import mechanize
from rins.core.strapdown_nsample import HIST_SIZE, mechanize_nsample
from rins.nav import coning as coef
from rins.nav.state import new_hist
from rins.rotations import quat_from_dcm, quat_multiply, quat_z
from rins.theory import coning as C
from rins.truth.closed_form import StaticRotatingIMU
from rins.truth.turntable import from_config
from rins.truth.vehicle import StaticVehicle

from tests.helpers import SCENARIOS

H = 0.01            # IMU sample interval [s]
P = 24              # samples per coning/sculling period: Omega h = 2 pi / 24 = 0.26
N_PERIODS = 5000    # 1200 s of motion
A_CONE = 1e-3       # half-cone angle [rad]; small, so the a^4 terms stay < 1 % for N = 4
A_SCUL, B_SCUL = 3e-4, 1.0   # sculling angle [rad] and acceleration [m/s^2]
# (family name, kernel family code, nsub) of the algorithms under test
ALGORITHMS = [(fam, coef.FAMILIES[fam], nsub) for fam, nsub in C.ALGORITHMS]
IDS = list(C.ALGORITHM_IDS)


def _omega():
    return 2.0 * np.pi / (P * H)


def measure_coning(a, nsub, family, n_periods=N_PERIODS):
    """Attitude drift rate [rad/s] about the cone axis and the error series, through
    mechanize_nsample (``rins.theory.coning.measured_coning_drift``)."""
    rate, err = C.measured_coning_drift(a, _omega(), H, P, n_periods, nsub, family)
    assert err.shape[0] == n_periods
    return rate, err


def measure_sculling(A, B, nsub, family, n_periods=N_PERIODS):
    """Rectified velocity error rate [m/s^2] along Up (x = East rotation, y = North force)."""
    return C.measured_sculling_error(A, B, _omega(), H, P, n_periods, nsub, family)


# ------------------------------------------------------------ coefficients
@pytest.mark.parametrize("nsub", [2, 3, 4])
def test_coefficients_are_the_optimal_ones(nsub):
    """sympy: the K_m cancelling x^3..x^(2N-1) and the resulting C_N equal the tables."""
    K, CN = C.derive_optimal(nsub)
    table = coef.separation_sums(coef.CONING_COEFFS[nsub], nsub)
    assert [str(k) for k in K] == [str(k) for k in table]
    assert int(CN) == coef.ASYMPTOTIC_C[("ignagni", nsub)]
    assert np.allclose(coef.KTAB[nsub, :nsub, :nsub], coef.coefficient_matrix(nsub))
    assert np.all(np.tril(coef.KTAB[nsub]) == 0)


def test_miller_three_sample_is_not_optimal():
    """The 33/80, 57/80 set only cancels x^3: it drifts far more than Ignagni's N=3."""
    Om = _omega()
    opt = C.coning_drift_exact(A_CONE, Om, H, 3)
    mil = C.coning_drift_exact(A_CONE, Om, H, 3, coeffs=coef.MILLER3)
    assert abs(mil) > 10 * abs(opt)


# ------------------------------------------------------------------ coning
@pytest.mark.parametrize("fam_name,family,nsub", ALGORITHMS, ids=IDS)
def test_coning_drift_matches_theory(fam_name, family, nsub):
    rate, err = measure_coning(A_CONE, nsub, family)
    Om = _omega()
    exact = C.coning_drift_exact(A_CONE, Om, H, nsub, fam_name)
    published = C.coning_drift_asymptotic(A_CONE, Om, H, nsub, fam_name)
    assert rate < 0 and exact < 0
    assert abs(rate / exact - 1) < 1e-3, (rate, exact)
    assert abs(rate / published - 1) < 0.05, (rate, published)
    # the error is a drift about the cone axis: the other components stay bounded and tiny
    assert np.abs(err[:, 1:]).max() < 1e-3 * abs(err[-1, 0]) + 1e-12


def test_coning_drift_falls_with_n():
    rates = [abs(measure_coning(A_CONE, n, 1, n_periods=2000)[0]) for n in (1, 2, 3, 4)]
    prev = abs(measure_coning(A_CONE, 1, 0, n_periods=2000)[0])
    assert rates[0] > 50 * rates[1] and rates[1] > 50 * rates[2] and rates[2] > 50 * rates[3]
    # previous-sample at h and the two-sample algorithm at T = 2h: both a^2 W x^4 / 60
    assert abs(prev / rates[1] - 1) < 0.02


# ---------------------------------------------------------------- sculling
@pytest.mark.parametrize("fam_name,family,nsub", ALGORITHMS, ids=IDS)
def test_sculling_error_matches_theory(fam_name, family, nsub):
    rate = measure_sculling(A_SCUL, B_SCUL, nsub, family)
    Om = _omega()
    exact = C.sculling_error_exact(A_SCUL, B_SCUL, Om, H, nsub, fam_name)
    published = C.sculling_error_asymptotic(A_SCUL, B_SCUL, Om, H, nsub, fam_name)
    assert abs(rate / exact - 1) < 1e-3, (rate, exact)
    assert abs(rate / published - 1) < 0.05, (rate, published)


def test_sculling_error_falls_with_n():
    rates = [abs(measure_sculling(A_SCUL, B_SCUL, n, 1, n_periods=2000)) for n in (1, 2, 3, 4)]
    assert rates[0] > 50 * rates[1] and rates[1] > 50 * rates[2] and rates[2] > 50 * rates[3]


def test_sculling_without_correction_would_fail():
    """Sensitivity: dropping the sculling term (N=2 increments summed, N=1 algorithm at T=2h)
    is far from the N=2 prediction, so the comparison above can fail."""
    Om = _omega()
    n2 = C.sculling_error_exact(A_SCUL, B_SCUL, Om, H, 2)
    none = C.sculling_error_exact(A_SCUL, B_SCUL, Om, H, 2, coeffs={})
    assert abs(none / n2) > 10


# ------------------------------------------------- kernel equivalences
def _rotating_table(n, scenario="exact-tilted.yaml"):
    sc = load_scenario(SCENARIOS / scenario)
    veh = StaticVehicle.from_scenario(sc)
    a0, wc = from_config(sc.turntable.config()).scheme.continuous_parameters()
    imu = StaticRotatingIMU(veh, a0, wc, sc.dt)
    th, dv = np.empty((n + 1, 3)), np.empty((n + 1, 3))
    imu.increments(0, th, dv)
    st = np.zeros(10)
    st[0:4] = quat_multiply(quat_from_dcm(veh.C_b_n), quat_z(a0))
    st[4:7] = veh.velocity_n(0.0)
    st[9] = veh.height
    ref = np.array([veh.lat, veh.lon, veh.height])
    return sc.dt, veh.earth, ref, th, dv, st


@pytest.mark.parametrize("vertical", [0, 1])
def test_family0_equals_mechanize(vertical):
    n, every = 24000, 10
    dt, earth, ref, th, dv, st = _rotating_table(n)
    s1, prev, o1 = st.copy(), np.concatenate([th[0], dv[0]]), np.empty((n // every, 10))
    r1 = mechanize(th[1:], dv[1:], dt, earth, ref, vertical, s1, prev, 1, every, o1)
    s2, hist, o2 = st.copy(), new_hist(st, th[0], dv[0]), np.empty((n // every, 10))
    r2 = mechanize_nsample(th[1:], dv[1:], dt, earth, ref, vertical, s2, hist, 1, every, o2, 1, 0, 0)
    assert r1 == r2 == n // every
    assert np.abs(o1 - o2).max() <= 1e-15
    assert np.abs(s1 - s2).max() <= 1e-15
    assert np.array_equal(prev, hist[:6])


@pytest.mark.parametrize("family,nsub,midpoint", [(0, 1, 1), (1, 2, 1), (1, 3, 0), (1, 4, 1)])
def test_chunk_independence(family, nsub, midpoint):
    n, every = 12 * 1000, 12
    dt, earth, ref, th, dv, st = _rotating_table(n)

    def run(cuts):
        s, hist = st.copy(), new_hist(st, th[0], dv[0])
        out = np.empty((n // every, 10))
        rows, k = 0, 1
        for c in cuts:
            rows += mechanize_nsample(th[k:k + c], dv[k:k + c], dt, earth, ref, 0, s, hist, k,
                                      every, out[rows:], nsub, family, midpoint)
            k += c
        assert k == n + 1 and rows == n // every
        return out, s, hist

    one = run([n])
    rng = np.random.default_rng(1)
    cuts = []
    left = n
    while left:
        c = min(left, nsub * int(rng.integers(1, 400)))
        cuts.append(c)
        left -= c
    many = run(cuts)
    for x, y in zip(one, many):
        assert np.array_equal(x, y)
    assert one[2].shape == (HIST_SIZE,)


def test_contract_is_checked():
    dt, earth, ref, th, dv, st = _rotating_table(16)
    out = np.empty((16, 10))
    hist = new_hist(st)
    bad = [dict(n=6, k=1, every=4, nsub=4, family=1),     # chunk length
           dict(n=8, k=2, every=4, nsub=4, family=1),     # k_first - 1
           dict(n=8, k=1, every=6, nsub=4, family=1),     # out_every
           dict(n=8, k=1, every=4, nsub=2, family=0),     # family 0 needs nsub 1
           dict(n=8, k=1, every=5, nsub=5, family=1)]     # nsub range
    for b in bad:
        with pytest.raises(ValueError):
            mechanize_nsample(th[1:1 + b["n"]], dv[1:1 + b["n"]], dt, earth, ref, 0, st.copy(),
                              hist.copy(), b["k"], b["every"], out, b["nsub"], b["family"], 0)


# --------------------------------------------------------------- midpoint
def test_midpoint_earth_terms_are_second_order():
    """Vehicle accelerating east on a small sphere (transport rate v/R changes along the update).

    Body level, heading East: omega_ib = [0, vE(t)/R, 0], f = [a, 0, -vE(t)^2/R]
    (g = 0, omega_ie = 0), the truth vE = v0 + a t, lon = (v0 t + a t^2/2)/R.
    Start-of-interval Earth terms leave an O(T) error, mid-interval ones O(T^2).
    """
    R, v0, acc, h = 1e5, 100.0, 1.0, 0.01
    n = 8000
    k = np.arange(0, n + 1, dtype=float)
    t1, t0 = k * h, (k - 1.0) * h
    ang = lambda t: (v0 * t + 0.5 * acc * t * t) / R
    vint = lambda t: -(v0 + acc * t) ** 3 / (3.0 * acc * R)
    th, dv = np.zeros((n + 1, 3)), np.zeros((n + 1, 3))
    th[:, 1] = ang(t1) - ang(t0)
    dv[:, 0] = acc * h
    dv[:, 2] = vint(t1) - vint(t0)
    earth = E.spherical(radius=R, gravity=0.0, omega_ie=0.0)
    errs = {}
    for nsub in (1, 2, 4):
        for mid in (0, 1):
            st = np.array([1.0, 0, 0, 0, v0, 0, 0, 0, 0, 0])
            hist = new_hist(st, th[0], dv[0])
            out = np.empty((n // nsub, 10))
            r = mechanize_nsample(th[1:], dv[1:], h, earth, np.zeros(3), 1, st, hist, 1, nsub,
                                  out, nsub, 1, mid)
            t = np.arange(1, r + 1) * (nsub * h)
            errs[nsub, mid] = np.abs(out[:r, 8] - ang(t)).max() * R      # east position [m]
    for nsub in (1, 2, 4):
        assert errs[nsub, 1] < 1e-2 * errs[nsub, 0]
    o0 = np.log2(errs[4, 0] / errs[2, 0])
    o1 = np.log2(errs[4, 1] / errs[2, 1])
    assert 0.8 < o0 < 1.2, errs
    assert 1.7 < o1 < 2.3, errs
