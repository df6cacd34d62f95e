"""The validated scenario as frozen dataclasses in SI units (``Scenario`` and its blocks).

Values only: no parsing here (``rins.config.scenario`` builds them from YAML). Arrays are
read-only float64; records compare by value (NaN equal to NaN), so
``parse_scenario(sc.text) == sc``."""
import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np


def _cmp_key(value):
    """Hashable, comparable stand-in: arrays by shape and values, NaN equal to NaN."""
    if isinstance(value, np.ndarray):
        return value.shape, tuple(value.ravel().tolist())
    if isinstance(value, float) and math.isnan(value):
        return "nan"
    if isinstance(value, dict):
        return tuple(sorted((k, _cmp_key(v)) for k, v in value.items()))
    if isinstance(value, (tuple, list)):
        return tuple(_cmp_key(v) for v in value)
    return value


class _Record:
    """Value semantics for frozen dataclasses holding numpy arrays (dataclass eq would
    compare arrays elementwise and fail) and NaN placeholders (Earth.radius for wgs84)."""

    def _key(self):
        return tuple(_cmp_key(getattr(self, f.name)) for f in dataclasses.fields(self) if f.compare)

    def __eq__(self, other):
        return type(other) is type(self) and self._key() == other._key()

    def __hash__(self):
        return hash(self._key())


def _frozen_array(values):
    a = np.array(values, dtype=np.float64)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Earth(_Record):
    """Earth model 'wgs84' or 'spherical'; radius [m] and gravity [m/s^2] (NaN for wgs84)."""
    model: str
    radius: float
    gravity: float


@dataclass(frozen=True, eq=False)
class Site(_Record):
    """latitude [rad] (|L| < pi/2), longitude [rad], height [m]."""
    latitude: float
    longitude: float
    height: float


@dataclass(frozen=True, eq=False)
class Attitude(_Record):
    """Body attitude [rad], CONVENTIONS.md: C_b^n = Rz(-heading) Rx(pitch) Ry(roll)."""
    heading: float
    pitch: float
    roll: float


@dataclass(frozen=True, eq=False)
class TurntableConfig(_Record):
    """The turntable block (rins.truth.schemes, rins.truth.turntable): scheme name; rate
    [rad/s] (0 for none, signed for continuous); accel [rad/s^2], dwell [s], angle [rad] of the indexing presets;
    start_angle [rad] (the fixed table angle for none); axis / inner_axis 'x'|'y'|'z' (outer
    axis in b, inner axis in the outer gimbal); moves (tuple of move dicts in SI units, for
    scheme 'moves'); encoder_bias, encoder_noise (2,) [rad] (outer, inner);
    axis_misalignment (2,) [rad]; lever_arm (3,) [m] IMU offset from the rotation centre, s
    frame. With scheme none/continuous about z, C_s^b = Rz(start_angle + rate t)."""
    scheme: str
    rate: float
    start_angle: float
    axis: str
    accel: float = 0.0
    dwell: float = 0.0
    angle: float = 0.0
    inner_axis: str = "x"
    moves: tuple = ()
    encoder_bias: np.ndarray = field(default_factory=lambda: _frozen_array([0.0, 0.0]))
    encoder_noise: np.ndarray = field(default_factory=lambda: _frozen_array([0.0, 0.0]))
    axis_misalignment: np.ndarray = field(default_factory=lambda: _frozen_array([0.0, 0.0]))
    lever_arm: np.ndarray = field(default_factory=lambda: _frozen_array([0.0, 0.0, 0.0]))

    @property
    def closed_form(self):
        """True when the exact closed-form increments apply (none/continuous about z, ideal)."""
        return (self.scheme in ("none", "continuous") and self.axis == "z"
                and not self.encoder_bias.any() and not self.encoder_noise.any()
                and not self.axis_misalignment.any() and not self.lever_arm.any())

    def config(self, seed=None):
        """Plain dict for ``rins.truth.turntable.from_config`` (SI values)."""
        d = {"scheme": self.scheme, "start_angle": self.start_angle, "outer_axis": self.axis,
             "inner_axis": self.inner_axis, "encoder_bias": tuple(self.encoder_bias),
             "encoder_noise": tuple(self.encoder_noise),
             "axis_misalignment": tuple(self.axis_misalignment),
             "lever_arm": tuple(self.lever_arm), "seed": seed}
        if self.scheme == "continuous":
            d["rate"] = self.rate
        elif self.scheme == "moves":
            d["moves"] = [dict(m) for m in self.moves]
        elif self.scheme != "none":
            d.update(rate=self.rate, accel=self.accel, dwell=self.dwell)
            if self.scheme == "reversing":
                d["angle"] = self.angle
        return d


