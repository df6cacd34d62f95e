"""The ``sweep:`` block of a scenario (docs/sweep.md): a grid of scenario values and a
number of Monte Carlo runs per grid point.

    sweep:
      grid: {turntable.rate: [2 deg/s, 6 deg/s], site.latitude: [0 deg, 45 deg]}
      runs: 20                  # seeds per grid point; `runs` alone is a Monte Carlo

The grid's product is run, each point with ``runs`` seeds. A grid key is any dotted
value key of the scenario (``imu.gyro.arw``) but ``seed`` (the runs choose it) and the
sweep block's own; each value is written as the key would be written, with its unit.
Each value is checked by applying it as an override to the scenario without its sweep
block, so that a key that does not exist or a value of the wrong unit fails at load time
with the usual one line, naming ``sweep.grid.<KEY>`` and the value.

``Scenario.text`` keeps the sweep block (a SWEEP.h5 describes itself); the scenario of
one run (``rins.sweep.points.run_scenario``) has none. Seeds: run ``k`` of every grid point gets
``run_seed(scenario.seed, k)``, from ``numpy.random.SeedSequence(seed, spawn_key=(k,))``:
it depends on nothing but the base seed and k (not on the worker count or the order),
and the grid points share their k-th noise draws (common random numbers: differences
between points are not buried in seed-to-seed scatter).
"""
import dataclasses
import json
import re
from dataclasses import dataclass

import numpy as np

from ..exceptions import ScenarioError
from .schema import SCHEMA, _convert

MAX_RUNS = 1_000_000        # runs of a whole sweep: one summary row (and journal file) each
FORBIDDEN = ("seed", "sweep")


@dataclass(frozen=True)
class Sweep:
    """The sweep block: ``keys`` (dotted scenario keys), ``written`` (per key the values
    as the user wrote them), ``values`` (per key the values in SI: floats, float arrays,
    or the words/bools as written), ``runs`` (seeds per grid point)."""
    keys: tuple
    written: tuple
    values: tuple
    runs: int

    @property
    def n_points(self):
        """Number of grid points (1 for a pure Monte Carlo)."""
        return int(np.prod([len(v) for v in self.written], dtype=np.int64))

    @property
    def n_runs(self):
        return self.n_points * self.runs

    def point(self, p):
        """Indices into each key's values of grid point ``p`` (the last key fastest)."""
        sizes = [len(v) for v in self.written]
        return tuple(int(i) for i in np.unravel_index(p, sizes)) if sizes else ()

    def locate(self, run):
        """(grid point, Monte Carlo index k) of run number ``run``."""
        return divmod(int(run), self.runs)

    def overrides(self, p):
        """``key=value`` overrides of grid point ``p`` (values as written); a
        ``turntable.rate`` of 0 also sets ``turntable.scheme=none`` (the table at rest)."""
        out, rest = [], []
        for j, (k, i) in enumerate(zip(self.keys, self.point(p))):
            first, *more = _value_overrides(k, self.written[j][i], self.values[j][i])
            out.append(first)
            rest += more            # last: a grid's own scheme key does not undo it
        return out + rest

    def representatives(self, base_scheme):
        """Per grid point, the first grid point of the same scenario (itself if none
        before it is): points that differ only in keys a table at rest does not read
        (``AT_REST_UNREAD``: the rate, accelerations, dwells of another scheme) are the
        same runs, computed once. ``base_scheme``: the turntable scheme of the scenario
        without its sweep block."""
        first, out = {}, []
        scheme_j = self.keys.index("turntable.scheme") if "turntable.scheme" in self.keys \
            else None
        rate_j = self.keys.index("turntable.rate") if "turntable.rate" in self.keys else None
        for p in range(self.n_points):
            idx = self.point(p)
            scheme = self.values[scheme_j][idx[scheme_j]] if scheme_j is not None \
                else base_scheme
            if rate_j is not None and _is_zero(self.values[rate_j][idx[rate_j]]):
                scheme = "none"
            key = tuple(("none" if k == "turntable.scheme" else None)
                        if scheme == "none" and (k in AT_REST_UNREAD or k == "turntable.scheme")
                        else json.dumps(self.written[j][i], sort_keys=True)
                        for j, (k, i) in enumerate(zip(self.keys, idx)))
            out.append(first.setdefault(key, p))
        return out


#: turntable keys that a table at rest (scheme none) does not read
AT_REST_UNREAD = ("turntable.rate", "turntable.accel", "turntable.dwell", "turntable.angle",
                  "turntable.moves", "turntable.inner_axis")


def _is_zero(si):
    return isinstance(si, float) and si == 0.0


def _value_overrides(key, written, si):
    """The overrides of one grid value: ``key=written``, and for a ``turntable.rate`` of 0
    the table at rest (``turntable.scheme=none``), which a rate of 0 is for any scheme."""
    out = [_override(key, written)]
    if key == "turntable.rate" and _is_zero(si):
        out.append("turntable.scheme=none")
    return out


