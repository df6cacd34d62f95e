"""Speed and memory of rins against the C reference (shared/limit/mech.c) and pyins.

    .venv/bin/python -m tools.bench            # or: make bench

Prints, measured in this run (the machine is noisy, so ratios are what count):

1. kernel: rins.strapdown.mechanize ns/step on precomputed increments (10 h at
   100 Hz, static base, 30 N, rotating 5 deg/s) next to the C reference's
   mech_run_arrays on the very same arrays, best of 5 interleaved repeats;
2. end to end: wall time and peak RSS of `rins run scenarios/paper-3.1-rotating.yaml`
   (60 h at 100 Hz, 1 Hz errors and HDF5, warm numba cache) next to the C
   reference's fused 60 h run (`mech fused 21600000 1`), alternating, and where the
   time goes (start-up, imports, scenario, numba, kernel, errors, output, exit:
   tools.run_breakdown);
3. peer: pyins (PyPI python-ins, if installed) integrating the same 1 h increments
   (its own coning/sculling step included), ns/step and final position error,
   beside rins and the C reference on that input;
4. truth generation (exact increments) against the mechanization, samples/s, for the
   static case and the 1 h ship-motion voyage on a continuous and a dual-axis table;
5. a moving run with and without the background read-ahead; 6. dataset memory, size and
   compression; 7. the sensor stage with every stochastic term on; 8. the cost of the
   input and output checks of a run (``checks``) against the 60 h run itself; 9. the
   throughput of ``rins sweep`` on 1 and 2 local workers (``sweep``); 10. the batched
   Monte Carlo kernel beside the single-trajectory one (``batch``, tools.bench_batch);
   11. truth generation from a logged trajectory and ``rins mechanize`` (``logged``,
   tools.bench_logged); 12. what ``/truth/imu_errors`` costs a run in time, peak RSS and
   file size (``imu_errors``, tools.imu_errors_cost).

One module of some 590 lines: the sections share the C reference, the increments and the
child-process measurements, and each is a function that ``--skip`` names.
"""
import argparse
import os
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from rins import earth
from rins.core.strapdown import mechanize
from rins.rotations import dcm_from_euler, quat_from_dcm
from rins.truth.closed_form import StaticRotatingIMU
from rins.truth.vehicle import StaticVehicle
from tools import _cref

ROOT = Path(__file__).resolve().parents[1]

D2R = np.pi / 180


def increments(n, hpr=(0.0, 0.0, 0.0), rate=100.0):
    """(n+1, 3) exact increments, row 0 = the sample before t = 0, and the vehicle."""
    veh = StaticVehicle(30 * D2R, 0.0, 0.0, dcm_from_euler(*np.radians(hpr)), earth.wgs84())
    imu = StaticRotatingIMU(veh, 0.0, 5 * D2R, 1.0 / rate)
    th, dv = np.empty((n + 1, 3)), np.empty((n + 1, 3))
    imu.increments(0, th, dv)
    return th, dv, veh


