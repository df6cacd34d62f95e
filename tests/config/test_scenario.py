"""rins.scenario: schema, defaults, every class of bad input, overrides, round trip of text."""
import dataclasses
import math
import pathlib
import pickle

import numpy as np
import pytest
import yaml

from rins.exceptions import ScenarioError
from rins.config.scenario import (SCHEMA, Scenario, apply_overrides, load_scenario, parse_scenario,
                           with_overrides)

from tests.helpers import SCENARIOS  # noqa: E402
DEG = math.pi / 180
DEG_H = math.pi / 180 / 3600
ARCSEC = math.pi / 648000
UG = 9.80665e-6


def scn(overrides=(), **keys):
    """Scenario from a minimal mapping updated with ``keys``."""
    raw = {"name": "t", "duration": "10 s"}
    raw.update(keys)
    return parse_scenario(yaml.safe_dump(raw), overrides)


def bad(key, value_text, *phrases, overrides=(), **keys):
    """The scenario fails with a one-line message naming key, value and what was expected."""
    with pytest.raises(ScenarioError) as info:
        scn(overrides, **keys)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"scenario key '{key}': got {value_text}, expected "), msg
    for phrase in phrases:
        assert phrase in msg, msg
    return msg


# ---------------------------------------------------------------- defaults and values

def test_minimal_scenario_takes_documented_defaults():
    sc = scn()
    assert sc.name == "t" and sc.duration == 10.0 and sc.imu_rate == 100.0
    assert sc.earth.model == "wgs84" and math.isnan(sc.earth.radius) and math.isnan(sc.earth.gravity)
    assert sc.site.latitude == pytest.approx(30 * DEG) and sc.site.longitude == pytest.approx(108 * DEG)
    assert sc.site.height == 0.0
    assert (sc.attitude.heading, sc.attitude.pitch, sc.attitude.roll) == (0.0, 0.0, 0.0)
    assert sc.turntable.scheme == "none" and sc.turntable.rate == 0.0 and sc.turntable.axis == "z"
    for s in (sc.imu.gyro, sc.imu.accel):
        for a in (s.bias, s.scale_factor, s.noise):
            assert a.shape == (3,) and a.dtype == np.float64 and not a.any()
        assert s.misalignment.shape == (3, 3) and not s.misalignment.any()
    ie = sc.navigation.initial_errors
    assert sc.navigation.vertical == "fixed"
    assert not (ie.attitude.any() or ie.velocity.any() or ie.position.any())
    assert sc.output.rate == 1.0 and sc.output.imu is False and sc.seed == 0
    assert sc.dt == 0.01 and sc.n_steps == 1000 and sc.output_every == 100 and sc.n_out == 11


def test_values_are_si():
    sc = scn(duration="2 h", imu_rate="200 Hz",
             earth={"model": "spherical", "radius": "6000 km", "gravity": "1 g"},
             site={"latitude": "-45 deg", "longitude": "-10 deg", "height": "1 nmi"},
             attitude={"heading": "30 deg", "pitch": "3 deg", "roll": "5 deg"},
             turntable={"scheme": "continuous", "rate": "-5 deg/s", "start_angle": "90 deg"},
             imu={"gyro": {"bias": "0.01 deg/h", "scale_factor": "10 ppm", "arw": "0.002 deg/sqrt(h)"},
                  "accel": {"bias": ["50 ug", "-50 ug", "1 mg"], "vrw": "10 ug/sqrt(Hz)"}},
             navigation={"vertical": "free", "initial_errors": {
                 "attitude": ["10 arcsec", "-10 arcsec", "1 arcmin"],
                 "velocity": "0.1 m/s", "position": ["1 m", "2 m", "3 m"]}},
             output={"rate": "10 Hz", "imu": True}, seed=7)
    assert sc.duration == 7200.0 and sc.imu_rate == 200.0
    assert sc.earth == type(sc.earth)("spherical", 6.0e6, 9.80665)
    assert sc.site.latitude == pytest.approx(-45 * DEG) and sc.site.height == 1852.0
    assert sc.attitude.pitch == pytest.approx(3 * DEG)
    assert sc.turntable.rate == pytest.approx(-5 * DEG) and sc.turntable.start_angle == pytest.approx(90 * DEG)
    np.testing.assert_allclose(sc.imu.gyro.bias, [0.01 * DEG_H] * 3, rtol=1e-12)
    np.testing.assert_allclose(sc.imu.gyro.scale_factor, [1e-5] * 3, rtol=1e-12)
    np.testing.assert_allclose(sc.imu.gyro.noise, [0.002 * DEG / 60] * 3, rtol=1e-12)
    np.testing.assert_allclose(sc.imu.accel.bias, [50 * UG, -50 * UG, 1000 * UG], rtol=1e-12)
    np.testing.assert_allclose(sc.imu.accel.noise, [10 * UG] * 3, rtol=1e-12)
    ie = sc.navigation.initial_errors
    np.testing.assert_allclose(ie.attitude, [10 * ARCSEC, -10 * ARCSEC, 60 * ARCSEC], rtol=1e-12)
    np.testing.assert_allclose(ie.velocity, [0.1] * 3) and np.testing.assert_allclose(ie.position, [1, 2, 3])
    assert sc.navigation.vertical == "free" and sc.output.imu is True and sc.seed == 7
    assert sc.n_steps == 1_440_000 and sc.output_every == 20 and sc.n_out == 72_001


