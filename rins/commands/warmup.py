"""Cold start of a run: the kernels it needs beyond its vehicle's kinematics (a static
run: beyond its increments and sensors), compiled by a helper process while the run
compiles the kinematics, both into the one numba cache.

Measured (``python -m tools.cold_start``: the ship voyage, 60 s, an empty cache): the
run spends ~85 % of its cold start in numba's compiler, which is Python code under a
global lock, so a second thread cannot compile beside the first; a second process can,
and the cache (``NUMBA_CACHE_DIR``, inherited) hands its work over: a dispatcher looks in
the cache when it is first called, so the run loads what the helper has compiled by then.
The run compiles in the order it calls: the vehicle kinematics (``integrate_nodes``),
the generator's grid, the truth states, the point rates, the Chebyshev fits and cell
integrals, the sensors and last the mechanization. The helper takes the same list from
its end: the mechanization and the sensors (called once on made-up increments), then
the generator's kernels by signature (``generator_signatures``: numba compiles a
signature without running it, so no vehicle is needed); the two meet in the middle.
Where they meet, two pipes keep them from compiling one kernel twice: the helper says
which kernel it has begun and ended, the run waits for one the helper is compiling
(``_AwaitingCache``) and claims those it compiles, and the helper stops at a claimed one.

``start(sc)`` starts it only when it can help: two cores or more and the mechanization not
yet in the cache (a warm start starts nothing); ``rins run`` asks for it (``simulate``
itself starts nothing; a sweep's one-thread workers have the other cores busy). A static
run on the closed form compiles its increments and sensor errors (1.2 s) while the helper
compiles the mechanization (2.5 s; ``python -m tools.cold_start
scenarios/paper-3.1-rotating.yaml --set duration="1 h" --baseline DIR``, alternating, load
4.3: 3.3-5.4 s, median 4.1, without the helper, 3.0-4.1 s, median 3.7, with it). On Linux
the helper is forked (it starts compiling at
once; the run's objects frozen out of the garbage collector meanwhile, so that neither
process copies the pages a collection would write), elsewhere a new interpreter given
the scenario's text (without the pipes). ``stop`` ends it when the run has its kernels.
Its output goes nowhere; it is in a session of its own, so a signal to the run's
terminal does not reach it (it ends by itself after its compiles).
"""
import gc
import os
import select
import signal
import subprocess
import sys
import time
import warnings
import weakref

import numpy as np


def _cached(dispatcher):
    """True when ``dispatcher`` (a cache=True numba dispatcher) has an index in the cache."""
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    path = getattr(cache_file, "_index_path", None)
    return path is None or os.path.exists(path)


def numba_target():
    """Load numba's CPU target (its typing and lowering registries) now, without the probe
    for scipy's BLAS. numba loads the target at the first call of a kernel, cached or not,
    and its ``numba.np.arraymath`` then imports ``scipy.linalg.cython_blas`` (0.2-0.3 s:
    scipy.linalg, scipy._lib, numpy.f2py) only to set ``_HAVE_BLAS``, which chooses the
    inner product of ``np.cov`` and ``np.corrcoef`` in a kernel (rins's kernels call
    neither). Hidden for that one import, the probe fails and the loop is chosen; BLAS
    itself stays importable (``np.dot`` in a kernel imports it when it is typed).
    Nothing is hidden when scipy.linalg or the target is loaded already. ``start`` calls
    it after the fork, in the run and in the helper: each loads its own at the same time
    (loaded before the fork, the two processes would share its pages copy-on-write and
    the helper would begin no sooner)."""
    if "numba.np.arraymath" in sys.modules:
        return
    from numba.core.registry import cpu_target
    hide = "scipy.linalg" not in sys.modules
    if hide:
        sys.modules["scipy.linalg.cython_blas"] = None
    try:
        cpu_target.target_context.refresh()
    finally:
        if hide and sys.modules.get("scipy.linalg.cython_blas", 0) is None:
            del sys.modules["scipy.linalg.cython_blas"]


def start(sc):
    """The helper process for scenario ``sc`` (an object with ``poll``, ``terminate``,
    ``wait`` and ``kill``, for ``stop``), or None; numba's target loaded then
    (``numba_target``)."""
    helper = _helper(sc)
    numba_target()
    return helper