def rins_kernel(th, dv, veh, dt):
    state = np.zeros(10)
    state[:4] = quat_from_dcm(veh.C_b_n)
    prev = np.concatenate([th[0], dv[0]])
    out = np.empty((th.shape[0] // 100 + 2, 10))
    ref = np.array([veh.lat, veh.lon, veh.height])
    t0 = time.perf_counter()
    mechanize(th[1:], dv[1:], dt, veh.earth, ref, 1, state, prev, 1, 100, out)
    return time.perf_counter() - t0, state


def c_kernel(lib, th, dv, veh, dt):
    state = np.array([*quat_from_dcm(veh.C_b_n), 0, 0, 0, veh.lat, veh.lon, 0.0])
    t0 = time.perf_counter()
    _cref.run_arrays(lib, th, dv, dt, 1, state)
    return time.perf_counter() - t0, state


def horizontal_error(dlat, dlon, veh):
    r_m, r_n = earth.radii(veh.earth, np.sin(veh.lat))
    return float(np.hypot(dlat * r_m, dlon * r_n * np.cos(veh.lat)))


def section_kernel(lib, hours):
    n = int(hours * 360000)
    th, dv, veh = increments(n)
    rins_kernel(th[:1001], dv[:1001], veh, 0.01)           # compile / load cache
    tr, tc = [], []
    for _ in range(5):
        tr.append(rins_kernel(th, dv, veh, 0.01)[0])
        if lib is not None:
            tc.append(c_kernel(lib, th, dv, veh, 0.01)[0])
    r = min(tr) / n * 1e9
    print(f"\n1. kernel, {hours:g} h static rotating at 100 Hz ({n} steps), best of 5")
    print(f"   rins mechanize      {r:7.1f} ns/step")
    if lib is not None:
        c = min(tc) / n * 1e9
        print(f"   C reference arrays  {c:7.1f} ns/step")
        print(f"   ratio rins / C      {r / c:7.2f}   (target <= 1.2)")


GNU_TIME = "/usr/bin/time"


def _child_run(cmd):
    """Wall time [s] and peak RSS [MB] of one child process.

    The peak is read by GNU time, which starts the child from its own small process:
    a child that this process starts directly inherits, in its ru_maxrss, this
    process's own peak at the exec (subprocess spawns by vfork), so after section 1's
    arrays it read 339 MB for a run whose own peak is 286 MB. Without GNU time, the
    child's rusage is used (an upper bound)."""
    gnu = os.access(GNU_TIME, os.X_OK)
    with tempfile.NamedTemporaryFile("r", suffix=".rss") as f:
        full = [GNU_TIME, "-f", "%M", "-o", f.name] + cmd if gnu else cmd
        t0 = time.perf_counter()
        proc = subprocess.Popen(full, stdout=subprocess.DEVNULL, cwd=ROOT)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        rss_kb = float(f.read().split()[-1]) if gnu else usage.ru_maxrss
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed with status {proc.returncode}")
    return wall, rss_kb / 1024.0


def section_end_to_end(exe, repeat=3):
    """2. The 60 h paper run end to end against the C reference's fused 60 h run, the two
    alternating (like with like on a machine whose speed drifts); the ratio of the best
    and the median of the ratios of the pairs; then where the time of the fastest run
    went (``tools.run_breakdown``, one more run, instrumented)."""
    from tools.run_breakdown import measure, print_breakdown
    rins = str(ROOT / ".venv" / "bin" / "rins") if (ROOT / ".venv/bin/rins").exists() else "rins"
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bench.h5"
        cmd = [rins, "run", "scenarios/paper-3.1-rotating.yaml", "-o", str(out), "--force", "-q"]
        _child_run(cmd)                                     # warm the numba cache
        runs, tc = [], []
        for _ in range(repeat):
            runs.append(_child_run(cmd))
            if exe is not None:
                t0 = time.perf_counter()
                subprocess.run([str(exe), "fused", "21600000", "1"], check=True,
                               stdout=subprocess.DEVNULL)
                tc.append(time.perf_counter() - t0)
        size = out.stat().st_size / 2**20
        detail = measure("scenarios/paper-3.1-rotating.yaml", [], out)
    wall = min(r[0] for r in runs)
    rss = max(r[1] for r in runs)
    print("\n2. end to end: rins run scenarios/paper-3.1-rotating.yaml (60 h, 100 Hz, 1 Hz "
          f"output), alternating with the C reference, load average {os.getloadavg()[0]:.1f}")
    print(f"   rins run            {wall:7.2f} s wall (best of {repeat}: "
          f"{' '.join(f'{r[0]:.2f}' for r in runs)}), peak RSS <= {rss:.0f} MB (target <= 300 MB),"
          f" HDF5 {size:.0f} MB")
    if exe is not None:
        c = min(tc)
        pairs = sorted(r[0] / t for r, t in zip(runs, tc))
        print(f"   C reference fused   {c:7.2f} s wall (best of {repeat}: "
              f"{' '.join(f'{t:.2f}' for t in tc)})")
        print(f"   ratio rins / C      {wall / c:7.2f} of the best, {pairs[len(pairs) // 2]:.2f} "
              f"the median of the pairs   (target <= 2)")
    print("   where the time goes (tools.run_breakdown: one more run, instrumented):")
    print_breakdown([detail], ["seconds"], indent="     ")


def _pyins_run(th, dv, veh, dt):
    """pyins 1.x on the same increments: its own coning/sculling, then its integrator."""
    import pandas as pd
    from pyins import strapdown, transform
    T = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])   # RFU <-> FRD, ENU <-> NED
    th_f, dv_f = th @ T.T, dv @ T.T
    n = th.shape[0]
    idx = np.arange(n) * dt
    cols = ["gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"]
    imu = pd.DataFrame(np.hstack([th_f, dv_f]), index=idx, columns=cols)
    C_nb = T @ veh.C_b_n @ T.T
    rph = transform.mat_to_rph(C_nb)
    pva = pd.Series({"lat": np.degrees(veh.lat), "lon": np.degrees(veh.lon), "alt": 0.0,
                     "VN": 0.0, "VE": 0.0, "VD": 0.0,
                     "roll": rph[0], "pitch": rph[1], "heading": rph[2]})
    t0 = time.perf_counter()
    inc = strapdown.compute_increments_from_imu(imu, "increment")
    integ = strapdown.Integrator(pva, with_altitude=False)
    traj = integ.integrate(inc)
    el = time.perf_counter() - t0
    last = traj.iloc[-1]
    return el, np.radians(last.lat) - veh.lat, np.radians(last.lon) - veh.lon


