"""rins.nav.error_series: the Euler angles a caller has already give the bits of the ones
navigation_errors would compute itself."""
import numpy as np

from rins import earth
from rins.nav.error_series import euler_angles, navigation_errors


def _states(rng, n):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q_b = rng.normal(size=(n, 4))
    q_b /= np.linalg.norm(q_b, axis=1, keepdims=True)
    return {"q_s_n": q, "q_b_n": q_b, "v_n": rng.normal(size=(n, 3)),
            "dlat": rng.normal(scale=1e-6, size=n), "dlon": rng.normal(scale=1e-6, size=n),
            "h": rng.normal(size=n)}


def test_given_euler_angles_give_the_same_bits():
    rng = np.random.default_rng(7)
    truth, nav = _states(rng, 500), _states(rng, 500)
    e = earth.wgs84()
    plain = navigation_errors(truth, nav, e, 0.5, 1.9)
    given = navigation_errors(truth, nav, e, 0.5, 1.9,
                              euler=(euler_angles(truth["q_b_n"]), euler_angles(nav["q_b_n"])))
    assert plain.keys() == given.keys()
    for k in plain:
        assert plain[k].tobytes() == given[k].tobytes(), k
    # and they are used: other angles give other errors
    other = navigation_errors(truth, nav, e, 0.5, 1.9,
                              euler=(euler_angles(nav["q_b_n"]), euler_angles(nav["q_b_n"])))
    assert not other["euler"].any() and plain["euler"].any()
