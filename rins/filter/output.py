"""ESTIMATE.h5, the file ``rins filter`` writes (docs/filter.md): the layout of a rins
dataset (format 2) for /truth, /nav (the filtered solution) and /error (it against the
truth), and beside them

* ``/sigma``: the filter's 1-sigma of ``phi`` (N, 3) [rad ENU], ``dv`` (N, 3) [m/s],
  ``dlat``, ``dlon`` [rad], ``dh`` [m], ``gyro_bias`` (N, 3) [rad/s], ``accel_bias`` (N, 3)
  [m/s^2] (IMU frame), and ``north``, ``east``, ``up`` [m] on the axes of ``/error``;
* ``/estimate``: ``gyro_bias``, ``accel_bias`` (N, 3), the total bias estimates, IMU frame;
  ``gyro_scale_factor``, ``accel_scale_factor`` (N, 3) [-] with ``--states scale_factor``,
  ``gyro_misalignment``, ``accel_misalignment`` (N, 6) [rad] (xy, xz, yx, yz, zx, zy) with
  ``--states misalignment``, ``g_sensitivity`` (N, 9) [rad/s per m/s^2] (row-major);
  ``baro_bias`` [m], ``odometer_scale_factor`` [-] (N,) when those streams are fused (and
  their 1-sigma under ``/sigma``);
* ``/nees``: ``nees`` (N,), the normalised estimation error squared of the navigation
  states (attribute ``dof``: 9, or 7 with a held vertical channel);
* ``/innovation/<sensor>``: ``t``, ``nu``, ``S``, ``component`` of every scalar update of
  the stream (its time, innovation, predicted variance and row within the epoch), and
  ``/innovation/<sensor>/epoch``: ``t``, ``nis``, ``dof`` of every epoch;
* ``/aiding``: the input's aiding streams, copied, so that outages and epochs are in the
  same file as the estimate.

A record without /truth (``rins filter --align``) gives /nav, /sigma, /estimate,
/innovation and /aiding: no /truth, /error or /nees. An aligned start adds the root
attributes ``alignment`` (the mode), ``alignment_start`` and ``alignment_window`` [s],
``alignment_euler`` (the coarse heading, pitch, roll [rad]), ``alignment_sigma`` (the
prior's 1-sigma of phi E, N, U [rad]), ``alignment_bound`` (the closed-form bound, rad)
and, with a truth, ``alignment_error`` (the coarse phi against it [rad]).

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
    "north": (("m", "-", "filter 1-sigma of the north position error (/error/north's axis)"),
              None),
    "east": (("m", "-", "filter 1-sigma of the east position error (/error/east's axis)"),
             None),
    "up": (("m", "-", "filter 1-sigma of the height error (/error/dh's axis)"), None),
}
_INNOVATION_META = {
    "nu": ("units of the row", "-", "innovation z - H x of the scalar update (position "
           "rows [m], velocity rows [m/s], ...)"),
    "S": ("units of the row^2", "-", "predicted variance of the innovation, H P H' + R"),
    "component": ("1", "-", "the measurement row within its epoch (0, 1, ...: GNSS "
                  "position E, N, U, then velocity E, N, U)"),
}
_EPOCH_META = {
    "nis": ("1", "-", "normalised innovation squared of the epoch: sum of nu^2 / S of its "
            "scalar updates"),
    "dof": ("1", "-", "scalar updates of the epoch (the NIS's degrees of freedom)"),
}
_SCALE_FACTOR_META = {
    "gyro_scale_factor": ("1", "s", "gyro scale-factor error x, y, z"),
    "accel_scale_factor": ("1", "s", "accelerometer scale-factor error x, y, z"),
    "gyro_misalignment": ("rad", "s", "gyro misalignment M[i, j], columns xy, xz, yx, yz, "
                          "zx, zy"),
    "accel_misalignment": ("rad", "s", "accelerometer misalignment M[i, j], columns xy, "
                           "xz, yx, yz, zx, zy"),
    "g_sensitivity": ("rad/s/(m/s^2)", "s", "gyro g-sensitivity G_g[i, j], columns xx, "
                      "xy, xz, yx, yy, yz, zx, zy, zz (row-major)"),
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
    sc = result.scenario
    if not result.aiding_streams:       # a result made without the input's streams
        sc = replace(sc, aiding=None)
    w = DatasetWriter(path, sc, force=force, memory=True)
    w.before_commit = before_commit
    with w:
        if result.error:
            w.sink(OutputBlock(0, result.t, result.truth, result.nav, result.error,
                               imu_errors=result.imu_errors))
        else:
            _nav_only(w, result)
        if sc.aiding is not None:
            for sensor in sc.aiding.sensors:
                block = result.aiding_streams.get(sensor)
                if block is not None:
                    w.aiding_sink(sensor, block)
        for sensor, rec in result.innovation.items():
            if rec["t"].shape[0]:
                w.add_group(f"innovation/{sensor}", rec["t"], {
                    k: (rec[k], m, None) for k, m in _INNOVATION_META.items()})
                w.add_group(f"innovation/{sensor}/epoch", rec["epoch_t"], {
                    k: (rec[k], m, None) for k, m in _EPOCH_META.items()})
        sensor = [k for k in _SENSOR_META if k in result.estimate]
        sf = {k: m for k, m in _SCALE_FACTOR_META.items() if k in result.estimate}
        w.add_group("sigma", result.t, {
            **{k: (result.sigma[k], m, d) for k, (m, d) in _SIGMA_META.items()},
            **{k: (result.sigma[k], (u, f, "filter 1-sigma of the " + t), None)
               for k, (u, f, t) in _SENSOR_META.items() if k in sensor},
            **{k: (result.sigma[k], (u, f, "filter 1-sigma of the " + t),
                   "xyz" if result.sigma[k].shape[1] == 3 else None)
               for k, (u, f, t) in sf.items()}})
        w.add_group("estimate", result.t, {
            **{k: (result.estimate[k], m, d) for k, (m, d) in _ESTIMATE_META.items()},
            **{k: (result.estimate[k], (u, f, "estimated " + t), None)
               for k, (u, f, t) in _SENSOR_META.items() if k in sensor},
            **{k: (result.estimate[k], (u, f, "estimated " + t),
                   "xyz" if result.estimate[k].shape[1] == 3 else None)
               for k, (u, f, t) in sf.items()}})
        if result.nees is not None:
            g = w.add_group("nees", result.t, {"nees": (result.nees, (
                "1", "-", "normalised estimation error squared of the navigation states"),
                None)})
            g.attrs["dof"] = result.dof
        a = w._f.attrs
        for k, (v, units) in _alignment_attrs(result.alignment).items():
            a[k] = v
            if units:
                a[k + "_units"] = units
        a["filter_aiding"] = ",".join(result.aiding)
        a["filter_states"] = ",".join(result.state_names)
        a["filter_updates"] = ",".join(f"{k}={v}" for k, v in result.updates.items())
        a["filter_input"] = str(dataset)
    return path


def _nav_only(w, result):
    """/nav alone (a record without /truth: no /truth, no /error). The writer lays out
    the three output groups of a dataset; the two without data go before any is
    written, so that the file holds only what was filtered."""
    from ..dataset import STATE_NAMES
    for g in ("truth", "error"):
        # /truth/imu_errors goes with its group
        for key in [k for k in w._cols if k[0] == g or (g == "truth" and k[0] == "imu_errors")]:
            del w._cols[key]
        del w._f[g]
    w._cols["nav", "t"].append(result.t)
    for name in STATE_NAMES:
        w._cols["nav", name].append(result.nav[name])


def _alignment_attrs(rep):
    """The root attributes of an aligned start (``FilterResult.alignment``): name ->
    (value, units)."""
    if not rep:
        return {}
    out = {"alignment": (rep["mode"], ""), "alignment_start": (float(rep["t"]), "s"),
           "alignment_window": (float(rep["window"]), "s"),
           "alignment_euler": (rep["euler"], "rad"),
           "alignment_sigma": (rep["sigma"], "rad"),
           "alignment_bound": (rep["bound"], "rad")}
    if "error" in rep:
        out["alignment_error"] = (rep["error"], "rad")
    return out
