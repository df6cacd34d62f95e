"""The ``filter:`` block of a scenario (docs/scenario.md, docs/sweep.md): the options of
``rins filter`` that ``rins sweep`` runs on every run of a sweep (a filter Monte Carlo).

    filter:
      aiding: [gnss]                         # streams to fuse (default: every stream)
      states: [scale_factor]                 # further error states (default: none)
      attitude: [20 arcsec, 20 arcsec, 0.5 deg]   # 1-sigma prior floors, E, N, U
      gyro_bias: 0.001 deg/h
      max_step: 1 s

The keys are ``aiding`` and the fields of ``rins.filter.kalman.FilterOptions``, built
from the dataclass's own fields (``specs``), so that a field added there is a key here
without more work: its unit comes from ``UNITS`` (the fields known today), from the
field's ``metadata`` (``{"kind": "time", "unit": "s"}``, or ``{"choices": (...)}`` for a
word), or from the type of its default: a bool is true/false, a tuple of words a list of
words, a word (or None) any word, an int an integer >= 0, a float (or three) without a
kind a bare number, anything else (a structure) is passed to FilterOptions as written. Values are written with their
units, as every scenario value; unknown keys are refused by the schema's own check
(``rins.config.schema``: one line naming ``filter.<KEY>``).

The filter is imported only for a scenario that has the block (importing it costs some
0.3 s that a scenario without it does not pay).
"""
import dataclasses
from dataclasses import dataclass

from ..exceptions import ScenarioError

#: the known fields' (units kind, the unit their default is written in)
UNITS = {"attitude": ("angle", "arcsec"), "velocity": ("velocity", "m/s"),
         "position": ("length", "m"), "gyro_bias": ("angular_rate", "deg/h"),
         "accel_bias": ("acceleration", "ug"), "baro_bias": ("length", "m"),
         "odometer_scale_factor": ("dimensionless", "ppm"), "max_step": ("time", "s"),
         "scale_factor": ("dimensionless", "ppm"), "misalignment": ("angle", "arcsec"),
         "g_sensitivity": ("g_sensitivity", "deg/h/g")}
#: axes of a three-valued field in messages
AXES = {"attitude": "E, N, U"}


@dataclass(frozen=True, eq=False)
class Spec:
    """One key of the block: ``kind`` a ``rins.config.units`` kind, 'bool', 'words' (a
    list of words), 'word' (one word, of ``choices`` when given) or 'int'; ``default``
    as written (with its unit); ``shape`` 'scalar' or 'vec3'; ``axes`` for messages."""
    kind: str
    default: object
    shape: str = "scalar"
    axes: str = "x, y, z"
    choices: tuple = ()


def _written(value, unit):
    from .units import format_quantity
    return format_quantity(float(value), unit, 12)


def _spec(f):
    """The ``Spec`` of FilterOptions field ``f`` (a dataclasses.Field)."""
    default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
    meta = dict(f.metadata or {})
    kind, unit = meta.get("kind"), meta.get("unit")
    if kind is None and f.name in UNITS:
        kind, unit = UNITS[f.name]
    if "choices" in meta:
        return Spec("word", default, choices=tuple(meta["choices"]))
    if isinstance(default, bool):
        return Spec("bool", default)
    if isinstance(default, str) or (default is None and kind is None):
        return Spec("word", default)
    if isinstance(default, tuple) and all(isinstance(w, str) for w in default) and kind is None:
        return Spec("words", list(default))
    if isinstance(default, int) and kind is None:
        return Spec("int", default)
    numbers = isinstance(default, (tuple, list)) and len(default) == 3 and all(
        isinstance(v, (int, float)) for v in default)
    if not (numbers or isinstance(default, float)):
        return Spec("any", default)     # a structure: passed to FilterOptions as written
    if kind is None:                    # a number without a unit: written bare
        return Spec("dimensionless", list(default) if numbers else default,
                    "vec3" if numbers else "scalar")
    if unit is None:                    # a kind without a unit: written in SI
        from .units import KINDS
        unit = KINDS[kind][0]
    if numbers:
        return Spec(kind, [_written(v, unit) for v in default], "vec3",
                    AXES.get(f.name, "x, y, z"))
    return Spec(kind, _written(default, unit))


