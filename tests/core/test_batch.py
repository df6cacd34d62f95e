"""The batched Monte Carlo kernel (rins.core.batch, rins.montecarlo) against the
single-trajectory route: a trajectory's bits do not depend on K, its column, the thread
split or the chunking; fed to rins.core.strapdown.mechanize, its own increments give its
trajectory to round-off; without noise the batch is simulate(); the noise has the
variances the sensor model asks for; what the kernel cannot do is refused."""
import numpy as np
import pytest

import rins
from rins.core import batch as B
from rins.core.strapdown import STATE_SIZE, mechanize
from rins.exceptions import ScenarioError
from rins.montecarlo import BatchPlan, simulate_batch
from tests.helpers import SCENARIOS

PAPER = SCENARIOS / "paper-3.1-rotating.yaml"
NOISY = ["imu.preset=navigation", "imu.accel.bias_random_walk=10 ug/sqrt(h)",
         "imu.gyro.bias_random_walk=0.001 deg/h/sqrt(h)"]


def _sc(duration, extra=()):
    return rins.load_scenario(PAPER, [f"duration={duration}", *extra])


def test_a_trajectory_does_not_depend_on_k_column_threads_or_chunks():
    sc = _sc("300 s", NOISY)
    alone = simulate_batch(sc, [7], threads=1)
    seeds = list(range(100, 170))
    seeds[67] = 7                              # the second tile, the second thread's group
    many = simulate_batch(sc, seeds, threads=2, chunk_size=1000)
    for key, v in alone.error.items():
        assert np.array_equal(v[0], many.error[key][67]), key
    assert np.array_equal(alone.final_state[0], many.final_state[67])
    # and the other trajectories differ (the seed reaches the draws)
    assert not np.array_equal(many.final_state[66], many.final_state[67])


def test_a_trajectory_is_the_mechanization_of_its_own_increments():
    sc = _sc("600 s", NOISY)
    seeds = [3, 4]
    res = simulate_batch(sc, seeds, threads=1)
    plan = BatchPlan(sc, np.array(seeds))
    prev0 = np.stack([plan.rows(B.X_PREV + q) for q in range(6)])
    m = plan.increments(1, sc.n_steps)
    for j in range(len(seeds)):
        state, prev = plan.state0.copy(), prev0[:, j].copy()
        out = np.empty((2, STATE_SIZE))
        mechanize(np.ascontiguousarray(m[:, :3, j]), np.ascontiguousarray(m[:, 3:, j]), sc.dt,
                  plan.earth, plan.ref, plan.vertical, state, prev, 1, sc.n_steps, out)
        got = res.final_state[j]
        # round-off only (the batch's sine, square root and reciprocals are polynomials
        # and products of its own); measured after 60000 updates: 5e-15 on the unit
        # quaternion, 5e-13 m/s, 1.1e-17 rad (0.07 nm) on the position, against errors
        # of 1e-7 rad and 1e-2 m/s
        d = np.abs(got - state)
        print("batch - mechanize: q %.2e, v %.2e m/s, lat/lon %.2e rad"
              % (d[:4].max(), d[4:7].max(), d[7:9].max()))
        assert d[:4].max() < 1e-13
        assert d[4:7].max() < 1e-11
        assert d[7:9].max() < 1e-16


def test_without_noise_the_batch_is_simulate():
    sc = _sc("30 min")                         # the paper's gyro bias, no stochastic term
    res = simulate_batch(sc, 3)
    ref = rins.simulate(sc)
    for j in range(3):
        assert np.array_equal(res.final_state[j], res.final_state[0])
    for key in ("phi", "dv", "dlat", "dlon", "horizontal"):
        d = np.max(np.abs(res.error[key][0] - ref.error[key]))
        rel = d / np.max(np.abs(ref.error[key]))
        print(f"batch - simulate, {key}: {d:.2e} ({rel:.1e} of its largest value)")
        assert rel < 1e-8, key


def test_noise_has_the_sensor_models_variances():
    dt = 0.01
    arw, vrw = 0.01, 50e-6 * 9.80665                 # rad/sqrt(s)-ish and m/s/sqrt(s)-ish
    sc = _sc("60 s", [f"imu.gyro.arw={arw} rad/sqrt(s)", f"imu.accel.vrw={vrw} m/s/sqrt(s)"])
    clean = BatchPlan(_sc("60 s"), np.arange(1)).increments(1, 100)[:, :, 0]
    K = 512
    res = BatchPlan(sc, np.arange(K)).increments(1, 100) - clean[:, :, None]
    n = res.shape[0] * K
    for c, sigma in ((0, arw), (1, arw), (2, arw), (3, vrw), (4, vrw), (5, vrw)):
        got = res[:, c, :].std()
        assert abs(got / (sigma * np.sqrt(dt)) - 1) < 5 / np.sqrt(2 * n), c
    # turn-on bias: one draw per trajectory, constant over the run
    sig_on = 1e-5
    sc = _sc("60 s", [f"imu.gyro.turn_on_bias={sig_on} rad/s"])
    K = 4096
    res = (BatchPlan(sc, np.arange(K)).increments(1, 3) - clean[:3, :, None]) / dt
    assert np.allclose(res[0], res[2], rtol=0, atol=1e-12)
    assert abs(res[0, 0].std() / sig_on - 1) < 5 / np.sqrt(2 * K)
    assert abs(np.corrcoef(res[0, 0], res[0, 1])[0, 1]) < 5 / np.sqrt(K)


