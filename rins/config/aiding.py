"""The ``aiding`` block of a scenario: which aiding sensors a run simulates, at what rate
and with what errors (frozen SI records), read and checked against the run.

Keys (docs/scenario.md, defaults in ``rins.config.schema.SCHEMA['aiding']``)::

    aiding:
      gnss:     {rate, position_noise (E, N, U), velocity_noise (E, N, U),
                 lever_arm (body x, y, z), outages: [{start, duration}]}
      baro:     {rate, noise, bias, bias_drift}
      odometer: {rate, noise, scale_factor}
      zupt:     {rate, noise}
      position: {rate, noise (E, N, U)}

A sensor is simulated when its section is written (``aiding.zupt: {}`` takes every
default). Each rate must divide the IMU rate (its epochs are IMU sample times); noises are
1-sigma white noise of one measurement. ZUPTs and known-position fixes are made only while
the vehicle stands still, so a run without standstill refuses them. The streams
themselves are made by ``rins.aiding``. Here too: the checks of the vertical channel that
an aiding stream feeds (``navigation.vertical: baro``) or that the motion forbids.
"""
import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import ScenarioError
from .records import _Record

SENSORS = ("gnss", "baro", "odometer", "zupt", "position")


@dataclass(frozen=True, eq=False)
class GnssConfig(_Record):
    """GNSS receiver: rate [Hz]; position_noise (3,) [m] and velocity_noise (3,) [m/s]
    1-sigma, E, N, U; lever_arm (3,) [m] antenna from the navigation point, body frame;
    outages: tuple of (start [s], duration [s]), no fix in [start, start + duration)."""
    rate: float
    position_noise: np.ndarray
    velocity_noise: np.ndarray
    lever_arm: np.ndarray
    outages: tuple = ()


@dataclass(frozen=True, eq=False)
class BaroConfig(_Record):
    """Barometric altimeter: rate [Hz]; noise [m] 1-sigma; bias [m] at t = 0; bias_drift
    [m/sqrt(s)] the random walk of the bias."""
    rate: float
    noise: float
    bias: float
    bias_drift: float


@dataclass(frozen=True, eq=False)
class OdometerConfig(_Record):
    """Odometer (ground vehicles): rate [Hz]; noise [m/s] 1-sigma; scale_factor [-]: the
    reading is (1 + scale_factor) times the forward (body y) speed."""
    rate: float
    noise: float
    scale_factor: float


@dataclass(frozen=True, eq=False)
class ZuptConfig(_Record):
    """Zero-velocity updates at standstill: rate [Hz]; noise [m/s] 1-sigma per axis."""
    rate: float
    noise: float


@dataclass(frozen=True, eq=False)
class PositionConfig(_Record):
    """Known-position fixes at standstill: rate [Hz]; noise (3,) [m] 1-sigma, E, N, U."""
    rate: float
    noise: np.ndarray


@dataclass(frozen=True, eq=False)
class Aiding(_Record):
    """The aiding sensors of a run; a sensor not simulated is None."""
    gnss: GnssConfig = None
    baro: BaroConfig = None
    odometer: OdometerConfig = None
    zupt: ZuptConfig = None
    position: PositionConfig = None

    @property
    def sensors(self):
        """Names of the simulated sensors, in ``SENSORS`` order."""
        return tuple(s for s in SENSORS if getattr(self, s) is not None)

    def __getitem__(self, name):
        return getattr(self, name)


def _rate(r, sensor, imu_rate, duration):
    key = f"aiding.{sensor}.rate"
    rate = r(key)
    ratio = imu_rate / rate if rate > 0 else math.inf
    if not (rate > 0 and round(ratio) >= 1 and math.isclose(ratio, round(ratio), rel_tol=1e-9)):
        r.fail(key, f"a rate that divides imu_rate ({r.written('imu_rate')}): imu_rate/rate "
                    f"must be a whole number >= 1, got {ratio:.6g}")
    if rate * duration < 1:
        r.fail(key, f"a rate giving at least one measurement in the run (duration "
                    f"{r.written('duration')})")
    return rate


def _positive(r, key, vector=False):
    """A 1-sigma noise, at least its floor ``rins.aiding.checks.MIN_NOISE``."""
    from ..aiding.checks import MIN_NOISE
    v = r(key)
    unit = "m/s" if "velocity" in key or any(s in key for s in (".odometer.", ".zupt.")) \
        else "m"
    if not np.all(np.asarray(v) >= MIN_NOISE[unit]):
        r.fail(key, f"a 1-sigma noise >= {MIN_NOISE[unit]:g} {unit} (a measurement without "
                    "noise would make its covariance singular)"
                    + (", or 3 of them" if vector else ""))
    return v


