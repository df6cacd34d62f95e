"""Scenario files: YAML with engineering units -> validated, frozen, SI dataclasses.

``load_scenario(path, overrides)`` and ``parse_scenario(text, overrides)`` return a
``Scenario``; every mistake in the input raises a one-line ``ScenarioError`` naming the
dotted key, the value as written and what was expected. The schema, with units and
defaults, is ``SCHEMA`` below and docs/scenario.md.

``Scenario.text`` is the effective scenario (user values after overrides, defaults filled
in, written as the user wrote them, with units) dumped as YAML: it is stored with the
results, and ``parse_scenario(sc.text) == sc``.

One module of some 590 lines on purpose: the reader, the overrides and the checks that
span several sections (the turntable against the IMU rate, the trajectory against the
site, the aiding against the navigation) all go through one reader state, which records
the effective text as it checks (and reads the CAL.yaml of navigation.compensation with
the same reader).
"""
import copy
import math
from pathlib import Path

import yaml

from ..exceptions import ScenarioError, ScenarioFileError, short_repr
from ..io.trajectory_file import apply_log, held_log_reader, scenario_log
from ..sensors.presets import preset_values
from ..truth.schemes import DEFAULT_RATE, INDEXING_PRESETS, PRESET_AXES
from .aiding import check_baro_samples, check_fixed_channel, read_aiding, read_baro_channel
from .records import (Attitude, Earth, Imu, InitialErrors, Navigation, Output, Scenario,
                      SensorErrors, Site, TrajectoryConfig, TurntableConfig)
from .schema import (_MISSING, REQUIRED, SCHEMA, _allowed, _check_keys, _convert, _expected)
from .filter import read_filter
from .sweep import read_sweep
from .segments import check_segments
from .units import KINDS


# ---------------------------------------------------------------- reading


class _Reader:
    """Reads leaves from the user's mapping, falling back to defaults, and records every
    value used, as written, into ``effective`` (which becomes Scenario.text)."""

    def __init__(self, raw):
        self.raw = raw
        self.effective = {}

    def has(self, key):
        node = self.raw
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                return False
            node = node[part]
        return True

    def written(self, key):
        """The value of ``key`` as used (written by the user or the default)."""
        node = self.effective
        for part in key.split("."):
            node = node[part]
        return node

    def __call__(self, key):
        parts = key.split(".")
        leaf = SCHEMA
        for part in parts:
            leaf = leaf[part]
        if self.has(key):
            node = self.raw
            for part in parts:
                node = node[part]
            value = node
        elif leaf.default is REQUIRED:
            raise ScenarioError(key, _MISSING, _expected(leaf) + " (this key is required)")
        else:
            value = leaf.default
        out = self.effective
        for part in parts[:-1]:
            out = out.setdefault(part, {})
        out[parts[-1]] = value
        return _convert(leaf, value, key)

    def fail(self, key, expected):
        raise ScenarioError(key, self.written(key), expected)


MAX_LATITUDE = math.radians(89.99)
MAX_IMU_RATE = 1e5          # Hz: no IMU samples faster; a dt of 10 us
# rad: largest angle an IMU sample may turn through; the coning/sculling corrections are
# series in it (docs/coning.md) and their truncation stays below 1e-7 of it up to here
MAX_SAMPLE_ANGLE = 0.1
MIN_SAMPLES_PER_PERIOD = 10  # a sinusoid of the ship motion is resolved by the IMU
MAX_ACCEL_BIAS = 1e3        # m/s^2 (about 100 g): beyond any accelerometer's range


def _per_sample(r, key, rate, dt, value=None):
    """Refuse a rate [rad/s] that turns the IMU by more than MAX_SAMPLE_ANGLE per sample."""
    if abs(rate) * dt > MAX_SAMPLE_ANGLE:
        limit = MAX_SAMPLE_ANGLE / dt * 180 / math.pi
        expected = (f"an angular rate of at most {limit:.4g} deg/s at this imu_rate (the "
                    f"IMU may turn {MAX_SAMPLE_ANGLE} rad per sample, where the coning "
                    "algorithms' error is bounded)")
        if value is None:
            r.fail(key, expected)
        raise ScenarioError(key, value, expected)