def test_frozen_and_read_only():
    sc = scn()
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.duration = 1.0
    with pytest.raises(ValueError):
        sc.imu.gyro.bias[0] = 1.0
    with pytest.raises(ValueError):
        sc.imu.gyro.misalignment[0, 1] = 1.0


def test_scalar_broadcasts_to_three_axes():
    sc = scn(imu={"gyro": {"bias": "0.005 deg/h"}})
    np.testing.assert_array_equal(sc.imu.gyro.bias, np.full(3, 0.005 * DEG_H))
    assert scn(imu={"gyro": {"bias": 0}}).imu.gyro.bias.tolist() == [0.0, 0.0, 0.0]


def test_misalignment_forms():
    mis = lambda value: scn(imu={"gyro": {"misalignment": value}}).imu.gyro.misalignment
    a = ARCSEC
    np.testing.assert_allclose(mis("1 arcsec"), a * (np.ones((3, 3)) - np.eye(3)), rtol=1e-12)
    six = mis([f"{k} arcsec" for k in (1, 2, 3, 4, 5, 6)])  # xy, xz, yx, yz, zx, zy
    np.testing.assert_allclose(six, a * np.array([[0, 1, 2], [3, 0, 4], [5, 6, 0]]), rtol=1e-12)
    full = mis([[0, "1 arcsec", "2 arcsec"], ["3 arcsec", "0 arcsec", "4 arcsec"],
                ["5 arcsec", "6 arcsec", 0]])
    np.testing.assert_array_equal(full, six)


def test_misalignment_errors():
    bad("imu.gyro.misalignment", "['1 arcsec', '1 arcsec', '1 arcsec']", "list of 6", "3x3",
        imu={"gyro": {"misalignment": ["1 arcsec"] * 3}})
    bad("imu.accel.misalignment", "[['1 arcsec', 0, 0], [0, 0, 0], [0, 0, 0]]", "zero diagonal",
        imu={"accel": {"misalignment": [["1 arcsec", 0, 0], [0, 0, 0], [0, 0, 0]]}})
    bad("imu.gyro.misalignment[1]", "[0, 0]", "row of 3",
        imu={"gyro": {"misalignment": [[0, 0, 0], [0, 0], [0, 0, 0]]}})
    bad("imu.gyro.misalignment[2][0]", "'1 m'", "an angle",
        imu={"gyro": {"misalignment": [[0, 0, 0], [0, 0, 0], ["1 m", 0, 0]]}})


# ---------------------------------------------------------------- bad input, class by class

def test_unknown_key_top_level():
    bad("durration", "'1 h'", "known key", "at top level", "duration", "imu_rate", durration="1 h")


def test_unknown_key_nested():
    bad("imu.gyro.biass", "'1 deg/h'", "under 'imu.gyro'", "bias, scale_factor, misalignment, arw",
        imu={"gyro": {"biass": "1 deg/h"}})
    bad("navigation.initial_errors.heading", "'1 deg'", "attitude, velocity, position",
        navigation={"initial_errors": {"heading": "1 deg"}})


