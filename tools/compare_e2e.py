"""End-to-end time of ``rins run`` against an earlier commit, interleaved so that both see
the same load: a git worktree of REV in a temporary folder (its own numba cache, warmed
first), then PAIRS alternating runs of the same scenario in each tree; prints every wall
and user time, the medians and the best, and their ratios.

    python -m tools.compare_e2e REV [--pairs 7] [--scenario scenarios/paper-3.1-rotating.yaml]
"""
import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _run(tree, scenario, out, cache):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
    t0 = time.perf_counter()
    # -m from the tree's own folder: its rins, not the installed one
    subprocess.run([sys.executable, "-m", "rins.cli", "run", scenario, "-o", str(out),
                    "--force", "-q"], cwd=tree, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    return wall, resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - before


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev")
    ap.add_argument("--pairs", type=int, default=7)
    ap.add_argument("--scenario", default="scenarios/paper-3.1-rotating.yaml")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "base"
        subprocess.run(["git", "worktree", "add", "--detach", "-f", str(base), args.rev],
                       cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        try:
            trees = {"base": (base, Path(tmp) / "cache"),
                     "this": (ROOT, Path(os.environ.get("NUMBA_CACHE_DIR",
                                                        ROOT / ".numba_cache")))}
            for tree, cache in trees.values():             # warm each cache
                _run(tree, args.scenario, Path(tmp) / "w.h5", cache)
            times = {k: [] for k in trees}
            for _ in range(args.pairs):
                for name, (tree, cache) in trees.items():
                    times[name].append(_run(tree, args.scenario, Path(tmp) / f"{name}.h5",
                                            cache))
                    print(f"{name}: {times[name][-1][0]:.2f} s wall, "
                          f"{times[name][-1][1]:.2f} s user")
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=ROOT,
                           stdout=subprocess.DEVNULL)
    med = {k: statistics.median(w for w, _ in v) for k, v in times.items()}
    best = {k: min(w for w, _ in v) for k, v in times.items()}
    user = {k: statistics.median(u for _, u in v) for k, v in times.items()}
    print(f"{args.scenario}, {args.pairs} interleaved pairs, load average "
          f"{os.getloadavg()[0]:.2f}: median {med['this']:.2f} s vs {med['base']:.2f} s at "
          f"{args.rev} ({med['this'] / med['base']:.3f}x), best {best['this']:.2f} vs "
          f"{best['base']:.2f} s ({best['this'] / best['base']:.3f}x), user "
          f"{user['this']:.2f} vs {user['base']:.2f} s")


if __name__ == "__main__":
    main()
