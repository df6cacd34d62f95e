"""rins.commands.warmup: the helper that compiles a run's vehicle-independent kernels (a
static run's mechanization) on a cold cache. It starts only when it can help, compiles
with the run's own argument types (so the run finds its kernels in the cache), and leaves
every result's bits as they were."""
import gc
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import rins
from rins.commands import warmup
from tests.helpers import ROOT, SCENARIOS

SHIP = SCENARIOS / "ship-dual-axis.yaml"


def test_nothing_is_started_for_a_warm_cache():
    static = rins.load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", ["duration=60 s"])
    ship = rins.load_scenario(SHIP, ["duration=10 s"])
    for sc in (static, ship):
        warmup.warm(sc)                     # in this process: compiled or loaded, cached
        kernel = warmup._mechanization(sc)
        # the cache's index file, which start() looks for, is where numba keeps it
        assert os.path.exists(kernel._cache._cache_file._index_path)
        assert warmup._cached(kernel)
        assert warmup.start(sc) is None
    warmup.stop(None)


_RUN_AFTER_HELPER = """
import json, sys
import rins
from numba.core import event
from rins.commands import warmup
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
    # (the helper as started where there is no fork: ``python -m rins.commands.warmup``, the
    # scenario's text on its stdin)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    ship = rins.load_scenario(SHIP, ["duration=10 s"])
    subprocess.run([sys.executable, "-m", "rins.commands.warmup"], input=ship.text, env=env, cwd=ROOT,
                   capture_output=True, text=True, check=True)
    r = subprocess.run([sys.executable, "-c", _RUN_AFTER_HELPER, str(SHIP)], env=env,
                       cwd=ROOT, capture_output=True, text=True, check=True)
    compiled = set(json.loads(r.stdout))
    helper = {k.py_func.__qualname__ for k, _ in warmup.generator_signatures(ship)}
    helper.add(warmup._mechanization(ship).py_func.__qualname__)
    assert "integrate_nodes" in compiled          # the cache was cold for what the helper left
    assert not compiled & helper, compiled & helper
    assert len(helper) == 10             # nine generator kernels and the mechanization


def test_a_static_run_after_the_helper_compiles_only_its_increments(tmp_path):
    # the closed form of a static run: the helper compiles the mechanization and the
    # sensor errors and none of the general generator's kernels (the run has no use for
    # them); the run then compiles its increments alone
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    paper = SCENARIOS / "paper-3.1-rotating.yaml"
    static = rins.load_scenario(paper, ["duration=10 s"])
    assert warmup.generator_signatures(static) == []
    chebyshev = rins.load_scenario(paper, ["duration=10 s", "turntable.scheme=reversing"])
    assert warmup.generator_signatures(chebyshev)       # a static vehicle, general truth
    subprocess.run([sys.executable, "-m", "rins.commands.warmup"], input=static.text, env=env,
                   cwd=ROOT, capture_output=True, text=True, check=True)
    r = subprocess.run([sys.executable, "-c", _RUN_AFTER_HELPER, str(paper)], env=env,
                       cwd=ROOT, capture_output=True, text=True, check=True)
    assert set(json.loads(r.stdout)) == {"static_rotating_increments"}


def test_a_static_run_on_a_cold_cache_starts_the_helper(tmp_path, monkeypatch):
    forked = []
    monkeypatch.setattr(warmup, "_fork", lambda sc: forked.append(sc) or "helper")
    monkeypatch.setattr(warmup, "_cached", lambda kernel: False)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    static = rins.load_scenario(SCENARIOS / "paper-3.1-rotating.yaml", ["duration=60 s"])
    if sys.platform.startswith("linux"):
        assert warmup.start(static) == "helper" and forked == [static]


_TARGET = """
import sys
import numpy as np
from numba import njit
from rins.commands import warmup
warmup.numba_target()
print("scipy.linalg" in sys.modules, "scipy.linalg.cython_blas" in sys.modules)


@njit
def dot(a, b):
    return np.dot(a, b)