def test_missing_unit():
    bad("imu.gyro.bias", "0.005", "missing unit", "angular rate", imu={"gyro": {"bias": 0.005}})
    bad("imu_rate", "100", "missing unit", "frequency", imu_rate=100)
    bad("imu.accel.bias[1]", "50", "missing unit", imu={"accel": {"bias": ["1 ug", 50, "1 ug"]}})


def test_wrong_dimension():
    bad("imu.gyro.bias", "'0.01 m'", "an angular rate such as '0.005 deg/h'",
        imu={"gyro": {"bias": "0.01 m"}})
    bad("imu.gyro.arw", "'0.01 deg/h'", "angle random walk", "deg/sqrt(h)",
        imu={"gyro": {"arw": "0.01 deg/h"}})
    bad("imu.gyro.scale_factor", "'1 deg'", "dimensionless", imu={"gyro": {"scale_factor": "1 deg"}})
    bad("site.height", "'3 s'", "a length", site={"height": "3 s"})


def test_non_finite():
    bad("site.height", "nan", "finite", site={"height": float("nan")})
    bad("imu.accel.bias", "'inf ug'", "finite", imu={"accel": {"bias": "inf ug"}})


def test_unparseable():
    bad("duration", "'ten hours'", "a time such as '60 h'", duration="ten hours")


@pytest.mark.parametrize("lat", ["90 deg", "-90 deg", "91 deg", "100 deg", "1.6 rad"])
def test_latitude_must_be_inside_the_poles(lat):
    bad("site.latitude", repr(lat), "strictly between -90 deg and 90 deg", "cos(latitude)",
        site={"latitude": lat})


def test_latitude_just_inside_the_poles_is_accepted():
    assert scn(site={"latitude": "89.99 deg"}).site.latitude == pytest.approx(89.99 * DEG)


def test_pitch_must_be_below_90_deg():
    bad("attitude.pitch", "'90 deg'", "strictly between -90 deg and 90 deg",
        attitude={"pitch": "90 deg"})


@pytest.mark.parametrize("duration", ["0 h", "-1 h", 0])
def test_duration_positive(duration):
    bad("duration", repr(duration), "> 0", duration=duration)


@pytest.mark.parametrize("rate", ["0 Hz", "-100 Hz"])
def test_imu_rate_positive(rate):
    bad("imu_rate", repr(rate), "> 0", imu_rate=rate)


@pytest.mark.parametrize("rate", ["0 Hz", "-1 Hz"])
def test_output_rate_positive(rate):
    bad("output.rate", repr(rate), "> 0", output={"rate": rate})


@pytest.mark.parametrize("rate", ["3 Hz", "200 Hz", "0.3 Hz"])
def test_output_rate_divides_imu_rate(rate):
    bad("output.rate", repr(rate), "divides imu_rate", "must be an integer", output={"rate": rate})


def test_duration_whole_output_intervals_and_samples():
    bad("duration", "'2.5 s'", "whole number of output intervals", duration="2.5 s")
    bad("duration", "'0.015 s'", "whole number of IMU samples", duration="0.015 s")
    assert scn(duration="2.5 s", output={"rate": "2 Hz"}).n_out == 6


def test_wrong_list_length():
    bad("imu.gyro.bias", "['1 deg/h', '1 deg/h']", "list of 3 (x, y, z)", "got a list of 2",
        imu={"gyro": {"bias": ["1 deg/h"] * 2}})
    bad("navigation.initial_errors.position", "['1 m', '1 m', '1 m', '1 m']", "(E, N, U)",
        navigation={"initial_errors": {"position": ["1 m"] * 4}})


def test_bad_words():
    bad("turntable.scheme", "'dual'", "one of: none, continuous", turntable={"scheme": "dual"})
    bad("turntable.axis", "'w'", "one of: x, y, z",
        turntable={"scheme": "continuous", "rate": "5 deg/s", "axis": "w"})
    bad("navigation.algorithm", "'bortz'", "previous_sample, ignagni",
        navigation={"algorithm": "bortz"})
    bad("earth.model", "'flat'", "spherical", "wgs84", earth={"model": "flat"})
    bad("navigation.vertical", "'damped'", "fixed, free", navigation={"vertical": "damped"})


