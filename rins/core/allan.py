"""Overlapping Allan variance kernels (numba), beside ``rins.sensors.allan``.

One channel at a time: ``y`` (n,) the per-sample increments of a rate [rad or m/s per
sample of h seconds] with a constant ``mean`` taken off (it changes no Allan variance and
keeps the phase small, so the second differences lose no digits), the phase
x_0 = 0, x_k = sum_{i<k} (y_i - mean) [rad, m/s], and for each averaging factor m the
overlapping estimator of IEEE Std 1139 / 952 on the N = n + 1 phase points,

    sum_{k=0}^{N-2m-1} (x_{k+2m} - 2 x_{k+m} + x_k)^2,

which ``rins.sensors.allan`` divides by 2 (m h)^2 (N - 2m). O(N) per m, no temporaries:
the phase overwrites the increments it is made of.
"""
from numba import njit

BLOCK = 4096    # terms summed before they join the total: rounding grows with the block
                # length, not with N (a plain running sum of 2e7 terms loses ~N eps)


@njit(cache=True, nogil=True, error_model="numpy", fastmath=False)
def phase(x, mean):
    """In place: x (n + 1,) holds the increments y in x[1:]; on return the phase
    [rad, m/s] x_0 = 0, x_k = sum_{i<k} (y_i - mean), summed with Neumaier's compensation
    (the phase of a 2e7-sample record keeps ~1e-16 of its size). In place, so that a
    channel costs 8 bytes a sample."""
    s = 0.0
    c = 0.0
    for i in range(1, x.shape[0]):
        v = x[i] - mean
        t = s + v
        if abs(s) >= abs(v):
            c += (s - t) + v
        else:
            c += (v - t) + s
        s = t
        x[i] = s + c
    x[0] = 0.0


@njit(cache=True, nogil=True, error_model="numpy", fastmath=False)
def second_difference_sums(x, ms, out):
    """out[j] = sum_k (x_{k+2m} - 2 x_{k+m} + x_k)^2 for m = ms[j] (x the phase, (N,))."""
    N = x.shape[0]
    for j in range(ms.shape[0]):
        m = ms[j]
        total = 0.0
        part = 0.0
        cnt = 0
        for k in range(N - 2 * m):
            d = x[k + 2 * m] - 2.0 * x[k + m] + x[k]
            part += d * d
            cnt += 1
            if cnt == BLOCK:
                total += part
                part = 0.0
                cnt = 0
        out[j] = total + part