def read_aiding(r, imu_rate, duration, standstill):
    """The ``Aiding`` record from the scenario reader ``r`` (``rins.config.scenario``), or
    None when no aiding sensor is written. imu_rate [Hz], duration [s]; standstill: the
    vehicle stands still at some time of the run."""
    if not r.has("aiding") or not any(r.has(f"aiding.{s}") for s in SENSORS):
        return None
    out = {}
    if r.has("aiding.gnss"):
        k = "aiding.gnss."
        outages = r(k + "outages")
        for i, (start, length) in enumerate(outages):
            if start + length > duration:
                raise ScenarioError(f"{k}outages[{i}]", r.written(k + "outages")[i],
                                    f"an outage inside the run: start + duration at most the "
                                    f"duration ({r.written('duration')})")
        out["gnss"] = GnssConfig(_rate(r, "gnss", imu_rate, duration),
                                 _positive(r, k + "position_noise", True),
                                 _positive(r, k + "velocity_noise", True),
                                 r(k + "lever_arm"), outages)
    if r.has("aiding.baro"):
        k = "aiding.baro."
        drift = r(k + "bias_drift")
        if drift < 0:
            r.fail(k + "bias_drift", "a random walk >= 0 such as '0.5 m/sqrt(h)'")
        out["baro"] = BaroConfig(_rate(r, "baro", imu_rate, duration), _positive(r, k + "noise"),
                                 r(k + "bias"), drift)
    if r.has("aiding.odometer"):
        k = "aiding.odometer."
        sf = r(k + "scale_factor")
        if not abs(sf) < 0.5:
            r.fail(k + "scale_factor", "a scale-factor error within +-0.5 (50 %)")
        out["odometer"] = OdometerConfig(_rate(r, "odometer", imu_rate, duration),
                                         _positive(r, k + "noise"), sf)
    for sensor, cls, vector in (("zupt", ZuptConfig, False), ("position", PositionConfig, True)):
        if not r.has(f"aiding.{sensor}"):
            continue
        if not standstill:
            r(f"aiding.{sensor}.rate")
            r.fail(f"aiding.{sensor}.rate", f"a run in which the vehicle stands still ("
                                            f"{sensor} fixes are made only at standstill: a "
                                            "static vehicle or a static segment)")
        out[sensor] = cls(_rate(r, sensor, imu_rate, duration),
                          _positive(r, f"aiding.{sensor}.noise", vector))
    return Aiding(**out)


def check_fixed_channel(r, vertical, trajectory):
    """The fixed channel holds the start height and vU = 0: a moving vehicle that keeps
    its height on average (a ship, heave aside) may use it, one that climbs may not."""
    climbs = getattr(trajectory, "file", None) or any(
        seg["type"] == "climb" or "climb" in seg for seg in trajectory.segments)
    if climbs and vertical == "fixed":
        r.fail("navigation.vertical", "free or baro for a vehicle that changes height (the "
                                      "fixed channel holds the start height)")


def read_baro_channel(r, vertical, aiding):
    """The time constant [s] of ``navigation.vertical: baro`` (rins.nav.baro), checked
    against the baro stream that feeds it; 100 s (unused) for the other channels. Read
    before the effective text is made, so that it is in it."""
    if vertical != "baro":
        return 100.0
    if aiding is None or aiding.baro is None:
        r.fail("navigation.vertical", "an aiding.baro block for vertical: baro (the loop is "
                                      "fed by the baro stream), or fixed / free")
    tau = r("navigation.baro_time_constant")
    if not tau > 0:
        r.fail("navigation.baro_time_constant", "a time > 0 such as '100 s'")
    if not tau >= 10.0 / aiding.baro.rate:
        r.fail("navigation.baro_time_constant", f"a time of at least 10 baro epochs "
                                                f"({10.0 / aiding.baro.rate:g} s): the loop "
                                                "runs at the baro rate")
    return tau


def check_baro_samples(r, vertical, aiding, imu_rate, n_sub):
    """A baro epoch holds a whole number of the N-sample algorithm's updates."""
    if vertical != "baro":
        return
    per_baro = round(imu_rate / aiding.baro.rate)
    if per_baro % n_sub:
        r.fail("navigation.samples", f"a divisor of the samples per baro epoch ({per_baro}) "
                                     "with vertical: baro")
