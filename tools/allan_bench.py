"""``rins allan`` figures: the preset readings, and the 60 h record against allantools.

    python -m tools.allan_bench presets [--seeds 3]      # every preset: reading / B, ARW
    python -m tools.allan_bench oadev [--hours 60]       # dataset vs allantools.oadev
    python -m tools.allan_bench bound                    # what one record can resolve

``presets``: each preset's IMU at rest (``rins.sensors.allan.allan``) on the record the
acceptance names (2 h for the MEMS and tactical FOG grades, 24 h for navigation and
strategic, 100 Hz), seeds 1..N: the datasheet reading (curve minimum / 0.664) over the
asked bias instability B (and the 68 % interval of that point, seed 1), the fitted
white noise over the asked one, the minimum over
tau of the asked terms' closed-form curve over 0.664 B (the dip, without the
estimator's scatter) and the tau range over which the model's own Allan deviation is
within -10 % of 0.664 B.

``bound``: for each preset's channel on its record, without simulating: at every tau of
the record's grid the asked terms' closed-form curve c (over 0.664 B), Greenhall's edf of
the overlapping estimator there (for the noise type of the curve's slope) and the chance
that one record's point at that tau reads within 10 % of B, P(0.9 <= c sqrt(chi2_edf /
edf) <= 1.1); printed: the tau where that chance is largest, c and the edf there, the
chance, and the product of a preset's six channels' best chances (the chance that one
record reads every channel within 10 % even if the reading were taken at each channel's
best tau, chosen knowing the model).

``oadev``: a rins dataset of the navigation preset at rest (``rins run --imu``, the
stationary scenario, ``--hours`` long at 100 Hz) analysed by ``rins allan DATASET
--json`` in a fresh process (its peak RSS as the process reports it, ``ru_maxrss``, and
its wall time), then the same /imu columns given to allantools' ``oadev``
(rates, data_type="freq", at the same taus; its own process, its own peak RSS and wall
time): the largest relative difference over every tau and channel.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RECORD_H = {"consumer_mems": 2, "tactical_mems": 2, "tactical_fog": 2, "navigation": 24,
            "strategic": 24}


def floor_range(req, tol=0.1):
    """tau range [s] where the bias-instability model alone is within -tol of 0.664 B."""
    from rins.sensors.processes import ALLAN_FLOOR, avar_bias_instability
    tau = np.logspace(-3, 7, 4001)
    a = np.sqrt(avar_bias_instability(tau, req["model"], req["bias"], req["T"]))
    ok = np.flatnonzero(a >= (1 - tol) * ALLAN_FLOOR * req["bias"])
    runs = np.split(ok, np.flatnonzero(np.diff(ok) > 1) + 1)
    run = max(runs, key=len)
    return tau[run[0]], tau[run[-1]], a[run].max() / (ALLAN_FLOOR * req["bias"])


def presets(seeds):
    import rins
    from rins.sensors import allan
    from rins.sensors.processes import ALLAN_FLOOR
    print(f"{'preset':<14} {'axis':<8} {'h':>3} {'reading/B (seeds)':<20} "
          f"{'68 % interval, seed 1':<22} {'N fit/asked':<22} {'closed min/F':>12}  floor (model "
          "within -10 %, peak)")
    for name, hours in RECORD_H.items():
        rows = {}
        for seed in range(1, seeds + 1):
            sc = rins.parse_scenario(f"name: {name}\nduration: {hours} h\nimu_rate: 100 Hz\n"
                                     f"imu: {{preset: {name}}}\nseed: {seed}\n")
            t0 = time.perf_counter()
            res = allan.allan(sc)
            fits = allan.fit(res)
            el = time.perf_counter() - t0
            for a, f in enumerate(fits):
                req = res["requested"][a]
                rows.setdefault(a, []).append((f["bias_floor"] / req["bias"],
                                               f["white"] / req["white"], req,
                                               f["bias_floor_interval"]))
        for a, r in rows.items():
            req = r[0][2]
            tau = res["tau"]
            closed = np.sqrt(allan.model_avar(tau, req)).min() / (ALLAN_FLOOR * req["bias"])
            lo, hi, peak = floor_range(req)
            interval = f"{r[0][3][0] / req['bias']:.3f}-{r[0][3][1] / req['bias']:.3f}"
            print(f"{name:<14} {allan.AXES[a]:<8} {hours:>3} "
                  f"{' '.join(f'{x[0]:.3f}' for x in r):<20} {interval:<22} "
                  f"{' '.join(f'{x[1]:.4f}' for x in r):<22} {closed:>12.3f}  "
                  f"{lo:.3g}-{hi:.3g} s ({req['model']}, T = {req['T']:g} s, peak {peak:.2f})")
        print(f"  ({name}: {el:.1f} s for the last seed's record and fit)", flush=True)


def bound():
    import rins
    from scipy.stats import chi2
    from rins.sensors import allan
    from rins.sensors.processes import ALLAN_FLOOR
    print(f"{'preset':<14} {'axis':<8} {'h':>3} {'best tau [s]':>12} {'c there':>8} "
          f"{'edf':>8} {'P(within 10 %)':>15}")
    for name, hours in RECORD_H.items():
        sc = rins.parse_scenario(f"name: {name}\nduration: {hours} h\nimu_rate: 100 Hz\n"
                                 f"imu: {{preset: {name}}}\nseed: 1\n")
        N = int(round(hours * 3600 * 100)) + 1
        m = np.asarray(allan._grid(N), dtype=np.int64)
        tau = m * 0.01
        every = 1.0
        for a, req in enumerate(allan.requested(sc)):
            avar = allan.model_avar(tau, req)
            c = np.sqrt(avar) / (ALLAN_FLOOR * req["bias"])
            edf = allan.edf_greenhall(allan.noise_alpha(tau, avar), m, N)
            p = chi2.cdf(edf * (1.1 / c) ** 2, edf) - chi2.cdf(edf * (0.9 / c) ** 2, edf)
            i = int(np.argmax(p))
            every *= p[i]
            print(f"{name:<14} {allan.AXES[a]:<8} {hours:>3} {tau[i]:>12.4g} {c[i]:>8.3f} "
                  f"{edf[i]:>8.1f} {p[i]:>15.3f}")
        print(f"  {name}: every channel within 10 % on one record, at best {every:.3f}",
              flush=True)


def _child(code):
    """Run ``code`` in a fresh interpreter (cwd: the repository): (stdout, wall s). The
    code prints its own peak RSS (``resource.getrusage(RUSAGE_SELF).ru_maxrss``)."""
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=Path(__file__).resolve().parents[1])
    wall = time.perf_counter() - t0
    if r.returncode:
        sys.exit(r.stderr)
    return r.stdout, wall


def oadev(hours, folder):
    folder = Path(folder)
    data = folder / f"nav-{hours:g}h.h5"
    if not data.exists():
        sc = folder / "static.yaml"
        sc.write_text(f"name: allan-bench\nduration: {hours:g} h\nimu_rate: 100 Hz\n"
                      "site: {latitude: 30 deg}\nturntable: {scheme: none}\n"
                      "imu: {preset: navigation}\noutput: {rate: 0.01 Hz}\nseed: 5\n")
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "rins.cli", "run", str(sc), "--imu", "-o",
                        str(data), "-q"], check=True)
        print(f"dataset {data} written in {time.perf_counter() - t0:.0f} s")
    ours_code = ("import json, resource, sys, time\n"
                 "from rins.cli import main\n"
                 "t0 = time.perf_counter()\n"
                 f"sys.argv = ['rins', 'allan', {str(data)!r}, '--json', '--max-time', 'none']\n"
                 "import io, contextlib\n"
                 "buf = io.StringIO()\n"
                 "with contextlib.redirect_stdout(buf):\n"
                 "    rc = main(sys.argv[1:])\n"
                 "rep = json.loads(buf.getvalue())\n"
                 "print(json.dumps({'tau': rep['tau_s'], 'adev': rep['adev_si'], 'rc': rc,\n"
                 "  'wall': time.perf_counter() - t0,\n"
                 "  'rss': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))\n")
    out, wall_ours = _child(ours_code)
    ours = json.loads(out)
    tau = np.array(ours["tau"])
    np.save(folder / "taus.npy", tau)
    ref_code = ("import json, resource, time\n"
                "import numpy as np, h5py, allantools\n"
                f"taus = np.load({str(folder / 'taus.npy')!r})\n"
                "t0 = time.perf_counter()\n"
                "res = []\n"
                f"with h5py.File({str(data)!r}, 'r') as f:\n"
                "    dt = float(f['imu/t'][1] - f['imu/t'][0])\n"
                "    for name in ('dtheta', 'dv'):\n"
                "        for j in range(3):\n"
                "            y = f['imu/' + name][1:, j]\n"
                "            r = (y - y.mean()) / dt      # rates; a constant changes no ADEV\n"
                "            t, ad, _, _ = allantools.oadev(r, rate=1 / dt, data_type='freq',\n"
                "                                           taus=taus)\n"
                "            res.append(ad.tolist())\n"
                "print(json.dumps({'tau': t.tolist(), 'adev': res,\n"
                "  'wall': time.perf_counter() - t0,\n"
                "  'rss': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))\n")
    out, wall_ref = _child(ref_code)
    ref = json.loads(out)
    a, b = np.array(ours["adev"]), np.array(ref["adev"])
    if a.shape != b.shape or not np.allclose(ref["tau"], tau, rtol=1e-12):
        sys.exit(f"tau grids differ: {a.shape} vs {b.shape}")
    rel = np.abs(a / b - 1)
    n = int(round(hours * 3600 * 100))
    print(f"record: {hours:g} h at 100 Hz, {n} samples x 6 channels, {tau.size} taus "
          f"({tau[0]:g} to {tau[-1]:g} s)")
    print(f"max |rins / allantools - 1| over every tau and channel: {rel.max():.3g} "
          f"(at tau = {tau[np.unravel_index(rel.argmax(), rel.shape)[1]]:g} s)")
    print(f"rins allan (whole command, fresh process): {ours['wall']:.1f} s inside, "
          f"{wall_ours:.1f} s wall, peak RSS {ours['rss']:.0f} MiB")
    print(f"allantools.oadev (read + 6 channels): {ref['wall']:.1f} s inside, "
          f"{wall_ref:.1f} s wall, peak RSS {ref['rss']:.0f} MiB")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("what", choices=("presets", "oadev", "bound"))
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--hours", type=float, default=60.0)
    p.add_argument("--folder", default=None, help="where the dataset goes (default: a "
                                                  "temporary folder)")
    a = p.parse_args()
    if a.what == "presets":
        presets(a.seeds)
    elif a.what == "bound":
        bound()
    else:
        if a.folder:
            os.makedirs(a.folder, exist_ok=True)
            oadev(a.hours, a.folder)
        else:
            with tempfile.TemporaryDirectory() as d:
                oadev(a.hours, d)


if __name__ == "__main__":
    main()