def test_turntable_rate():
    bad("turntable.rate", "nothing", "required", turntable={"scheme": "continuous"})
    bad("turntable.rate", "'0 deg/s'", "nonzero", turntable={"scheme": "continuous", "rate": "0 deg/s"})
    bad("turntable.rate", "'5 Hz'", "angular rate", turntable={"scheme": "none", "rate": "5 Hz"})
    sc = scn(turntable={"scheme": "none", "rate": "5 deg/s", "start_angle": "10 deg"})
    assert sc.turntable.rate == 0.0 and sc.turntable.start_angle == pytest.approx(10 * DEG)


def test_earth_radius_only_for_spherical():
    bad("earth.radius", "'6000 km'", "only allowed with model: spherical",
        earth={"model": "wgs84", "radius": "6000 km"})
    bad("earth.gravity", "'0 m/s^2'", "> 0", earth={"model": "spherical", "gravity": "0 m/s^2"})


def test_negative_noise_density():
    bad("imu.accel.vrw", "'-1 ug/sqrt(Hz)'", ">= 0", imu={"accel": {"vrw": "-1 ug/sqrt(Hz)"}})


def test_wrong_yaml_types():
    bad("duration", "{'h': 60}", "a time", duration={"h": 60})
    bad("output.imu", "'yes please'", "true or false", output={"imu": "yes please"})
    bad("output.imu", "1", "true or false", output={"imu": 1})
    bad("seed", "1.5", "integer >= 0", seed=1.5)
    bad("seed", "-1", "integer >= 0", seed=-1)
    bad("seed", "True", "integer >= 0", seed=True)
    bad("name", "5", "string", name=5)
    bad("site", "'30 deg'", "a mapping", "latitude", site="30 deg")


def test_required_keys():
    with pytest.raises(ScenarioError, match="scenario key 'name': got nothing, .*required"):
        parse_scenario("duration: 1 h")
    with pytest.raises(ScenarioError, match="scenario key 'duration': got nothing, .*required"):
        parse_scenario("name: x")


def test_unreadable_sources():
    with pytest.raises(ScenarioError, match=r"^scenario file '/nonexistent/x.yaml': no such file$"):
        load_scenario("/nonexistent/x.yaml")
    with pytest.raises(ScenarioError, match=r"^scenario file '<string>': not valid YAML at line 2"):
        parse_scenario("name: x\n  duration: [1 h\n")
    with pytest.raises(ScenarioError, match="a mapping"):
        parse_scenario("- name: x\n")


# ---------------------------------------------------------------- overrides

def test_overrides():
    sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml",
                       ["duration=2 h", "imu.gyro.bias=[0.01 deg/h, 0 deg/h, 0 deg/h]",
                        "output.imu=true", "seed=5", "site.latitude = 45 deg"])
    assert sc.duration == 7200.0 and sc.output.imu is True and sc.seed == 5
    np.testing.assert_allclose(sc.imu.gyro.bias, [0.01 * DEG_H, 0, 0], rtol=1e-12)
    assert sc.site.latitude == pytest.approx(45 * DEG)
    static = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", ["turntable.scheme=none"])
    assert static.turntable.rate == 0.0
    scalar = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", ["imu.gyro.bias=0.01 deg/h"])
    np.testing.assert_allclose(scalar.imu.gyro.bias, [0.01 * DEG_H] * 3, rtol=1e-12)


def test_override_creates_missing_section_and_keeps_input():
    raw = {"name": "t", "duration": "10 s"}
    out = apply_overrides(raw, ["imu.accel.bias=50 ug", "output.rate=10 Hz"])
    assert out["imu"] == {"accel": {"bias": "50 ug"}} and out["output"] == {"rate": "10 Hz"}
    assert raw == {"name": "t", "duration": "10 s"}
    assert apply_overrides(None, ["name=x"]) == {"name": "x"}