def section_peer(lib):
    n = 360000
    th, dv, veh = increments(n, hpr=(30.0, 3.0, 5.0))
    print("\n3. peers on the same input: 1 h, tilted (heading 30, pitch 3, roll 5 deg), rotating 5 deg/s,"
          " 100 Hz, exact increments")
    print(f"   {'':22}{'ns/step':>10}{'final horizontal error [m]':>30}")
    t, s = rins_kernel(th, dv, veh, 0.01)
    print(f"   {'rins':22}{t / n * 1e9:10.1f}{horizontal_error(s[7], s[8], veh):30.3e}")
    if lib is not None:
        t, s = c_kernel(lib, th, dv, veh, 0.01)
        print(f"   {'C reference':22}{t / n * 1e9:10.1f}"
              f"{horizontal_error(s[7] - veh.lat, s[8] - veh.lon, veh):30.3e}")
    try:
        _pyins_run(th[:1001], dv[:1001], veh, 0.01)
        t, dlat, dlon = _pyins_run(th, dv, veh, 0.01)
        print(f"   {'pyins (python-ins)':22}{t / n * 1e9:10.1f}{horizontal_error(dlat, dlon, veh):30.3e}")
    except ImportError:
        print("   pyins: not installed (pip install '.[peers]' to add the column)")


def _generate(make, n, chunk=65536, repeats=2):
    """Seconds to generate samples 0 .. n with a fresh truth object in pipeline-sized
    chunks, best of ``repeats`` (after a warm-up call: numba and matrix caches)."""
    th, dv = np.empty((chunk, 3)), np.empty((chunk, 3))
    make().increments(0, th[:2], dv[:2])                       # compile / warm
    best, last = np.inf, None
    for _ in range(repeats):
        truth = make()
        t0 = time.perf_counter()
        k = 0
        while k <= n:
            c = min(chunk, n + 1 - k)
            truth.increments(k, th[:c], dv[:c])
            k += c
        t = time.perf_counter() - t0
        if t < best:
            best, last = t, truth
    return best, last


