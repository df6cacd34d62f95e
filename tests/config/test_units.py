"""rins.units against conversions written out by hand, and every error class."""
import math
import pickle

import pytest

from rins.exceptions import ScenarioError
from rins.config.units import format_quantity, parse_quantity, preprocess, registry

G0 = 9.80665          # standard gravity [m/s^2]
DEG = math.pi / 180   # [rad]
HOUR = 3600.0         # [s]

HAND = [
    # (text, kind, SI value by hand)
    ("1 deg", "angle", DEG),
    ("1 arcmin", "angle", math.pi / 10800),
    ("1 arcsec", "angle", math.pi / 648000),
    ("1 mrad", "angle", 1e-3),
    ("1 urad", "angle", 1e-6),
    ("1 µrad", "angle", 1e-6),
    ("1 deg/h", "angular_rate", math.pi / 180 / 3600),
    ("0.005 deg/h", "angular_rate", 0.005 * math.pi / 180 / 3600),
    ("1 deg/s", "angular_rate", math.pi / 180),
    ("1 ug", "acceleration", 9.80665e-6),
    ("1 mg", "acceleration", 9.80665e-3),
    ("1 g", "acceleration", G0),
    ("0.5 g", "acceleration", 0.5 * G0),
    ("1 g0", "acceleration", G0),
    ("1 m/s^2", "acceleration", 1.0),
    ("1 m/s", "velocity", 1.0),
    ("1 nmi", "length", 1852.0),
    ("1 km", "length", 1000.0),
    ("1 h", "time", HOUR),
    ("1 min", "time", 60.0),
    ("1 Hz", "frequency", 1.0),
    ("1 kHz", "frequency", 1000.0),
    ("1 ppm", "dimensionless", 1e-6),
    ("1 %", "dimensionless", 0.01),
    (3, "dimensionless", 3.0),
    ("1e-4", "dimensionless", 1e-4),
    ("1 deg/sqrt(h)", "arw", math.pi / 180 / 60),
    ("1 deg/h/sqrt(Hz)", "arw", math.pi / 180 / 3600),
    ("1 rad/sqrt(s)", "arw", 1.0),
    ("1 m/s/sqrt(h)", "vrw", 1 / 60),
    ("1 ug/sqrt(Hz)", "vrw", 9.80665e-6),
    ("1 g/sqrt(Hz)", "vrw", G0),
]


@pytest.mark.parametrize("text, kind, si", HAND)
def test_hand_conversion(text, kind, si):
    assert parse_quantity(text, kind, "k") == pytest.approx(si, rel=1e-12)


def test_micro_and_milli_g_are_accelerations_not_masses():
    reg = registry()
    for unit, factor in (("ug", 1e-6), ("mg", 1e-3)):
        q = reg.Quantity(1, unit)
        assert q.dimensionality == reg.Quantity(1, "m/s^2").dimensionality
        assert q.to("m/s^2").magnitude == pytest.approx(factor * G0, rel=1e-12)
    # gram itself and kg are still masses, so "2 kg" is not an acceleration
    with pytest.raises(ScenarioError):
        parse_quantity("2 kg", "acceleration", "k")


def test_preprocess():
    assert preprocess("deg/sqrt(h)") == "deg/(h)**0.5"
    assert preprocess("g/sqrt(Hz)") == "g0/(Hz)**0.5"
    assert preprocess("kg") == "kg" and preprocess("mg") == "mg" and preprocess("ug") == "ug"


@pytest.mark.parametrize("kind", ["angle", "angular_rate", "acceleration", "velocity", "length",
                                  "time", "frequency", "arw", "vrw"])
def test_exact_zero_needs_no_unit(kind):
    assert parse_quantity(0, kind, "k") == 0.0
    assert parse_quantity("0", kind, "k") == 0.0
    assert parse_quantity(0.0, kind, "k") == 0.0


def test_format_quantity():
    assert format_quantity(math.pi / 648000, "arcsec") == "1 arcsec"
    assert format_quantity(1e-6, "arcsec") == "0.206265 arcsec"
    assert format_quantity(0.005 * DEG / HOUR, "deg/h") == "0.005 deg/h"
    assert format_quantity(2 * DEG / 60, "deg/sqrt(h)") == "2 deg/sqrt(h)"


def _error(value, kind, key="imu.gyro.bias"):
    with pytest.raises(ScenarioError) as info:
        parse_quantity(value, kind, key)
    e = info.value
    msg = str(e)
    assert "\n" not in msg
    assert msg.startswith(f"scenario key '{key}': got ")
    assert e.key == key and e.value is value
    return msg


def test_error_message_format():
    assert _error("0.01 m", "angular_rate") == (
        "scenario key 'imu.gyro.bias': got '0.01 m', expected an angular rate such as "
        "'0.005 deg/h'")


@pytest.mark.parametrize("value, kind", [(5, "angle"), ("5", "angular_rate"), (1.5, "time"),
                                         ("100", "frequency"), ("2e-3", "arw")])
def test_missing_unit(value, kind):
    assert "missing unit" in _error(value, kind)


@pytest.mark.parametrize("value, kind, phrase", [
    ("0.01 m", "angular_rate", "an angular rate"),
    ("1 deg/h", "angle", "an angle"),
    ("5 ppm", "angle", "an angle"),          # radians are dimensionless in pint
    ("1 deg", "dimensionless", "a dimensionless number"),
    ("5 deg/s", "frequency", "a frequency"),
    ("100 Hz", "angular_rate", "an angular rate"),
    ("1 ug", "velocity", "a velocity"),
    ("1 deg/h", "arw", "an angle random walk"),
    ("1 deg/h", "arw", "deg/sqrt(h)"),
    ("1 m/s^2", "vrw", "a velocity random walk"),
    ("2 mg", "length", "a length"),
    ("1 m", "time", "a time"),
])
def test_wrong_dimension(value, kind, phrase):
    msg = _error(value, kind)
    assert phrase in msg and "such as" in msg


