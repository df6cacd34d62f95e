"""rins.warmup: the helper that compiles a moving run's vehicle-independent kernels on a cold
cache. It starts only when it can help, compiles with the run's own argument types (so
the run finds its kernels in the cache), and leaves every result's bits as they were."""
import json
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


_RUN_AFTER_HELPER = """
import json, sys
import rins
from numba.core import event
from rins import warmup
sc = rins.load_scenario(sys.argv[1], ["duration=10 s"])
compiled = []


class Compiled(event.Listener):
    def on_start(self, e):
        compiled.append(e.data["dispatcher"].py_func.__qualname__)

    def on_end(self, e):
        pass


event.register("numba:compile", Compiled())
warmup.start = lambda sc: None       # this process alone, after the helper's
rins.simulate(sc)
print(json.dumps(compiled))
"""


def test_after_the_helper_the_run_compiles_only_its_vehicle_integration(tmp_path):
    # an empty cache; warm() in one process (the helper), then the run in another: the run
    # finds every kernel the helper compiled (the signatures are the run's own) and
    # compiles only what the helper leaves it, the vehicle's node integration
    # (the helper as started where there is no fork: ``python -m rins.warmup``, the
    # scenario's text on its stdin)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    ship = rins.load_scenario(SHIP, ["duration=10 s"])
    subprocess.run([sys.executable, "-m", "rins.warmup"], input=ship.text, env=env, cwd=ROOT,
                   capture_output=True, text=True, check=True)
    r = subprocess.run([sys.executable, "-c", _RUN_AFTER_HELPER, str(SHIP)], env=env,
                       cwd=ROOT, capture_output=True, text=True, check=True)
    compiled = set(json.loads(r.stdout))
    helper = {k.py_func.__qualname__ for k, _ in warmup.generator_signatures(ship)}
    helper.add(warmup._mechanization(ship).py_func.__qualname__)
    assert "integrate_nodes" in compiled          # the cache was cold for what the helper left
    assert not compiled & helper, compiled & helper
    assert len(helper) == 10             # nine generator kernels and the mechanization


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


def test_a_run_of_one_thread_starts_no_helper(monkeypatch):
    # the workers of a sweep run one thread each, one per core: a helper each would
    # compete with the other workers for the cores
    asked = []
    monkeypatch.setattr(warmup, "start", lambda sc: asked.append(sc) or None)
    ship = rins.load_scenario(SHIP, ["duration=2 s"])
    rins.simulate(ship, threads=1, read_ahead=False)
    assert asked == []
    rins.simulate(ship)
    assert asked == [ship]


def test_a_dropped_helper_is_ended_and_reaped():
    # a run that raises drops its helper: the forked child is ended and reaped then, not
    # left compiling or as a zombie
    if not sys.platform.startswith("linux"):
        pytest.skip("not Linux: the helper is a subprocess.Popen")
    ship = rins.load_scenario(SHIP, ["duration=2 s"])
    child = warmup._fork(ship)
    pid = child.pid
    assert child.poll() is None                 # still compiling (or loading) the kernels
    del child
    with pytest.raises(ProcessLookupError):     # gone, and no zombie left to signal
        os.kill(pid, 0)