def _check_rates(r, dt, scheme, trajectory, sensors):
    """Physical limits that depend on the sample interval dt [s]: rates against the
    per-sample angle, periods, dwells, ramps and segments against dt."""
    if scheme != "none" and r.has("turntable.rate"):
        _per_sample(r, "turntable.rate", r("turntable.rate"), dt)
    tt_ramp = 1.875 * abs(r("turntable.rate") if r.has("turntable.rate") else
                          DEFAULT_RATE) / r("turntable.accel")
    if scheme in INDEXING_PRESETS and tt_ramp < dt:
        r.fail("turntable.accel", f"an angular acceleration whose ramp lasts at least one "
                                  f"sample ({dt:.3g} s); this one ramps in {tt_ramp:.3g} s")
    dwell = r("turntable.dwell")
    if scheme in INDEXING_PRESETS and 0 < dwell < dt:
        r.fail("turntable.dwell", f"0 or at least one sample ({dt:.3g} s)")
    for i, m in enumerate(r("turntable.moves") if scheme == "moves" else ()):
        key, written = f"turntable.moves[{i}]", r.written("turntable.moves")[i]
        if "dwell" in m:
            if 0 < m["dwell"] < dt:
                raise ScenarioError(f"{key}.dwell", written["dwell"],
                                    f"0 or at least one sample ({dt:.3g} s)")
            continue
        _per_sample(r, f"{key}.rate", m["rate"], dt, written["rate"])
        if 1.875 * m["rate"] / m["accel"] < dt:
            raise ScenarioError(f"{key}.accel", written["accel"],
                                f"an angular acceleration whose ramp lasts at least one "
                                f"sample ({dt:.3g} s)")
    if trajectory.transition < 2 * dt:
        r.fail("trajectory.transition", f"a time of at least two samples ({2 * dt:.3g} s)")
    for i, seg in enumerate(trajectory.segments):
        key, written = f"trajectory.segments[{i}]", r.written("trajectory.segments")[i]
        if seg.get("duration", math.inf) < dt:
            raise ScenarioError(f"{key}.duration", written["duration"],
                                f"a time of at least one sample ({dt:.3g} s)")
        if seg["type"] in ("turn", "attitude"):
            _per_sample(r, f"{key}.rate", seg["rate"], dt, written["rate"])
    for name, amp, period, _ in trajectory.ship_motion:
        p = f"trajectory.ship_motion.{name}."
        if period < MIN_SAMPLES_PER_PERIOD * dt:
            r.fail(p + "period", f"a period of at least {MIN_SAMPLES_PER_PERIOD} samples "
                                 f"({MIN_SAMPLES_PER_PERIOD * dt:.3g} s) to be resolved")
        if name in ("roll", "pitch", "yaw"):
            _per_sample(r, p + "amplitude", amp * 2 * math.pi / period, dt)
    g = sensors["gyro"]
    if (abs(g.bias) * dt > MAX_SAMPLE_ANGLE).any():
        r.fail("imu.gyro.bias", "a bias whose angle per sample stays below "
                                    f"{MAX_SAMPLE_ANGLE} rad")
    if (abs(sensors["accel"].bias) > MAX_ACCEL_BIAS).any():
        r.fail("imu.accel.bias", f"a bias below {MAX_ACCEL_BIAS:g} m/s^2 (about 100 g)")


