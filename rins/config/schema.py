"""The scenario schema: every key, its units kind, shape and default, and the conversion of
a written value to SI (``SCHEMA``, ``Leaf``, ``convert``). docs/scenario.md documents the
same keys for users; ``rins.config.scenario`` reads a file against it."""
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import ScenarioError
from ..sensors.presets import NAMES as GRADE_NAMES
from ..sensors.processes import MODELS
from ..truth.schemes import PRESETS
from .filter import Spec as _FilterSpec, convert as _filter_convert, specs as _filter_specs
from .records import _frozen_array
from .units import describe, parse_quantity


REQUIRED = object()  # marks a key without a default


@dataclass(frozen=True)
class Leaf:
    """One scenario value: ``kind`` is a rins.config.units kind, 'name', 'bool', 'seed' or a tuple of
    allowed words; ``shape`` 'scalar', 'vec3' (scalar broadcast or 3 values) or 'matrix'
    (misalignment); ``axes``, ``note`` and ``example`` only shape error messages."""
    kind: Any
    default: Any = REQUIRED
    shape: str = "scalar"
    axes: str = "x, y, z"
    note: str = ""
    example: str = ""


class _FilterSection(dict):
    """The keys of the ``filter`` block (``rins.config.filter``), made on first use from
    the fields of ``rins.filter.kalman.FilterOptions``: importing the filter costs some
    0.3 s, which a scenario without the block does not pay. A dict that fills itself the
    first time it is looked into."""

    def _fill(self):
        if not dict.__len__(self):
            dict.update(self, {k: Leaf(s, s.default) for k, s in _filter_specs().items()})

    def __getitem__(self, key):
        self._fill()
        return dict.__getitem__(self, key)

    def __contains__(self, key):
        self._fill()
        return dict.__contains__(self, key)

    def __iter__(self):
        self._fill()
        return dict.__iter__(self)

    def __len__(self):
        self._fill()
        return dict.__len__(self)

    def get(self, key, default=None):
        self._fill()
        return dict.get(self, key, default)

    def keys(self):
        self._fill()
        return dict.keys(self)

    def items(self):
        self._fill()
        return dict.items(self)

    def values(self):
        self._fill()
        return dict.values(self)


def _vec(kind, default, axes="x, y, z"):
    return Leaf(kind, default, "vec3", axes)


def _sensor(bias, noise_key, noise_default, rw, quantum, gyro):
    """The keys of one triad: Eq. (10)'s, then the stochastic terms (docs/sensors.md)."""
    keys = {"bias": _vec(bias[0], bias[1]),
            "scale_factor": _vec("dimensionless", "0 ppm"),
            "misalignment": Leaf("angle", "0 arcsec", "matrix"),
            noise_key: _vec(noise_key, noise_default),
            "bias_instability": _vec(bias[0], bias[1]),
            "bias_correlation_time": _vec("time", "100 s"),
            "bias_model": Leaf(MODELS, "flicker"),
            "bias_random_walk": _vec(rw[0], rw[1]),
            "turn_on_bias": _vec(bias[0], bias[1]),
            "quantization": _vec(quantum[0], quantum[1]),
            "scale_factor_asymmetry": _vec("dimensionless", "0 ppm")}
    if gyro:
        keys["g_sensitivity"] = Leaf("g_sensitivity", "0 deg/h/g", "diag_or_matrix")
    else:
        # what a systematic calibration estimates (docs/sensors.md, docs/calibration.md)
        keys["quadratic"] = _vec("accel_quadratic", "0 ug/g^2")
        keys["inner_lever_arm"] = Leaf("length", "0 m", "diag_or_matrix")
    return keys


