"""Manoeuvres of the moving vehicle (issue 14 part 3): flat turns, attitude segments, a
turn with a climb, per-segment transitions.

Each check goes by a route independent of the code under test: closed forms of the
targets, the bank and the smootherstep, finite differences of the state, the numpy
formulas of the point rates, the Gauss-Legendre quadrature reference against the
Chebyshev generator, and the strapdown mechanization fed the increments.
"""
import math

import numpy as np
import pytest

from rins import earth
from rins.config.scenario import load_scenario, parse_scenario
from rins.rotations import dcm_from_euler
from rins.simulation import build_truth, simulate
from rins.truth import schemes
from rins.truth import turntable as TT
from rins.truth.general import ChebyshevTruth
from rins.truth.vehicle import MovingVehicle
from tests.helpers import SCENARIOS
from tests.reference.quadrature import MotionIMU, QuadratureTruth

LAT = math.radians(30.0)
E = earth.wgs84()
DEG = math.pi / 180.0
ARCSEC = math.pi / 648000
REL = 5e-14          # the Chebyshev generator's bound per sample (tests/truth/test_chebyshev.py)


def _manoeuvres(ship=True):
    """Every new segment form, beside base pitch and roll and (optionally) ship motion."""
    d = {"start": {"lat": LAT, "lon": 2.0, "h": 50.0, "speed": 20.0, "heading": 0.4,
                   "pitch": 0.01, "roll": -0.02},
         "transition": 2.0,
         "segments": [
             {"type": "cruise", "duration": 3.0},
             {"type": "turn", "heading_change": 60 * DEG, "rate": 10 * DEG, "bank": "flat"},
             {"type": "attitude", "pitch": 4 * DEG, "roll": -3 * DEG, "rate": 2 * DEG,
              "transition": 1.0},
             # the turn lasts longer than its climb (15 s against 8 s) ...
             {"type": "turn", "heading_change": -90 * DEG, "rate": 6 * DEG,
              "climb": {"height_change": 12.0, "rate": 1.5}},
             # ... and here the climb (15 s against 6 s), with its own transition
             {"type": "turn", "heading_change": 30 * DEG, "rate": 5 * DEG, "bank": "flat",
              "climb": {"height_change": -30.0, "rate": 2.0}, "transition": 1.2},
             {"type": "attitude", "pitch": 0.0, "rate": 1 * DEG},
             {"type": "cruise", "duration": 2.0}]}
    if ship:
        d["ship_motion"] = {"roll": {"amplitude": 3 * DEG, "period": 8.0, "phase": 0.3},
                            "pitch": {"amplitude": 2 * DEG, "period": 6.0, "phase": 1.0},
                            "yaw": {"amplitude": 1 * DEG, "period": 10.0},
                            "surge": {"amplitude": 0.7, "period": 9.0, "phase": 0.5},
                            "sway": {"amplitude": 0.5, "period": 7.0, "phase": 2.0},
                            "heave": {"amplitude": 0.8, "period": 5.0, "phase": 0.1}}
    return d


@pytest.fixture(scope="module")
def calm():
    return MovingVehicle(_manoeuvres(ship=False))


@pytest.fixture(scope="module")
def rough():
    return MovingVehicle(_manoeuvres())


def _car(bank, v=20.0, rate=10 * DEG):
    return MovingVehicle({"start": {"lat": LAT, "lon": 0.0, "h": 0.0, "speed": v},
                          "segments": [{"type": "cruise", "duration": 2.0},
                                       {"type": "turn", "heading_change": 90 * DEG,
                                        "rate": rate, "bank": bank},
                                       {"type": "cruise", "duration": 2.0}]})


def _fd(f, t, d):
    """Fourth-order central difference of f (array-valued over t) at t with step d."""
    return (f(t - 2 * d) - 8 * f(t - d) + 8 * f(t + d) - f(t + 2 * d)) / (12 * d)


def _sample_times(tr):
    """Times inside transitions and plateaus, just off the breakpoints."""
    b = tr.breakpoints
    t = np.concatenate([0.5 * (b[:-1] + b[1:]), b[1:-1] + 0.05, b[1:-1] - 0.05, [-0.5, 0.0]])
    return np.unique(t[(t >= -0.5) & (t <= tr.duration - 0.05)])