def _build(raw, source, read_log=None):
    """Scenario from the loaded YAML mapping ``raw`` (after overrides)."""
    _check_keys(raw, SCHEMA)
    r = _Reader(raw or {})

    name = r("name")
    duration = r("duration")
    if duration <= 0:
        r.fail("duration", "a time > 0 such as '60 h'")
    imu_rate = r("imu_rate")
    if not 0 < imu_rate <= MAX_IMU_RATE:
        r.fail("imu_rate", "a frequency > 0 and at most 100 kHz, such as '100 Hz'")

    model = r("earth.model")
    if model == "spherical":
        radius, gravity = r("earth.radius"), r("earth.gravity")
        if not 1e3 <= radius <= 1e9:
            r.fail("earth.radius", "a length > 0 such as '6378137 m', from 1 km to 1e6 km "
                                   "(a body the mechanization's 1/R terms can carry)")
        if not 0 < gravity <= 1e3:
            r.fail("earth.gravity", "an acceleration > 0 such as '9.80665 m/s^2', at most "
                                    "1000 m/s^2")
    else:
        for key in ("radius", "gravity"):
            if r.has(f"earth.{key}"):
                raise ScenarioError(f"earth.{key}", raw["earth"][key],
                                    f"no {key} with model '{model}' (earth.{key} is only "
                                    f"allowed with model: spherical)")
        radius = gravity = math.nan

    # a logged trajectory (trajectory.file): its first row is the site and the attitude
    logged = scenario_log(r, source, read_log) if r.has("trajectory.file") else None
    if logged is None:
        latitude = r("site.latitude")
        if not abs(latitude) <= MAX_LATITUDE:
            r.fail("site.latitude", "a latitude strictly between -90 deg and 90 deg, within "
                                    "+-89.99 deg (the mechanization divides by cos(latitude): "
                                    "its rounding grows as 1/cos L and is NaN at 89.9999999 deg)")
        site = Site(latitude, r("site.longitude"), r("site.height"))

        heading, pitch = r("attitude.heading"), r("attitude.pitch")
        if not abs(pitch) < math.pi / 2:
            r.fail("attitude.pitch", "a pitch strictly between -90 deg and 90 deg (heading "
                                     "and roll are undefined at +-90 deg)")
        attitude = Attitude(heading, pitch, r("attitude.roll"))
    else:
        site, attitude, latitude = logged.site, logged.attitude, logged.site.latitude

    scheme, rate = r("turntable.scheme"), 0.0
    if scheme == "continuous":
        rate = r("turntable.rate")
        if rate == 0:
            r.fail("turntable.rate", "a nonzero angular rate such as '5 deg/s' for scheme "
                                     "continuous (or use scheme: none)")
    elif scheme in INDEXING_PRESETS:
        rate = r("turntable.rate") if r.has("turntable.rate") else DEFAULT_RATE
        if rate <= 0:
            r.fail("turntable.rate", f"an angular rate > 0 for scheme {scheme}")
    elif r.has("turntable.rate"):
        # checked and kept in text, so that `turntable.scheme=none` works as an override
        r("turntable.rate")
    t_accel, t_dwell, t_angle = r("turntable.accel"), r("turntable.dwell"), r("turntable.angle")
    if t_accel <= 0:
        r.fail("turntable.accel", "an angular acceleration > 0 such as '10 deg/s^2'")
    if t_dwell < 0:
        r.fail("turntable.dwell", "a time >= 0 such as '10 s'")
    moves = r("turntable.moves")
    if scheme == "moves" and not moves:
        r.fail("turntable.moves", "a non-empty list of moves for scheme: moves")
    if moves and scheme != "moves":
        r.fail("turntable.moves", "no moves unless scheme: moves")
    # a preset that needs its own gimbal axes (calibration_19: y, z) gets them by default
    axis, inner_axis = r("turntable.axis"), r("turntable.inner_axis")
    if scheme in PRESET_AXES:
        axis = axis if r.has("turntable.axis") else PRESET_AXES[scheme][0]
        inner_axis = inner_axis if r.has("turntable.inner_axis") else PRESET_AXES[scheme][1]
    turntable = TurntableConfig(scheme, rate, r("turntable.start_angle"), axis,
                          t_accel, t_dwell, t_angle, inner_axis, moves,
                          r("turntable.encoder.bias"), r("turntable.encoder.noise"),
                          r("turntable.axis_misalignment"), r("turntable.lever_arm"))
    if (turntable.encoder_noise < 0).any():
        r.fail("turntable.encoder.noise", "angles >= 0 (standard deviations)")
    if scheme == "reversing" and t_angle == 0:
        r.fail("turntable.angle", "a nonzero reversal angle such as '360 deg' for scheme "
                                  "reversing")
    if scheme in PRESET_AXES and (turntable.axis, turntable.inner_axis) != PRESET_AXES[scheme]:
        # the preset's moves are turns about the IMU's own axes on these gimbal axes only
        want = PRESET_AXES[scheme]
        key = "turntable.axis" if turntable.axis != want[0] else "turntable.inner_axis"
        r.fail(key, f"axis: {want[0]} and inner_axis: {want[1]} for scheme {scheme} (its "
                    "turns about the IMU's x, y and z need them)")
    moves_inner = scheme.startswith("dual_axis") or any(
        m.get("axis") == "inner" for m in moves)
    if turntable.axis == turntable.inner_axis and (moves_inner or
                                                   turntable.axis_misalignment.any()):
        r.fail("turntable.inner_axis", f"an inner axis other than the outer axis "
                                       f"({r.written('turntable.axis')}): the scheme or the "
                                       "axis_misalignment turns the inner axis")

    ship = []
    for k in ("roll", "pitch", "yaw", "surge", "sway", "heave"):
        p = f"trajectory.ship_motion.{k}."
        amp, period, phase = r(p + "amplitude"), r(p + "period"), r(p + "phase")
        if period <= 0:
            r.fail(p + "period", "a time > 0 such as '10 s'")
        if amp < 0:
            r.fail(p + "amplitude", "an amplitude >= 0 (the phase gives the sign)")
        if amp:
            ship.append((k, amp, period, phase))
    speed, transition = r("trajectory.speed"), r("trajectory.transition")
    if speed < 0:
        r.fail("trajectory.speed", "a speed >= 0 (the heading gives the direction)")
    if transition <= 0:
        r.fail("trajectory.transition", "a time > 0 such as '2 s'")
    trajectory = TrajectoryConfig(speed, transition, r("trajectory.segments"), tuple(ship))
    trajectory = apply_log(r, trajectory, logged, Earth(model, radius, gravity), duration)
    check_segments(trajectory, speed, attitude, 1.0 / imu_rate,
                   r.written("trajectory.segments"))
    if trajectory.moving and not abs(latitude) < math.radians(89.0):
        r.fail("site.latitude", "a latitude within +-89 deg for a moving vehicle (longitude "
                                "is singular at the poles)")

    imu = _read_imu(r)
    sensors = {"gyro": imu.gyro, "accel": imu.accel}

    vertical = r("navigation.vertical")
    k = "navigation.initial_errors."
    algorithm, n_sub = r("navigation.algorithm"), r("navigation.samples")
    midpoint = r("navigation.midpoint")
    if algorithm == "previous_sample" and n_sub not in (1, "auto"):
        r.fail("navigation.samples", "1 with algorithm previous_sample (or algorithm: ignagni)")
    initial = InitialErrors(r(k + "attitude"), r(k + "velocity"), r(k + "position"))
    lever_comp = r("navigation.lever_arm_compensation")
    if trajectory.moving and turntable.lever_arm.any():
        r.fail("turntable.lever_arm", "0 m for a moving vehicle (the lever-arm model assumes "
                                      "a non-rotating body)")
    check_fixed_channel(r, vertical, trajectory)

    out_rate = r("output.rate")
    if out_rate <= 0:
        r.fail("output.rate", "a frequency > 0 such as '1 Hz'")
    output = Output(out_rate, r("output.imu"))
    seed = r("seed")
    standstill = not trajectory.moving or (not trajectory.ship_motion and any(
        seg["type"] == "static" for seg in trajectory.segments))
    aiding = read_aiding(r, imu_rate, duration, standstill)
    baro_tau = read_baro_channel(r, vertical, aiding)
    filter_block = read_filter(r, aiding)
    sweep = read_sweep(r, raw or {}, lambda b, o: _build(apply_overrides(b, o), source, read_log))

    # whole numbers of samples and of output intervals: the runner steps in integers
    samples = duration * imu_rate
    if round(samples) < 1 or not math.isclose(samples, round(samples), rel_tol=1e-9):
        r.fail("duration", f"a whole number of IMU samples (duration * imu_rate = {samples:.6g})")
    per_output = imu_rate / out_rate
    if round(per_output) < 1 or not math.isclose(per_output, round(per_output), rel_tol=1e-9):
        r.fail("output.rate", f"a rate that divides imu_rate ({r.written('imu_rate')}): "
                              f"imu_rate/rate must be an integer, got {per_output:.6g}")
    if round(samples) % round(per_output):
        intervals = round(samples) / round(per_output)
        r.fail("duration", f"a whole number of output intervals of 1/output.rate "
                           f"(got {intervals:.6g} intervals)")

    compensation = _read_compensation(r, source)     # its block goes into the text
    # the earth section is only recorded as read, so wgs84 keeps no radius/gravity
    text = yaml.safe_dump(r.effective, sort_keys=False, default_flow_style=None,
                          allow_unicode=True, width=100)
    # "auto": the fast previous-sample kernel on a static base; on a moving vehicle the
    # Ignagni 2-sample algorithm with mid-update Earth rates (docs/coning.md: the
    # previous-sample correction misses the rate x rate-curvature term, and Earth and
    # transport rates taken at the start of the update are only first order)
    if algorithm == "auto":
        algorithm = "ignagni" if trajectory.moving else "previous_sample"
    if n_sub == "auto":
        n_sub = 2 if algorithm == "ignagni" and round(per_output) % 2 == 0 else 1
    if midpoint == "auto":
        midpoint = trajectory.moving
    if round(per_output) % n_sub:
        r.fail("navigation.samples", f"a divisor of the samples per output interval "
                                     f"({round(per_output)})")
    _check_rates(r, 1.0 / imu_rate, scheme, trajectory, sensors)
    check_baro_samples(r, vertical, aiding, imu_rate, n_sub)
    navigation = Navigation(vertical, initial, algorithm, n_sub, midpoint, lever_comp,
                            baro_tau, compensation)
    return Scenario(name, duration, imu_rate, Earth(model, radius, gravity), site, attitude,
                    turntable, trajectory, imu, navigation, output, seed, aiding=aiding,
                    filter=filter_block, sweep=sweep, text=text, source=source)