def specs():
    """{key: Spec} of the block: ``aiding`` and every field of FilterOptions, in order."""
    from ..filter.kalman import FilterOptions
    out = {"aiding": Spec("words", None)}
    for f in dataclasses.fields(FilterOptions):
        out[f.name] = _spec(f)
    return out


@dataclass(frozen=True)
class FilterConfig:
    """The filter block in SI: ``aiding`` (tuple of stream names, or None: every stream of
    the dataset), ``options`` (tuple of (FilterOptions field, SI value) pairs: floats,
    tuples of floats, bools, words)."""
    aiding: object
    options: tuple

    def filter_options(self):
        """The ``rins.filter.kalman.FilterOptions`` of the block."""
        from ..filter.kalman import FilterOptions
        return FilterOptions(**dict(self.options))

    def streams(self, aiding):
        """The streams the filter fuses of a run whose aiding block is ``aiding``."""
        return tuple(self.aiding) if self.aiding is not None else tuple(aiding.sensors)


def read_filter(r, aiding):
    """The ``FilterConfig`` of the scenario being read (None without a filter block),
    recorded in ``r.effective`` as written (defaults filled in). ``r``: the scenario
    reader (``rins.config.scenario``); ``aiding``: the run's Aiding record (or None)."""
    if not r.has("filter"):
        return None
    from ..filter.kalman import parse_states
    if aiding is None:
        raise ScenarioError("filter", r.raw.get("filter"), "a filter block beside an aiding "
                                                          "block (the streams it fuses; "
                                                          "docs/scenario.md)")
    options = []
    streams = None
    for key in specs():
        if key == "aiding" and not r.has("filter.aiding"):
            continue                    # every stream of the dataset
        value = r(f"filter.{key}")
        if key == "aiding":
            if value is not None:
                missing = [s for s in value if s not in aiding.sensors]
                if missing or not value:
                    r.fail("filter.aiding", "a non-empty list of the aiding block's streams "
                                            f"({', '.join(aiding.sensors)})")
                streams = tuple(dict.fromkeys(value))
            continue
        if key == "states":
            try:
                value = parse_states(value)
            except ValueError as exc:
                text = str(exc).replace("--states: ", "")
                r.fail("filter.states", text.split("expected ", 1)[-1] if "expected " in text
                       else f"states of the filter's model ({text})")
        options.append((key, value))
    return FilterConfig(streams, tuple(options))


def convert(spec, value, key):
    """The SI / Python value of one key of the block (``rins.config.schema`` calls it for
    the kinds of this block), or ScenarioError."""
    from .units import parse_quantity
    if spec.kind == "words":
        if value is None and spec.default is None:
            return None
        if isinstance(value, str):
            value = [w.strip() for w in value.split(",") if w.strip()]
        if not isinstance(value, list) or not all(isinstance(w, str) and w for w in value):
            raise ScenarioError(key, value, "a list of words such as [gnss, zupt]")
        return tuple(value)
    if spec.kind == "bool":
        if not isinstance(value, bool):
            raise ScenarioError(key, value, "true or false")
        return value
    if spec.kind == "any":
        return value
    if spec.kind == "word":
        if value is None and spec.default is None:
            return None
        if not isinstance(value, str) or (spec.choices and value not in spec.choices):
            raise ScenarioError(key, value, f"one of: {', '.join(spec.choices)}"
                                if spec.choices else "a word")
        return value
    if spec.kind == "int":
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ScenarioError(key, value, "an integer >= 0")
        return value
    if spec.shape == "vec3":
        if not isinstance(value, list):
            value = [value] * 3
        if len(value) != 3:
            raise ScenarioError(key, value, f"a value or a list of 3 ({spec.axes})")
        out = tuple(parse_quantity(v, spec.kind, f"{key}[{i}]") for i, v in enumerate(value))
        if min(out) < 0:
            raise ScenarioError(key, value, "values >= 0 (1-sigma priors)")
        return out
    v = parse_quantity(value, spec.kind, key)
    if not v >= 0 or (key.endswith("max_step") and v == 0):
        raise ScenarioError(key, value, "a value > 0" if key.endswith("max_step")
                            else "a value >= 0 (a 1-sigma prior)")
    return v


__all__ = ["FilterConfig", "Spec", "convert", "read_filter", "specs"]