def _helper(sc):
    if (os.cpu_count() or 1) < 2 or _cached(_mechanization(sc)):
        return None
    if sys.platform.startswith("linux"):
        return _fork(sc)
    # elsewhere a new interpreter, given the scenario's text: macOS's system libraries are
    # not safe to use in a forked child (hence spawn as multiprocessing's default there),
    # Windows has no fork
    try:
        proc = subprocess.Popen([sys.executable, "-m", "rins.commands.warmup"],
                                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
        proc.stdin.write(sc.text.encode("utf-8"))
        proc.stdin.close()
    except OSError:                 # no helper: the run compiles everything itself
        return None
    return proc


def _fork(sc):
    """A forked helper: it starts compiling at once, with this process's modules and
    parsed scenario (a new interpreter spends ~1.4 s importing and parsing first). The
    child touches nothing but numba's compiler, the cache and its two pipes and leaves
    by ``os._exit``: no handler, finalizer or buffer of the run runs or flushes in it.
    Threads of this process (the dataset's idle writer) do not exist in the child; their
    locks are not taken there.

    The meeting in the middle, by two pipes: the child reports when it begins and ends
    each item of ``_items(sc)``, and the run waits for an item the helper is compiling
    instead of compiling it a second time (``_AwaitingCache``); the run claims an item
    it compiles itself, and the child, on coming to a claimed item, stops (the run,
    which goes the other way, has every later item)."""
    try:
        progress_r, progress_w = os.pipe()
        claims_r, claims_w = os.pipe()
    except OSError:
        return None
    with warnings.catch_warnings():     # Python >= 3.12 warns of fork beside threads
        warnings.simplefilter("ignore", DeprecationWarning)
        # the objects of this process frozen out of the garbage collector: a collection
        # writes to every object it visits, and each page so written is copied, in both
        # processes, after a fork (measured: without it both began compiling 0.35 s later)
        froze = gc.get_freeze_count() == 0
        if froze:
            gc.freeze()
        try:
            pid = os.fork()
        except OSError:
            pid = None
    if pid != 0:
        os.close(progress_w)
        os.close(claims_r)
        if pid is None:
            os.close(progress_r)
            os.close(claims_w)
            if froze:
                gc.unfreeze()
            return None
        return _Child(pid, progress_r, claims_w, _items(sc), froze)
    status = 1
    try:
        os.close(progress_r)
        os.close(claims_w)
        os.setsid()                     # a signal to the run's terminal does not reach it
        for s in (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)):
            if s is not None:
                signal.signal(s, signal.SIG_DFL)
        null = os.open(os.devnull, os.O_RDWR)
        for fd in (0, 1, 2):
            os.dup2(null, fd)
        numba_target()
        warm(sc, report=_Reporter(progress_w, claims_r))
        status = 0
    finally:
        os._exit(status)


def _lines(fd, buf, timeout=0.0):
    """(complete lines read from fd within timeout [s], the rest, False at end of file).
    ``poll``, not ``select``: a process with a thousand files open has descriptors that
    ``select`` refuses."""
    poller = select.poll()
    poller.register(fd, select.POLLIN)
    if not poller.poll(int(timeout * 1000)):
        return [], buf, True
    data = os.read(fd, 4096)
    if not data:
        return [], buf, False
    *lines, rest = (buf + data).split(b"\n")
    return lines, rest, True


class _Reporter:
    """The child's side of the pipes: ``report(tag, i)`` writes ``tag i`` (begin, end)
    and tells, for tag begin, whether the item is the run's (claimed: stop here). A pipe
    the run has closed (it is done with the helper) is ignored."""

    def __init__(self, progress, claims):
        self.progress, self.claims, self._buf = progress, claims, b""
        self.claimed = None

    def __call__(self, tag, i):
        while self.claims is not None:
            lines, self._buf, alive = _lines(self.claims, self._buf)
            for line in lines:
                c = int(line.split()[1])
                self.claimed = c if self.claimed is None else min(self.claimed, c)
            if not alive:
                self.claims = None
            if not lines:
                break
        if tag == "begin" and self.claimed is not None and i >= self.claimed:
            return False
        try:
            os.write(self.progress, b"%s %d\n" % (tag.encode(), i))
        except OSError:
            pass
        return True