def _override(key, value):
    # JSON is YAML: the override's value is read back exactly as written in the block
    return f"{key}={json.dumps(value)}"


def run_seed(base_seed, k):
    """Seed (0 <= seed < 2**63) of Monte Carlo run k of every grid point."""
    state = np.random.SeedSequence(int(base_seed), spawn_key=(int(k),)).generate_state(
        1, np.uint64)
    return int(state[0] >> np.uint64(1))


def _leaf(key):
    node = SCHEMA
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def read_sweep(r, raw, build):
    """The ``Sweep`` of the scenario being read (None without a sweep block), recorded in
    ``r.effective`` (so in Scenario.text) as written. ``r``: the scenario reader;
    ``raw``: the user's mapping after overrides; ``build(raw_without_sweep, overrides)``:
    builds a Scenario from that mapping with ``key=value`` overrides applied (the check
    of each grid value)."""
    if not r.has("sweep"):
        return None
    block = raw.get("sweep") or {}
    grid = block.get("grid", {})
    runs = block.get("runs", 1)
    if grid is None:
        grid = {}
    if not isinstance(grid, dict):
        raise ScenarioError("sweep.grid", grid, "a mapping {DOTTED.KEY: [values with units]} "
                                                "such as {turntable.rate: [2 deg/s, 6 deg/s]}")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ScenarioError("sweep.runs", runs, "an integer >= 1 (the Monte Carlo runs, "
                                                "seeds, per grid point)")
    base = {k: v for k, v in raw.items() if k != "sweep"}
    # the count first: a grid of 10^6 points is refused before its values are checked
    size = runs
    for vals in grid.values():
        size *= len(vals) if isinstance(vals, list) and vals else 1
    if size > MAX_RUNS:
        raise ScenarioError("sweep.grid", f"{len(grid)} key(s) x {runs} run(s)",
                            f"at most {MAX_RUNS} runs in all (grid points x runs = {size})")
    keys, written, values = [], [], []
    for key, vals in grid.items():
        where = f"sweep.grid.{key}"
        if not isinstance(key, str) or key.split(".")[0] in FORBIDDEN:
            raise ScenarioError(where, vals, "a scenario key other than seed and sweep "
                                             "(the runs choose the seeds)")
        leaf = _leaf(key)
        if isinstance(leaf, dict):
            raise ScenarioError(where, vals, f"a value key, not the section '{key}' (e.g. "
                                             f"{key}.{next(iter(leaf))})")
        if not isinstance(vals, list) or not vals:
            raise ScenarioError(where, vals, "a non-empty list of values, each with its "
                                             "unit, such as [2 deg/s, 6 deg/s]")
        si = []
        for value in vals:
            _check_value(key, value, base, build, leaf)
            si.append(_si(leaf, value, key))
        keys.append(key)
        written.append(tuple(vals))
        values.append(tuple(si))
    sweep = Sweep(tuple(keys), tuple(written), tuple(values), runs)
    if sweep.n_runs > MAX_RUNS:
        raise ScenarioError("sweep.runs", runs, f"at most {MAX_RUNS} runs in all (grid points "
                                                f"x runs = {sweep.n_runs})")
    r.effective["sweep"] = {"grid": {k: list(w) for k, w in zip(keys, written)}, "runs": runs}
    return sweep


def _check_value(key, value, base, build, leaf):
    """Build the scenario with ``key`` set to ``value``; its error, renamed to the grid's
    key, if it is not valid."""
    where = f"sweep.grid.{key}"
    si = None
    if key == "turntable.rate":         # a rate of 0 is checked as the table at rest
        try:
            si = _si(leaf, value, key)
        except ScenarioError as exc:
            raise ScenarioError(where, value, exc.expected) from None
    try:
        build(base, _value_overrides(key, value, si))
    except ScenarioError as exc:
        if exc.key == key or exc.key is None:
            # the override's own wording names the override; here it is a grid value
            raise ScenarioError(where, value, exc.expected.split(" (override ")[0]) from None
        raise ScenarioError(where, value, f"a value with which the scenario is valid ({exc})"
                            ) from None


def _si(leaf, value, key):
    """The SI value of a grid value (checked already): float, float array, or the value."""
    v = _convert(leaf, value, key)
    if isinstance(v, (bool, str)) or v is None:
        return v
    if isinstance(v, (int, float, np.floating)):
        return float(v)
    try:
        return np.asarray(v, dtype=float)
    except (TypeError, ValueError):     # moves, segments: lists of mappings
        return value


def with_seed(sc, seed):
    """``sc`` with another seed (0 <= seed < 2**63), without parsing it again: the seed is
    a leaf no other check depends on; its effective text says the new seed."""
    seed = int(seed)
    if not 0 <= seed < 2 ** 63:
        raise ScenarioError("seed", seed, "an integer >= 0 (below 2**63)")
    text = re.sub(r"^seed: .*$", f"seed: {seed}", sc.text, count=1, flags=re.M)
    return dataclasses.replace(sc, seed=seed, text=text)


__all__ = ["Sweep", "read_sweep", "run_seed", "with_seed"]