# ---------------------------------------------------------------- flat turns
def test_flat_turn_keeps_the_roll_and_feels_the_centripetal_force():
    v, rate = 20.0, 10 * DEG
    flat, banked = _car("flat"), _car("coordinated")
    s = flat.segments[1]
    t = np.linspace(s["t0"] - 1, s["t1"] + 1, 101)
    st, sb = flat.state(t), banked.state(t)
    assert np.array_equal(st["euler"][:, 2], np.zeros(t.size))
    assert np.array_equal(st["euler_rates"][:, 2], np.zeros(t.size))
    # the same path: the bank changes the attitude only
    np.testing.assert_array_equal(st["v_n"], sb["v_n"])
    np.testing.assert_array_equal(st["euler"][:, 0], sb["euler"][:, 0])
    # the coordinated turn of today banks by atan(v omega / g) on the plateau: 19.6 deg
    plateau = (t > s["t0"] + 2.5) & (t < s["t1"] - 2.5)
    np.testing.assert_allclose(sb["euler"][plateau, 2], math.atan(v * rate / banked.g_ref),
                               rtol=0, atol=1e-15)
    assert abs(math.degrees(math.atan(v * rate / banked.g_ref)) - 19.6) < 0.05
    # without the bank the body feels the centripetal v psi_dot along its x axis (right)
    g = np.array([earth.gravity(E, math.sin(la), h) for la, h in zip(st["lat"], st["h"])])
    f_n = st["a_n"] + np.stack([0 * g, 0 * g, g], -1)
    f_b = np.einsum("nji,nj->ni", st["C_b_n"], f_n)
    np.testing.assert_allclose(f_b[:, 0], v * st["euler_rates"][:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(f_b[plateau, 0], v * rate, rtol=1e-14)
    np.testing.assert_allclose(f_b[:, 2], g, rtol=1e-14)       # and the road holds it up


def test_flat_turn_in_the_dataset_has_roll_zero():
    """The acceptance case end to end: 20 m/s, 10 deg/s, /truth/euler of a run."""
    text = """
name: car-turn
duration: 20 s
output: {rate: 10 Hz}
trajectory:
  speed: 20 m/s
  segments:
    - {type: cruise, duration: 2 s}
    - {type: turn, angle: 90 deg, rate: 10 deg/s, bank: BANK}
navigation: {vertical: free}
"""
    flat = simulate(parse_scenario(text.replace("BANK", "flat")))
    banked = simulate(parse_scenario(text.replace("BANK", "coordinated")))
    assert np.ptp(flat.truth["euler"][:, 0]) > 80 * DEG       # it turned
    assert np.abs(flat.truth["euler"][:, 2]).max() < 1e-15
    assert abs(np.degrees(banked.truth["euler"][:, 2].max()) - 19.6) < 0.05
    for res in (flat, banked):
        assert res.error["horizontal"].max() < 1e-3
        assert np.abs(res.error["phi"]).max() < 1e-3 * ARCSEC


# ----------------------------------------------------------- attitude segments
def test_attitude_segment_reaches_the_commanded_angles_and_only_turns_the_body(calm):
    tr = calm
    s = tr.segments[2]
    D = max(abs(4 * DEG - 0.01), abs(-3 * DEG + 0.02)) / (2 * DEG)
    assert s["t1"] - s["t0"] == pytest.approx(D + 1.0, abs=1e-12)
    st = tr.state(np.array([s["t0"], 0.5 * (s["t0"] + s["t1"]), s["t1"], tr.duration]))
    np.testing.assert_allclose(st["euler"][0, 1:], [0.01, -0.02], rtol=0, atol=1e-15)
    np.testing.assert_allclose(st["euler"][2, 1:], [4 * DEG, -3 * DEG], rtol=0, atol=1e-15)
    # the larger change (the pitch) at the commanded rate, the other in proportion
    np.testing.assert_allclose(st["euler_rates"][1, 1:],
                               2 * DEG * np.array([1.0, (-3 * DEG + 0.02) / (4 * DEG - 0.01)]),
                               rtol=1e-13)
    # the last segment returns the pitch and keeps the roll that was not commanded
    np.testing.assert_allclose(st["euler"][3, 1:], [0.0, -3 * DEG], rtol=0, atol=1e-15)
    # the velocity keeps its direction: the same path as a cruise of the same length
    cruise = _manoeuvres(ship=False)
    cruise["segments"][2] = {"type": "cruise", "duration": s["t1"] - s["t0"]}
    ref = MovingVehicle(cruise)
    t = np.linspace(s["t0"], s["t1"], 41)
    a, b = tr.state(t), ref.state(t)
    np.testing.assert_array_equal(a["v_n"], b["v_n"])
    np.testing.assert_array_equal(a["a_n"], np.zeros_like(a["a_n"]))
    north, east = earth.metres_per_radian(E, LAT, 50.0)
    assert np.abs(a["dlat"] - b["dlat"]).max() * north < 1e-9
    assert np.abs(a["dlon"] - b["dlon"]).max() * east < 1e-9


def test_attitude_segment_at_rest():
    """A vehicle at rest tilts 20 deg nose up and back (a tilt test)."""
    tr = MovingVehicle({"start": {"lat": LAT, "lon": 0.0},
                        "segments": [{"type": "static", "duration": 1.0},
                                     {"type": "attitude", "pitch": 20 * DEG, "rate": 5 * DEG},
                                     {"type": "static", "duration": 1.0}]})
    st = tr.state(np.array([tr.segments[1]["t1"], tr.duration]))
    np.testing.assert_allclose(st["euler"][:, 1], 20 * DEG, rtol=0, atol=1e-15)
    assert not st["v_n"].any()


def test_descriptions_of_the_new_segments_are_validated():
    base = {"start": {"lat": LAT, "lon": 0.0, "speed": 5.0}}
    turn = {"type": "turn", "heading_change": 1.0, "rate": 0.1}
    for seg, phrase in (
            (dict(turn, bank="banked"), "bank must be one of"),
            (dict(turn, heading=1.0), "unknown field 'heading'"),
            (dict(turn, climb={"height_change": 0.0, "rate": 1.0}), "height_change must not be 0"),
            (dict(turn, climb={"height_change": 1.0, "rate": -1.0}), "'rate' must be > 0"),
            (dict(turn, climb={"height_change": 1.0, "rate": 1.0, "x": 1}), "unknown field 'x'"),
            (dict(turn, climb=3.0), "a dict"),
            ({"type": "attitude", "rate": 0.1}, "must change the pitch or the roll"),
            ({"type": "attitude", "pitch": 0.3, "rate": 0.0}, "'rate' must be > 0"),
            ({"type": "attitude", "pitch": math.pi / 2, "rate": 0.1}, "strictly between"),
            ({"type": "climb", "height_change": 1.0, "rate": 1.0, "bank": "flat"},
             "unknown field 'bank'")):
        with pytest.raises(ValueError, match=phrase):
            MovingVehicle(dict(base, segments=[seg]))


# --------------------------------------------------------- turns with a climb
def test_turn_with_climb_reaches_both(calm):
    tr = calm
    for i, dpsi, dh, rate, vrate, tau in ((3, -90 * DEG, 12.0, 6 * DEG, 1.5, 2.0),
                                          (4, 30 * DEG, -30.0, 5 * DEG, 2.0, 1.2)):
        s = tr.segments[i]
        D1, D2 = abs(dpsi) / rate, abs(dh) / vrate
        assert s["t1"] - s["t0"] == pytest.approx(max(D1, D2) + tau, abs=1e-12)
        st = tr.state(np.array([s["t0"], s["t1"]]))
        assert st["euler"][1, 0] - st["euler"][0, 0] == pytest.approx(dpsi, abs=1e-14)
        assert st["h"][1] - st["h"][0] == pytest.approx(dh, abs=1e-12)
        # while both plateaus last: the helix, and the flight-path angle in the pitch
        tm = s["t0"] + tau + 0.5 * (min(D1, D2) - tau)
        p = tr.state(tm)
        assert p["euler_rates"][0, 0] == pytest.approx(math.copysign(rate, dpsi), rel=1e-14)
        assert p["v_n"][0, 2] == pytest.approx(math.copysign(vrate, dh), rel=1e-14)
        speed = np.hypot(*p["v_n"][0, :2])
        assert p["euler"][0, 1] == pytest.approx(4 * DEG + math.atan(p["v_n"][0, 2] / speed),
                                                 rel=1e-14)
        # the shorter one has ended before the segment does, and its end is a breakpoint
        end_short = s["t0"] + min(D1, D2) + tau
        assert np.abs(tr.breakpoints - end_short).min() < 1e-9
        q = tr.state(0.5 * (end_short + s["t1"]))
        if D2 < D1:
            assert q["v_n"][0, 2] == 0.0 and q["euler_rates"][0, 0] != 0.0
        else:
            assert q["euler_rates"][0, 0] == 0.0 and q["v_n"][0, 2] != 0.0
    # bank: the first is coordinated, the second flat (plus the base roll of -3 deg)
    r3 = tr.state(tr.segments[3]["t0"] + 5.0)
    v = np.hypot(*r3["v_n"][0, :2])
    assert r3["euler"][0, 2] == pytest.approx(-3 * DEG + math.atan(v * -6 * DEG / tr.g_ref),
                                              rel=1e-14)
    r4 = tr.state(np.linspace(*[tr.segments[4][k] for k in ("t0", "t1")], 9))
    np.testing.assert_allclose(r4["euler"][:, 2], -3 * DEG, rtol=0, atol=1e-15)


# ------------------------------------------------------- per-segment transition
def test_per_segment_transition_sets_the_join_length():
    c = 10 * DEG
    base = {"start": {"lat": LAT, "lon": 0.0, "speed": 10.0}, "transition": 2.0,
            "segments": [{"type": "cruise", "duration": 1.0},
                         {"type": "turn", "heading_change": 90 * DEG, "rate": c}]}
    short = dict(base, segments=[base["segments"][0], dict(base["segments"][1],
                                                           transition=0.5)])
    for desc, tau in ((base, 2.0), (short, 0.5)):
        tr = MovingVehicle(desc)
        s = tr.segments[1]
        assert s["transition"] == tau
        assert s["t1"] - s["t0"] == pytest.approx(9.0 + tau, abs=1e-12)
        for bp in (s["t0"] + tau, s["t0"] + 9.0):
            assert np.abs(tr.breakpoints - bp).min() < 1e-12
        # S(1/2) = 1/2: half the rate at mid-ramp, and S(x) = 10x^3 - 15x^4 + 6x^5 before
        x = np.array([0.5, 0.25])
        rates = tr.state(s["t0"] + x * tau)["euler_rates"][:, 0]
        np.testing.assert_allclose(rates, c * (10 * x**3 - 15 * x**4 + 6 * x**5), rtol=1e-13)
    # the scenario key reaches the truth the same way
    sc = parse_scenario("""
name: t
duration: 20 s
trajectory:
  speed: 10 m/s
  segments:
    - {type: turn, angle: 90 deg, rate: 10 deg/s, transition: 0.5 s}
    - {type: turn, angle: 90 deg, rate: 10 deg/s}
navigation: {vertical: free}
""")
    tr = build_truth(sc)[0].vehicle
    assert [s["t1"] - s["t0"] for s in tr.segments] == pytest.approx([9.5, 11.0])


# ----------------------------------------------------------------- derivatives
@pytest.mark.parametrize("fixture", ["rough", "calm"])
def test_state_derivatives(fixture, request):
    """v_n against the position, a_n against v_n, the Euler rates against the angles,
    omega_nb^b against C^T dC/dt (fourth-order differences), C against the convention."""
    tr = request.getfixturevalue(fixture)
    t = _sample_times(tr)
    st = tr.state(t)

    def pos(tt):
        s = tr.state(tt)
        return np.stack([s["dlat"], s["dlon"], s["h"]], -1)

    rate = _fd(pos, t, 1e-3)      # the 0.7 s ramps: truncation d^4 x^(5) / 30 ~ 1e-10
    r_m, r_n = earth.radii_array(E, np.sin(st["lat"]))
    v_fd = np.stack([rate[:, 1] * (r_n + st["h"]) * np.cos(st["lat"]),
                     rate[:, 0] * (r_m + st["h"]), rate[:, 2]], -1)
    np.testing.assert_allclose(v_fd, st["v_n"], rtol=0, atol=1e-9)
    fast = lambda key: (lambda tt: tr.state(tt, exact_position=False)[key])
    d = 1e-3
    np.testing.assert_allclose(_fd(fast("v_n"), t, d), st["a_n"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(_fd(fast("euler"), t, d), st["euler_rates"], rtol=0, atol=1e-10)
    C = st["C_b_n"]
    W = np.swapaxes(C, 1, 2) @ _fd(fast("C_b_n"), t, d)
    np.testing.assert_allclose(W + np.swapaxes(W, 1, 2), 0.0, atol=1e-10)
    w_fd = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1)
    np.testing.assert_allclose(w_fd, st["omega_nb_b"], rtol=0, atol=1e-10)
    np.testing.assert_allclose(C, dcm_from_euler(*st["euler"].T), atol=1e-15)


def test_rates_continuous_across_joins(rough):
    imu = MotionIMU(rough, 0.2, 5 * DEG, 0.01)
    joins = rough.breakpoints[(rough.breakpoints > 0) & (rough.breakpoints < rough.duration)]
    assert joins.size >= 20
    jumps = []
    for eps in (1e-3, 1e-5, 1e-7):
        wa, fa = imu.rates(joins - eps)
        wb, fb = imu.rates(joins + eps)
        jumps.append((np.abs(wb - wa).max(), np.abs(fb - fa).max()))
    jumps = np.array(jumps)
    assert np.all(jumps[:, 1] < 10 * np.array([1e-3, 1e-5, 1e-7])), jumps
    assert np.all(jumps[:, 0] < 1 * np.array([1e-3, 1e-5, 1e-7])), jumps
    np.testing.assert_allclose(jumps[1:] / jumps[:-1], 1e-2, rtol=0.05)


@pytest.mark.parametrize("fixture", ["rough", "calm"])
def test_point_rates_match_the_formulas(fixture, request):
    """body_rates (the generator's point kernel) against omega_ib^b, f^b written out in
    numpy from state()."""
    from rins.core.body_rates import body_rates
    tr = request.getfixturevalue(fixture)
    t = np.random.default_rng(3).uniform(-0.5, tr.duration, 400)
    st = tr.state(t)
    lat, h, v = st["lat"], st["h"], st["v_n"]
    r_m, r_n = earth.radii_array(E, np.sin(lat))
    w_en = np.stack([-v[:, 1] / (r_m + h), v[:, 0] / (r_n + h),
                     v[:, 0] * np.tan(lat) / (r_n + h)], -1)
    w_ie = earth.omega_ie_n(E, lat)
    g = np.array([earth.gravity(E, math.sin(la), hh) for la, hh in zip(lat, h)])
    f_n = st["a_n"] + np.cross(2 * w_ie + w_en, v)
    f_n[:, 2] += g
    C_n_b = np.swapaxes(st["C_b_n"], 1, 2)
    out = np.empty((t.size, 6))
    body_rates(t, *tr.kernel_args(), out)
    np.testing.assert_allclose(out[:, :3], st["omega_nb_b"] + np.einsum(
        "nij,nj->ni", C_n_b, w_ie + w_en), rtol=0, atol=1e-16)
    np.testing.assert_allclose(out[:, 3:], np.einsum("nij,nj->ni", C_n_b, f_n),
                               rtol=0, atol=1e-13)


# ------------------------------------------------------------------ exactness
def test_chebyshev_matches_quadrature_on_the_manoeuvres(rough):
    """The production generator against the Gauss-Legendre reference, cut at the
    breakpoints, on a dual-axis table: every sample of the run."""
    mech = TT.Turntable(schemes.preset("dual_axis_16"))
    dt = 0.01
    n = int(round(rough.duration / dt))
    ch = ChebyshevTruth(rough, mech, dt, rough.duration)
    qu = QuadratureTruth(rough, mech, dt, rough.duration, nodes=8)
    a, b = np.empty((n, 3)), np.empty((n, 3))
    c, d = np.empty((n, 3)), np.empty((n, 3))
    ch.increments(1, a, b)
    qu.increments(1, c, d)
    assert np.abs(a - c).max() <= REL * np.abs(c).max()
    assert np.abs(b - d).max() <= REL * np.abs(d).max()


def test_per_sample_quadrature_kernel_agrees(rough):
    """MotionIMU (Gauss-Legendre per sample in one numba kernel, its own cached copy of
    the kinematics) against the Chebyshev generator, the table at rest."""
    dt, n = 0.01, int(rough.duration / 0.01)
    a, b = np.empty((n, 3)), np.empty((n, 3))
    MotionIMU(rough, 0.0, 0.0, dt).increments(1, a, b)
    c, d = np.empty((n, 3)), np.empty((n, 3))
    ChebyshevTruth(rough, TT.Turntable(schemes.preset("none")), dt, rough.duration).increments(
        1, c, d)
    assert np.abs(a - c).max() <= REL * np.abs(c).max()
    assert np.abs(b - d).max() <= REL * np.abs(d).max()


def test_short_transition_beside_a_table_breakpoint():
    """A climb with a 0.4 s transition of its own, whose ramp starts 6.2 ms after a
    dual-axis move's breakpoint (18 s): the interval between the table's earlier
    breakpoint and 18 s ended in a piece of 2 samples, and the breakpoint sample beside
    it, integrated on that piece's 16-point polynomial continued by one sample, was off
    by 2.2e-9 of the largest increment (T_16(2) ~ 4e8 times the coefficients' rounding).
    The planner now gives such a remnant to the piece before it; what remains is the
    continuation of a 52-point fit by one sample (~T_52(1.02) times the rounding)."""
    tr = MovingVehicle({"start": {"lat": LAT, "lon": 2.0, "h": 50.0, "speed": 20.0,
                                  "heading": 0.4},
                        "segments": [{"type": "cruise", "duration": 3.0037},
                                     {"type": "climb", "height_change": -30.005, "rate": 2.0,
                                      "transition": 0.4},
                                     {"type": "cruise", "duration": 3.0}]})
    mech = TT.Turntable(schemes.preset("dual_axis_16"))
    dt, n = 0.01, 2140
    ch = ChebyshevTruth(tr, mech, dt, tr.duration)
    assert np.any(np.isclose(ch.integrator.edges, 18.0, atol=1e-12))   # the table's
    qu = QuadratureTruth(tr, mech, dt, tr.duration, nodes=8)
    a, b = np.empty((n, 3)), np.empty((n, 3))
    c, d = np.empty((n, 3)), np.empty((n, 3))
    ch.increments(1, a, b)
    qu.increments(1, c, d)
    assert np.abs(a - c).max() <= 1e-12 * np.abs(c).max()
    assert np.abs(b - d).max() <= 1e-12 * np.abs(d).max()
    # away from the breakpoint samples, the generator's bound of every sample
    bp = np.searchsorted(np.arange(1, n + 1) * dt, ch.integrator.edges)
    inner = np.setdiff1d(np.arange(n), np.concatenate([bp - 1, bp, bp + 1]))
    assert np.abs(a - c)[inner].max() <= REL * np.abs(c).max()
    assert np.abs(b - d)[inner].max() <= REL * np.abs(d).max()


def test_car_scenario_matches_quadrature():
    sc = load_scenario(SCENARIOS / "car-manoeuvres.yaml")
    truth, _ = build_truth(sc)
    assert isinstance(truth, ChebyshevTruth)
    qu = QuadratureTruth(truth.vehicle, truth.turntable, sc.dt, sc.duration, nodes=8)
    segs = {s["type"] + str(i): s for i, s in enumerate(truth.vehicle.segments)}
    # the flat turn, the attitude segment, the turn with climb: each from its start
    for key in ("turn3", "attitude5", "turn10"):
        k0 = int(round(segs[key]["t0"] / sc.dt)) - 50
        n = 1500
        a, b = np.empty((n, 3)), np.empty((n, 3))
        c, d = np.empty((n, 3)), np.empty((n, 3))
        truth.increments(k0, a, b)
        qu.increments(k0, c, d)
        tol = REL + 4e-16 * 0.8 * k0 * sc.dt      # the rounding of the absolute time
        assert np.abs(a - c).max() <= tol * np.abs(c).max(), key
        assert np.abs(b - d).max() <= tol * np.abs(d).max(), key


def test_car_scenario_navigation_stays_on_truth():
    """Error-free IMU over the shipped 10 min drive: the solution stays on the truth, and
    its output truth shows the commanded manoeuvres."""
    sc = load_scenario(SCENARIOS / "car-manoeuvres.yaml")
    res = simulate(sc)
    segs = build_truth(sc)[0].vehicle.segments
    e = res.truth["euler"]
    at = lambda x: int(np.searchsorted(res.t, x))
    i = at(segs[5]["t1"] + 10.0)                  # the cruise after the attitude segment
    np.testing.assert_allclose(e[i, 1:], [2 * DEG, -3 * DEG], rtol=0, atol=1e-14)
    a, b = at(math.floor(segs[10]["t0"])), at(math.ceil(segs[10]["t1"]))
    assert (e[b, 0] - e[a, 0]) % (2 * math.pi) == pytest.approx(270 * DEG, abs=1e-12)
    assert res.truth["h"][b] - res.truth["h"][a] == pytest.approx(8.0, abs=1e-9)
    assert np.abs(e[:, 2]).max() == pytest.approx(3 * DEG, abs=1e-12)   # no bank, only the roll segment
    assert res.error["horizontal"].max() <= 1e-3
    assert np.abs(res.error["phi"]).max() <= 1e-3 * ARCSEC
    assert np.abs(res.error["dh"]).max() <= 1e-3