class _Child:
    """A forked helper's pid with the part of ``subprocess.Popen`` that ``stop`` uses, and
    its progress (``begun``, ``ended``: indices into its items) read from its pipe. While
    it runs, the caches of its items' kernels wait for it (``_AwaitingCache``). It is ended
    and reaped when dropped (a run that raises does not leave it behind)."""

    #: the longest wait for one kernel the helper is compiling [s]; then the run compiles
    #: it itself (the slowest kernel takes ~3 s on this machine)
    WAIT = 60.0

    def __init__(self, pid, progress=None, claims=None, items=(), froze=False):
        self.pid, self.returncode = pid, None
        self.progress, self.claims = progress, claims
        self.begun, self.ended = set(), set()
        self._buf = b""
        self._froze = froze
        self._caches = []
        for i, (kernel, _) in enumerate(items):
            cache = getattr(kernel, "_cache", None)
            if cache is not None and not isinstance(cache, _AwaitingCache):
                kernel._cache = _AwaitingCache(cache, self, i)
                self._caches.append(kernel)

    def read(self, timeout=0.0):
        """Take in what the helper has reported, waiting up to timeout [s] for it."""
        if self.progress is None:
            return
        lines, self._buf, alive = _lines(self.progress, self._buf, timeout)
        for line in lines:
            tag, i = line.split()
            (self.begun if tag == b"begin" else self.ended).add(int(i))
        if not alive:                   # the helper has ended
            os.close(self.progress)
            self.progress = None

    def busy_with(self, i):
        """True while the helper compiles item i (it has begun and not ended it)."""
        self.read()
        return i in self.begun and i not in self.ended and self.progress is not None

    def wait_for(self, i):
        """Wait until the helper has ended item i, has ended itself, or WAIT has passed."""
        end = time.monotonic() + self.WAIT
        while self.busy_with(i) and time.monotonic() < end:
            self.read(min(0.5, max(0.0, end - time.monotonic())))

    def claim(self, i):
        """Tell the helper that the run compiles item i itself."""
        if self.claims is not None:
            try:
                os.write(self.claims, b"claim %d\n" % i)
            except OSError:
                pass

    def close(self):
        """Stop working with the helper: the kernels' own caches back, the pipes closed,
        the garbage collector's frozen objects (``_fork``) given back to it."""
        if self._froze:
            self._froze = False
            gc.unfreeze()
        for kernel in self._caches:
            if isinstance(kernel._cache, _AwaitingCache):
                kernel._cache = kernel._cache.inner
        self._caches = []
        for name in ("progress", "claims"):
            fd = getattr(self, name)
            if fd is not None:
                os.close(fd)
                setattr(self, name, None)

    def poll(self):
        if self.returncode is None:
            try:
                pid, status = os.waitpid(self.pid, os.WNOHANG)
            except ChildProcessError:
                pid, status = self.pid, 0
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def terminate(self):
        self._signal(signal.SIGTERM)

    def kill(self):
        self._signal(signal.SIGKILL)

    def _signal(self, sig):
        if self.poll() is None:
            try:
                os.kill(self.pid, sig)
            except ProcessLookupError:
                pass

    def wait(self, timeout):
        end = time.monotonic() + timeout
        while self.poll() is None:
            if time.monotonic() > end:
                raise subprocess.TimeoutExpired("rins.commands.warmup", timeout)
            time.sleep(0.01)
        return self.returncode

    def __del__(self):
        stop(self)


class _AwaitingCache:
    """A kernel's numba cache (``Dispatcher._cache``) in the run while the helper works:
    on a miss while the helper compiles the kernel, it waits for the helper and looks
    again (the helper began it earlier, so it ends it sooner than the run could compile
    it: before, the two processes compiled the kernel where they met twice, 0.5 to 0.7 s
    of the cold start); on a miss of a kernel the helper has not begun, the run claims
    it. Everything else goes to the kernel's own cache. It refers to the helper weakly:
    a dropped helper (a run that raised) is ended and gives the kernels their caches
    back."""

    def __init__(self, inner, helper, i):
        self.inner, self._helper, self._i = inner, weakref.ref(helper), i

    def load_overload(self, sig, target_context):
        cres = self.inner.load_overload(sig, target_context)
        helper = self._helper()
        if cres is None and helper is not None:
            if helper.busy_with(self._i):
                helper.wait_for(self._i)
                cres = self.inner.load_overload(sig, target_context)
            elif self._i not in helper.begun:
                helper.claim(self._i)
        return cres

    def __getattr__(self, name):
        return getattr(self.inner, name)


def _mechanization(sc):
    """The mechanization kernel ``simulate`` runs for ``sc`` (as its ``general`` flag)."""
    from ..core.strapdown import mechanize
    from ..core.strapdown_nsample import mechanize_nsample
    nav = sc.navigation
    return mechanize_nsample if nav.algorithm != "previous_sample" or nav.midpoint else mechanize


def stop(proc):
    """End the helper if it still runs (the run has compiled or loaded what it needs)."""
    if isinstance(proc, _Child):
        proc.close()
    if proc is not None and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5)