@dataclass(frozen=True, eq=False)
class TrajectoryConfig(_Record):
    """The vehicle's motion: initial speed [m/s], transition time of the smooth joins [s],
    segments (tuple of dicts in SI units, the ``rins.truth.vehicle.MovingVehicle`` description) and ship_motion
    (dict name -> (amplitude [rad or m], period [s], phase [rad])). file: the resolved path
    of a logged trajectory (``trajectory.file``, ``rins.truth.logged``; '' for none), frame
    'enu' | 'ned' its frame, smoothing [s] the knot spacing of its least-squares spline
    (0: the spline through the rows); residual: the smoothed path against the log
    (``rins.truth.logged.LoggedVehicle.residual``, a tuple of (name, value) pairs); log:
    the ``rins.io.trajectory_file.TrajectoryLog`` read from ``file`` when the scenario was
    parsed (or a dataset's stored copy of it), which ``rins.simulation.build_truth``
    follows and ``rins.dataset`` stores (None without a file)."""
    speed: float = 0.0
    transition: float = 2.0
    segments: tuple = ()
    ship_motion: tuple = ()
    file: str = ""
    frame: str = "enu"
    smoothing: float = 0.0
    residual: tuple = field(default=(), compare=False)
    log: object = field(default=None, compare=False, repr=False)

    @property
    def moving(self):
        """False for a vehicle at rest at the site for the whole run."""
        return bool(self.file or self.speed or self.segments and any(
            s["type"] != "static" for s in self.segments) or self.ship_motion)

    def description(self, site, attitude):
        """The ``rins.truth.vehicle.MovingVehicle`` description (SI dict)."""
        return {"start": {"lat": site.latitude, "lon": site.longitude, "h": site.height,
                          "speed": self.speed, "heading": attitude.heading,
                          "pitch": attitude.pitch, "roll": attitude.roll},
                "transition": self.transition,
                "segments": [dict(s) for s in self.segments],
                "ship_motion": {k: {"amplitude": a, "period": p, "phase": ph}
                                for k, a, p, ph in self.ship_motion}}


@dataclass(frozen=True, eq=False)
class SensorErrors(_Record):
    """Errors of a sensor triad (read-only float64 arrays), as in rins.sensors.

    bias (3,) [rad/s gyro, m/s^2 accel]; scale_factor (3,) [-]; misalignment (3, 3) [rad],
    zero diagonal, M[i, j] sensitivity of axis i to axis j; noise (3,) white-noise density
    [rad/sqrt(s) gyro ARW, m/s/sqrt(s) accel VRW].

    The stochastic and rate-dependent terms (docs/sensors.md), per axis:
    bias_instability (3,) datasheet B [rad/s, m/s^2] (Allan floor 0.664 B);
    bias_correlation_time (3,) [s] (> 0); bias_model 'flicker' (default) | 'gauss_markov';
    bias_random_walk (3,) [rad/s/sqrt(s), m/s^2/sqrt(s)]; turn_on_bias (3,) 1-sigma run-to-run
    bias [rad/s, m/s^2]; quantization (3,) LSB of the increments [rad, m/s];
    scale_factor_asymmetry (3,) [-] (positive minus negative input scale factor);
    g_sensitivity (3, 3) [rad/s per m/s^2] (gyros only; zero for accelerometers);
    quadratic (3,) [s^2/m] (accelerometers only: y += quadratic f^2, the g^2 term);
    inner_lever_arm (3, 3) [m] (accelerometers only: row i the offset of accelerometer i
    from the IMU centre, s frame; it senses [f + omega x (omega x r_i) + omega' x r_i]_i).
    """
    bias: np.ndarray
    scale_factor: np.ndarray
    misalignment: np.ndarray
    noise: np.ndarray
    bias_instability: np.ndarray = field(default_factory=lambda: _frozen_array([0.0] * 3))
    bias_correlation_time: np.ndarray = field(default_factory=lambda: _frozen_array([100.0] * 3))
    bias_model: str = "flicker"
    bias_random_walk: np.ndarray = field(default_factory=lambda: _frozen_array([0.0] * 3))
    turn_on_bias: np.ndarray = field(default_factory=lambda: _frozen_array([0.0] * 3))
    quantization: np.ndarray = field(default_factory=lambda: _frozen_array([0.0] * 3))
    scale_factor_asymmetry: np.ndarray = field(default_factory=lambda: _frozen_array([0.0] * 3))
    g_sensitivity: np.ndarray = field(default_factory=lambda: _frozen_array(np.zeros((3, 3))))
    quadratic: np.ndarray = field(default_factory=lambda: _frozen_array([0.0] * 3))
    inner_lever_arm: np.ndarray = field(default_factory=lambda: _frozen_array(np.zeros((3, 3))))

    @property
    def stochastic(self):
        """Names of the terms set beyond Eq. (10)'s bias, scale factor, misalignment and
        white noise (what the linear theory does not model)."""
        return [k for k in ("bias_instability", "bias_random_walk", "turn_on_bias",
                            "quantization", "scale_factor_asymmetry", "g_sensitivity",
                            "quadratic", "inner_lever_arm")
                if np.asarray(getattr(self, k)).any()]