print(dot(np.arange(3.0), np.arange(3.0)), "scipy.linalg" in sys.modules)
"""


def test_numba_target_loads_without_scipy_and_leaves_blas_importable(tmp_path):
    # the target's registries without scipy's BLAS probe (0.2-0.3 s of every start), and
    # BLAS still there for a kernel that types np.dot afterwards
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-c", _TARGET], env=env, cwd=ROOT,
                       capture_output=True, text=True, check=True)
    assert r.stdout.split() == ["False", "False", "5.0", "True"], r.stdout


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


def test_the_run_command_starts_the_helper_and_simulate_does_not(monkeypatch, tmp_path):
    # the helper is a start-up aid of the command line: the library's pipeline (tests,
    # sweeps, notebooks) carries none of it
    asked = []
    monkeypatch.setattr(warmup, "start", lambda sc: asked.append(sc) or None)
    ship = rins.load_scenario(SHIP, ["duration=2 s"])
    rins.simulate(ship)
    rins.simulate(ship, threads=1, read_ahead=False)
    assert asked == []
    from rins.cli import main
    assert main(["run", str(SHIP), "--set", "duration=2 s", "-o", str(tmp_path / "s.h5"),
                 "-q"]) == 0
    assert [sc.text for sc in asked] == [ship.text]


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


class _Store:
    """A stand-in for a kernel's numba cache: load_overload gives what has been saved."""

    def __init__(self):
        self.saved, self.loads = {}, 0
        self._cache_file = object()

    def load_overload(self, sig, target_context):
        self.loads += 1
        return self.saved.get(sig)


class _Kernel:
    def __init__(self):
        self._cache = _Store()


def test_the_run_waits_for_the_kernel_the_helper_compiles_and_claims_the_others():
    # the two sides of the forked helper's pipes, in one process: the run's (_Child, whose
    # _AwaitingCache wraps each item's cache) and the helper's (_Reporter)
    progress_r, progress_w = os.pipe()
    claims_r, claims_w = os.pipe()
    kernels = [_Kernel() for _ in range(4)]
    stores = [k._cache for k in kernels]
    # the pid of this process: poll() finds no child of that pid, so it counts as ended
    child = warmup._Child(os.getpid(), progress_r, claims_w, [(k, None) for k in kernels])
    helper = warmup._Reporter(progress_w, claims_r)
    assert all(isinstance(k._cache, warmup._AwaitingCache) for k in kernels)
    assert kernels[1]._cache._cache_file is stores[1]._cache_file     # the rest delegated

    # item 1 begun by the helper: the run's miss waits until the helper has saved it
    assert helper("begin", 1)

    def finish():
        time.sleep(0.3)
        stores[1].saved["sig"] = "compiled by the helper"
        helper("end", 1)

    threading.Thread(target=finish).start()
    t0 = time.monotonic()
    assert kernels[1]._cache.load_overload("sig", None) == "compiled by the helper"
    assert time.monotonic() - t0 >= 0.25
    assert stores[1].loads == 2                 # the miss, then the helper's result

    # item 2 not begun: no wait, the run compiles it and claims it; the helper, coming
    # to item 2 or a later one, stops (the run has those)
    t0 = time.monotonic()
    assert kernels[2]._cache.load_overload("sig", None) is None
    assert time.monotonic() - t0 < 0.2
    assert not helper("begin", 3)
    assert not helper("begin", 2)
    child.read()
    assert child.begun == {1}                   # the refused begins were not reported

    # item 0 begun and the helper gone (its end of the pipe closed): no wait
    assert helper("begin", 0)
    os.close(progress_w)
    t0 = time.monotonic()
    assert kernels[0]._cache.load_overload("sig", None) is None
    assert time.monotonic() - t0 < 1.0

    child.close()                               # the kernels get their own caches back
    assert [k._cache for k in kernels] == stores
    os.close(claims_r)


def test_closing_the_helper_gives_the_frozen_objects_back_to_the_collector():
    gc.freeze()                                 # as _fork does before the fork
    assert gc.get_freeze_count() > 0
    child = warmup._Child(os.getpid(), froze=True)
    child.close()
    assert gc.get_freeze_count() == 0