def _request_scan(truth, total=1 << 18, k0=50000):
    """One-thread cost per sample of the Chebyshev integrator by request size: what the
    generator's read-ahead block (rins.truth.BLOCK) saves."""
    I = truth.integrator
    y = np.empty((I.C, total))
    I.integrals(k0, y)                                  # warm: matrices of every shape
    cost = {}
    for size in (4096, 32768, total):
        part = np.empty((I.C, size))
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            for a in range(0, total, size):
                I.integrals(k0 + a, part)
            best = min(best, time.perf_counter() - t0)
        cost[size] = best / total * 1e9
    print("     one thread by request size, ns/sample: " + ", ".join(
        f"{s}: {c:.0f} ({c / cost[total]:.2f}x)" for s, c in cost.items()))


def _point_kernels(truth, n=200000):
    """ns per point of the generator's body-rate kernel at random times (the fit's nodes
    are not in time order): body_rates (the moving vehicle's) and motion_rates (the same
    rates with the per-block expansions of a sample-by-sample quadrature)."""
    from rins.core.body_rates import body_rates, motion_rates
    args = truth.vehicle.kernel_args()
    t = np.random.default_rng(1).uniform(0.0, truth.vehicle.t_end - 1.0, n)
    out = np.empty((n, 6))
    body_rates(t[:8], *args, out[:8])
    motion_rates(t[:8], 0.0, 0.0, *args, out[:8])
    cost = []
    for f, extra in ((body_rates, ()), (motion_rates, (0.0, 0.0))):
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            f(t, *extra, *args, out)
            best = min(best, time.perf_counter() - t0)
        cost.append(best / n * 1e9)
    print(f"     point kernels, ns/point: body_rates {cost[0]:.0f}, the block kernel's "
          f"motion_rates {cost[1]:.0f}")


