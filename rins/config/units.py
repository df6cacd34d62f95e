"""Engineering units of scenario files -> SI floats, with pint and inertial-datasheet units.

Everything inside rins is SI with angles in radians; scenario files write units out
(``0.005 deg/h``, ``50 ug``, ``0.001 deg/sqrt(h)``). pint reads them, with these additions
and rewrites, because a general-purpose units library reads datasheets wrongly:

* ``ug`` and ``mg`` are micro-g and milli-g, accelerations of 1e-6 and 1e-3 standard gravity
  (9.80665 m/s^2), not micro- and milligrams: they are defined as units of their own, which
  pint resolves before trying prefix + gram. ``g0`` is pint's standard gravity.
* a bare ``g`` token (``1 g``, ``0.5 g``, ``g/sqrt(Hz)``) is rewritten to ``g0``: scenarios
  never hold masses, so ``g`` is always standard gravity (``kg`` is left alone).
* ``sqrt(X)`` is rewritten to ``(X)**0.5`` (pint has no sqrt), so the noise densities
  ``deg/sqrt(h)``, ``deg/h/sqrt(Hz)``, ``m/s/sqrt(h)``, ``ug/sqrt(Hz)`` work.
* ``µ``/``μ`` are read as the micro prefix ``u`` (``µrad`` = ``urad``).

pint already knows ``deg``, ``arcmin``, ``arcsec``, ``h``, ``Hz``, ``nmi`` (1852 m),
``ppm`` (1e-6), ``%``, ``rpm`` and the SI prefixes (``mrad``, ``urad``).

pint treats radians as dimensionless, so the dimension check compares root units, in which
radian appears: an angle must carry an angle unit and a dimensionless number must not
(``5 ppm`` is not an angle, ``1 deg`` is not a scale factor, ``5 deg/s`` is not a frequency).
"""
import functools
import math
import re

import pint

from ..exceptions import ScenarioError

# kind -> (SI root units, phrase for messages, example). parse_quantity returns values in
# the first entry's units; radian is one of pint's root units, so it is part of the check.
KINDS = {
    "angle": ("radian", "an angle", "'20 arcsec'"),
    "angular_rate": ("radian / second", "an angular rate", "'0.005 deg/h'"),
    "angular_acceleration": ("radian / second ** 2", "an angular acceleration", "'10 deg/s^2'"),
    "acceleration": ("meter / second ** 2", "an acceleration", "'50 ug'"),
    "velocity": ("meter / second", "a velocity", "'0.1 m/s'"),
    "length": ("meter", "a length", "'10 m'"),
    "time": ("second", "a time", "'60 h'"),
    "frequency": ("1 / second", "a frequency", "'100 Hz'"),
    "dimensionless": ("dimensionless", "a dimensionless number", "'10 ppm'"),
    "arw": ("radian / second ** 0.5", "an angle random walk",
            "'0.001 deg/sqrt(h)' or '0.06 deg/h/sqrt(Hz)'"),
    "vrw": ("meter / second ** 1.5", "a velocity random walk",
            "'0.01 m/s/sqrt(h)' or '50 ug/sqrt(Hz)'"),
    # the stochastic sensor terms (rins.sensors, docs/sensors.md)
    "rrw": ("radian / second ** 1.5", "a rate random walk", "'0.01 deg/h/sqrt(h)'"),
    "arw_accel": ("meter / second ** 2.5", "an acceleration random walk", "'1 ug/sqrt(h)'"),
    "length_rw": ("meter / second ** 0.5", "a random walk of a length",
                  "'0.5 m/sqrt(h)'"),
    "g_sensitivity": ("radian * second / meter", "a g-sensitivity", "'1 deg/h/g'"),
}

# a leading number, including nan/inf so that they get their own message
_NUMBER = re.compile(r"\s*[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf(?:inity)?)",
                     re.IGNORECASE)


_SQRT = re.compile(r"sqrt\(([^()]*)\)")
_BARE_G = re.compile(r"(?<![\w.])g(?![\w(])")


@functools.lru_cache(maxsize=None)
def registry():
    """The pint UnitRegistry with the inertial-datasheet units (built once per process).

    pint keeps its parsed definition files in its own cache folder (``cache_folder=":auto:"``,
    the user's cache directory): a start builds the registry in 0.05 instead of 0.3 s. Where
    that folder cannot be used, or holds a file another process is writing at that moment
    (pint writes it in place), the registry is built without it: the same units."""
    try:
        reg = pint.UnitRegistry(cache_folder=":auto:")
    except Exception:               # any failure of the cache: the plain registry
        reg = pint.UnitRegistry()
    reg.define("ug = 1e-6 * standard_gravity")  # micro-g, an acceleration
    reg.define("mg = 1e-3 * standard_gravity")  # milli-g, an acceleration
    return reg