def _read_imu(r):
    """The imu block: ``imu.preset`` fills the keys not written (so that Scenario.text
    spells the effective values out), then every key is read and checked."""
    preset = r("imu.preset")
    if preset != "none":
        raw_imu = dict(r.raw.get("imu") or {})
        for sensor, values in preset_values(preset).items():
            section = dict(raw_imu.get(sensor) or {})
            for key, value in values.items():
                section.setdefault(key, value)
            raw_imu[sensor] = section
        r.raw = {**r.raw, "imu": raw_imu}
    sensors = {}
    for sensor, noise, kind, rw in (("gyro", "arw", "angular_rate", "rrw"),
                                    ("accel", "vrw", "acceleration", "arw_accel")):
        k = f"imu.{sensor}."
        bias, scale_factor, misalignment = r(k + "bias"), r(k + "scale_factor"), r(k + "misalignment")
        density = r(k + noise)
        if (density < 0).any():
            r.fail(k + noise, f"a noise density >= 0 such as {KINDS[noise][2]}")
        terms = {}
        for key, what, example in (
                ("bias_instability", "a bias instability", KINDS[kind][2]),
                ("bias_random_walk", "a random-walk density", KINDS[rw][2]),
                ("turn_on_bias", "a 1-sigma turn-on bias", KINDS[kind][2]),
                ("quantization", "an LSB", "'1e-7 rad'" if sensor == "gyro" else "'1e-4 m/s'")):
            terms[key] = r(k + key)
            if (terms[key] < 0).any():
                r.fail(k + key, f"{what} >= 0 such as {example}")
        terms["bias_correlation_time"] = r(k + "bias_correlation_time")
        if not (terms["bias_correlation_time"] > 0).all():
            r.fail(k + "bias_correlation_time", "a correlation time > 0 such as '100 s'")
        terms["bias_model"] = r(k + "bias_model")
        terms["scale_factor_asymmetry"] = r(k + "scale_factor_asymmetry")
        if sensor == "gyro":
            terms["g_sensitivity"] = r(k + "g_sensitivity")
        else:
            terms["quadratic"] = r(k + "quadratic")
            terms["inner_lever_arm"] = r(k + "inner_lever_arm")
        sensors[sensor] = SensorErrors(bias, scale_factor, misalignment, density, **terms)
    return Imu(sensors["gyro"], sensors["accel"], preset)