def test_a_dropped_helper_gives_the_kernels_their_caches_back():
    if not sys.platform.startswith("linux"):
        pytest.skip("not Linux: the helper is a subprocess.Popen")
    ship = rins.load_scenario(SHIP, ["duration=2 s"])
    kernels = [k for k, _ in warmup._items(ship)]
    own = [k._cache for k in kernels]
    child = warmup._fork(ship)
    assert all(isinstance(k._cache, warmup._AwaitingCache) for k in kernels)
    del child
    assert [k._cache for k in kernels] == own
    assert gc.get_freeze_count() == 0


_COLD_RUN = """
import json, os, sys, time
from numba.core import event
import rins
log = open(sys.argv[2], "a", buffering=1)
RUN = os.getpid()


class Compiled(event.Listener):
    # the forked helper inherits this listener and the file: one line per top-level
    # compile either process begins (a helper ended in the middle of one began it)
    depth = 0

    def on_start(self, e):
        name = e.data["dispatcher"].py_func.__qualname__
        if Compiled.depth == 0:
            log.write(json.dumps([os.getpid(), name]) + "\\n")
        Compiled.depth += 1
        # both held up where they meet, the run by 2 s before the kernel of the meeting
        # (body_rates comes before it), the helper by 4 s inside it: the helper has begun
        # table_rates when the run comes to it, and is still compiling it
        if os.getpid() == RUN and name == "body_rates":
            time.sleep(2.0)
        if os.getpid() != RUN and name == "table_rates":
            time.sleep(4.0)

    def on_end(self, e):
        Compiled.depth -= 1


event.register("numba:compile", Compiled())
from rins.commands import warmup      # as rins run starts it
sc = rins.load_scenario(sys.argv[1], ["duration=60 s"])
helper = warmup.start(sc)
rins.simulate(sc)
warmup.stop(helper)
log.write(json.dumps([os.getpid(), "(end)"]) + "\\n")
"""


def test_on_a_cold_cache_the_run_and_its_helper_compile_each_kernel_once(tmp_path):
    # the meeting in the middle: the run waits for the kernel the helper is compiling and
    # claims those it compiles, so no kernel of the helper's list is compiled twice (before
    # the pipes, the kernel where the two met was); between them they compile every one.
    # The two are held up where they meet (see _COLD_RUN), so that the run comes to
    # table_rates while the helper compiles it
    if not sys.platform.startswith("linux"):
        pytest.skip("not Linux: the spawned helper has no pipes")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    log = tmp_path / "compiles.jsonl"
    subprocess.run([sys.executable, "-c", _COLD_RUN, str(SHIP), str(log)], env=env, cwd=ROOT,
                   check=True, capture_output=True, text=True)
    time.sleep(0.5)                             # a helper's last line
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    run = next(pid for pid, name in rows if name == "(end)")
    by = {}
    for pid, name in rows:
        by.setdefault(name, set()).add("run" if pid == run else "helper")
    ship = rins.load_scenario(SHIP, ["duration=10 s"])
    items = {k.py_func.__qualname__ for k, _ in warmup._items(ship)}
    assert items <= set(by), items - set(by)
    assert all(len(by[name]) == 1 for name in items), {n: by[n] for n in items}
    helper = {name for name in items if by[name] == {"helper"}}
    assert {"mechanize_nsample", "table_rates"} <= helper, by


_CONSOLE = """
import gc, sys
from rins import cli
sys.argv = ["rins", "theory", sys.argv[1]]
status = cli.console()
print(status, "dask" in sys.modules, gc.get_freeze_count() > 0)
import dask.base                # dask itself imports as ever afterwards
import pint
print(pint.Quantity("3 deg/h").to("rad/s").magnitude)
"""


def test_the_command_starts_without_dask_and_exits_without_the_last_collection():
    # the rins command hides dask from pint's import (0.12 s of a start, for pint's
    # dask-array support) and freezes its objects before the interpreter's exit
    pytest.importorskip("dask")
    static = SCENARIOS / "paper-3.1-rotating.yaml"
    r = subprocess.run([sys.executable, "-c", _CONSOLE, str(static)], cwd=ROOT,
                       capture_output=True, text=True, check=True)
    lines = r.stdout.split("\n")
    assert lines[-3] == "0 False True", r.stdout
    assert abs(float(lines[-2]) - 3 * np.pi / 180 / 3600) < 1e-18