@pytest.mark.parametrize("value", ["nan deg/h", "inf deg/h", "-inf deg/h", float("nan"),
                                   float("inf"), "1e999 deg/h", "nan"])
def test_non_finite(value):
    assert "finite" in _error(value, "angular_rate")


@pytest.mark.parametrize("value", ["5 dge/h", "deg/h", "", "five deg/h", "5 deg/", "5 (",
                                   "5 1/0", None, True, [1, 2], {"a": 1}])
def test_unparseable(value):
    assert "an angular rate such as" in _error(value, "angular_rate")


@pytest.mark.parametrize("value", ["1 -deg", "1 deg*0", "1 2*deg", "1 deg+deg", "1 (deg)*1e3"])
def test_a_unit_is_never_arithmetic(value):
    # pint's expression parser evaluates these: '-deg' negates, 'deg*0' zeroes a value
    assert "cannot read" in _error(value, "angle")


def test_a_unit_string_is_bounded_in_length():
    # pint's parser takes time growing faster than the length (100 kB: over a minute)
    assert "at most 100 characters" in _error("1 " + "deg*" * 25_000 + "deg", "angle")
    assert parse_quantity("1 " + "(" * 20 + "deg" + ")" * 20, "angle", "k") == math.radians(1)


def test_error_pickles():
    e = ScenarioError("a.b", "1 m", "an angle")
    assert str(pickle.loads(pickle.dumps(e))) == str(e)


def test_a_broken_or_missing_pint_cache_gives_the_same_units(tmp_path):
    # pint keeps its parsed definitions in the user's cache folder (XDG_CACHE_HOME here);
    # a missing folder, a fresh cache and a cache file cut short (a process that was
    # writing it) all give the same registry
    import os
    import subprocess
    import sys
    code = ("from rins.config.units import parse_quantity; "
            "print(repr(parse_quantity('0.01 deg/h', 'angular_rate', 'k')), "
            "repr(parse_quantity('25 ug/sqrt(Hz)', 'vrw', 'k')))")
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path / "cache"))

    def run():
        return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True).stdout

    first = run()                                    # no cache yet: made
    pickles = list((tmp_path / "cache" / "pint").glob("*.pickle"))
    assert pickles
    assert run() == first                            # read from the cache
    for p in pickles:
        p.write_bytes(p.read_bytes()[:100])
    assert run() == first                            # a cut-short file: built without it
    rate, vrw = map(float, first.split())
    assert rate == pytest.approx(0.01 * DEG / HOUR, rel=1e-15)
    assert vrw == pytest.approx(25e-6 * G0, rel=1e-15)


# --- the unit memo: pint's answers kept in the user's cache --------------------------

@pytest.fixture
def memo_home(tmp_path, monkeypatch):
    """A fresh cache folder for the memo, and the process's memo read anew from it."""
    from rins.config import units
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("RINS_UNIT_MEMO", raising=False)
    units._memo.cache_clear()
    yield tmp_path
    units._memo.cache_clear()


@pytest.mark.parametrize("text, kind, si", [h for h in HAND if isinstance(h[0], str) and " " in h[0].strip()])
def test_a_unit_read_from_the_memo_is_the_one_pint_reads(memo_home, text, kind, si):
    from rins.config import units
    first = parse_quantity(text, kind, "k")        # pint's answer, then kept
    units._memo.cache_clear()                      # a new process: the memo file read
    memo = units._memo()
    unit = text.strip().split(" ", 1)[1].strip()
    assert unit in memo.entries, sorted(memo.entries)
    assert parse_quantity(text, kind, "k") == first == pytest.approx(si, rel=1e-12)
    # pint asked directly, without the memo, gives the same root units
    assert units._to_si_factor(unit, registry()) == units._to_si_factor(unit)


def test_a_damaged_memo_is_ignored_and_a_wrong_kind_still_refused(memo_home):
    from rins.config import units
    parse_quantity("1 deg/h", "angular_rate", "k")
    (path,) = (memo_home / "rins").glob("units-*.json")
    path.write_text("{not json")
    units._memo.cache_clear()
    assert parse_quantity("2 deg/h", "angular_rate", "k") == pytest.approx(2 * DEG / HOUR)
    with pytest.raises(ScenarioError, match="an angle"):
        parse_quantity("2 deg/h", "angle", "k")     # a hit still has its dimension checked


def test_a_scenario_of_units_read_before_does_not_import_pint(memo_home):
    import subprocess
    import sys
    code = ("import sys; from rins.config import load_scenario; "
            "load_scenario('scenarios/paper-3.1-rotating.yaml'); print('pint' in sys.modules)")
    env = {**__import__("os").environ, "XDG_CACHE_HOME": str(memo_home)}
    first, second = (subprocess.run([sys.executable, "-c", code], env=env, text=True,
                                    capture_output=True, check=True).stdout.strip()
                     for _ in range(2))
    assert (first, second) == ("True", "False")
    env["RINS_UNIT_MEMO"] = "0"
    assert subprocess.run([sys.executable, "-c", code], env=env, text=True,
                          capture_output=True, check=True).stdout.strip() == "True"
