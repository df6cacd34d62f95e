"""Earth models against published WGS-84 values and the spherical limit."""
import os

import numpy as np
import pytest

from rins import earth


def test_wgs84_normal_gravity_at_equator_and_pole():
    e = earth.wgs84()
    assert earth.gravity(e, 0.0, 0.0) == pytest.approx(9.7803253359, abs=1e-10)
    assert earth.gravity(e, 1.0, 0.0) == pytest.approx(9.8321849378, abs=1e-9)


def test_wgs84_free_air_gradient():
    # textbook free-air gradient ~ -3.086e-6 s^-2 at mid latitudes
    e = earth.wgs84()
    s = np.sin(np.radians(45))
    grad = (earth.gravity(e, s, 100.0) - earth.gravity(e, s, 0.0)) / 100.0
    assert grad == pytest.approx(-3.086e-6, rel=3e-3)


def test_wgs84_radii():
    e = earth.wgs84()
    r_m, r_n = earth.radii(e, 0.0)
    a, e2 = 6378137.0, 6.69437999014e-3
    assert r_n == pytest.approx(a, abs=1e-6)
    assert r_m == pytest.approx(a * (1 - e2), abs=1e-3)
    r_m, r_n = earth.radii(e, 1.0)     # at the pole both equal a^2/b
    b = a * (1 - 1 / 298.257223563)
    assert r_m == pytest.approx(a * a / b, rel=1e-12)
    assert r_n == pytest.approx(a * a / b, rel=1e-12)


def test_spherical_is_constant():
    e = earth.spherical(6.4e6, 9.8)
    for s in (0.0, 0.5, 0.99):
        assert earth.radii(e, s) == (6.4e6, 6.4e6)
        assert earth.gravity(e, s, 1000.0) == 9.8


def test_array_radii_match_kernel():
    e = earth.wgs84()
    s = np.linspace(-0.99, 0.99, 7)
    rm, rn = earth.radii_array(e, s)
    for i, si in enumerate(s):
        assert (rm[i], rn[i]) == pytest.approx(earth.radii(e, si), rel=1e-15)


def test_the_python_layer_formulas_are_the_kernels_to_the_bit():
    # rins.earth.radii and gravity run the kernels' formulas as Python (no compile for a
    # few scalar calls); the compiled kernels, which the mechanization calls, must give
    # the same bits
    from rins.core import earth as kernels
    rng = np.random.default_rng(7)
    for e in (earth.wgs84(), earth.spherical()):
        for s, h in zip(rng.uniform(-1.0, 1.0, 200), rng.uniform(-500.0, 12000.0, 200)):
            assert earth.radii(e, s) == kernels.radii(e, s)
            assert earth.gravity(e, s, h) == kernels.gravity(e, s, h)


_CALLEE_FIRST = """
import os

import numpy as np
from rins import earth
from rins.core import earth as kernels
from rins.core.strapdown import STATE_SIZE, mechanize
# the contracting mechanization compiled first: radii and gravity compile as its callees
n = 8
state = np.zeros(STATE_SIZE)
state[0] = 1.0
mechanize(np.full((n, 3), 1e-6), np.full((n, 3), 1e-4), 0.01, earth.wgs84(),
          np.array([0.5, 0.1, 0.0]), 0, state, np.zeros(6), 1, 1, np.empty((n + 1, STATE_SIZE)))
rng = np.random.default_rng(3)
e = earth.wgs84()
bad = 0
for s, h in zip(rng.uniform(-1.0, 1.0, 2000), rng.uniform(-500.0, 12000.0, 2000)):
    bad += earth.gravity(e, s, h) != kernels.gravity(e, s, h)
    bad += earth.radii(e, s) != kernels.radii(e, s)
print(bad)
"""


def test_a_kernel_compiled_as_a_contracting_kernels_callee_keeps_its_bits(tmp_path):
    # numba gives a kernel without an explicit fastmath the flags of the kernel that first
    # compiles it as a callee: radii and gravity say fastmath=False, so compiled first
    # inside the mechanization (fastmath "contract") they are still the plain formulas
    import subprocess
    import sys
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-c", _CALLEE_FIRST], env=env, capture_output=True,
                       text=True, check=True)
    assert r.stdout.split() == ["0"], r.stdout
