"""The parameter space of each scheme family within a table's limits (docs/design.md).

A ``Candidate`` is one scheme with its parameters: ``written``, the ``turntable:`` block as
a scenario writes it (values with units, ready to paste), and ``config``, the same block
in SI for ``rins.truth.turntable.from_config``. ``candidates(family, table)`` lists a
family's candidates:

* ``none``: the table at rest;
* ``continuous``: the rate (the table's rates up to ``max_rate``);
* ``reversing``: the rate and the swing (360 or 720 deg each way), the dwell;
* ``four_position``, ``eight_position``: the rate and the dwell at each position;
* ``dual_axis_16``: both 16-position orders (``dual_axis_16``, PSINS' improved
  ``dual_axis_16_psins``), the rate and the dwell (a table with ``axes: 2``);
* ``moves``: custom sequences as ``moves`` lists: the two-position flip (+180, -180 deg)
  and, on two axes, the four-attitude sequence O+ I+ O- I- (each 180 deg).

Every move accelerates at the table's ``max_accel`` (lowered where the ramp would last
less than ``min_ramp``, two IMU samples in a search); every dwell is at least
``min_dwell``. Units: SI inside (rad, rad/s, rad/s^2, s), degrees and seconds written.
"""
import math
from dataclasses import dataclass, field

#: deg/s: the rates a search tries (the table's max_rate is added)
RATES_DEG_S = (1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 60.0)
#: s: the dwells a search tries (the table's min_dwell is added, shorter ones dropped)
DWELLS_S = (5.0, 10.0, 30.0, 60.0, 300.0)
#: deg: the swings of the reversing family, each way
SWINGS_DEG = (360.0, 720.0)
MIN_RATE_DEG_S = 0.5        # a slower table is no modulation within a mission

_DEG = math.pi / 180.0


def _fmt(x):
    return f"{x:.6g}"


@dataclass(frozen=True)
class Candidate:
    """One scheme: ``family``, ``label`` (scheme and parameters in words), ``written``
    (the turntable block with units), ``config`` (SI, for ``from_config``), ``params``
    (rate [rad/s], dwell [s], swing [rad] where they apply)."""
    family: str
    label: str
    written: dict
    config: dict
    params: dict = field(default_factory=dict)


def rates(table):
    """The rates [rad/s] a search tries on ``table`` (rins.config.design.Table)."""
    top = table.max_rate / _DEG
    out = sorted({r for r in RATES_DEG_S if r <= top + 1e-9} | ({top} if top >= MIN_RATE_DEG_S
                                                                 else set()))
    return [r * _DEG for r in out if r >= MIN_RATE_DEG_S]


def dwells(table):
    """The dwells [s] a search tries: min_dwell and the longer of DWELLS_S."""
    return sorted({table.min_dwell} | {d for d in DWELLS_S if d > table.min_dwell})


def accel_for(rate, table, min_ramp):
    """rad/s^2: the table's max_accel, lowered so that the ramp to ``rate`` (1.875 rate /
    accel, docs/schemes.md) lasts at least ``min_ramp`` s (the simulation needs a ramp of
    a sample or more); rounded down to 3 significant digits in deg/s^2."""
    a = min(table.max_accel, 1.875 * rate / min_ramp) if min_ramp > 0 else table.max_accel
    deg = a / _DEG
    e = math.floor(math.log10(deg)) - 2
    return math.floor(deg / 10 ** e) * 10 ** e * _DEG


def _base(family, scheme, rate, table, dwell=None, min_ramp=0.0):
    accel = accel_for(rate, table, min_ramp)
    written = {"scheme": scheme, "rate": f"{_fmt(rate / _DEG)} deg/s",
               "accel": f"{_fmt(accel / _DEG)} deg/s^2"}
    config = {"scheme": scheme, "rate": rate, "accel": accel}
    if dwell is not None:
        written["dwell"] = f"{_fmt(dwell)} s"
        config["dwell"] = dwell
    return written, config


def _moves(seq, rate, dwell, table, min_ramp=0.0):
    """(written, SI) moves lists of ``seq`` [(axis, angle deg)], a dwell after each."""
    w, s = [], []
    accel = accel_for(rate, table, min_ramp)
    for axis, angle in seq:
        w.append({"axis": axis, "angle": f"{_fmt(angle)} deg", "rate": f"{_fmt(rate / _DEG)} deg/s",
                  "accel": f"{_fmt(accel / _DEG)} deg/s^2"})
        s.append({"axis": axis, "angle": angle * _DEG, "rate": rate, "accel": accel})
        if dwell > 0:
            w.append({"dwell": f"{_fmt(dwell)} s"})
            s.append({"dwell": dwell})
    return w, s


#: the custom sequences of the moves family: name -> (axes needed, [(axis, angle deg)])
SEQUENCES = {"two-position flip": (1, [("outer", 180.0), ("outer", -180.0)]),
             "four-attitude dual-axis": (2, [("outer", 180.0), ("inner", 180.0),
                                             ("outer", -180.0), ("inner", -180.0)])}


def candidates(family, table, min_ramp=0.0):
    """The candidates of ``family`` within ``table``'s limits (an empty list when the
    table cannot run the family: a dual-axis family on one axis, a rate below
    MIN_RATE_DEG_S); ``min_ramp`` [s]: the shortest ramp of a move (see ``accel_for``)."""
    out = []
    if family == "none":
        return [Candidate("none", "none", {"scheme": "none"}, {"scheme": "none"})]
    if family == "dual_axis_16" and table.axes < 2:
        return []
    for w in rates(table):
        r = f"{_fmt(w / _DEG)} deg/s"
        if family == "continuous":
            written, config = _base(family, "continuous", w, table)
            del written["accel"], config["accel"]
            out.append(Candidate(family, f"continuous {r}", written, config, {"rate": w}))
            continue
        for d in dwells(table):
            if family == "reversing":
                for swing in SWINGS_DEG:
                    written, config = _base(family, "reversing", w, table, d, min_ramp)
                    written["angle"] = f"{_fmt(swing)} deg"
                    config["angle"] = swing * _DEG
                    out.append(Candidate(family, f"reversing +-{_fmt(swing)} deg at {r}, "
                                                 f"dwell {_fmt(d)} s", written, config,
                                         {"rate": w, "dwell": d, "swing": swing * _DEG}))
            elif family in ("four_position", "eight_position"):
                written, config = _base(family, family, w, table, d, min_ramp)
                out.append(Candidate(family, f"{family} at {r}, dwell {_fmt(d)} s", written,
                                     config, {"rate": w, "dwell": d}))
            elif family == "dual_axis_16":
                for scheme in ("dual_axis_16", "dual_axis_16_psins"):
                    written, config = _base(family, scheme, w, table, d, min_ramp)
                    out.append(Candidate(family, f"{scheme} at {r}, dwell {_fmt(d)} s",
                                         written, config, {"rate": w, "dwell": d}))
            elif family == "moves":
                for name, (axes, seq) in SEQUENCES.items():
                    if axes > table.axes:
                        continue
                    mw, ms = _moves(seq, w, d, table, min_ramp)
                    out.append(Candidate(family, f"moves ({name}) at {r}, dwell {_fmt(d)} s",
                                         {"scheme": "moves", "moves": mw},
                                         {"scheme": "moves", "moves": ms},
                                         {"rate": w, "dwell": d, "swing": math.pi}))
            else:
                raise ValueError(f"unknown family {family!r}")
    return out
