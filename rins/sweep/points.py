"""The scenarios of a sweep's grid points and runs (the ``sweep`` block, read by
``rins.config.sweep``; docs/sweep.md).

``point_scenario(sc, p)`` is grid point p of sweep scenario ``sc`` with the base seed;
``run_scenario(sc, p, k)`` its run k, seeded ``run_seed(sc.seed, k)``.
"""
import yaml

from ..config import parse_scenario
from ..config.sweep import run_seed, with_seed


def point_scenario(sc, p):
    """The scenario of grid point p of sweep scenario ``sc``: its effective text without
    the sweep block, with the point's values (its seed is the base seed)."""
    raw = yaml.safe_load(sc.text) or {}
    raw.pop("sweep", None)
    text = yaml.safe_dump(raw, sort_keys=False, default_flow_style=None, allow_unicode=True,
                          width=100)
    return parse_scenario(text, sc.sweep.overrides(p), source=sc.source)


def run_scenario(sc, p, k):
    """The scenario of run k at grid point p of sweep scenario ``sc``: the point's scenario
    with the run's seed ``run_seed(sc.seed, k)``."""
    return with_seed(point_scenario(sc, p), run_seed(sc.seed, k))
