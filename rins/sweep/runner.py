"""The runs of a sweep: one run (``run_one``), and the backends that execute many.

``run_one(scenario, seed)`` is the unit every backend calls: one ``simulate`` with one
thread and no read-ahead (a run per core), reduced to its summary row and, with
``series=True``, its output-rate error series. A batched kernel (K trajectories per
call) plugs in as another backend that returns the same rows for the same
(scenario, seed) pairs.

Backends (``execute``), each yielding ``(run, row, series, status)`` as runs finish, in
any order (the results do not depend on it). The parent parses each grid point once
(``jobs``) and sends the point's Scenario (a few kB pickled) and the run's seed with each
task, so that a worker never parses a scenario:

* ``workers=1``: in this process, one run after the other;
* ``workers=N``: ``concurrent.futures.ProcessPoolExecutor`` in a ``forkserver`` context
  (``spawn`` where there is none) whose server has ``PRELOAD`` imported, workers that
  leave SIGINT/SIGTERM/SIGHUP to the parent (which stops them) and share the numba cache
  through ``NUMBA_CACHE_DIR``;
* ``scheduler="tcp://HOST:PORT"``: the same task on an existing ``dask.distributed``
  cluster, connected with a timeout (``CONNECT_TIMEOUT``) so that an unreachable
  scheduler is one line, not a hang.

Units: rows in SI (m, rad, m/s), series as ``rins.simulation.Result.error`` plus ``t`` [s].
"""
import asyncio
import hashlib
import multiprocessing
import os
import signal

import numpy as np

CONNECT_TIMEOUT = 4.0       # s: connecting to a Dask scheduler (refused or silent)
WORKER_TIMEOUT = 10.0       # s: for the scheduler to have one live worker
#: summary columns of a run, with their shape per run and unit
ROW_COLUMNS = {"final_horizontal": ((), "m"), "peak_horizontal": ((), "m"),
               "final_phi": ((3,), "rad"), "final_dv": ((3,), "m/s"),
               "final_dlat": ((), "rad"), "final_dlon": ((), "rad")}
#: error series kept per run with --series (rins.nav.error_series names)
SERIES = ("phi", "dv", "dlat", "dlon", "dh", "euler", "north", "east", "horizontal")


class WorkerLost(RuntimeError):
    """A worker process ended abruptly (killed, out of memory): the sweep stops, resumable."""


def run_one(scenario, seed=None, series=False):
    """(row, series) of one run of ``scenario`` (a Scenario without sweep block), with
    ``seed`` replacing its seed when given. row: ROW_COLUMNS as floats / (3,) arrays;
    series: None, or {"t": [s], SERIES...} float64 arrays. Raises what the run raises
    (a non-finite result as ``NonFiniteResult``). A scenario with a filter block is
    filtered (``rins.sweep.filtered.run_filtered``): its row has the filter's columns
    too, its series the filter's per-epoch series, always, under ``filter.``."""
    from ..config.sweep import with_seed
    sc = scenario if seed is None else with_seed(scenario, seed)
    if sc.filter is not None:
        # a filter sweep: the run filtered (rins.sweep.filtered), its row and series
        from .filtered import run_filtered
        return run_filtered(sc, sc.filter.streams(sc.aiding), SERIES if series else ())
    from ..report import check_result
    from ..simulation import simulate
    res = simulate(sc, threads=1, read_ahead=False)
    check_result(res)
    e = res.error
    row = {"final_horizontal": float(e["horizontal"][-1]),
           "peak_horizontal": float(np.max(np.abs(e["horizontal"]))),
           "final_phi": np.array(e["phi"][-1], dtype=float),
           "final_dv": np.array(e["dv"][-1], dtype=float),
           "final_dlat": float(e["dlat"][-1]), "final_dlon": float(e["dlon"][-1])}
    out = None
    if series:
        out = {"t": np.asarray(res.t, dtype=float)}
        out.update({k: np.ascontiguousarray(e[k], dtype=float) for k in SERIES})
    return row, out