@pytest.mark.parametrize("override, key", [("durration=1 h", "durration"),
                                           ("imu.gyro.biass=1 deg/h", "imu.gyro.biass"),
                                           ("imu.gyro.bias.x=1 deg/h", "imu.gyro.bias.x"),
                                           ("duration.x=1 h", "duration.x"),
                                           ("imu.magnetometer.bias=1 nT", "imu.magnetometer.bias")])
def test_bad_override_key(override, key):
    with pytest.raises(ScenarioError) as info:
        scn([override])
    msg = str(info.value)
    assert msg.startswith(f"scenario key '{key}': got '") and override in msg


def test_override_without_equals_sign():
    with pytest.raises(ScenarioError, match="key=value"):
        scn(["duration"])


def test_override_value_is_validated():
    bad("duration", "'2 m'", "a time", overrides=["duration=2 m"])


def test_with_overrides():
    sc = load_scenario(SCENARIOS / "exact-level.yaml")
    short = with_overrides(sc, ["duration=1 h"])
    assert short.duration == 3600.0 and short.source == sc.source
    assert dataclasses.replace(short, duration=sc.duration) == sc


# ---------------------------------------------------------------- text round trip and files

FILES = sorted(SCENARIOS.glob("*.yaml"))


def test_all_four_shipped_scenarios_are_there():
    assert {f.name for f in FILES} >= {"paper-3.1-static.yaml", "paper-3.1-rotating.yaml",
                                       "exact-level.yaml", "exact-tilted.yaml"}


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_text_round_trip(path):
    sc = load_scenario(path, ["seed=3"])
    again = parse_scenario(sc.text)
    assert again == sc and again.text == sc.text
    assert hash(again) == hash(sc)
    assert "seed: 3" in sc.text
    assert pickle.loads(pickle.dumps(sc)) == sc


def test_equality_sees_differences():
    sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml")
    assert with_overrides(sc, ["imu.gyro.bias=[0.005 deg/h, 0.005 deg/h, 0.006 deg/h]"]) != sc
    assert with_overrides(sc, ["earth.radius=6378138 m"]) != sc
    assert with_overrides(sc, ["imu.gyro.bias=0.005 deg/h"]) == sc  # same physics, other text


def test_text_keeps_units_as_written():
    sc = scn(duration="0.5 h", imu={"gyro": {"bias": "0.005 deg/h"}})
    raw = yaml.safe_load(sc.text)
    assert raw["duration"] == "0.5 h" and raw["imu"]["gyro"]["bias"] == "0.005 deg/h"
    assert raw["imu_rate"] == "100 Hz"  # defaults are written out too
    assert "radius" not in raw["earth"]


def test_paper_rotating():
    sc = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml")
    assert sc.name == "paper-3.1-rotating" and sc.duration == 60 * 3600 and sc.imu_rate == 100
    assert sc.earth == type(sc.earth)("spherical", 6378137.0, 9.80665)
    assert sc.site.latitude == pytest.approx(30 * DEG) and sc.site.longitude == pytest.approx(108 * DEG)
    assert sc.turntable.scheme == "continuous" and sc.turntable.rate == pytest.approx(5 * DEG)
    np.testing.assert_allclose(sc.imu.gyro.bias, [0.005 * DEG_H] * 3, rtol=1e-12)
    assert not (sc.imu.gyro.scale_factor.any() or sc.imu.gyro.misalignment.any()
                or sc.imu.gyro.noise.any() or sc.imu.accel.bias.any() or sc.imu.accel.noise.any())
    assert sc.navigation.vertical == "fixed" and sc.output.rate == 1.0 and sc.seed == 1
    assert sc.n_steps == 21_600_000 and sc.n_out == 216_001


def test_paper_static_differs_only_by_turntable():
    rot = load_scenario(SCENARIOS / "paper-3.1-rotating.yaml")
    static = load_scenario(SCENARIOS / "paper-3.1-static.yaml")
    assert static.turntable.scheme == "none" and static.turntable.rate == 0.0
    assert dataclasses.replace(static, name=rot.name, turntable=rot.turntable) == rot