@dataclass(frozen=True, eq=False)
class Imu(_Record):
    """Errors of the gyro and accelerometer triads, in the IMU frame s; preset: the grade
    of ``imu.preset`` ('none' or a name of ``rins.sensors.presets.GRADES``), whose values
    are already in the triads."""
    gyro: SensorErrors
    accel: SensorErrors
    preset: str = "none"


@dataclass(frozen=True, eq=False)
class InitialErrors(_Record):
    """Initial navigation errors, ENU: attitude phi [rad], velocity [m/s], position [m]."""
    attitude: np.ndarray
    velocity: np.ndarray
    position: np.ndarray


@dataclass(frozen=True, eq=False)
class Navigation(_Record):
    """vertical channel 'fixed', 'free' or 'baro'; initial errors; algorithm 'previous_sample' (one
    sample plus the previous one per update) or 'ignagni' (N-sample optimal coning and
    sculling, N = samples); midpoint: Earth/transport rates at mid-update;
    lever_arm_compensation: remove the turntable lever-arm acceleration; vertical 'baro':
    the channel damped by the baro stream (``rins.nav.baro``) with time constant
    baro_time_constant [s]; compensation: the ``Imu`` of ``navigation.compensation`` (a
    CAL.yaml of ``rins calibrate``) whose errors the navigation computer removes from the
    increments (``rins.calibration_compensation``), or None."""
    vertical: str
    initial_errors: InitialErrors
    algorithm: str = "previous_sample"
    samples: int = 1
    midpoint: bool = False
    lever_arm_compensation: bool = True
    baro_time_constant: float = 100.0
    compensation: object = None     # an Imu: the CAL.yaml's estimates the navigation removes


@dataclass(frozen=True, eq=False)
class Output(_Record):
    """rate [Hz] of stored navigation outputs; imu: also store the full-rate increments."""
    rate: float
    imu: bool


@dataclass(frozen=True, eq=False)
class Scenario(_Record):
    """A validated scenario, SI units. Equality ignores ``text`` and ``source``.

    To change values use ``with_overrides`` (re-validates and rewrites ``text``);
    ``dataclasses.replace`` works but leaves ``text`` describing the old scenario.

    duration [s], imu_rate [Hz], seed (int >= 0), text (effective scenario as YAML),
    source (file path or '<string>').
    """
    name: str
    duration: float
    imu_rate: float
    earth: Earth
    site: Site
    attitude: Attitude
    turntable: TurntableConfig
    trajectory: TrajectoryConfig
    imu: Imu
    navigation: Navigation
    output: Output
    seed: int
    aiding: object = None       # rins.config.records.Aiding (the aiding block), or None
    filter: object = None       # the filter block (rins.config.filter.FilterConfig), or None
    sweep: object = None        # the sweep block (rins.config.sweep), or None
    text: str = field(default="", compare=False, repr=False)
    source: str = field(default="<string>", compare=False)

    @property
    def dt(self):
        """IMU sample interval [s]."""
        return 1.0 / self.imu_rate

    @property
    def n_steps(self):
        """Number of IMU samples (integration steps) in the run."""
        return round(self.duration * self.imu_rate)

    @property
    def output_every(self):
        """IMU samples per output interval."""
        return round(self.imu_rate / self.output.rate)

    @property
    def n_out(self):
        """Number of output epochs, t = 0, 1/output.rate, ..., duration (t = 0 included)."""
        return self.n_steps // self.output_every + 1