def failed_row():
    """The row of a failed run: NaN in every column."""
    return {k: np.full(shape, np.nan) if shape else np.nan
            for k, (shape, _) in ROW_COLUMNS.items()}


def one_line(exc):
    """A run's error as one line (its status)."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if type(exc).__name__ not in ("ScenarioError", "NonFiniteResult"):
        text = f"{type(exc).__name__}: {text}"
    return text[:300]


def task(scenario, seed, run, series):
    """Run number ``run``: ``run_one(scenario, seed)`` as (run, row, series, status), where
    ``scenario`` is the run's grid point (a Scenario, pickled to the worker: a worker
    never parses a scenario). What a worker executes; every run-level error is caught
    into status, so that the other runs go on; ``scenario`` may be the ScenarioError of a
    grid point whose values do not go together."""
    try:
        if isinstance(scenario, Exception):
            raise scenario
        row, ser = run_one(scenario, seed, series=series)
        return run, row, ser, ""
    except Exception as exc:            # a run's failure is data: the others go on
        return run, failed_row(), None, one_line(exc)


def jobs(sc, runs):
    """(point scenario, seed, run) of each run number in ``runs`` of sweep scenario ``sc``,
    each grid point parsed once."""
    from ..config.sweep import run_seed
    from .points import point_scenario
    from ..exceptions import ScenarioError
    points = {}
    for run in runs:
        p, k = sc.sweep.locate(run)
        if p not in points:
            try:
                points[p] = point_scenario(sc, p)
            except ScenarioError as exc:   # each value is valid alone, not all together
                points[p] = exc
        yield points[p], run_seed(sc.seed, k), run


def _init_worker():
    # the parent owns the signals: it stops the workers itself, and a terminal's SIGINT to
    # the process group must not print a traceback from every worker
    for s in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if s is not None:
            signal.signal(s, signal.SIG_IGN)
    # tqdm's default lock is a multiprocessing semaphore registered with the resource
    # tracker; a worker stopped by the parent could not unregister it ("leaked semaphore")
    import threading
    from tqdm import tqdm
    tqdm.set_lock(threading.RLock())


#: imported once by the fork server, so that each worker starts as a fork of a process
#: that has numpy, numba and rins loaded (a spawned worker imports them itself)
PRELOAD = ("rins.sweep.runner", "rins.simulation")


def _context():
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(list(PRELOAD))
    _start_forkserver_quietly()
    return ctx


def _start_forkserver_quietly():
    """Start multiprocessing's fork server with its standard error on /dev/null. A sweep
    interrupted while the pool starts a worker unlinks the pool's semaphores under the
    child the fork server is making, which then prints multiprocessing's own traceback
    on the terminal (seen in ``python -m tools.signal_trials --command sweep``): the
    command's one line is the whole story, the run is journaled or not. A worker's own
    failures still reach the sweep, as the run's status or as a lost worker."""
    from multiprocessing import forkserver
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        forkserver.ensure_running()     # a no-op when it runs already
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def execute(sc, runs, series, workers=1, scheduler=None):
    """Yield (run, row, series, status) for each run number in ``runs`` of sweep scenario
    ``sc`` as it finishes, in any order. ``workers``: local processes (1: this process);
    ``scheduler``: a Dask scheduler address or Client instead. Closing the generator (an
    interrupt) stops the work."""
    runs = list(runs)
    if not runs:
        return
    if scheduler is not None:
        yield from _dask(sc, runs, series, scheduler)
    elif workers <= 1:
        for point, seed, run in jobs(sc, runs):
            yield task(point, seed, run, series)
    else:
        yield from _local(sc, runs, series, workers)


