"""The IMU's errors: what the sensors report instead of the truth (docs/sensors.md).

* ``model``: ``SensorModel``, the deterministic errors of Eq. (10) and the stochastic
  terms (bias instability, random walks, turn-on bias, quantization, g-sensitivity,
  scale-factor asymmetry) set up for the kernels of ``rins.core.sensors``, and the
  random streams, one per error source.
* ``processes``: the exact discrete forms of the Gauss-Markov and random-walk biases, the
  flicker-like sums (``flicker``, ``flicker_wide``) and the Allan-variance signature of
  every term.
* ``presets``: the grade presets of ``imu.preset`` with their sources.
* ``allan``: the sources (a scenario's IMU at rest, a dataset's /imu, a record), the
  overlapping Allan deviation at every tau of the whole record, its intervals and the
  fit with its uncertainties (``rins allan``).
"""
from .model import STREAMS, SensorModel

__all__ = ["SensorModel", "STREAMS"]