def describe(kind, example=""):
    """What a value of ``kind`` looks like, for error messages: "an angle such as '20 arcsec'"."""
    _, phrase, default_example = KINDS[kind]
    return f"{phrase} such as {example or default_example}"


def preprocess(units):
    """Rewrite a unit string into pint syntax: sqrt(X) -> (X)**0.5, bare g -> g0, µ -> u."""
    units = units.replace("µ", "u").replace("μ", "u")
    while True:  # innermost sqrt first, so sqrt(sqrt(x)) also works
        new = _SQRT.sub(r"(\1)**0.5", units)
        if new == units:
            break
        units = new
    return _BARE_G.sub("g0", units)


#: longest unit string read: a datasheet unit is a few characters, and pint's parser
#: takes time that grows faster than the length
MAX_UNIT_LENGTH = 100


def _to_si_factor(units, reg):
    """SI magnitude and root UnitsContainer of 1 ``units``: a unit expression (products,
    quotients, powers and square roots of units), never arithmetic on numbers, which
    pint's ``parse_expression`` would evaluate ('-deg' negating, 'deg*0' zeroing a value)."""
    if len(units) > MAX_UNIT_LENGTH:
        raise ValueError(f"a unit of at most {MAX_UNIT_LENGTH} characters")
    unit = reg.parse_units(preprocess(units))
    root = reg.Quantity(1, unit).to_root_units()
    return float(root.magnitude), root._units


def _same_units(a, b):
    """Root unit containers equal, exponents compared to rounding (sqrt powers are floats)."""
    a, b = dict(a), dict(b)
    return a.keys() == b.keys() and all(abs(a[k] - b[k]) < 1e-9 for k in a)


#: largest |value| accepted in SI units: 3e7 years, 1e15 m; the model multiplies values
#: together (a bias by a duration, a density by a rate), so 1e300 would overflow
MAX_SI_MAGNITUDE = 1e15


def parse_quantity(value, kind, key):
    """SI float of a scenario value: ``value`` a string like '0.005 deg/h' or a number.

    ``kind`` is one of KINDS; the result is in its SI unit (rad, rad/s, m/s^2, m/s, m, s, Hz,
    -, rad/sqrt(s), m/s/sqrt(s)). A bare number is accepted only for 'dimensionless' and for
    exact zero. Raises ScenarioError (naming ``key``) for anything else: a missing unit, a
    unit of the wrong dimension, a non-finite number, text that is not a quantity.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown quantity kind {kind!r}")  # programming error, not user input
    expected = describe(kind)
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ScenarioError(key, value, expected)
    if isinstance(value, str):
        match = _NUMBER.match(value)
        if not match:
            raise ScenarioError(key, value, f"{expected} (a number followed by a unit)")
        magnitude, units = float(match.group()), value[match.end():].strip()
    else:
        try:
            magnitude, units = float(value), ""
        except OverflowError:                 # an integer of hundreds of digits
            raise ScenarioError(key, value, f"a finite number: {expected}") from None
    if not math.isfinite(magnitude):
        raise ScenarioError(key, value, f"a finite number: {expected}")
    if not units:
        if magnitude == 0.0 or kind == "dimensionless":
            return magnitude
        raise ScenarioError(key, value, f"{expected} (missing unit: a bare number is only "
                                        f"accepted when it is 0)")
    reg = registry()
    si_units = KINDS[kind][0]
    try:
        factor, root = _to_si_factor(units, reg)
        _, want = _to_si_factor(si_units, reg)
    except Exception as exc:  # pint raises many types (and Python ones on odd syntax)
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ScenarioError(key, value, f"{expected} (cannot read {units!r} as a unit: "
                                        f"{reason})") from None
    if not _same_units(root, want):
        raise ScenarioError(key, value, expected)
    si = magnitude * factor
    if not math.isfinite(si):  # e.g. 1e308 km
        raise ScenarioError(key, value, f"a finite number: {expected}")
    if abs(si) > MAX_SI_MAGNITUDE:
        raise ScenarioError(key, value, f"{expected}, of magnitude below {MAX_SI_MAGNITUDE:g} in "
                                        "SI units (the model's products must stay finite)")
    return si


def format_quantity(si_value, unit_str, digits=6):
    """``si_value`` (SI, radians) written in ``unit_str``: format_quantity(1e-6, 'arcsec') ->
    '0.206265 arcsec'. For printing only; the unit's dimension is not checked."""
    factor, _ = _to_si_factor(unit_str, registry())
    return f"{si_value / factor:.{digits}g} {unit_str}"