def test_markov_states_keep_their_steady_and_random_walk_variances():
    K, n = 4096, 500
    sc = _sc("60 s", ["imu.gyro.bias_instability=0.01 deg/h", "imu.gyro.bias_model=gauss_markov",
                      "imu.gyro.bias_correlation_time=2 s",
                      "imu.accel.bias_random_walk=100 ug/sqrt(h)"])
    plan = BatchPlan(sc, np.arange(K))
    from rins.sensors.processes import gm_components
    g = sc.imu.gyro
    sigma = gm_components("gauss_markov", g.bias_instability[0], g.bias_correlation_time[0])[0][1]
    b0 = plan.rows(B.X_GM)
    assert abs(b0.std() / sigma - 1) < 5 / np.sqrt(2 * K)
    plan.increments(1, n)
    b = plan.rows(B.X_GM)
    assert abs(b.std() / sigma - 1) < 5 / np.sqrt(2 * K)           # stationary
    phi = np.exp(-sc.dt * (n + 1) / g.bias_correlation_time[0])      # from b(-dt)... b(n dt)
    assert abs(np.corrcoef(b0, b)[0, 1] - phi) < 5 / np.sqrt(K)
    q = sc.imu.accel.bias_random_walk[0]
    rw = plan.rows(B.X_RW + 3)                                        # n + 1 innovations
    assert abs(rw.std() / (q * np.sqrt(sc.dt * (n + 1))) - 1) < 5 / np.sqrt(2 * K)


def test_both_sensors_markov_states_are_independent():
    # both sensors with Gauss-Markov states (words of their own, slots 3 + 3 t + m): each
    # keeps its steady variance, the gyro's and the accelerometer's are uncorrelated,
    # and a gyro's states are the same bits whether or not the accelerometer has one
    K, n = 4096, 300
    gyro = ["imu.gyro.bias_instability=0.01 deg/h", "imu.gyro.bias_model=gauss_markov",
            "imu.gyro.bias_correlation_time=2 s"]
    accel = ["imu.accel.bias_instability=50 ug", "imu.accel.bias_model=gauss_markov",
             "imu.accel.bias_correlation_time=3 s"]
    from rins.sensors.processes import gm_components
    both = BatchPlan(_sc("60 s", gyro + accel), np.arange(K))
    alone = BatchPlan(_sc("60 s", gyro), np.arange(K))
    both.increments(1, n)
    alone.increments(1, n)
    sc = _sc("60 s", gyro + accel)
    for c, sensor in ((0, sc.imu.gyro), (1, sc.imu.gyro), (3, sc.imu.accel), (5, sc.imu.accel)):
        i = c % 3
        sigma = gm_components("gauss_markov", sensor.bias_instability[i],
                              sensor.bias_correlation_time[i])[0][1]
        assert abs(both.rows(B.X_GM + c).std() / sigma - 1) < 5 / np.sqrt(2 * K), c
    for g, a in ((0, 3), (1, 4), (2, 5), (0, 5)):
        r = np.corrcoef(both.rows(B.X_GM + g), both.rows(B.X_GM + a))[0, 1]
        assert abs(r) < 5 / np.sqrt(K), (g, a, r)
    for c in range(3):
        assert np.array_equal(both.rows(B.X_GM + c), alone.rows(B.X_GM + c))

@pytest.mark.parametrize("sets, key", [
    (["imu.gyro.quantization=1e-7 rad"], "imu.gyro.quantization"),
    (["imu.accel.scale_factor_asymmetry=100 ppm"], "imu.accel.scale_factor_asymmetry"),
    (["turntable.scheme=four_position"], "turntable.scheme"),
    (["turntable.rate=60 deg/s"], "turntable.rate"),
    (["navigation.algorithm=ignagni", "navigation.samples=2"], "navigation.algorithm"),
    (["navigation.vertical=baro"], "navigation.vertical"),
])
def test_out_of_scope_is_refused_by_key(sets, key):
    with pytest.raises(ScenarioError) as e:
        simulate_batch(_sc("60 s", sets), 2)
    assert e.value.key == key


def test_a_moving_vehicle_is_refused():
    sc = rins.load_scenario(SCENARIOS / "ship-dual-axis.yaml", ["duration=60 s"])
    with pytest.raises(ScenarioError) as e:
        simulate_batch(sc, 2)
    assert e.value.key == "trajectory"


def test_the_batch_spread_is_simulates_spread():
    """The same statistics by two generators: 128 batch trajectories against 128 runs of
    simulate() (xoshiro256++ streams, ziggurat normals), final errors after 10 min of the
    navigation preset; the variance ratios within the F test's two-sided 99.9 % bounds."""
    from scipy import stats
    sc = _sc("10 min", ["imu.preset=navigation"])
    n = 128
    mc = simulate_batch(sc, n, series=False)
    single = [rins.simulate(rins.with_overrides(sc, [f"seed={s}"])) for s in range(n)]
    lo, hi = stats.f.ppf([0.0005, 0.9995], n - 1, n - 1)
    for key, col in (("phi", 2), ("phi", 0), ("dv", 0), ("dlat", None)):
        a = mc.final[key] if col is None else mc.final[key][:, col]
        b = np.array([r.error[key][-1] if col is None else r.error[key][-1, col] for r in single])
        assert lo < a.var() / b.var() < hi, (key, col, a.var() / b.var())
