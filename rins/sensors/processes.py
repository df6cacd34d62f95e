"""The stochastic bias processes: exact discrete forms and Allan-variance signatures.

All SI: rates in rad/s (gyro) or m/s^2 (accelerometer), h the sample interval [s],
tau the averaging time [s]. docs/sensors.md derives every line.

* ``gauss_markov_step(h, T, sigma)``: first-order Gauss-Markov bias b' = -b/T + w with
  steady standard deviation sigma. Exactly, b_k = phi b_{k-1} + sw w_k with
  phi = exp(-h/T), sw = sigma sqrt(1 - phi^2), and the sample's integral
  I_k = int b dt = a b_{k-1} + c b_k + r_k, where r_k (variance vr) is independent of
  every state and of every other sample (the process is Markov: given the end points of
  a sample, its inside is independent of the rest). So one normal per state per sample
  is exact, and the r_k join the white noise.
* ``random_walk_step(h, K)``: the limit T -> inf with q = K^2: trapezoid a = c = h/2,
  vr = K^2 h^3 / 12 (the Brownian bridge).
* ``ALLAN_GM_PEAK``: the Allan deviation of a Gauss-Markov process peaks at
  0.6174 sigma at tau = 1.893 T; ``bias_instability`` B sets sigma = 0.664 B / 0.6174 so
  that the peak is the IEEE Std 952 floor 0.664 B.
* ``FLICKER_RATIOS``, ``FLICKER_WEIGHTS``: the flicker-like sum of three Gauss-Markov
  processes (T, T/10, T/100) whose Allan deviation is 0.664 B within -1.8/+0.7 % over
  tau in [T/50, 2 T] (and within 10 % over [T/96, 3.4 T]).
* ``WIDE_RATIOS``, ``WIDE_WEIGHTS``: ``flicker_wide``, three Gauss-Markov processes (T,
  T/55.9, T/3089) whose Allan deviation stays within 1.00-1.26 x 0.664 B over tau in
  [1.79e-4 T, 6.13 T] (4.5 decades; the presets whose white noise meets the floor
  decades below their longest tau).
* ``avar_*``: the Allan variance of each term, for the datasheet lines of ``rins allan``.
"""
import math

import numpy as np

ALLAN_FLOOR = 0.664                 # IEEE Std 952: flicker floor = 0.664 B (sqrt(2 ln 2 / pi))
ALLAN_GM_PEAK = 0.6173642831444356  # max over tau of sigma_A(tau) / sigma, Gauss-Markov
ALLAN_GM_PEAK_AT = 1.8926173792845997   # its tau / T
FLICKER_RATIOS = (1.0, 0.1, 0.01)   # correlation times of the sum, / bias_correlation_time
FLICKER_WEIGHTS = (2.1145, 1.5119, 2.0522)  # sigma_m^2 / (0.664 B)^2 (least squares, >= 0)
# the wide flicker-like sum: three Gauss-Markov processes (T, T/55.9, T/3089), variances
# chosen (minimax of log sigma_A over 4.5 decades, then scaled) so that the Allan deviation
# never falls below 0.664 B over tau in [1.79e-4 T, 6.13 T] and peaks at 1.26 x 0.664 B:
# three states cannot hold a floor flatter over that width (+-11.5 % when centred)
WIDE_RATIOS = (1.0, 0.0178821, 0.0003237)
WIDE_WEIGHTS = (3.9652, 3.7324, 3.9269)
MODELS = ("gauss_markov", "flicker", "flicker_wide")


def _gm_avar_unit(x):
    """Allan variance / sigma^2 of a Gauss-Markov process at tau = x T (x > 0)."""
    x = np.asarray(x, dtype=float)
    small = x < 1e-3
    xs = np.where(small, 1.0, x)
    big = 2.0 / xs ** 2 * (xs - 1.5 + 2.0 * np.exp(-xs) - 0.5 * np.exp(-2.0 * xs))
    # series for tiny x (cancellation): sigma_A^2 / sigma^2 = 2 x / 3 - x^2 / 2 + ...
    ser = 2.0 * x / 3.0 - x ** 2 / 2.0 + 7.0 * x ** 3 / 30.0
    return np.where(small, ser, big)


