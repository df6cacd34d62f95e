"""Human-readable summary of a run: final and peak errors in engineering units."""
import numpy as np

from .constants import ARCSEC_RAD, DEG_RAD, NMI_M


def summary_rows(result):
    """List of (quantity, unit, final, peak |.|) for a ``Result``."""
    e = result.error
    rows = []
    for i, c in enumerate("ENU"):
        rows.append((f"phi_{c}", "arcsec", e["phi"][:, i] / ARCSEC_RAD))
    for i, c in enumerate(("heading", "pitch", "roll")):
        rows.append((f"{c} error", "arcsec", e["euler"][:, i] / ARCSEC_RAD))
    for i, c in enumerate("ENU"):
        rows.append((f"dV_{c}", "m/s", e["dv"][:, i]))
    rows.append(("north error", "m", e["north"]))
    rows.append(("east error", "m", e["east"]))
    rows.append(("horizontal error", "m", e["horizontal"]))
    rows.append(("horizontal error", "nmi", e["horizontal"] / NMI_M))
    rows.append(("height error", "m", e["dh"]))
    return [(name, unit, float(x[-1]), float(np.max(np.abs(x)))) for name, unit, x in rows]


def format_summary(result):
    """Table of final and peak errors as a string."""
    sc = result.scenario
    head = (f"{sc.name}: {sc.duration / 3600:g} h at {sc.imu_rate:g} Hz, "
            f"{result.n_rows} output rows")
    lines = [head, f"{'quantity':<18}{'unit':>8}{'final':>14}{'peak |.|':>14}"]
    for name, unit, final, peak in summary_rows(result):
        lines.append(f"{name:<18}{unit:>8}{final:>14.4g}{peak:>14.4g}")
    return "\n".join(lines)


#: beyond these the linear error model, and the run's error series, stop meaning much
SMALL_ERROR_ATTITUDE_RAD = 5.0 * DEG_RAD
SMALL_ERROR_POSITION_M = 1.0e6


def check_finite(t, groups, what="the run"):
    """Raise ``NonFiniteResult`` at the first non-finite value of ``groups`` ({group: {name:
    array whose first axis is time t [s]}}), naming the time, the group and the quantity;
    ``what`` names the producer in the message ('the run', 'the filter')."""
    from .exceptions import NonFiniteResult
    for group, series in groups.items():
        for name, values in series.items():
            bad = ~np.isfinite(values)
            if bad.any():
                row = int(np.argmax(bad.reshape(bad.shape[0], -1).any(axis=1)))
                raise NonFiniteResult(f"{what} produced a non-finite /{group}/{name} at "
                                      f"t = {t[row]:.6g} s; nothing written (the inputs are "
                                      "outside what the mechanization can resolve)")


def check_result(result):
    """Raise ``NonFiniteResult`` at the first non-finite value of the navigation solution or
    its errors (naming the time and the quantity); return a one-line warning when the
    errors leave the small-error regime, else None."""
    check_finite(result.t, {"nav": result.nav, "error": result.error})
    e = result.error
    att = float(np.max(np.abs(e["phi"]))) if e["phi"].size else 0.0
    pos = float(np.max(e["horizontal"])) if e["horizontal"].size else 0.0
    if att > SMALL_ERROR_ATTITUDE_RAD or pos > SMALL_ERROR_POSITION_M:
        return (f"the errors leave the small-error regime (attitude up to {att / DEG_RAD:.3g} "
                f"deg, position up to {pos / 1e3:.4g} km): the series are valid, their "
                "linear-theory reading is not")
    return None
