"""ESTIMATE.h5, the file ``rins filter`` writes (docs/filter.md): the layout of a rins
dataset (format 2) for /truth, /nav (the filtered solution) and /error (it against the
truth), and beside them

* ``/sigma``: the filter's 1-sigma of ``phi`` (N, 3) [rad ENU], ``dv`` (N, 3) [m/s],
  ``dlat``, ``dlon`` [rad], ``dh`` [m], ``gyro_bias`` (N, 3) [rad/s], ``accel_bias`` (N, 3)
  [m/s^2] (IMU frame);
* ``/estimate``: ``gyro_bias``, ``accel_bias`` (N, 3), the total bias estimates, IMU frame;
  ``baro_bias`` [m], ``odometer_scale_factor`` [-] (N,) when those streams are fused (and
  their 1-sigma under ``/sigma``);
* ``/nees``: ``nees`` (N,), the normalised estimation error squared of the navigation
  states (attribute ``dof``: 9, or 7 with a held vertical channel).

Written atomically (temp then rename) with the same no-overwrite rule as ``rins run``.
"""
from dataclasses import replace


from ..dataset import DatasetWriter

_SIGMA_META = {
    "phi": (("rad", "n (ENU)", "filter 1-sigma of the misalignment phi E, N, U"), "enu"),
    "dv": (("m/s", "n (ENU)", "filter 1-sigma of the velocity error E, N, U"), "enu"),
    "dlat": (("rad", "-", "filter 1-sigma of the latitude error"), None),
    "dlon": (("rad", "-", "filter 1-sigma of the longitude error"), None),
    "dh": (("m", "-", "filter 1-sigma of the height error"), None),
    "gyro_bias": (("rad/s", "s", "filter 1-sigma of the gyro bias estimate x, y, z"), "xyz"),
    "accel_bias": (("m/s^2", "s", "filter 1-sigma of the accelerometer bias estimate x, y, z"),
                   "xyz"),
}
_SENSOR_META = {
    "baro_bias": ("m", "-", "baro bias"),
    "odometer_scale_factor": ("1", "b", "odometer scale-factor error"),
}
_ESTIMATE_META = {
    "gyro_bias": (("rad/s", "s", "estimated gyro bias x, y, z (constant plus Gauss-Markov "
                                 "states)"), "xyz"),
    "accel_bias": (("m/s^2", "s", "estimated accelerometer bias x, y, z (constant plus "
                                  "Gauss-Markov states)"), "xyz"),
}


def write_estimate(path, result, *, force=False, before_commit=None, dataset=""):
    """Write a ``rins.filter.FilterResult`` atomically to ``path``."""
    from ..simulation import OutputBlock
    sc = replace(result.scenario, aiding=None)    # the streams stay in the input file
    w = DatasetWriter(path, sc, force=force, memory=True)
    w.before_commit = before_commit
    with w:
        w.sink(OutputBlock(0, result.t, result.truth, result.nav, result.error))
        sensor = [k for k in _SENSOR_META if k in result.estimate]
        w.add_group("sigma", result.t, {
            **{k: (result.sigma[k], m, d) for k, (m, d) in _SIGMA_META.items()},
            **{k: (result.sigma[k], (u, f, "filter 1-sigma of the " + t), None)
               for k, (u, f, t) in _SENSOR_META.items() if k in sensor}})
        w.add_group("estimate", result.t, {
            **{k: (result.estimate[k], m, d) for k, (m, d) in _ESTIMATE_META.items()},
            **{k: (result.estimate[k], (u, f, "estimated " + t), None)
               for k, (u, f, t) in _SENSOR_META.items() if k in sensor}})
        g = w.add_group("nees", result.t, {"nees": (result.nees, (
            "1", "-", "normalised estimation error squared of the navigation states"), None)})
        g.attrs["dof"] = result.dof
        a = w._f.attrs
        a["filter_aiding"] = ",".join(result.aiding)
        a["filter_states"] = ",".join(result.state_names)
        a["filter_updates"] = ",".join(f"{k}={v}" for k, v in result.updates.items())
        a["filter_input"] = str(dataset)
    return path