def gm_components(model, B, T):
    """[(T_m, sigma_m)] of the bias-instability model for datasheet B and correlation T."""
    if B == 0.0:
        return []
    if model == "gauss_markov":
        return [(T, ALLAN_FLOOR * B / ALLAN_GM_PEAK)]
    if model == "flicker":
        return [(T * r, ALLAN_FLOOR * B * math.sqrt(w))
                for r, w in zip(FLICKER_RATIOS, FLICKER_WEIGHTS)]
    if model == "flicker_wide":
        return [(T * r, ALLAN_FLOOR * B * math.sqrt(w))
                for r, w in zip(WIDE_RATIOS, WIDE_WEIGHTS)]
    raise ValueError(f"unknown bias model {model!r}")


def _f_var_b(x):
    """x - 2 (1 - e^-x) + (1 - e^-2x) / 2 (series below 1e-2: it cancels to x^3 / 3)."""
    if x < 1e-2:
        return x ** 3 / 3 - x ** 4 / 4 + 7 * x ** 5 / 60 - x ** 6 / 24 + 31 * x ** 7 / 2520
    return x + 2.0 * math.expm1(-x) - 0.5 * math.expm1(-2.0 * x)


def _g_resid(x):
    """2 f(x) - (1 - e^-x)^4 / (1 - e^-2x): the residual variance / (sigma T)^2."""
    if x < 1e-2:
        return x ** 3 / 6 - x ** 5 / 60 + 17 * x ** 7 / 10080
    e1, e2 = -math.expm1(-x), -math.expm1(-2.0 * x)
    return 2.0 * _f_var_b(x) - e1 ** 4 / e2


def gauss_markov_step(h, T, sigma):
    """(phi, sw, a, c, vr) of a Gauss-Markov process (correlation T, steady sigma) over h."""
    x = h / T
    e1, e2 = -math.expm1(-x), -math.expm1(-2.0 * x)   # 1 - phi, 1 - phi^2
    phi = math.exp(-x)
    c = T * e1 * e1 / e2
    a = T * e1 - c * phi
    return phi, sigma * math.sqrt(e2), a, c, (sigma * T) ** 2 * _g_resid(x)


def random_walk_step(h, K):
    """(sw, a, c, vr) of a random walk b' = K w over h (K [unit/sqrt(s)])."""
    return K * math.sqrt(h), 0.5 * h, 0.5 * h, K * K * h ** 3 / 12.0


# ---------------------------------------------------------------- Allan signatures

def avar_white(tau, N):
    """White rate noise (ARW/VRW N): N^2 / tau."""
    return N * N / np.asarray(tau, dtype=float)


def avar_random_walk(tau, K):
    """Rate random walk K: K^2 tau / 3."""
    return K * K * np.asarray(tau, dtype=float) / 3.0


def avar_rate_ramp(tau, R):
    """Rate ramp R [unit/s]: R^2 tau^2 / 2 (IEEE Std 952)."""
    return 0.5 * (R * np.asarray(tau, dtype=float)) ** 2


def avar_quantization(tau, q):
    """Quantization of the increments with LSB q, residual carried: 3 Q^2 / tau^2 with
    Q = q / sqrt(12) (IEEE Std 952), i.e. sigma_A = q / (2 tau)."""
    return (q / (2.0 * np.asarray(tau, dtype=float))) ** 2


def avar_bias_instability(tau, model, B, T):
    """The bias-instability model's Allan variance (a sum of Gauss-Markov curves)."""
    tau = np.asarray(tau, dtype=float)
    out = np.zeros_like(tau)
    for Tm, sm in gm_components(model, B, T):
        out += sm * sm * _gm_avar_unit(tau / Tm)
    return out
