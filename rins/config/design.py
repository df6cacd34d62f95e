"""The ``design:`` block of a budget (docs/design.md): the turntable's limits, the scheme
families to search, the metric, the Monte Carlo confirmation.

    design:
      table: {axes: 1, max_rate: 20 deg/s, max_accel: 20 deg/s^2, min_dwell: 5 s}
      families: [continuous, reversing, four_position, eight_position, dual_axis_16, moves]
      metric: final_horizontal
      confirm: {runs: 50}
      finalists: 5

``read_design(raw)`` takes the budget's YAML mapping (after ``--set`` overrides) and
returns a ``Design`` in SI (rad/s, rad/s^2, s) or raises ScenarioError naming the key, the
value and what was expected. The keys are in ``rins.config.schema.SCHEMA["design"]`` (an
unknown key is refused by the scenario reader with the others); this module checks the
values and what they must mean together.
"""
from dataclasses import dataclass

from ..exceptions import ScenarioError
from .schema import SCHEMA, _convert

#: the scheme families of the search (rins.design.families); dual_axis_16 searches both
#: 16-position orders (the plain one and PSINS' improved one)
FAMILIES = ("none", "continuous", "reversing", "four_position", "eight_position",
            "dual_axis_16", "moves")
#: families that need a second (inner) gimbal axis
DUAL_AXIS_FAMILIES = ("dual_axis_16",)
#: what the runs are ranked by: SI units (m, rad)
METRICS = {"final_horizontal": "m", "peak_horizontal": "m", "final_heading": "rad",
           "cep50": "m"}
MAX_RUNS = 10_000           # Monte Carlo runs per finalist
MAX_FINALISTS = 50


@dataclass(frozen=True)
class Table:
    """The turntable's limits: ``axes`` (1: the outer axis only; 2: outer and inner),
    ``max_rate`` [rad/s], ``max_accel`` [rad/s^2], ``min_dwell`` [s] (the shortest stop
    at an indexing position, for the encoders and the servo to settle)."""
    axes: int
    max_rate: float
    max_accel: float
    min_dwell: float


@dataclass(frozen=True)
class Design:
    """The design block in SI: ``table`` (Table), ``families`` (tuple of FAMILIES),
    ``metric`` (a METRICS key), ``runs`` (Monte Carlo runs per finalist), ``finalists``;
    ``written``: the block as written (for DESIGN.h5)."""
    table: Table
    families: tuple
    metric: str
    runs: int
    finalists: int
    written: dict


def _count(value, key, lo, hi, what):
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ScenarioError(key, value, f"an integer from {lo} to {hi} ({what})")
    return value


def read_design(raw):
    """The ``Design`` of budget mapping ``raw`` (a loaded YAML mapping, overrides applied),
    or ScenarioError (one line) for a missing block or a bad value."""
    block = (raw or {}).get("design")
    if not isinstance(block, dict):
        raise ScenarioError("design", "nothing" if block is None else block,
                            "a design block such as 'design: {table: {axes: 1, max_rate: "
                            "20 deg/s}, families: [reversing, four_position]}' (docs/design.md)")
    leaves = SCHEMA["design"]["table"]
    table_raw = block.get("table") or {}
    if not isinstance(table_raw, dict):
        raise ScenarioError("design.table", table_raw, "a mapping {axes, max_rate, max_accel, "
                                                       "min_dwell}")
    axes = table_raw.get("axes", 1)
    if axes not in (1, 2) or isinstance(axes, bool):
        raise ScenarioError("design.table.axes", axes, "1 (a single-axis table) or 2 (a "
                                                       "dual-axis table)")
    si = {}
    for k in ("max_rate", "max_accel", "min_dwell"):
        value = table_raw.get(k, leaves[k].default)
        si[k] = _convert(leaves[k], value, f"design.table.{k}")
    for k in ("max_rate", "max_accel"):
        if not si[k] > 0:
            raise ScenarioError(f"design.table.{k}", table_raw.get(k),
                                "a value > 0 (the table must turn)")
    if si["min_dwell"] < 0:
        raise ScenarioError("design.table.min_dwell", table_raw.get("min_dwell"),
                            "a time >= 0 such as '5 s'")
    table = Table(int(axes), si["max_rate"], si["max_accel"], si["min_dwell"])

    families = block.get("families")
    if families is None:
        # the table at rest among them: a budget can be one that rotation makes worse
        families = [f for f in FAMILIES if axes == 2 or f not in DUAL_AXIS_FAMILIES]
    if not isinstance(families, list) or not families:
        raise ScenarioError("design.families", families, f"a non-empty list of families "
                                                         f"from: {', '.join(FAMILIES)}")
    for f in families:
        if f not in FAMILIES:
            raise ScenarioError("design.families", f, f"a family from: {', '.join(FAMILIES)}")
    if len(set(families)) != len(families):
        raise ScenarioError("design.families", families, "each family once")
    metric = block.get("metric", "final_horizontal")
    if metric not in METRICS:
        raise ScenarioError("design.metric", metric, f"one of: {', '.join(METRICS)}")
    confirm = block.get("confirm") or {}
    if not isinstance(confirm, dict):
        raise ScenarioError("design.confirm", confirm, "a mapping such as {runs: 50}")
    runs = _count(confirm.get("runs", 50), "design.confirm.runs", 1, MAX_RUNS,
                  "the Monte Carlo runs per finalist")
    finalists = _count(block.get("finalists", 5), "design.finalists", 1, MAX_FINALISTS,
                       "the candidates the Monte Carlo confirms")
    return Design(table, tuple(families), metric, runs, finalists, block)
