"""Aiding measurements of a run: GNSS, barometric height, odometer, zero-velocity updates
and known-position fixes, made from the run's truth at their own rates with noise drawn
from the scenario's seed (``rins.config.aiding`` holds the block, docs/dataset.md the
``/aiding/<sensor>/...`` layout, ``rins.filter`` the filter that fuses them).

``streams(sc, vehicle, earth)`` yields ``(sensor, block)`` pairs in blocks of at most
``BLOCK`` epochs, so that memory does not depend on the run length; ``STREAM_META`` gives
each value's units, frame and description, ``NOISE_ATTRS`` the noise attributes stored
with each sensor.
"""
from .models import BLOCK, NOISE_ATTRS, STREAM_META, epochs, rng_for, streams

__all__ = ["BLOCK", "NOISE_ATTRS", "STREAM_META", "epochs", "rng_for", "streams"]