#: the keys of a triad a CAL.yaml may hold (what rins calibrate estimates)
CALIBRATED_KEYS = ("bias", "scale_factor", "misalignment", "scale_factor_asymmetry",
                   "g_sensitivity", "quadratic", "inner_lever_arm")


def _read_compensation(r, source):
    """The ``Imu`` of ``navigation.compensation`` (a CAL.yaml of ``rins calibrate``: one
    ``imu:`` block of calibrated keys; a path relative to the scenario's folder, or the
    block itself), or None; one ScenarioError naming the key and the file for anything
    else. The effective text holds the block itself, so that a dataset's stored scenario
    needs no file."""
    key = "navigation.compensation"
    if not r.has(key):
        return None
    value = r.raw["navigation"]["compensation"]
    name = value

    def bad(what):
        raise ScenarioError(key, name, f"a CAL.yaml written by rins calibrate ({what})")
    if isinstance(value, dict):
        raw = value
    elif isinstance(value, str) and value.strip() and "\0" not in value:
        path = Path(value)
        if not path.is_absolute() and source != "<string>":
            path = Path(source).parent / path
        try:
            if path.stat().st_size > MAX_FILE_BYTES:
                bad("this file is too large")
            raw = yaml.safe_load(path.read_text())
        except OSError as e:
            bad(e.strerror or str(e))
        except (yaml.YAMLError, UnicodeDecodeError, ValueError):
            bad("not valid YAML")
    else:
        bad("a file path, or its imu: block")
    if not isinstance(raw, dict) or set(raw) != {"imu"} or not isinstance(raw["imu"], dict) \
            or not raw["imu"] or set(raw["imu"]) - {"gyro", "accel"}:
        bad("one 'imu:' block of gyro and accel")
    for triad, block in raw["imu"].items():
        extra = sorted(set(block) - set(CALIBRATED_KEYS)) if isinstance(block, dict) else [""]
        if extra:
            bad(f"imu.{triad}.{extra[0]}: not a calibrated term of this IMU's layout; "
                f"expected {', '.join(CALIBRATED_KEYS)}")
    try:
        _check_keys({"imu": raw["imu"]}, SCHEMA)
        imu = _read_imu(_Reader({"imu": raw["imu"]}))
    except ScenarioError as e:
        bad(f"{e.key}: got {short_repr(e.value)}, expected {e.expected}")
    r.effective.setdefault("navigation", {})["compensation"] = {"imu": raw["imu"]}
    return imu


