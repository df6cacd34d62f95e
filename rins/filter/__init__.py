"""A reference filter on rins datasets: a closed-loop error-state Kalman filter (filterpy)
that re-mechanizes a dataset's measured increments with rins's kernels and fuses its
aiding streams (``rins filter DATASET.h5 -o ESTIMATE.h5``, docs/filter.md).

* ``kalman``: ``run_filter``, ``FilterOptions``, ``FilterResult``;
* ``measurements``: z, H, R of each aiding sensor;
* ``output``: the ESTIMATE.h5 layout (``/error``, ``/sigma``, ``/estimate``, ``/nees``).

The command is ``rins.commands.filter``. The names load on first use (PEP 562), so that
importing the package does not import scipy and filterpy.
"""
__all__ = ["FilterOptions", "FilterResult", "run_filter", "write_estimate"]

_WHERE = {"FilterOptions": "kalman", "FilterResult": "kalman", "run_filter": "kalman",
          "write_estimate": "output"}


def __getattr__(name):
    if name in _WHERE:
        from importlib import import_module
        return getattr(import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
