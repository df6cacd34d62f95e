"""The configuration layer: scenario files in engineering units -> a validated, frozen
``Scenario`` in SI units. Every check of user input is made here and fails with one
``ScenarioError`` line naming the dotted key, the value as written and what was expected.

* ``units``: the units vocabulary (pint with the inertial units: deg/h, ug, ppm, ...);
* ``schema``: every key with its kind, shape and default, and the value parsers;
* ``records``: the frozen SI dataclasses (``Scenario`` and its blocks);
* ``scenario``: reading YAML, overrides, the cross-key checks (``load_scenario``).
"""
import importlib

# imported when first named, as ``rins`` does: the program reads ``units`` alone at its
# start (``rins.cli``), without the schema's numba and numpy
_EXPORTS = {"Scenario": "records", "apply_overrides": "scenario", "load_scenario": "scenario",
            "parse_scenario": "scenario", "with_overrides": "scenario"}

__all__ = list(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