# ---------------------------------------------------------------- public API


#: sections that an override given as a mapping replaces whole rather than merges into:
#: a sweep block is one design (``--set 'sweep={runs: 10}'`` is a Monte Carlo of 10 runs,
#: without the grid written in the file; ``--set sweep.runs=10`` keeps the grid)
REPLACED_SECTIONS = ("sweep",)


def apply_overrides(raw, overrides):
    """New mapping: ``raw`` (loaded YAML, not modified) with ``key=value`` overrides applied.

    Keys are dotted (``imu.gyro.bias``) and must be in SCHEMA; values are read as YAML
    (``[0.01 deg/h, 0 deg/h, 0 deg/h]`` is a list, ``true`` a bool), else taken as the
    string. Missing sections are created; a section given as a mapping
    (``imu={gyro: {bias: 1 deg/h}}``) is merged into the one written, key by key, but
    the sections of ``REPLACED_SECTIONS`` (``sweep``), which it replaces.
    """
    if isinstance(overrides, str):  # one override, not a sequence of characters
        overrides = [overrides]
    if raw is not None and not isinstance(raw, dict):
        _check_keys(raw, SCHEMA)  # raises the top-level error
    out = copy.deepcopy(raw) if raw else {}
    for item in overrides:
        if not isinstance(item, str) or "=" not in item:
            raise ScenarioError("<override>", item, "an override key=value such as 'duration=2 h'")
        key, text = (s.strip() for s in item.split("=", 1))
        parts = key.split(".")
        schema, node = SCHEMA, out
        for i, part in enumerate(parts):
            prefix = ".".join(parts[:i])
            if not isinstance(schema, dict):
                raise ScenarioError(key, text, f"no key below '{prefix}', which is a value, "
                                               f"not a section (override {item!r})")
            if part not in schema:
                raise ScenarioError(key, text, _allowed(schema, prefix) + f" (override {item!r})")
            schema = schema[part]
            if i < len(parts) - 1 and isinstance(schema, dict):
                if node.get(part) is None:
                    node[part] = {}
                elif not isinstance(node[part], dict):
                    raise ScenarioError(".".join(parts[:i + 1]), node[part], "a mapping")
                node = node[part]
        try:
            value = _load_yaml(text, f"override {item!r}")
        except ScenarioFileError as exc:
            if "duplicate key" in exc.expected or "NUL" in exc.expected:
                raise
            value = text
        if isinstance(schema, dict) and isinstance(value, dict) and \
                isinstance(node.get(parts[-1]), dict) and key not in REPLACED_SECTIONS:
            # a section given as a mapping changes the keys it names, keeps the others
            _merge(node[parts[-1]], value)
        else:
            node[parts[-1]] = value
    return out


