"""The sweep block: grid, runs, the one-line refusals, the effective text, run scenarios
and seeds that depend only on the base seed and the Monte Carlo index."""
import numpy as np
import pytest

import rins
from rins.config.sweep import run_seed
from rins.sweep.points import run_scenario
from rins.constants import DEG_RAD
from rins.exceptions import ScenarioError
from tests.sweep.helpers import scenario

GRID = ("{grid: {turntable.rate: [2 deg/s, 6 deg/s], site.latitude: [0 deg, 45 deg, 60 deg]}, "
        "runs: 3}")


def test_grid_product_values_in_si_and_runs_per_point():
    sc = rins.parse_scenario(scenario(GRID))
    sw = sc.sweep
    assert sw.keys == ("turntable.rate", "site.latitude")
    assert sw.n_points == 6 and sw.n_runs == 18
    np.testing.assert_allclose(sw.values[0], np.array([2, 6]) * DEG_RAD)
    np.testing.assert_allclose(sw.values[1], np.array([0, 45, 60]) * DEG_RAD)
    # run 13 = point 4 (rate index 1, latitude index 1), Monte Carlo index 1
    assert sw.locate(13) == (4, 1)
    run = run_scenario(sc, 4, 1)
    assert run.turntable.rate == pytest.approx(6 * DEG_RAD)
    assert run.site.latitude == pytest.approx(45 * DEG_RAD)
    assert run.seed == run_seed(sc.seed, 1) and run.sweep is None
    assert "sweep" not in run.text and "sweep:" in sc.text
    assert rins.parse_scenario(sc.text) == sc           # the text keeps the block


def test_runs_alone_is_a_monte_carlo_and_seeds_come_from_seed_sequence():
    sc = rins.parse_scenario(scenario("{runs: 4}"))
    assert sc.sweep.n_points == 1 and sc.sweep.n_runs == 4 and sc.sweep.keys == ()
    seeds = [run_scenario(sc, 0, k).seed for k in range(4)]
    expected = [int(np.random.SeedSequence(11, spawn_key=(k,)).generate_state(1, np.uint64)[0])
                >> 1 for k in range(4)]
    assert seeds == expected and len(set(seeds)) == 4
    assert all(0 <= s < 2 ** 63 for s in seeds)
    # the k-th seed does not depend on how many runs there are (nor on any order)
    bigger = rins.parse_scenario(scenario("{runs: 40}"))
    assert [run_scenario(bigger, 0, k).seed for k in range(4)] == seeds


def test_no_sweep_block_leaves_the_scenario_as_it_was():
    text = scenario("{runs: 2}").replace("sweep: {runs: 2}\n", "")
    sc = rins.parse_scenario(text)
    assert sc.sweep is None and "sweep" not in sc.text
    assert rins.parse_scenario(text, ["sweep.runs=5"]).sweep.n_runs == 5


@pytest.mark.parametrize("block, key, phrase", [
    ("{grid: {turntable.rat: [2 deg/s]}}", "sweep.grid.turntable.rat", "a known key"),
    ("{grid: {nothing.here: [1]}}", "sweep.grid.nothing.here", "a known key"),
    ("{grid: {turntable.rate: [2 deg/s, 3 m]}}", "sweep.grid.turntable.rate", "angular rate"),
    ("{grid: {imu.gyro.arw: [1 deg/h]}}", "sweep.grid.imu.gyro.arw", "angle random walk"),
    ("{runs: 0}", "sweep.runs", "an integer >= 1"),
    ("{runs: -3}", "sweep.runs", "an integer >= 1"),
    ("{runs: 2.5}", "sweep.runs", "an integer >= 1"),
    ("{grid: {seed: [1, 2]}}", "sweep.grid.seed", "other than seed"),
    ("{grid: {imu.gyro: [1]}}", "sweep.grid.imu.gyro", "not the section"),
    ("{grid: {turntable.rate: 2 deg/s}}", "sweep.grid.turntable.rate", "non-empty list"),
    ("{grid: {turntable.rate: []}}", "sweep.grid.turntable.rate", "non-empty list"),
    ("{grid: [1, 2]}", "sweep.grid", "a mapping"),
    ("{rnus: 3}", "sweep.rnus", "a known key"),
    ("{grid: {imu_rate: [1 Hz]}}", "sweep.grid.imu_rate", "turntable.rate"),
])
def test_bad_sweep_blocks_are_one_line_naming_the_key_and_value(block, key, phrase):
    with pytest.raises(ScenarioError) as e:
        rins.parse_scenario(scenario(block))
    assert e.value.key == key
    msg = str(e.value)
    assert "\n" not in msg and phrase in msg, msg


def test_a_run_scenario_is_the_point_parsed_with_its_seed():
    from rins.config.sweep import with_seed
    from rins.sweep.points import point_scenario
    sc = rins.parse_scenario(scenario(GRID))
    run = run_scenario(sc, 5, 2)
    parsed = rins.parse_scenario(point_scenario(sc, 5).text, [f"seed={run_seed(11, 2)}"])
    assert run == parsed and run.text == parsed.text
    with pytest.raises(ScenarioError):
        with_seed(run, -1)
