"""The quintic smootherstep S(x) = 6 x^5 - 15 x^4 + 10 x^3 on [0, 1], its derivative and
its integral, shared by the vehicle's rate trapezoids (``rins.core.vehicle``) and the
turntable's ramps (``rins.core.gimbal``): one inline numba kernel, one rounding."""
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy")
def smootherstep(x):
    """S(x), S'(x) and I(x) = integral_0^x S for x in (0, 1)."""
    x2 = x * x
    return (x2 * x * (10.0 + x * (-15.0 + 6.0 * x)),
            30.0 * x2 * (1.0 - x) * (1.0 - x),
            x2 * x2 * (2.5 + x * (-3.0 + x)))