def _local(sc, runs, series, workers):
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool
    pool = ProcessPoolExecutor(max_workers=min(workers, len(runs)), mp_context=_context(),
                               initializer=_init_worker)
    pending = set()
    finished = False
    try:
        # a bounded queue: an interrupt leaves few submitted runs to cancel
        todo = jobs(sc, runs)
        for job in todo:
            pending.add(pool.submit(task, *job, series))
            if len(pending) >= 2 * workers:
                break
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                try:
                    result = fut.result()
                except BrokenProcessPool:
                    raise WorkerLost("a worker process ended abruptly (killed or out of "
                                     "memory)") from None
                job = next(todo, None)
                if job is not None:
                    pending.add(pool.submit(task, *job, series))
                yield result
        finished = True
    finally:
        for fut in pending:
            fut.cancel()
        if not finished:
            # an interrupt: a run in progress is not waited for, its worker is stopped
            # (ProcessPoolExecutor has no public way before Python 3.14)
            killed = []
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                if proc.is_alive():
                    proc.kill()
                    killed.append(proc.pid)
        pool.shutdown(wait=True, cancel_futures=True)
        if not finished and sc.filter is not None:
            # a filter run's dataset, in a folder its killed worker could not remove
            from .filtered import remove_temporaries
            remove_temporaries(killed)


def connect(scheduler):
    """A ``dask.distributed.Client`` of ``scheduler``; ValueError (one line) when it cannot
    be reached within CONNECT_TIMEOUT or distributed is not installed."""
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("--scheduler needs dask.distributed: pip install 'rins[dask]'") \
            from None
    try:
        # the Client's own timeout covers the TCP connect, not a peer that accepts and
        # never answers: the scheduler's identity is asked first, with a deadline
        asyncio.run(asyncio.wait_for(_identity(scheduler), CONNECT_TIMEOUT))
        client = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, asyncio.TimeoutError, ValueError, TypeError,
            MemoryError, OverflowError) as exc:     # a peer that answers junk, too
        reason = " ".join(str(exc).split())[:200]
        raise ValueError(f"--scheduler: cannot reach '{scheduler}' within "
                         f"{CONNECT_TIMEOUT:g} s ({reason or type(exc).__name__})") from None
    try:
        # a scheduler without a live worker would hold every run forever, without a word
        client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
    except (OSError, TimeoutError, asyncio.TimeoutError):
        client.close()
        raise ValueError(f"--scheduler: '{scheduler}' has no live worker within "
                         f"{WORKER_TIMEOUT:g} s; start one (dask worker {scheduler}) or give "
                         "--workers N for local processes") from None
    return client


async def _identity(scheduler):
    from distributed.core import rpc
    r = rpc(scheduler, timeout=CONNECT_TIMEOUT)
    try:
        return await r.identity()
    finally:
        await r.close_rpc()


def _dask(sc, runs, series, scheduler):
    import logging
    from distributed import as_completed
    client = scheduler if not isinstance(scheduler, str) else connect(scheduler)
    futures = []
    # keys unique to this sweep: the cluster may hold another sweep's runs
    tag = hashlib.sha256(f"{series}\n{sc.text}".encode()).hexdigest()[:12]
    # a lost scheduler makes the client log its reconnection tracebacks (30 lines) to
    # stderr, from its own thread and after close() returns; the sweep says it in one
    # line instead, and the client's logger stays quiet once the scheduler is gone
    log = logging.getLogger("distributed.client")
    try:
        futures = [client.submit(task, point, seed, run, series, pure=False,
                                 key=f"rins-sweep-{tag}-{run}")
                   for point, seed, run in jobs(sc, runs)]
        for fut in as_completed(futures, loop=client.loop):
            try:
                result = fut.result()
            except Exception as exc:     # noqa: BLE001 - KilledWorker, lost connection, ...
                if _scheduler_lost(client, exc):
                    log.setLevel(logging.CRITICAL + 1)
                    raise WorkerLost(f"the Dask scheduler '{client.scheduler.address}' "
                                     "was lost (its connection closed)") from None
                raise WorkerLost(f"a Dask worker failed ({one_line(exc)})") from None
            yield result
    finally:
        if futures and client.status == "running":
            client.cancel(futures)
        if isinstance(scheduler, str):
            client.close()


def _scheduler_lost(client, exc):
    """Whether ``exc`` (raised by a run's future) is the scheduler's loss rather than a
    worker's: the client no longer connected, or the run cancelled for that reason."""
    return client.status != "running" or "scheduler-connection-lost" in str(exc)
