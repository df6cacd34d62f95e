"""What every figure of rins keeps to on its axes (``rins.plot``, ``rins.sweep.plot``,
``rins.filter.plot``): angles in the unit that reads them best, matplotlib's multiplier
in the axis label rather than over the legend, the user's text drawn as text."""
import numpy as np

from .constants import ARCSEC_RAD


def plain_text(name):
    """A name as plain text in a figure: '$' would start a mathtext formula (and fail on
    a bad one, with an empty message)."""
    return str(name).replace("$", r"\$")


def angle_unit(angles):
    """(radians per unit, unit) that reads ``angles`` [rad] best: arcsec below 1 arcmin
    of largest magnitude, arcmin below 1 deg, else deg."""
    top = float(np.nanmax(np.abs(angles), initial=0.0))
    if top < 60 * ARCSEC_RAD:
        return ARCSEC_RAD, "arcsec"
    if top < 3600 * ARCSEC_RAD:
        return 60 * ARCSEC_RAD, "arcmin"
    return 3600 * ARCSEC_RAD, "deg"


def fold_offsets(fig):
    """Each y axis's multiplier (matplotlib's '1e-5' drawn at the axis's top, under a
    legend placed above it) moved into its label: '[1e-05 arcsec]'."""
    fig.canvas.draw()
    for a in [x for ax in fig.axes for x in (ax, *ax.child_axes)]:
        off = a.yaxis.get_major_formatter().get_offset()
        label = a.get_ylabel()
        if off and label.endswith("]") and "[" in label:
            head, unit = label[:-1].rsplit("[", 1)
            a.yaxis.offsetText.set_visible(False)
            a.set_ylabel(f"{head}[{off.replace(chr(8722), '-')} {unit}]")
