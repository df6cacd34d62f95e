"""The baro-aided vertical channel (navigation.vertical: baro, rins.nav.baro): the loop's
response against the closed-form solution of its linear ODE, and on the shipped voyage a
height error held within the baro's own errors while the free channel diverges, with the
horizontal error of the fixed channel."""
import numpy as np
import pytest
from scipy.linalg import expm

from rins.config import load_scenario, parse_scenario
from rins.core.earth import gravity, radii
from rins.earth import wgs84
from rins.exceptions import ScenarioError
from rins.simulation import simulate
from tests.helpers import SCENARIOS


def test_loop_response_is_the_linear_third_order_loop():
    # an ideal IMU at rest, 10 m of initial height error, a near-perfect baro: the error
    # obeys dh' = dv - k1 dh, dv' = (2 g/R - k2) dh - a, a' = k3 dh (rins.nav.baro), whose
    # solution from [10, 0, 0] is a matrix exponential; the loop runs at 1 Hz, the ODE is
    # continuous: they agree to O(T / tau) = 1 % of the initial error
    tau = 100.0
    sc = parse_scenario(f"""
name: loop
duration: 20 min
navigation: {{vertical: baro, baro_time_constant: {tau} s,
             initial_errors: {{position: [0 m, 0 m, 10 m]}}}}
aiding: {{baro: {{rate: 1 Hz, noise: 1e-6 m}}}}
""")
    assert parse_scenario(sc.text) == sc          # the loop's settings are in the text
    assert sc.navigation.baro_time_constant == tau
    r = simulate(sc)
    e = wgs84()
    lat = sc.site.latitude
    r_m, r_n = radii(e, np.sin(lat))
    g = gravity(e, np.sin(lat), 0.0)
    R = np.sqrt(r_m * r_n)
    k1, k2, k3 = 3 / tau, 3 / tau ** 2 + 2 * g / R, 1 / tau ** 3
    # the free channel's own 2 g / R term: the kernel's gravity falls with height (the
    # radial gradient of normal gravity, 2 g / R to 0.3 %)
    A = np.array([[-k1, 1.0, 0.0], [2 * g / R - k2, 0.0, -1.0], [k3, 0.0, 0.0]])
    expected = np.array([(expm(A * t) @ [10.0, 0.0, 0.0])[0] for t in r.t])
    assert np.abs(r.error["dh"] - expected).max() < 0.1           # 1 % of 10 m
    assert abs(expected[100]) > 1.0                             # the transient is there
    assert np.abs(r.error["dh"][-60:]).max() < 0.05              # and it dies out


@pytest.fixture(scope="module")
def voyage():
    """The shipped voyage, 6 h, navigation-grade IMU: free, fixed and baro channels."""
    out = {}
    for vertical in ("free", "fixed", "baro"):
        sc = load_scenario(SCENARIOS / "ship-dual-axis.yaml", [
            "duration=6 h", "imu.preset=navigation", f"navigation.vertical={vertical}",
            "aiding={baro: {rate: 1 Hz, noise: 0.5 m, bias: 2 m}}", "seed=3"])
        out[vertical] = simulate(sc).error
    return out


def test_baro_holds_the_height_the_free_channel_loses(voyage):
    settled = slice(3600, None)              # after 36 loop time constants
    bound = 3 * 0.5 + 2.0                    # 3 x the baro noise plus its bias
    assert np.abs(voyage["baro"]["dh"][settled]).max() <= bound
    assert np.abs(voyage["free"]["dh"]).max() > 100 * bound


def test_baro_keeps_the_horizontal_error_of_the_fixed_channel(voyage):
    fixed, baro = voyage["fixed"]["horizontal"], voyage["baro"]["horizontal"]
    assert baro.max() <= 1.1 * fixed.max()
    assert baro[-1] <= 1.1 * fixed[-1] + 1.0
    assert voyage["free"]["horizontal"].max() > 2 * fixed.max()


@pytest.mark.parametrize("text, key", [
    ("navigation: {vertical: baro}", "navigation.vertical"),           # no baro stream
    ("navigation: {vertical: baro, baro_time_constant: 0 s}\naiding: {baro: {}}",
     "navigation.baro_time_constant"),
    ("navigation: {vertical: baro, baro_time_constant: 5 s}\naiding: {baro: {}}",
     "navigation.baro_time_constant"),
    ("trajectory: {speed: 5 m/s, segments: [{type: climb, height: 10 m, rate: 1 m/s}]}\n"
     "navigation: {vertical: fixed}", "navigation.vertical"),
])
def test_bad_vertical_input_names_the_key(text, key):
    with pytest.raises(ScenarioError) as e:
        parse_scenario("name: x\nduration: 1 h\n" + text)
    assert e.value.key == key