def generator_signatures(sc):
    """(kernel, argument types) of the general generator's kernels that a run of ``sc``
    compiles, in the reverse of the order the run first calls them (the helper starts
    where the run will end, so the two meet in the middle and at most one kernel is
    compiled twice). The types are the ones ``rins.truth.general`` and
    ``rins.numerics.chebyshev`` pass (contiguous float64 and int64 arrays, the constant
    tables read-only); tests/test_warmup.py checks that a run after ``warm`` compiles
    none of these. A moving vehicle of segments adds its point rates and its states
    (a logged trajectory has kernels of its own, which the run compiles). The closed form
    of a static run (``rins.simulation.build_truth``) has none of them."""
    if sc.turntable.closed_form and not sc.trajectory.moving:
        return []
    from numba import types as nt

    from ..core.body_rates import body_rates
    from ..core.chebyshev import (fit_pieces, grid_span, integrate_cells, node_times,
                                 slow_samples, split_columns)
    from ..core.gimbal import table_rates
    from ..core.vehicle import _state_kernel
    f8, i8 = nt.float64, nt.int64
    F1, F2, F3 = nt.float64[::1], nt.float64[:, ::1], nt.float64[:, :, ::1]
    I1, I2, B1 = nt.int64[::1], nt.int64[:, ::1], nt.boolean[::1]

    def ro(a):
        return a.copy(readonly=True)

    segments = sc.trajectory.moving and not sc.trajectory.file
    table = [
        (split_columns, (F2, F2, F2)),
        (slow_samples, (I1, f8, F1, I1, I1, i8, F1, F1, F3, I1, F1, F1, i8, F2)),
        (integrate_cells, (F2, i8, I1, ro(I1), ro(F2), F1, F2, i8, i8, i8, F2, B1)),
        (fit_pieces, (F2, I1, I1, I1, F1, I2, ro(F3), F3, F2, B1)),
        (table_rates, (F1, F2, F2, F1, F2, F2)),
        (body_rates, (F1, F2, F2, F1, F1, F1, F2, F2, F2, F2)) if segments else None,
        (node_times, (F1, F1, I1, I1, I1, ro(F2), F1)),
        (_state_kernel, (F1, F1, F2, F2, F2, F2, F2, F1, F1, F1, F1, nt.boolean,
                         F2, F2, F2, F1, F3, F2, F2, F2)) if segments else None,
        (grid_span, (F1, f8, I2)),
    ]
    return [row for row in table if row is not None]


def _items(sc):
    """The helper's work, in its order: (kernel, argument types) with the mechanization
    first (``warm`` calls it, its types are None here), then ``generator_signatures``."""
    return [(_mechanization(sc), None), *generator_signatures(sc)]


def warm(sc, n=1024, report=None):
    """Compile (or load) the kernels of ``sc``'s run but its vehicle's kinematics, last
    needed first: the mechanization and the sensor model, each called once with the
    argument types ``rins.simulation.simulate`` gives it (n samples of made-up increments;
    the results are thrown away), then ``generator_signatures(sc)``, compiled by
    signature without running (numba's ``Dispatcher.compile``). report: optional
    callable ``(tag, i)``, told "begin" and "end" of item i of ``_items(sc)``; a false
    answer to "begin" stops here (the forked helper's ``_Reporter``: the run has it)."""
    if report is None:
        def report(tag, i):
            return True
    if not report("begin", 0):
        return
    from .. import earth as _earth
    from ..core.strapdown import STATE_SIZE, VERTICAL_MODES, mechanize
    from ..core.strapdown_nsample import mechanize_nsample
    from ..nav.coning import FAMILIES
    from ..nav.state import new_hist
    from ..sensors import SensorModel
    earth = _earth.from_scenario(sc.earth)
    nav = sc.navigation
    th, dv = np.empty((n, 3)), np.empty((n, 3))
    mth, mdv = np.empty((n, 3)), np.empty((n, 3))
    th[:] = 1e-6
    dv[:] = 1e-4
    family = FAMILIES["ignagni" if nav.algorithm == "ignagni" else "previous"]
    state = np.zeros(STATE_SIZE)
    state[0] = 1.0
    out = np.empty((n // sc.output_every + 1, STATE_SIZE))
    c = n - n % nav.samples
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    # the vertical mode the run navigates with (a baro loop runs the free channel)
    vertical = VERTICAL_MODES["free" if nav.vertical == "baro" else nav.vertical]
    if _mechanization(sc) is mechanize:
        mechanize(th[:c], dv[:c], sc.dt, earth, ref, vertical, state, np.zeros(6), 1,
                  sc.output_every, out)
    else:
        mechanize_nsample(th[:c], dv[:c], sc.dt, earth, ref, vertical, state,
                          new_hist(state, th[0], dv[0]), 1, sc.output_every, out,
                          nav.samples, family, int(nav.midpoint))
    SensorModel(sc.imu, sc.dt, sc.seed).corrupt(th, dv, mth, mdv)
    report("end", 0)
    for i, (kernel, args) in enumerate(generator_signatures(sc), 1):
        if not report("begin", i):
            return              # the run has this item and every later one
        kernel.compile(args)
        report("end", i)


if __name__ == "__main__":
    from ..config import parse_scenario
    numba_target()
    warm(parse_scenario(sys.stdin.read(), source="<rins.commands.warmup>"))