def test_exact_scenarios():
    level = load_scenario(SCENARIOS / "exact-level.yaml")
    tilted = load_scenario(SCENARIOS / "exact-tilted.yaml")
    assert level.earth.model == "wgs84" and level.duration == 60 * 3600
    assert level.turntable.rate == pytest.approx(5 * DEG)
    for s in (level.imu.gyro, level.imu.accel):
        assert not (s.bias.any() or s.scale_factor.any() or s.misalignment.any() or s.noise.any())
    assert tilted.duration == 3600.0
    a = tilted.attitude
    assert (a.heading, a.pitch, a.roll) == pytest.approx((30 * DEG, 3 * DEG, 5 * DEG))
    assert dataclasses.replace(tilted, name=level.name, duration=level.duration,
                               attitude=level.attitude) == level


def test_schema_covers_the_documented_top_level_keys():
    assert list(SCHEMA) == ["name", "duration", "imu_rate", "earth", "site", "attitude",
                            "turntable", "trajectory", "imu", "navigation", "output", "seed",
                            "aiding", "filter", "sweep", "design"]
    # the design block is read by rins design from the budget file (rins.config.design),
    # not carried by the Scenario
    assert [f.name for f in dataclasses.fields(Scenario)][:15] == list(SCHEMA)[:15]


def test_turntable_schemes_and_mechanism_keys():
    sc = scn(turntable={"scheme": "dual_axis_16", "rate": "10 deg/s", "accel": "5 deg/s^2",
                        "dwell": "5 s", "encoder": {"bias": ["2 arcsec", "-1 arcsec"]},
                        "lever_arm": ["0.1 m", "0 m", "0 m"]})
    assert sc.turntable.accel == pytest.approx(5 * DEG)
    np.testing.assert_allclose(sc.turntable.encoder_bias, np.array([2, -1]) * DEG / 3600)
    assert not sc.turntable.closed_form
    bad("turntable.accel", "'5 deg/s'", "angular acceleration",
        turntable={"scheme": "four_position", "accel": "5 deg/s"})
    bad("turntable.encoder.bias", "['1 arcsec']", "list of 2",
        turntable={"scheme": "none", "encoder": {"bias": ["1 arcsec"]}})
    sc = scn(turntable={"scheme": "moves", "moves": [
        {"axis": "outer", "angle": "180 deg", "rate": "10 deg/s", "accel": "10 deg/s^2"},
        {"dwell": "10 s"},
        {"axis": "outer", "angle": "-180 deg", "rate": "10 deg/s", "accel": "10 deg/s^2"}]})
    assert sc.turntable.moves[0]["angle"] == pytest.approx(np.pi) and sc.turntable.moves[1] == {"dwell": 10.0}
    bad("turntable.moves[0].rate", "nothing", "required",
        turntable={"scheme": "moves", "moves": [{"axis": "outer", "angle": "1 deg", "accel": "1 deg/s^2"}]})


def test_trajectory_keys():
    sc = scn(trajectory={"speed": "10 m/s", "segments": [
        {"type": "cruise", "duration": "10 min"}, {"type": "turn", "angle": "90 deg", "rate": "3 deg/s"}],
        "ship_motion": {"heave": {"amplitude": "1 m", "period": "9 s"}}},
        navigation={"vertical": "free"})
    assert sc.trajectory.moving and sc.trajectory.segments[1]["heading_change"] == pytest.approx(np.pi / 2)
    assert sc.trajectory.ship_motion == (("heave", 1.0, 9.0, 0.0),)
    bad("navigation.vertical", "'fixed'", "free or baro for a vehicle that changes height",
        trajectory={"speed": "10 m/s", "segments": [
            {"type": "climb", "height": "10 m", "rate": "1 m/s"}]})
    # a vehicle that keeps its height may hold the channel (the start height, vU = 0)
    assert scn(trajectory={"speed": "10 m/s"}).navigation.vertical == "fixed"
    bad("trajectory.segments[0].type", "'loop'", "one of: static, cruise",
        trajectory={"segments": [{"type": "loop"}]}, navigation={"vertical": "free"})
    bad("trajectory.segments[0].rate", "nothing", "turn segment",
        trajectory={"segments": [{"type": "turn", "angle": "9 deg"}]}, navigation={"vertical": "free"})
    assert not scn().trajectory.moving


