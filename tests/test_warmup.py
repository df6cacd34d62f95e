"""rins.warmup: the helper that compiles a moving run's vehicle-independent kernels on a cold
cache. It starts only when it can help, compiles with the run's own argument types (so
the run finds its kernels in the cache), and leaves every result's bits as they were."""
import os
import subprocess
import sys

import numpy as np
import pytest

import rins
from rins import warmup
from tests.helpers import ROOT, SCENARIOS

SHIP = SCENARIOS / "ship-dual-axis.yaml"


def test_nothing_is_started_for_a_static_run_or_a_warm_cache():
    static = rins.load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", ["duration=60 s"])
    assert warmup.start(static) is None
    ship = rins.load_scenario(SHIP, ["duration=10 s"])
    warmup.warm(ship)                       # in this process: compiled or loaded, cached
    kernel = warmup._mechanization(ship)
    # the cache's index file, which start() looks for, is where numba keeps it
    assert os.path.exists(kernel._cache._cache_file._index_path)
    assert warmup._cached(kernel)
    assert warmup.start(ship) is None
    warmup.stop(None)


def test_the_helper_compiles_the_kernels_with_the_runs_signatures():
    ship = rins.load_scenario(SHIP, ["duration=10 s"])
    warmup.warm(ship)
    from rins.core.chebyshev import split_columns
    from rins.core.gimbal import table_rates
    from rins.core.strapdown_nsample import mechanize_nsample
    before = {f: set(f.signatures) for f in (split_columns, table_rates, mechanize_nsample)}
    rins.simulate(ship)                     # no new specialisation: the cache entries fit
    for f, sigs in before.items():
        assert set(f.signatures) == sigs, f


@pytest.mark.slow
def test_a_cold_start_with_the_helper_gives_the_same_bits(tmp_path):
    code = ("import sys, numpy as np, rins; sc = rins.load_scenario(sys.argv[1], "
            "['duration=60 s']); r = rins.simulate(sc); "
            "np.save(sys.argv[2], np.column_stack([r.error['phi'], r.error['dv']]))")
    runs = []
    for name in ("cold", "warm"):
        out = tmp_path / f"{name}.npy"
        env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
        subprocess.run([sys.executable, "-c", code, str(SHIP), str(out)], check=True, env=env,
                       cwd=ROOT)
        runs.append(np.load(out))
    assert np.array_equal(runs[0], runs[1])
