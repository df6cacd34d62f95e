"""Each family's candidates stay within the table's limits and build a turntable."""
import math

import pytest

from rins.config.design import FAMILIES, Table
from rins.design.families import accel_for, candidates
from rins.truth.turntable import from_config

DEG = math.pi / 180


@pytest.mark.parametrize("family", FAMILIES)
def test_candidates_within_the_table_limits(family):
    table = Table(2, 12 * DEG, 15 * DEG, 7.0)
    cands = candidates(family, table, min_ramp=0.2)
    assert cands
    for c in cands:
        cfg = c.config
        for m in cfg.get("moves", [cfg]):
            if "rate" in m:
                assert 0 < abs(m["rate"]) <= table.max_rate * (1 + 1e-12)
            if "accel" in m:
                assert 0 < m["accel"] <= table.max_accel
                assert 1.875 * m["rate"] / m["accel"] >= 0.2 * (1 - 1e-9)   # the ramp
            if "dwell" in m and family != "none":
                assert m["dwell"] >= table.min_dwell
        from_config(cfg)                 # a turntable the simulator builds
    if family == "continuous":
        assert max(c.config["rate"] for c in cands) == pytest.approx(12 * DEG)


def test_a_single_axis_table_has_no_dual_axis_candidate():
    table = Table(1, 20 * DEG, 20 * DEG, 5.0)
    assert candidates("dual_axis_16", table) == []
    assert all(c.config["moves"][2]["axis"] == "outer" for c in candidates("moves", table))
    orders = {c.config["scheme"] for c in candidates("dual_axis_16", Table(2, 20 * DEG, 20 * DEG, 5.0))}
    assert orders == {"dual_axis_16", "dual_axis_16_psins"}


def test_accel_lowered_for_a_short_ramp():
    table = Table(1, 20 * DEG, 20 * DEG, 5.0)
    a = accel_for(1 * DEG, table, 0.2)
    assert a <= 1.875 * 1 * DEG / 0.2 and a > 0.99 * 1.875 * 1 * DEG / 0.2
    assert accel_for(20 * DEG, table, 0.2) == pytest.approx(20 * DEG)