# The schema: nested sections of Leafs. Order here is the order of Scenario.text.
SCHEMA = {
    "name": Leaf("name"),
    "duration": Leaf("time"),
    "imu_rate": Leaf("frequency", "100 Hz"),
    "earth": {"model": Leaf(("wgs84", "spherical"), "wgs84"),
              "radius": Leaf("length", "6378137 m"),
              "gravity": Leaf("acceleration", "9.80665 m/s^2")},
    "site": {"latitude": Leaf("angle", "30 deg"),
             "longitude": Leaf("angle", "108 deg"),
             "height": Leaf("length", "0 m")},
    "attitude": {"heading": Leaf("angle", "0 deg"),
                 "pitch": Leaf("angle", "0 deg"),
                 "roll": Leaf("angle", "0 deg")},
    "turntable": {"scheme": Leaf(PRESETS + ("moves",), "none"),
                  "rate": Leaf("angular_rate", example="'5 deg/s'"),
                  "accel": Leaf("angular_acceleration", "10 deg/s^2"),
                  "dwell": Leaf("time", "10 s"),
                  "angle": Leaf("angle", "360 deg"),
                  "start_angle": Leaf("angle", "0 deg"),
                  "axis": Leaf(("x", "y", "z"), "z", note=" (the outer axis, in the body)"),
                  "inner_axis": Leaf(("x", "y", "z"), "x"),
                  "moves": Leaf("moves", []),
                  "encoder": {"bias": Leaf("angle", "0 arcsec", "vec2", "outer, inner"),
                              "noise": Leaf("angle", "0 arcsec", "vec2", "outer, inner")},
                  "axis_misalignment": Leaf("angle", "0 arcsec", "vec2", "about outer x inner, "
                                                                         "in the outer-inner plane"),
                  "lever_arm": _vec("length", "0 m")},
    "trajectory": {"file": Leaf("path", note=" (a logged trajectory, docs/motion.md)"),
                   "frame": Leaf(("enu", "ned"), "enu", note=" (of trajectory.file)"),
                   "smoothing": Leaf("time", "0 s"),
                   "speed": Leaf("velocity", "0 m/s"),
                   "transition": Leaf("time", "2 s"),
                   "segments": Leaf("segments", []),
                   "ship_motion": {k: {"amplitude": Leaf(kind, zero),
                                       "period": Leaf("time", "10 s"),
                                       "phase": Leaf("angle", "0 deg")}
                                   for k, kind, zero in (
                                       ("roll", "angle", "0 deg"), ("pitch", "angle", "0 deg"),
                                       ("yaw", "angle", "0 deg"), ("surge", "length", "0 m"),
                                       ("sway", "length", "0 m"), ("heave", "length", "0 m"))}},
    "imu": {"preset": Leaf(GRADE_NAMES, "none", note=" (an IMU grade, docs/sensors.md)"),
            "gyro": _sensor(("angular_rate", "0 deg/h"), "arw", "0 deg/sqrt(h)",
                            ("rrw", "0 deg/h/sqrt(h)"), ("angle", "0 rad"), True),
            "accel": _sensor(("acceleration", "0 ug"), "vrw", "0 m/s/sqrt(h)",
                             ("arw_accel", "0 ug/sqrt(h)"), ("velocity", "0 m/s"), False)},
    "navigation": {"vertical": Leaf(("fixed", "free", "baro"), "fixed"),
                   "baro_time_constant": Leaf("time", "100 s"),
                   "algorithm": Leaf(("auto", "previous_sample", "ignagni"), "auto"),
                   "samples": Leaf("count", "auto"),
                   "midpoint": Leaf("bool_auto", "auto"),
                   "lever_arm_compensation": Leaf("bool", True),
                   "compensation": Leaf("calibration_file", note=" (a CAL.yaml written by "
                                                                 "rins calibrate)"),
                   "initial_errors": {"attitude": _vec("angle", "0 arcsec", "E, N, U"),
                                      "velocity": _vec("velocity", "0 m/s", "E, N, U"),
                                      "position": _vec("length", "0 m", "E, N, U")}},
    "output": {"rate": Leaf("frequency", "1 Hz"), "imu": Leaf("bool", False)},
    "seed": Leaf("seed", 0),
    # aiding sensors (rins.config.aiding, rins.aiding): a sensor is simulated when its
    # section is written; the defaults are typical values, not zero
    "aiding": {
        "gnss": {"rate": Leaf("frequency", "1 Hz"),
                 "position_noise": _vec("length", ["1.5 m", "1.5 m", "3 m"], "E, N, U"),
                 "velocity_noise": _vec("velocity", ["0.05 m/s", "0.05 m/s", "0.1 m/s"],
                                        "E, N, U"),
                 "lever_arm": _vec("length", "0 m"),
                 "outages": Leaf("outages", [])},
        "baro": {"rate": Leaf("frequency", "1 Hz"), "noise": Leaf("length", "0.5 m"),
                 "bias": Leaf("length", "0 m"), "bias_drift": Leaf("length_rw", "0 m/sqrt(h)")},
        "odometer": {"rate": Leaf("frequency", "10 Hz"), "noise": Leaf("velocity", "0.05 m/s"),
                     "scale_factor": Leaf("dimensionless", "0 ppm")},
        "zupt": {"rate": Leaf("frequency", "1 Hz"), "noise": Leaf("velocity", "0.01 m/s")},
        "position": {"rate": Leaf("frequency", "1 Hz"),
                     "noise": _vec("length", "0.1 m", "E, N, U")},
    },
    # the options of the filter that rins sweep runs on every run (rins.config.filter)
    "filter": _FilterSection(),
    # a grid of scenario values x Monte Carlo runs (rins.config.sweep reads it; rins sweep)
    "sweep": {"grid": Leaf("sweep_grid", {}), "runs": Leaf("sweep_runs", 1)},
    # the scheme designer's block (rins.config.design reads it; rins design; docs/design.md)
    "design": {"table": {"axes": Leaf("design_axes", 1),
                         "max_rate": Leaf("angular_rate", "20 deg/s"),
                         "max_accel": Leaf("angular_acceleration", "20 deg/s^2"),
                         "min_dwell": Leaf("time", "5 s")},
               "families": Leaf("design_families", []),
               "metric": Leaf("design_metric", "final_horizontal"),
               "confirm": {"runs": Leaf("design_runs", 50)},
               "finalists": Leaf("design_finalists", 5)},
}