def _thread_scaling(n=2048, reps=60000):
    """How this machine's two cores share work: speed-up of a scalar, latency-bound loop
    and of a vectorised one when both run at once in two threads."""
    from concurrent.futures import ThreadPoolExecutor
    from numba import njit

    @njit(nogil=True)
    def scalar(x, reps):
        s = 0.0
        for r in range(reps):
            for i in range(x.shape[0]):
                s = s * 0.999999 + x[i]
        return s

    @njit(nogil=True, fastmath=True)
    def vector(x, y, reps):
        for r in range(reps):
            for i in range(x.shape[0]):
                y[i] = y[i] * 0.999 + x[i] * 1.0001
        return y[0]
    rng = np.random.default_rng(2)
    x = rng.random(n)
    # apart by an odd number of cache lines: arrays 4 KiB apart alias in the L1 that
    # the two threads may share
    pad = np.empty(2 * n + 1000)
    ys = [pad[:n], pad[n + 520:2 * n + 520]]
    for y in ys:
        y[:] = rng.random(n)
    out = []
    for f, args in ((scalar, [(x, reps // 4)] * 2), (vector, [(x, ys[0], reps), (x, ys[1], reps)])):
        f(*args[0][:-1], 1)
        t0 = time.perf_counter()
        f(*args[0])
        one = time.perf_counter() - t0
        with ThreadPoolExecutor(2) as ex:
            t0 = time.perf_counter()
            for fut in [ex.submit(f, *a) for a in args]:
                fut.result()
            two = time.perf_counter() - t0
        out.append(2 * one / two)
    print(f"     two threads at once, speed-up: scalar latency-bound loop {out[0]:.2f}x, "
          f"vectorised loop {out[1]:.2f}x")


def section_generation():
    """Truth generation vs mechanization throughput, static and ship-motion cases."""
    from rins.config import load_scenario
    from rins.core.strapdown_nsample import mechanize_nsample
    from rins.nav.coning import FAMILIES
    from rins.nav.state import new_hist
    from rins.simulation import build_truth
    ship = "scenarios/ship-dual-axis.yaml"
    cases = [("static, continuous 5 deg/s: closed form", "scenarios/paper-3.1-rotating.yaml",
              ["duration=1 h", "imu.gyro.bias=0 deg/h"], None),
             ("ship, continuous 10 deg/s: Chebyshev", ship, ["turntable.scheme=continuous"], None),
             ("ship, dual-axis 16: Chebyshev", ship, [], None)]
    print("\n4. truth generation vs mechanization, 1 h at 100 Hz (samples/s; higher is faster)")
    print(f"   {'case':<44}{'generation':>12}{'mechanization':>15}{'gen/mech time':>15}")
    for label, path, ov, alt in cases:
        sc = load_scenario(ROOT / path, ov)
        truth, earth = build_truth(sc)
        n = sc.n_steps
        make = (lambda: build_truth(sc)[0]) if alt is None else (lambda: alt(truth, sc))
        # the fast generators best of 5, as the mechanization (the slow references, which
        # take seconds a pass, best of 2): the machine varies by +-15 % from run to run
        t_gen, fastest = _generate(make, n, repeats=5 if alt is None else 2)
        th, dv = np.empty((n + 1, 3)), np.empty((n + 1, 3))
        truth.increments(0, th, dv)
        st0 = truth.states(np.zeros(1))
        ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
        nav = sc.navigation
        fam = FAMILIES["ignagni" if nav.algorithm == "ignagni" else "previous"]
        vert = 1 if nav.vertical == "fixed" else 0
        best = np.inf
        for _ in range(5):
            state = np.zeros(10)
            state[:4] = st0["q_s_n"][0]
            state[4:7] = st0["v_n"][0]
            state[9] = st0["h"][0]
            hist = new_hist(state, th[0], dv[0])
            out = np.empty((n // 100 + 2, 10))
            t0 = time.perf_counter()
            mechanize_nsample(th[1:], dv[1:], sc.dt, earth, ref, vert, state, hist, 1, 100, out,
                              nav.samples, fam, int(nav.midpoint))
            best = min(best, time.perf_counter() - t0)
        print(f"   {label:<44}{n / t_gen:>12.3g}{n / best:>15.3g}{t_gen / best:>15.2f}")
        if alt is None and hasattr(fastest, "integrator"):
            # where the generator's time goes: the stage clocks of the fastest pass,
            # summed over the generator's threads (so they may add up to more than
            # the wall time)
            st = fastest.integrator.stats
            parts = ", ".join(f"{k} {v / n * 1e9:.0f}" for k, v in st["seconds"].items())
            print(f"     stages, ns/sample, both threads: {parts}; mechanization "
                  f"{best / n * 1e9:.0f}; {st['evaluations'] / n * 100:.2f} evaluations of "
                  f"the rates per second of motion; "
                  f"{st['cells12'] / max(1, st['cells'] * fastest.integrator.C):.0%} of the "
                  f"cell channels with 12 coefficients")

            def one_thread():
                tr = build_truth(sc)[0]
                tr.integrator.workers = 1
                return tr
            t1, fast1 = _generate(one_thread, n, repeats=3)
            parts = ", ".join(f"{k} {v / n * 1e9:.0f}"
                              for k, v in fast1.integrator.stats["seconds"].items())
            print(f"     on one thread: {n / t1:.3g} samples/s, gen/mech time {t1 / best:.2f};"
                  f" stages, ns/sample: {parts}")
            if "dual-axis" in label:
                _request_scan(one_thread())
                _point_kernels(fastest)
                _thread_scaling()
    print("   (target for the moving-vehicle issue: gen/mech time <= 1)")


def section_moving_run(hours=10.0, repeats=5):
    """The full-rate loop of simulate() on the ship voyage (dual-axis table), with the
    generator's blocks read ahead in a background thread and without."""
    from rins.config import load_scenario
    from rins.simulation import simulate
    sc = load_scenario(ROOT / "scenarios/ship-dual-axis.yaml", [f"duration={hours:g} h"])
    simulate(sc)                                            # warm
    got = {True: [], False: []}
    for _ in range(repeats):                                # interleaved: the machine drifts
        for ahead in (False, True):
            res = simulate(sc, read_ahead=ahead)
            got[ahead].append(res.timing["full_rate"] / sc.n_steps * 1e9)
    print(f"\n5. moving-vehicle run: simulate() on the ship voyage, {hours:g} h at 100 Hz, "
          f"dual-axis table; full-rate loop (generation, sensors, mechanization), median of "
          f"{repeats}")
    med = {k: float(np.median(v)) for k, v in got.items()}
    print(f"   generation, then navigation        {med[False]:7.1f} ns/sample")
    print(f"   next block read ahead meanwhile    {med[True]:7.1f} ns/sample"
          f"   ({med[False] / med[True]:.2f}x)")


# format 1 (the whole output held, then written uncompressed), measured before the
# streaming writer: 60 h / 10 Hz peaked at 1.15 GB and wrote 864 MB; 60 h / 1 Hz 82 MiB
FORMAT1_FIGURES = {"10 Hz peak RSS": 1152.0, "1 Hz file": 82.4}


def section_dataset():
    """Memory and size of the streaming dataset writer (format 2): peak RSS of a 60 h run
    at 10 Hz output and of a 1000 h run at 1 Hz (neither may depend on the number of
    rows), the 60 h / 1 Hz file against format 1's, and what deflating costs."""
    import h5py
    from rins.dataset import CHUNK_ROWS
    rins = str(ROOT / ".venv" / "bin" / "rins") if (ROOT / ".venv/bin/rins").exists() else "rins"
    paper = "scenarios/paper-3.1-rotating.yaml"
    cases = [("60 h, 1 Hz output", []), ("60 h, 10 Hz output", ["output.rate=10 Hz"]),
             ("1000 h, 1 Hz output", ["duration=1000 h"])]
    print("\n6. dataset: rins run scenarios/paper-3.1-rotating.yaml, streamed to HDF5 "
          "(shuffle + deflate 1, chunks of %d rows)" % CHUNK_ROWS)
    print(f"   {'case':<22}{'rows':>10}{'wall [s]':>10}{'peak RSS [MB]':>15}{'file [MB]':>11}")
    with tempfile.TemporaryDirectory() as tmp:
        sizes = {}
        for label, sets in cases:
            out = Path(tmp) / "d.h5"
            cmd = [rins, "run", paper, "-o", str(out), "--force", "-q"]
            for x in sets:
                cmd += ["--set", x]
            wall, rss = _child_run(cmd)
            size = out.stat().st_size / 2**20
            sizes[label] = size
            with h5py.File(out) as f:
                rows = f["error/t"].shape[0]
                if label.startswith("60 h, 1 Hz"):
                    data = [f[g][k][()] for g in ("truth", "nav", "error") for k in f[g]
                            if isinstance(f[g][k], h5py.Dataset) and f[g][k].dtype.kind == "f"]
            print(f"   {label:<22}{rows:>10}{wall:>10.2f}{rss:>15.0f}{size:>11.1f}")
        raw = sum(a.nbytes for a in data) / 2**20
        table = _compression_table(data, Path(tmp) / "c.h5")
    print(f"   target: peak RSS < 300 MB at 10 Hz and at 1000 h (format 1: "
          f"{FORMAT1_FIGURES['10 Hz peak RSS']:.0f} MB at 10 Hz); the 60 h / 1 Hz file "
          f"{sizes['60 h, 1 Hz output']:.1f} MB, {FORMAT1_FIGURES['1 Hz file'] / sizes['60 h, 1 Hz output']:.2f}x "
          f"smaller than format 1's {FORMAT1_FIGURES['1 Hz file']:.1f} MB (target >= 2x)")
    print(f"   the 60 h / 1 Hz rows ({raw:.0f} MB) under each filter, one core, best of 2 (rins "
          "deflates on its encoder threads, beside the run; docs/dataset.md):")
    for label, (size, cpu) in table.items():
        print(f"     {label:<52}{size:7.1f} MB ({raw / size:.2f}x){cpu:8.2f} s CPU")


def _compression_table(data, path):
    """{filters: (file MB, CPU s to write)} of the arrays ``data`` in chunks of CHUNK_ROWS:
    h5py's lzf and deflate filters beside rins's encoder (deflate, random planes stored)."""
    import h5py
    from rins.dataset import CHUNK_ROWS, encode_chunk
    out = {}
    for label, comp, opts in (("shuffle + lzf (h5py only)", "lzf", None),
                              ("shuffle + deflate 1", "gzip", 1),
                              ("shuffle + deflate 4", "gzip", 4),
                              ("rins: deflate 1, column chunks, random planes stored", "rins", None)):
        best = np.inf
        for _ in range(2):
            c0 = time.process_time()
            with h5py.File(path, "w") as f:
                for i, a in enumerate(data):
                    ch = (min(CHUNK_ROWS, a.shape[0]),) + a.shape[1:]
                    if comp == "rins":                  # as rins.dataset: a chunk a column
                        ch = ch[:1] + (1,) * (a.ndim - 1)
                        ds = f.create_dataset(str(i), shape=a.shape, dtype="<f8", chunks=ch,
                                              shuffle=True, compression="gzip", compression_opts=1)
                        for j in range(a.shape[1] if a.ndim == 2 else 1):
                            col = a[:, j:j + 1] if a.ndim == 2 else a
                            for r in range(0, a.shape[0], ch[0]):
                                ds.id.write_direct_chunk((r,) + (j,) * (a.ndim - 1),
                                                         encode_chunk(col[r:r + ch[0]], ch))
                    else:
                        f.create_dataset(str(i), data=a, chunks=ch, shuffle=True,
                                         compression=comp, compression_opts=opts)
            best = min(best, time.process_time() - c0)
        out[label] = (path.stat().st_size / 2**20, best)
    return out


def section_sensors(n=1_000_000, block=1024):
    """7. The sensor stage, every term on, per sample against the mechanization alone."""
    import rins
    from rins.sensors import SensorModel
    th, dv, veh = increments(n)
    sc = rins.parse_scenario("name: b\nduration: 1 h\nimu: {preset: tactical_mems, gyro: "
                             "{scale_factor_asymmetry: 100 ppm, quantization: 1e-7 rad}, accel: "
                             "{scale_factor_asymmetry: 100 ppm, quantization: 1e-6 m/s, "
                             "bias_random_walk: 10 ug/sqrt(h)}}\n")
    model = SensorModel(sc.imu, 0.01, 1)
    mth, mdv = np.empty_like(th), np.empty_like(dv)
    model.corrupt(th[:block], dv[:block], mth[:block], mdv[:block])      # compile / load
    rins_kernel(th[:1001], dv[:1001], veh, 0.01)
    ts, tm = [], []
    for _ in range(5):                                    # best of 5, interleaved
        t0 = time.perf_counter()
        for a in range(1, n + 1, block):
            model.corrupt(th[a:a + block], dv[a:a + block], mth[a:a + block], mdv[a:a + block])
        ts.append(time.perf_counter() - t0)
        tm.append(rins_kernel(th, dv, veh, 0.01)[0])
    s, m = min(ts) / n * 1e9, min(tm) / n * 1e9
    print(f"\n7. sensor stage, every term on (tactical_mems + asymmetry, quantization, random "
          f"walks), {n} samples in blocks of {block}, best of 5\n"
          f"   sensor stage        {s:7.1f} ns/sample\n   mechanize           {m:7.1f} ns/step\n"
          f"   ratio sensor / mech {s / m:7.2f}   (target <= 1.3)")


def section_checks():
    """What the reliability checks cost: the scenario's validation and range checks, the
    run-size estimate and the non-finite / small-error check of the output, against the
    60 h paper run (best of 3 each)."""
    from rins.config import load_scenario
    from rins.report import check_result
    from rins.commands.resources import estimate
    from rins.simulation import simulate
    path = ROOT / "scenarios/paper-3.1-rotating.yaml"
    sc = load_scenario(path)
    best = lambda f: min((lambda t0: (f(), time.perf_counter() - t0)[1])(time.perf_counter())
                         for _ in range(3))
    run = best(lambda: simulate(sc))
    res = simulate(sc)
    load = best(lambda: load_scenario(path))
    checks = best(lambda: (estimate(sc, True), check_result(res)))
    print("\n8. checks of a run: 60 h paper scenario")
    print(f"   simulate {run:.2f} s; loading and validating the scenario {load * 1e3:.1f} ms; "
          f"estimate + output check {checks * 1e3:.1f} ms ({checks / run:.2%} of the run)")


def section_sweep(runs=20, hours=48.0):
    """9. ``rins sweep`` throughput: 20 runs on 1 and 2 local workers (tools.sweep_checks)."""
    from tools.sweep_checks import throughput
    load = os.getloadavg()[0]
    t = throughput(runs, hours)
    print(f"\n9. rins sweep, {runs} runs of {hours:g} h at 100 Hz (static, 6 deg/s, navigation "
          "preset), whole command\n"
          f"   1 worker {t[1]:.1f} s, 2 workers {t[2]:.1f} s: {t[1] / t[2]:.2f}x (target >= "
          f"1.7 on 2 cores; load average {load:.1f} before: other processes take cores from "
          "the two workers)")


def section_filter():
    """13. ``rins filter`` on the 30 min car (1 Hz GNSS, tactical MEMS on a 6 deg/s table):
    wall time per output row in a fresh process (tools.filter_states; the 24 h car there)."""
    import tempfile
    from rins.config import load_scenario
    from tools.filter_states import cost
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as folder:
        m = cost(load_scenario(ROOT / "scenarios/filter-car.yaml"), folder)
    print(f"\n13. rins filter, 30 min car ({m['rows']} rows at 1 Hz, {m['updates']} scalar "
          f"updates): {m['wall_s']:.1f} s, {1e3 * m['wall_s'] / m['rows']:.2f} ms a row, peak "
          f"RSS {m['peak_rss_mib']:.0f} MiB (load average {load:.1f} before)")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--hours", type=float, default=10.0, help="kernel section length [h]")
    p.add_argument("--skip", default="", help="comma list of sections to skip: "
                                              "kernel,e2e,peer,generation,run,dataset,"
                                              "sensors,checks,sweep,batch,logged,"
                                              "imu_errors,filter")
    a = p.parse_args(argv)
    skip = set(a.skip.split(","))
    lib = exe = None
    if _cref.available():
        lib, exe = _cref.load(), _cref.build()[1]
    else:
        print(f"C reference not found at {_cref.SOURCE}: its columns are left out")
    print(f"rins bench on {os.cpu_count()} cores")
    if "kernel" not in skip:
        section_kernel(lib, a.hours)
    if "e2e" not in skip:
        section_end_to_end(exe)
    if "peer" not in skip:
        section_peer(lib)
    if "generation" not in skip:
        section_generation()
    if "run" not in skip:
        section_moving_run()
    if "dataset" not in skip:
        section_dataset()
    if "sensors" not in skip:
        section_sensors()
    if "checks" not in skip:
        section_checks()
    if "sweep" not in skip:
        section_sweep()
    if "batch" not in skip:
        from tools.bench_batch import section_batch
        section_batch()
    if "logged" not in skip:
        from tools.bench_logged import section_logged
        section_logged()
    if "imu_errors" not in skip:
        from tools.imu_errors_cost import section as section_imu_errors
        section_imu_errors()
    if "filter" not in skip:
        section_filter()


if __name__ == "__main__":
    main()
