"""Cold start of a moving run: the kernels it needs beyond the vehicle's, compiled by a
helper process while the run compiles the vehicle's, both into the one numba cache.

Measured (``python -m tools.cold_start``: the ship voyage, 60 s, an empty cache): the
run spends ~85 % of its cold start in numba's compiler, which is Python code under a
global lock, so a second thread cannot compile beside the first; a second process can,
and the cache (``NUMBA_CACHE_DIR``, inherited) hands its work over: a dispatcher looks in
the cache when it is first called, so the run loads what the helper has compiled by then.
The run's own order is vehicle kinematics (``rins.core.vehicle``, ~40 % of the compile
time), body rates, then the Chebyshev integrator, the gimbal, the sensors and the
mechanization; the helper compiles the last four meanwhile, on a static vehicle on the
scenario's own turntable and navigation (the same argument types, so the same cache
entries), from the scenario's effective text on its stdin.

``start(sc)`` starts it only when it can help: a moving vehicle, two cores or more, and the
mechanization not yet in the cache (a warm start starts nothing). ``stop`` ends it when
the run has its kernels. Its output goes nowhere; it is in a session of its own, so a
signal to the run's terminal does not reach it (it ends by itself after its compiles).
"""
import os
import subprocess
import sys

import numpy as np


def _cached(dispatcher):
    """True when ``dispatcher`` (a cache=True numba dispatcher) has an index in the cache."""
    cache_file = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
    path = getattr(cache_file, "_index_path", None)
    return path is None or os.path.exists(path)


def start(sc):
    """The helper process (``subprocess.Popen``) for scenario ``sc``, or None."""
    if not sc.trajectory.moving or (os.cpu_count() or 1) < 2 or _cached(_mechanization(sc)):
        return None
    try:
        proc = subprocess.Popen([sys.executable, "-m", "rins.warmup"], stdin=subprocess.PIPE,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True)
        proc.stdin.write(sc.text.encode("utf-8"))
        proc.stdin.close()
    except OSError:                 # no helper: the run compiles everything itself
        return None
    return proc


def _mechanization(sc):
    """The mechanization kernel ``simulate`` runs for ``sc`` (as its ``general`` flag)."""
    from .core.strapdown import mechanize
    from .core.strapdown_nsample import mechanize_nsample
    nav = sc.navigation
    return mechanize_nsample if nav.algorithm != "previous_sample" or nav.midpoint else mechanize


def stop(proc):
    """End the helper if it still runs (the run has compiled or loaded what it needs)."""
    if proc is not None and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()


class _WithBreakpoint:
    """A static vehicle (``rins.truth.Vehicle``) with one breakpoint inside a sample, as a
    moving vehicle's segments have, so that the integrator's kernel for such samples
    (``slow_samples``) compiles in the helper too; t [s] the breakpoint."""

    def __init__(self, vehicle, t):
        self._vehicle = vehicle
        self.breakpoints = np.array([t])

    def __getattr__(self, name):
        return getattr(self._vehicle, name)


def warm(sc, n=1024):
    """Compile (or load) the kernels of ``sc``'s run that do not depend on its vehicle: its
    mechanization, the Chebyshev generator and gimbal rates of its turntable and its
    sensor model, each called once with the argument types ``rins.simulation.simulate``
    gives it (n samples of made-up increments; the results are thrown away)."""
    from . import earth as _earth
    from .core.strapdown import STATE_SIZE, VERTICAL_MODES, mechanize
    from .core.strapdown_nsample import mechanize_nsample
    from .nav.coning import FAMILIES
    from .nav.state import new_hist
    from .sensors import SensorModel
    from .truth.general import ChebyshevTruth
    from .truth.turntable import from_config
    from .truth.vehicle import StaticVehicle
    earth = _earth.from_scenario(sc.earth)
    nav = sc.navigation
    th, dv = np.empty((n, 3)), np.empty((n, 3))
    mth, mdv = np.empty((n, 3)), np.empty((n, 3))
    th[:] = 1e-6
    dv[:] = 1e-4
    # the mechanization first: the run needs it last, and it is the largest of these
    family = FAMILIES["ignagni" if nav.algorithm == "ignagni" else "previous"]
    state = np.zeros(STATE_SIZE)
    state[0] = 1.0
    out = np.empty((n // sc.output_every + 1, STATE_SIZE))
    c = n - n % nav.samples
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    vertical = VERTICAL_MODES[nav.vertical]
    if _mechanization(sc) is mechanize:
        mechanize(th[:c], dv[:c], sc.dt, earth, ref, vertical, state, np.zeros(6), 1,
                  sc.output_every, out)
    else:
        mechanize_nsample(th[:c], dv[:c], sc.dt, earth, ref, vertical, state,
                          new_hist(state, th[0], dv[0]), 1, sc.output_every, out,
                          nav.samples, family, int(nav.midpoint))
    vehicle = _WithBreakpoint(StaticVehicle.from_scenario(sc), (100.37 + 0.5) * sc.dt)
    truth = ChebyshevTruth(vehicle, from_config(sc.turntable.config()), sc.dt,
                           2.0 * n * sc.dt, seed=sc.seed)
    truth.configure(threads=1, read_ahead=False)
    truth.increments(0, th[:1], dv[:1])     # sample 0 alone, as simulate asks for it
    truth.increments(1, th, dv)
    if nav.lever_arm_compensation:
        truth.lever_arm_increments(0, n)
    SensorModel(sc.imu, sc.dt, sc.seed).corrupt(th, dv, mth, mdv)


if __name__ == "__main__":
    from .config import parse_scenario
    warm(parse_scenario(sys.stdin.read(), source="<rins.warmup>"))