class _Missing:
    """Stands for an absent required key in messages: "got nothing"."""

    def __repr__(self):
        return "nothing"


_MISSING = _Missing()


def _allowed(schema, path):
    where = f"under '{path}'" if path else "at top level"
    return f"a known key (allowed {where}: {', '.join(schema)})"


def _check_keys(raw, schema, path=""):
    """Every key of ``raw`` is in ``schema`` and every section is a mapping (None = empty)."""
    if raw is None:
        return
    if not isinstance(raw, dict):
        raise ScenarioError(path or "<top level>", raw,
                            f"a mapping with keys {', '.join(schema)}")
    for key, value in raw.items():
        dotted = f"{path}.{key}" if path else str(key)
        if key not in schema:
            raise ScenarioError(dotted, value, _allowed(schema, path))
        if isinstance(schema[key], dict):
            _check_keys(value, schema[key], dotted)


def _expected(leaf):
    """Message text for what ``leaf`` accepts."""
    if isinstance(leaf.kind, tuple):
        return f"one of: {', '.join(leaf.kind)}{leaf.note}"
    if isinstance(leaf.kind, _FilterSpec):
        return f"a filter option written as its default is ({leaf.kind.default})"
    text = {"name": "a non-empty string", "bool": "true or false",
            "path": "a file path (CSV or HDF5 log, docs/motion.md)",
            "calibration_file": "a file path (a CAL.yaml of rins calibrate, "
                                "docs/calibration.md)",
            "seed": "an integer >= 0 (below 2**63)", "count": "an integer from 1 to 4 or auto",
            "bool_auto": "true, false or auto",
            "moves": "a list of moves {axis: outer|inner, angle, rate, accel} or {dwell}",
            "segments": "a list of segments {type: static|cruise|accelerate|turn|climb|"
                        "attitude, ...}",
            "outages": "a list of outages {start: time, duration: time}"
            }.get(leaf.kind) or describe(leaf.kind, leaf.example)
    if leaf.shape == "vec3":
        text += f", or a list of 3 ({leaf.axes})"
    elif leaf.shape == "vec2":
        text += f", or a list of 2 ({leaf.axes})"
    elif leaf.shape == "matrix":
        text += (", or a list of 6 [xy, xz, yx, yz, zx, zy], or a 3x3 nested list with "
                 "zero diagonal")
    elif leaf.shape == "diag_or_matrix":
        text += " (each axis to its own), or a list of 3 (x, y, z), or a 3x3 nested list"
    return text


