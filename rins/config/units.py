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
import hashlib
import json
import math
import os
import re
import sys
import tempfile
from pathlib import Path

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
    # an accelerometer's quadratic (g^2) coefficient: output acceleration per input squared
    "accel_quadratic": ("second ** 2 / meter", "a quadratic coefficient", "'10 ug/g^2'"),
}

# a leading number, including nan/inf so that they get their own message
_NUMBER = re.compile(r"\s*[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf(?:inity)?)",
                     re.IGNORECASE)


_SQRT = re.compile(r"sqrt\(([^()]*)\)")
_BARE_G = re.compile(r"(?<![\w.])g(?![\w(])")


#: the units rins defines beside pint's own
DEFINITIONS = ("ug = 1e-6 * standard_gravity",   # micro-g, an acceleration
               "mg = 1e-3 * standard_gravity")   # milli-g, an acceleration


#: set by the ``rins`` program (``pint_without_dask``), never by the library
_PINT_WITHOUT_DASK = False


def pint_without_dask():
    """Have ``import_pint`` import pint with dask hidden from it: the ``rins`` program's
    choice (``rins.cli.main(command=True)``). pint imports dask at its own import when
    dask is installed (the ``dask`` extra), 0.12 s, for its support of dask arrays, which
    rins never gives it; dask itself imports as ever afterwards (``rins sweep
    --scheduler``). A program that imports rins keeps pint as it is."""
    global _PINT_WITHOUT_DASK
    _PINT_WITHOUT_DASK = True


def import_pint():
    """pint, imported on first use (a unit the memo does not hold, ``_to_si_factor``)."""
    if _PINT_WITHOUT_DASK and "pint" not in sys.modules and "dask" not in sys.modules:
        sys.modules["dask"] = None
        try:
            import pint
        finally:
            del sys.modules["dask"]
    import pint
    return pint


@functools.lru_cache(maxsize=None)
def registry():
    """The pint UnitRegistry with the inertial-datasheet units (built once per process).

    pint keeps its parsed definition files in its own cache folder (``cache_folder=":auto:"``,
    the user's cache directory): a start builds the registry in 0.05 instead of 0.3 s. Where
    that folder cannot be used, or holds a file another process is writing at that moment
    (pint writes it in place), the registry is built without it: the same units."""
    pint = import_pint()
    try:
        reg = pint.UnitRegistry(cache_folder=":auto:")
    except Exception:               # any failure of the cache: the plain registry
        reg = pint.UnitRegistry()
    for line in DEFINITIONS:
        reg.define(line)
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


def _to_si_factor(units, reg=None):
    """SI magnitude and root units ({root unit: exponent}) of 1 ``units``: a unit
    expression (products, quotients, powers and square roots of units), never arithmetic
    on numbers, which pint's ``parse_expression`` would evaluate ('-deg' negating, 'deg*0'
    zeroing a value). What pint answered is kept in the unit memo (``_memo``); ``reg``: a
    registry to ask instead (the memo then neither read nor written)."""
    if len(units) > MAX_UNIT_LENGTH:
        raise ValueError(f"a unit of at most {MAX_UNIT_LENGTH} characters")
    memo = _memo() if reg is None else None
    if memo is not None and units in memo.entries:
        factor, root = memo.entries[units]
        return factor, dict(root)
    reg = registry() if reg is None else reg
    unit = reg.parse_units(preprocess(units))
    root = reg.Quantity(1, unit).to_root_units()
    factor, root = float(root.magnitude), {str(k): float(v) for k, v in root._units.items()}
    if memo is not None:
        memo.add(units, factor, root)
    return factor, root


class _UnitMemo:
    """pint's answers for the unit strings read before, kept in a file of the user's cache
    (``$XDG_CACHE_HOME/rins/units-<key>.json``, or ``~/.cache``): a command whose
    scenario holds only units read before never imports pint (0.15-0.3 s of its start).
    The key hashes pint's version, ``DEFINITIONS`` and ``preprocess``'s rules, so a new
    pint or new rules start a new file. The file is written whole under a temporary name
    and renamed; a file that cannot be read or written is left alone (pint answers, as
    without the memo)."""

    MAX_ENTRIES = 2000          # unit strings kept (scenarios use a few dozen)

    def __init__(self, path):
        self.path = path
        self.entries = {}
        try:
            data = json.loads(path.read_text())
            self.entries = {u: (float(f), {str(k): float(v) for k, v in r.items()})
                            for u, (f, r) in data.items()}
        except (OSError, ValueError, TypeError, AttributeError):
            self.entries = {}

    def add(self, units, factor, root):
        self.entries[units] = (factor, root)
        if len(self.entries) > self.MAX_ENTRIES:
            return
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=self.path.name + ".", suffix=".tmp",
                                       dir=self.path.parent)
            with os.fdopen(fd, "w") as f:
                json.dump(self.entries, f)
            os.replace(tmp, self.path)
        except OSError:
            try:
                os.unlink(tmp)
            except (OSError, UnboundLocalError):
                pass


@functools.lru_cache(maxsize=None)
def _memo():
    """The unit memo of this process (None when ``RINS_UNIT_MEMO=0``)."""
    if os.environ.get("RINS_UNIT_MEMO", "1") == "0":
        return None
    from importlib.metadata import PackageNotFoundError, version
    try:
        pint_version = version("pint")
    except PackageNotFoundError:
        return None
    rules = "\n".join((pint_version, *DEFINITIONS, _SQRT.pattern, _BARE_G.pattern,
                       str(MEMO_RULES)))
    key = hashlib.sha256(rules.encode()).hexdigest()[:16]
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return _UnitMemo(root / "rins" / f"units-{key}.json")


#: raised when ``preprocess`` or ``_to_si_factor`` change what a unit string means
MEMO_RULES = 1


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
    si_units = KINDS[kind][0]
    try:
        factor, root = _to_si_factor(units)
        _, want = _to_si_factor(si_units)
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
    factor, _ = _to_si_factor(unit_str)
    return f"{si_value / factor:.{digits}g} {unit_str}"