def _merge(into, update):
    """Deep-merge mapping ``update`` into mapping ``into`` (in place)."""
    for k, v in update.items():
        if isinstance(v, dict) and isinstance(into.get(k), dict):
            _merge(into[k], v)
        else:
            into[k] = v


MAX_FILE_BYTES = 1 << 20     # a scenario is a few kB; anything near this is not one
MAX_NODES = 100_000          # YAML nodes after aliases are expanded (alias bombs)
MAX_DEPTH = 64               # nesting of mappings and lists


class _Loader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys (the last would silently win) and counts
    what aliases expand to before anything is built from them."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
            except TypeError:                 # an unhashable key: yaml's own error follows
                break
            if duplicate:
                raise ScenarioFileError(self.name, f"duplicate key '{key}' at line "
                                                   f"{key_node.start_mark.line + 1}: each key "
                                                   "may appear once")
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _check_size(node, source):
    """Refuse a composed document whose alias-expanded size or depth is beyond the limits."""
    count = 0
    stack = [(node, 1)]
    while stack:
        n, depth = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise ScenarioFileError(source, f"more than {MAX_NODES} YAML values once its "
                                            "aliases are expanded; not a scenario")
        if depth > MAX_DEPTH:
            raise ScenarioFileError(source, f"nested deeper than {MAX_DEPTH} levels; not a "
                                            "scenario")
        if isinstance(n, yaml.SequenceNode):
            stack.extend((c, depth + 1) for c in n.value)
        elif isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                stack.extend(((k, depth + 1), (v, depth + 1)))


def _load_yaml(text, source):
    """The mapping of a scenario text, or ScenarioFileError (one line)."""
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioFileError(source, f"larger than {MAX_FILE_BYTES >> 20} MiB; not a scenario")
    nul = text.find("\0")
    if nul >= 0:
        line = text.count("\n", 0, nul) + 1
        raise ScenarioFileError(source, f"contains a NUL byte (line {line}); not a text file")
    loader = _Loader(text)
    loader.name = source
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _check_size(node, source)
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "syntax error"
        raise ScenarioFileError(source, f"not valid YAML{where}: {problem}") from None
    except RecursionError:
        raise ScenarioFileError(source, f"nested deeper than {MAX_DEPTH} levels; not a "
                                        "scenario") from None
    finally:
        loader.dispose()


def parse_scenario(text, overrides=(), source="<string>", *, read_log=None):
    """Scenario from YAML ``text`` with ``key=value`` overrides (read_log: ``scenario_log``)."""
    return _build(apply_overrides(_load_yaml(text, source), overrides), source, read_log)


def load_scenario(path, overrides=()):
    """Scenario from the YAML file at ``path`` with ``key=value`` overrides."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read(MAX_FILE_BYTES + 1)   # /dev/zero ends here, not in a full memory
    except FileNotFoundError:
        raise ScenarioFileError(str(path), "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or " ".join(str(exc).split())
        raise ScenarioFileError(str(path), f"cannot be read ({reason})") from None
    return parse_scenario(text, overrides, source=str(path))


def with_overrides(scenario, overrides):
    """A new Scenario: ``scenario`` (its effective text, its log) with key=value overrides."""
    return parse_scenario(scenario.text, overrides, scenario.source,
                          read_log=held_log_reader(scenario, overrides))