def _convert(leaf, value, key):
    """The SI / Python value of one leaf, or ScenarioError."""
    kind = leaf.kind
    if isinstance(kind, _FilterSpec):
        return _filter_convert(kind, value, key)
    if isinstance(kind, tuple):
        if not isinstance(value, str) or value not in kind:
            raise ScenarioError(key, value, _expected(leaf))
        return value
    if kind in ("name", "path", "calibration_file"):
        if not isinstance(value, str) or not value.strip():
            raise ScenarioError(key, value, _expected(leaf))
        if any(ord(c) < 32 or ord(c) == 127 for c in value):
            # NUL (the YAML escape "\0") cannot be a path nor an HDF5 attribute
            raise ScenarioError(key, value, _expected(leaf) + " without control "
                                "characters (NUL, tab, newline)")
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            raise ScenarioError(key, value, _expected(leaf))
        return value
    if kind == "seed":
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2**63:
            raise ScenarioError(key, value, _expected(leaf))
        return value
    if kind == "count":
        if value == "auto":
            return value
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 4:
            raise ScenarioError(key, value, _expected(leaf))
        return value
    if kind == "bool_auto":
        if value != "auto" and not isinstance(value, bool):
            raise ScenarioError(key, value, _expected(leaf))
        return value
    if kind == "moves":
        return _moves(value, key)
    if kind == "segments":
        return _segments(value, key)
    if kind == "outages":
        return _outages(value, key)
    if leaf.shape == "scalar":
        return parse_quantity(value, kind, key)
    if leaf.shape == "vec3":
        return _frozen_array(_list(leaf, value, key, 3))
    if leaf.shape == "vec2":
        return _frozen_array(_list(leaf, value, key, 2))
    if leaf.shape == "diag_or_matrix":
        return _frozen_array(_diag_or_matrix(leaf, value, key))
    return _frozen_array(_misalignment(leaf, value, key))


# fields of list items: name -> units kind, per item type
_MOVE_FIELDS = {"axis": ("outer", "inner"), "angle": "angle", "rate": "angular_rate",
                "accel": "angular_acceleration"}


_SEGMENT_FIELDS = {
    "static": {"duration": "time"},
    "cruise": {"duration": "time"},
    "accelerate": {"speed": "velocity", "duration": "time", "transition": "time"},
    "turn": {"angle": "angle", "rate": "angular_rate", "bank": ("coordinated", "flat"),
             "climb": "climb", "transition": "time"},
    "climb": {"height": "length", "rate": "velocity", "transition": "time"},
    "attitude": {"pitch": "angle", "roll": "angle", "rate": "angular_rate",
                 "transition": "time"},
}

# the fields a segment may leave out (an attitude segment needs pitch or roll)
_SEGMENT_OPTIONAL = {"transition", "bank", "climb", "pitch", "roll"}

# a turn's climb: {height, rate}, both required
_CLIMB_FIELDS = {"height": "length", "rate": "velocity"}

# scenario names -> rins.truth.vehicle names
_SEGMENT_RENAME = {"angle": "heading_change", "height": "height_change"}


def _items(value, key, what):
    """[(dotted key, item)] of the list-valued key ``key`` (a list of ``what``)."""
    if not isinstance(value, list):
        raise ScenarioError(key, value, f"a list of {what}")
    return [(f"{key}[{i}]", m) for i, m in enumerate(value)]


def _refuse_unknown(m, k, allowed, expected):
    """One line for the first field of item ``m`` (key ``k``) not in ``allowed``."""
    for f in m:
        if f not in allowed:
            raise ScenarioError(f"{k}.{f}", m[f], expected)


