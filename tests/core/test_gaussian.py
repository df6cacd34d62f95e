"""The batched kernel's counter-based generator (rins.core.batch): the SplitMix64 hash
against its published output, the counter property, the branch-free Box-Muller normals
against scipy (moments, tails, Kolmogorov-Smirnov), and the polynomials that replace libm."""
import math

import numpy as np
from scipy import stats

from rins.core import batch as B

N_STREAMS = 1 << 16
PAIRS = 8                 # 2^20 normals: the moments to ~1e-3, tails to 4.5 sigma


def _normals(seed=11, k=5):
    streams = np.random.SeedSequence(seed).generate_state(N_STREAMS, np.uint64)
    out = np.empty((2 * PAIRS, N_STREAMS))
    B.draw_normals(streams, np.uint64(k), PAIRS, out)
    return out


def _mix64_numpy(z):
    """SplitMix64's finaliser in numpy (wrapping uint64 arithmetic): the second route."""
    z = np.asarray(z, dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def test_mix64_is_splitmix64():
    # the first output of SplitMix64 seeded with 0 (Vigna's splitmix64.c) is mix64(gamma)
    assert int(B.mix64(np.uint64(0x9E3779B97F4A7C15))) == 0xE220A8397B1DCDAF
    z = np.random.default_rng(1).integers(0, 2**63, 1000, dtype=np.uint64) * np.uint64(2)
    assert np.array_equal([B.mix64(v) for v in z[:50]], _mix64_numpy(z[:50]))


def test_words_are_counter_based():
    # word(stream, k, slot) = mix64(stream + (k SLOTS + slot) gamma): random access
    s, k = np.uint64(123456789), 987654
    with np.errstate(over="ignore"):
        ctr = (np.uint64(k) * np.uint64(B.SLOTS) + np.uint64(4)) * np.uint64(0x9E3779B97F4A7C15)
    assert int(B.word(s, np.uint64(k), 4)) == int(_mix64_numpy(s + ctr))
    # the one-time draws of a stream do not depend on the other streams beside it
    streams = np.random.SeedSequence(5).generate_state(70, np.uint64)
    a, b = np.empty((6, 70)), np.empty((6, 1))
    B.draw_normals(streams, np.uint64(B.ONCE), 3, a)
    B.draw_normals(streams[37:38], np.uint64(B.ONCE), 3, b)
    assert np.array_equal(a[:, 37], b[:, 0])


def test_normal_pairs_are_standard_normal():
    z = _normals().ravel()
    n = z.size
    assert abs(z.mean()) < 5 / np.sqrt(n)
    assert abs(z.var() - 1) < 5 * np.sqrt(2 / n)
    assert abs(stats.skew(z)) < 5 * np.sqrt(6 / n)
    assert abs(stats.kurtosis(z)) < 5 * np.sqrt(24 / n)
    assert stats.kstest(z, "norm").pvalue > 1e-3
    for x in (2.0, 3.0, 4.0, 4.5):
        p = 2 * stats.norm.sf(x)
        assert abs((np.abs(z) > x).mean() - p) < 5 * np.sqrt(p / n) + 1 / n, x
    # the largest |z| a word can give: u >= 2^-41
    assert np.abs(z).max() <= math.sqrt(2 * 41 * math.log(2)) + 1e-12


def test_normals_are_uncorrelated_within_pairs_across_words_and_samples():
    z = _normals()
    n = z.shape[1]
    nxt = _normals(k=6)
    for a, b in ((z[0], z[1]), (z[0], z[2]), (z[1], z[3]), (z[0], nxt[0]), (z[5], nxt[5])):
        assert abs(np.corrcoef(a, b)[0, 1]) < 5 / np.sqrt(n)
    # the pair's angle is uniform on the circle (the octant signs and swap)
    ang = np.arctan2(z[1], z[0])
    assert stats.kstest(ang, "uniform", args=(-np.pi, 2 * np.pi)).pvalue > 1e-3


def test_log_and_sine_polynomials():
    u = np.concatenate([np.random.default_rng(2).uniform(0, 1, 2000),
                        2.0 ** -np.arange(1, 60), [1.0, 0.5 ** 0.5, 2 ** -0.5 * 1.0000001]])
    got = np.array([B.log_unit(x) for x in u])
    assert np.max(np.abs(got - np.log(u))) < 1e-13
    d = np.linspace(-B.DLAT_MAX, B.DLAT_MAX, 4001)
    sc = np.array([B.sin_cos_small(v) for v in d])
    assert np.max(np.abs(sc[:, 0] - np.sin(d))) <= 2 * np.spacing(0.2)
    assert np.max(np.abs(sc[:, 1] - np.cos(d))) <= 2 * np.spacing(1.0)
    x = np.linspace(0.0, 0.00669438, 1001)           # e2 sin^2 L of WGS-84
    got = np.array([B.inv_sqrt_1m(v) for v in x])
    assert np.max(np.abs(got - 1 / np.sqrt(1 - x))) <= 2 * np.spacing(1.0)
    h = np.linspace(-np.pi / 4, np.pi / 4, 2001)
    sc = np.array([B.sin_cos_quarter(v) for v in h])
    assert np.max(np.abs(sc[:, 0] - np.sin(h))) < 1e-12
    assert np.max(np.abs(sc[:, 1] - np.cos(h))) < 1e-12