def test_navigation_algorithm_keys():
    sc = scn(navigation={"algorithm": "ignagni", "samples": 4, "midpoint": True})
    assert (sc.navigation.algorithm, sc.navigation.samples, sc.navigation.midpoint) == ("ignagni", 4, True)
    bad("navigation.samples", "2", "previous_sample", navigation={"samples": 2, "algorithm": "previous_sample"})
    sc = scn()
    assert (sc.navigation.algorithm, sc.navigation.samples, sc.navigation.midpoint) == ("previous_sample", 1, False)
    sc = scn(trajectory={"speed": "5 m/s"}, navigation={"vertical": "free"})
    assert (sc.navigation.algorithm, sc.navigation.samples, sc.navigation.midpoint) == ("ignagni", 2, True)
    sc = scn(["imu_rate=25 Hz"], trajectory={"speed": "5 m/s"}, navigation={"vertical": "free"})
    assert sc.navigation.samples == 1
    bad("navigation.samples", "5", "from 1 to 4", navigation={"algorithm": "ignagni", "samples": 5})
    bad("navigation.samples", "3", "divisor", navigation={"algorithm": "ignagni", "samples": 3})


MOVING = {"trajectory": {"speed": "10 m/s"}, "navigation": {"vertical": "free"}}


def test_the_config_layer_refuses_what_the_truth_models_cannot_build():
    """Each check names its own dotted key and the value as written (they used to surface
    from the truth layer as a bare ValueError, blamed on 'turntable' or after loading)."""
    bad("turntable.lever_arm", "['0.1 m', '0 m', '0 m']", "moving vehicle",
        turntable={"scheme": "four_position", "lever_arm": ["0.1 m", "0 m", "0 m"]}, **MOVING)
    bad("turntable.angle", "'0 deg'", "nonzero reversal angle",
        turntable={"scheme": "reversing", "angle": "0 deg"})
    bad("turntable.inner_axis", "'z'", "other than the outer axis",
        turntable={"scheme": "dual_axis_16", "axis": "z", "inner_axis": "z"})
    move = {"axis": "outer", "angle": "90 deg", "rate": "10 deg/s", "accel": "10 deg/s^2"}
    bad("turntable.moves[1].dwell", "'-1 s'", ">= 0",
        turntable={"scheme": "moves", "moves": [move, {"dwell": "-1 s"}]})
    bad("turntable.moves[0].angle", "'0 deg'", "nonzero angle",
        turntable={"scheme": "moves", "moves": [dict(move, angle="0 deg")]})
    bad("turntable.moves[0].accel", "'-1 deg/s^2'", "accel > 0",
        turntable={"scheme": "moves", "moves": [dict(move, accel="-1 deg/s^2")]})
    free = {"navigation": {"vertical": "free"}}
    bad("trajectory.segments[0].angle", "'0 deg'", "nonzero angle",
        trajectory={"segments": [{"type": "turn", "angle": "0 deg", "rate": "1 deg/s"}]}, **free)
    bad("trajectory.segments[0].height", "'0 m'", "nonzero height",
        trajectory={"segments": [{"type": "climb", "height": "0 m", "rate": "1 m/s"}]}, **free)
    bad("trajectory.segments[1].type", "'static'", "decelerate to 0 m/s",
        trajectory={"speed": "5 m/s", "segments": [{"type": "cruise", "duration": "1 s"},
                                                   {"type": "static", "duration": "1 s"}]}, **free)
    bad("trajectory.ship_motion.roll.amplitude", "'-1 deg'", ">= 0",
        trajectory={"ship_motion": {"roll": {"amplitude": "-1 deg", "period": "8 s"}}}, **free)
    bad("site.latitude", "'89.5 deg'", "within +-89 deg for a moving vehicle",
        site={"latitude": "89.5 deg"}, **MOVING)
    # the same values are accepted where the models can build them
    assert scn(turntable={"scheme": "four_position", "lever_arm": ["0.1 m", "0 m", "0 m"]})
    assert scn(site={"latitude": "89.5 deg"}).site.latitude == pytest.approx(89.5 * DEG)
    assert scn(trajectory={"speed": "5 m/s", "segments": [
        {"type": "accelerate", "speed": "0 m/s", "duration": "5 s"},
        {"type": "static", "duration": "1 s"}]}, **free).trajectory.moving