def _moves(value, key):
    """Tuple of move dicts (SI) of turntable.moves."""
    out = []
    for k, m in _items(value, key, "moves"):
        if not isinstance(m, dict):
            raise ScenarioError(k, m, "a move {axis, angle, rate, accel} or {dwell: time}")
        if "dwell" in m:
            if set(m) != {"dwell"}:
                raise ScenarioError(k, m, "a dwell alone: {dwell: 10 s}")
            dwell = parse_quantity(m["dwell"], "time", f"{k}.dwell")
            if dwell < 0:
                raise ScenarioError(f"{k}.dwell", m["dwell"], "a dwell time >= 0 such as '10 s'")
            out.append({"dwell": dwell})
            continue
        d = {}
        _refuse_unknown(m, k, _MOVE_FIELDS, "a move field: axis, angle, rate, accel (or a dwell)")
        for f, kind in _MOVE_FIELDS.items():
            if f not in m:
                raise ScenarioError(f"{k}.{f}", _MISSING, f"the move's {f} (required)")
            if isinstance(kind, tuple):
                if m[f] not in kind:
                    raise ScenarioError(f"{k}.{f}", m[f], "one of: outer, inner")
                d[f] = m[f]
            else:
                d[f] = parse_quantity(m[f], kind, f"{k}.{f}")
        for f in ("rate", "accel"):
            if d[f] <= 0:
                raise ScenarioError(f"{k}.{f}", m[f], f"a {f} > 0 (the angle carries the sign)")
        if d["angle"] == 0:
            raise ScenarioError(f"{k}.angle", m["angle"], "a nonzero angle (its sign gives "
                                                          "the direction)")
        out.append(d)
    return tuple(out)


def _segments(value, key):
    """Tuple of segment dicts (SI, ``rins.truth.vehicle`` names) of trajectory.segments."""
    out = []
    for k, m in _items(value, key, "segments"):
        if not isinstance(m, dict) or m.get("type") not in _SEGMENT_FIELDS:
            raise ScenarioError(f"{k}.type", m.get("type") if isinstance(m, dict) else m,
                                f"one of: {', '.join(_SEGMENT_FIELDS)}")
        fields = _SEGMENT_FIELDS[m["type"]]
        d = {"type": m["type"]}
        _refuse_unknown(m, k, {"type", *fields},
                        f"a field of a {m['type']} segment: {', '.join(fields)}")
        for f, kind in fields.items():
            if f not in m:
                if f in _SEGMENT_OPTIONAL:
                    continue
                raise ScenarioError(f"{k}.{f}", _MISSING, f"the {m['type']} segment's {f}")
            if isinstance(kind, tuple):
                if m[f] not in kind:
                    raise ScenarioError(f"{k}.{f}", m[f], f"one of: {', '.join(kind)}")
                d[f] = m[f]
                continue
            if kind == "climb":
                d[f] = _segment_climb(m[f], f"{k}.{f}")
                continue
            d[_SEGMENT_RENAME.get(f, f)] = _segment_value(m, f, kind, k)
        if m["type"] == "attitude" and "pitch" not in m and "roll" not in m:
            raise ScenarioError(f"{k}.pitch", _MISSING, "the attitude segment's pitch or roll "
                                                        "(the angle to reach)")
        out.append(d)
    return tuple(out)


def _segment_value(m, f, kind, k):
    """SI value of field f of segment item m (key k), with the segment rules on its range."""
    v = parse_quantity(m[f], kind, f"{k}.{f}")
    if f in ("duration", "rate", "transition") and v <= 0:
        raise ScenarioError(f"{k}.{f}", m[f], f"a {f} > 0")
    if f in ("angle", "height") and v == 0:
        raise ScenarioError(f"{k}.{f}", m[f], f"a nonzero {f} (its sign gives the "
                                               "direction)")
    if f == "pitch" and not abs(v) < np.pi / 2:
        raise ScenarioError(f"{k}.{f}", m[f], "a pitch strictly between -90 deg and 90 deg "
                                              "(heading and roll are undefined at +-90 deg)")
    return v


def _segment_climb(value, k):
    """The climb of a turn, {height, rate} -> {height_change [m], rate [m/s]}."""
    if not isinstance(value, dict):
        raise ScenarioError(k, value, "a climb {height, rate} such as {height: 100 m, "
                                      "rate: 2 m/s}")
    _refuse_unknown(value, k, _CLIMB_FIELDS, "a field of a turn's climb: height, rate")
    d = {}
    for f, kind in _CLIMB_FIELDS.items():
        if f not in value:
            raise ScenarioError(f"{k}.{f}", _MISSING, f"the climb's {f}")
        d[_SEGMENT_RENAME.get(f, f)] = _segment_value(value, f, kind, k)
    return d


def _outages(value, key):
    """Tuple of (start, duration) [s] of aiding.gnss.outages, in the order written."""
    out = []
    for k, m in _items(value, key, "outages {start, duration}"):
        if not isinstance(m, dict):
            raise ScenarioError(k, m, "an outage {start: time, duration: time}")
        _refuse_unknown(m, k, ("start", "duration"), "an outage field: start, duration")
        d = {}
        for f in ("start", "duration"):
            if f not in m:
                raise ScenarioError(f"{k}.{f}", _MISSING, f"the outage's {f} (required)")
            d[f] = parse_quantity(m[f], "time", f"{k}.{f}")
        if d["start"] < 0:
            raise ScenarioError(f"{k}.start", m["start"], "a start time >= 0 s (inside the run)")
        if d["duration"] <= 0:
            raise ScenarioError(f"{k}.duration", m["duration"], "a duration > 0 such as '60 s'")
        out.append((d["start"], d["duration"]))
    return tuple(out)


def _list(leaf, value, key, n):
    """n SI values from a scalar (broadcast) or a list of exactly n."""
    if not isinstance(value, list):
        return [parse_quantity(value, leaf.kind, key)] * n
    if len(value) != n:
        raise ScenarioError(key, value, _expected(leaf) + f" (got a list of {len(value)})")
    return [parse_quantity(v, leaf.kind, f"{key}[{i}]") for i, v in enumerate(value)]


def _misalignment(leaf, value, key):
    """3x3 matrix [rad] from a scalar (all off-diagonals), 6 off-diagonals or a 3x3 list."""
    off = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]  # order of the 6-list form
    m = np.zeros((3, 3))
    if isinstance(value, list) and len(value) == 3 and all(isinstance(r, list) for r in value):
        for i, row in enumerate(value):
            if len(row) != 3:
                raise ScenarioError(f"{key}[{i}]", row, "a row of 3 angles of a 3x3 matrix")
            for j, v in enumerate(row):
                m[i, j] = parse_quantity(v, leaf.kind, f"{key}[{i}][{j}]")
        if np.diag(m).any():
            # the diagonal would be a scale factor: that has its own key
            raise ScenarioError(key, value, "a 3x3 matrix with zero diagonal (the diagonal is "
                                            "the scale factor, see scale_factor)")
        return m
    if isinstance(value, list) and len(value) != 6:
        raise ScenarioError(key, value, _expected(leaf) + f" (got a list of {len(value)})")
    for (i, j), v in zip(off, _list(leaf, value, key, 6)):
        m[i, j] = v
    return m


def _diag_or_matrix(leaf, value, key):
    """3x3 matrix from a scalar or 3 values (the diagonal) or a 3x3 nested list."""
    if isinstance(value, list) and len(value) == 3 and all(isinstance(r, list) for r in value):
        m = np.zeros((3, 3))
        for i, row in enumerate(value):
            if len(row) != 3:
                raise ScenarioError(f"{key}[{i}]", row, "a row of 3 values of a 3x3 matrix")
            for j, v in enumerate(row):
                m[i, j] = parse_quantity(v, leaf.kind, f"{key}[{i}][{j}]")
        return m
    return np.diag(_list(leaf, value, key, 3))
