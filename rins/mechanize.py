"""Navigate a recorded stream of IMU increments (or rates) with rins's
mechanization, from a given initial state, and compare it with the record's reference.

``mechanize_record(path, ...)`` is the function behind ``rins mechanize``
(``rins.commands.mechanize``). Its initial state
and the sample-0 convention (``rins.nav.state``):

* sample 0 of the record (the first row; for a rins dataset ``/imu`` row 0, which covers
  (-dt, 0]) is **not navigated**: it primes the two-sample algorithms (``prev`` of
  ``rins.core.strapdown.mechanize``, ``hist`` of ``mechanize_nsample``), as in
  ``rins.simulation.simulate``;
* the state is the one **at the end of sample 0**, t = 0; the first update uses samples
  1 .. N (N = navigation.samples), over (0, N dt];
* it is the reference's state at t = 0 (a rins dataset: its truth at t = 0, rebuilt from
  the stored scenario exactly as the run built it; another record: its reference row at
  the time of sample 0), perturbed by ``navigation.initial_errors``, then each quantity
  given by ``init`` ({lat, lon, h, heading, pitch, roll, vE, vN, vU}, SI, rins's body
  attitude) replaces the reference's. A record without a reference needs lat, lon, h,
  heading, pitch, roll and vE, vN, vU in ``init`` (``--init at-rest`` gives the three
  zeros; never a silent 0);
* heading, pitch and roll are the body's; on a turntable the IMU's attitude at t = 0 is
  C_b^n C_s^b of the table angles at sample 0.

Table angles (docs/motion.md, "Rotating-IMU records"): a record's own (CSV columns
``outer``/``inner``, HDF5 datasets of those names, a layout file's ``table``, a rins
dataset's ``/imu/turntable_angles``), else the commanded angles of ``scenario``'s
turntable (``run.note`` says so), else none (a body-fixed IMU; ``turntable='none'``
says so whatever the scenario). The body attitude of ``/nav`` is C_s^n C_s^b^T of them
at each output sample.

The algorithm is the ``navigation`` block of the scenario: for a rins dataset its own (a
``scenario`` file's navigation block or ``overrides`` such as
``navigation.algorithm=ignagni`` change it), so that on the dataset's own ``/imu`` the
result is its ``/nav`` bit for bit; for other records that block of ``scenario`` (its
earth and output blocks too), by default the moving-vehicle one: free vertical channel,
Ignagni 2-sample coning/sculling with mid-update Earth rates, 1 Hz output.

The output is a ``rins.simulation.Result`` (``/truth`` the reference, ``/nav``, ``/error``
in the layout of ``rins run``) written by ``rins.dataset.DatasetWriter``, atomically;
without a reference /truth and /error hold NaN. Record layouts: ``rins.io.imu_record``;
table attitude of imported records: ``rins.nav.table_attitude``. One module of ~540
lines: the two paths (a rins dataset rebuilt from its stored scenario, an imported record
given a scenario of its own) share the initial state, the loop and their checks.
"""
import math
import time
from pathlib import Path

import numpy as np
import yaml

from . import earth as _earth
from .config import parse_scenario
from .config.scenario import MAX_LATITUDE
from .config.units import parse_quantity
from .core.strapdown import STATE_SIZE
from .exceptions import ScenarioError
from .io.imu_record import KEY, read_record
from .nav.state import initial_state
from .nav.table_attitude import RecordTable, SequentialSamples, check_table_steps, peak_rate
from .rotations import dcm_from_euler, quat_conj, quat_from_dcm, quat_multiply
from .simulation import DEFAULT_CHUNK, BaroFeed, Navigator, _OutputRows, build_truth

INIT_KINDS = {"lat": "angle", "lon": "angle", "h": "length", "heading": "angle",
              "pitch": "angle", "roll": "angle", "vE": "velocity", "vN": "velocity",
              "vU": "velocity", "velocity": "velocity"}
VELOCITY = ("vE", "vN", "vU")
# the table's maximum rate for the check of a record's angle steps: this factor times the
# scenario scheme's peak rate (a real table overshoots its command a little)
TABLE_RATE_MARGIN = 1.5
# the navigation block of a record without a scenario: a moving vehicle's (the
# defaults "auto" choose for one in rins.config.scenario)
MOVING_NAVIGATION = {"vertical": "free", "algorithm": "ignagni", "midpoint": True}


def parse_init(items):
    """{name: SI value} of ``--init`` items 'lat=30 deg' (ScenarioError on '--init')."""
    out = {}
    for item in items or ():
        if item.strip() == "at-rest":
            out.update(dict.fromkeys(VELOCITY, 0.0))
            continue
        if "=" not in item:
            raise ScenarioError("--init", item, "KEY=VALUE with KEY one of "
                                                f"{', '.join(INIT_KINDS)}, e.g. 'lat=30 deg'")
        k, v = (s.strip() for s in item.split("=", 1))
        if k not in INIT_KINDS:
            raise ScenarioError("--init", item, f"a key of {', '.join(INIT_KINDS)}")
        out[k] = parse_quantity(v, INIT_KINDS[k], f"--init {k}")
        if k == "velocity":
            if out.pop(k) != 0.0:
                raise ScenarioError("--init velocity", v, "0 m/s (a start at rest); give vE, "
                                    "vN and vU for a moving start")
            out.update(dict.fromkeys(VELOCITY, 0.0))
        if k == "lat" and not abs(out[k]) <= MAX_LATITUDE:
            raise ScenarioError(f"--init {k}", v, "a latitude within +-89.99 deg (the "
                                "navigation frame is undefined at the poles)")
        if k == "pitch" and not abs(out[k]) < math.pi / 2:
            raise ScenarioError(f"--init {k}", v, "a pitch within +-90 deg")
    return out


def _apply_init(state, init, truth0, ref, q_s_b0=None):
    """The state (in place) with the quantities of ``init`` replacing the reference's;
    q_s_b0: the table attitude at sample 0 the body's attitude goes through (default the
    truth's)."""
    if not init:
        return state
    if "lat" in init:
        state[7] = init["lat"] - ref[0]
    if "lon" in init:
        state[8] = init["lon"] - ref[1]
    if "h" in init:
        state[9] = init["h"]
    for i, k in enumerate(("vE", "vN", "vU")):
        if k in init:
            state[4 + i] = init[k]
    if any(k in init for k in ("heading", "pitch", "roll")):
        from .rotations import euler_from_quat
        e = [float(x[0]) for x in euler_from_quat(truth0["q_b_n"][:1])]
        e = [init.get(k, e[i]) for i, k in enumerate(("heading", "pitch", "roll"))]
        q_b_n = quat_from_dcm(dcm_from_euler(*e))
        q_s_b = quat_multiply(quat_conj(truth0["q_b_n"][0]), truth0["q_s_n"][0]) \
            if q_s_b0 is None else q_s_b0
        state[0:4] = quat_multiply(q_b_n, q_s_b)
    return state


def _navigate(sc, truth, earth, state, source, sample0, sink, chunk_size=DEFAULT_CHUNK,
              progress=False, baro=False):
    """The loop of ``rins.simulation.simulate`` over recorded increments, with its own
    ``Navigator``: source(k, c) gives samples k .. k + c - 1 as contiguous (c, 3) arrays;
    sample0 = (dtheta, dv) of sample 0. baro: the record is a rins dataset whose scenario
    has the baro stream that fed ``navigation.vertical: baro`` (rebuilt from its scenario
    and truth, the same draws). Returns the ``Result`` (rows through ``_OutputRows``, as a
    run's)."""
    t_start = time.perf_counter()
    nav = sc.navigation
    if nav.vertical == "baro" and not baro:
        # an aided channel needs the aiding stream an imported record does not carry
        raise ScenarioError("navigation.vertical", nav.vertical,
                            "free or fixed for an imported record (it carries no baro "
                            "stream to feed the loop; a rins dataset's own does)")
    n_steps, every = sc.n_steps, sc.output_every
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    nsub = nav.samples
    post = _OutputRows(sc, truth, earth, ref, n_steps // every + 1, sink)
    m = max(nsub, min(int(chunk_size), n_steps))
    m -= m % nsub
    th0, dv0 = sample0
    calibrated = None
    if nav.compensation is not None:
        # navigation.compensation: the CAL.yaml's errors removed before mechanizing
        from .calibration_compensation import Compensation
        calibrated = Compensation(nav.compensation, sc.dt)
        t0 = np.array(th0, dtype=float).reshape(1, 3)
        d0 = np.array(dv0, dtype=float).reshape(1, 3)
        calibrated.apply(t0, d0)
        th0, dv0 = t0[0], d0[0]
    feed = BaroFeed(sc, truth, earth) if nav.vertical == "baro" else None
    navigator = Navigator(sc, earth, ref, state, th0, dv0, feed)
    out = np.empty((m // every + 1, STATE_SIZE))
    post.reserve(out.shape[0])
    post.add(state[None])
    from tqdm import tqdm
    bar = tqdm(total=n_steps, unit="sample", unit_scale=True, disable=not progress,
               desc=sc.name, leave=False)
    k = 1
    while k <= n_steps:
        c = min(m, n_steps - k + 1)
        th, dv = source(k, c)
        if calibrated is not None:
            th, dv = np.array(th, dtype=float), np.array(dv, dtype=float)
            calibrated.apply(th, dv)
        post.add(out[:navigator.run(th, dv, k, out)])
        k += c
        bar.update(c)
    bar.close()
    post.finish()
    return post.result({"mechanize": time.perf_counter() - t_start})


def _scenario_raw(path):
    if path is None:
        return {}
    from .config.scenario import _load_yaml
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("--scenario", str(path), "an existing scenario file") from None
    raw = _load_yaml(text, str(path))
    return raw if isinstance(raw, dict) else {}


def _record_error(path, e):
    """The ScenarioError on the record (this command's one line) of a DatasetFormatError."""
    from .io.hdf5 import HDF5FormatError
    if isinstance(e, HDF5FormatError):
        return ScenarioError(KEY, str(path), f"{e.expected} at {e.where or '/'} (in "
                                             f"'{Path(path).name}')")
    return ScenarioError(KEY, str(path), str(e))


def _open_dataset(path):
    """The guarded ``HDF5File`` of a rins dataset (``rins.dataset.open_dataset``), its
    errors as this command's one-line ScenarioError on the record."""
    from .dataset import DatasetFormatError, open_dataset
    try:
        return open_dataset(path)
    except DatasetFormatError as e:
        raise _record_error(path, e) from None


def _imu_datasets(h, path, n_rows):
    """/imu/dtheta and /imu/dv of the open dataset ``h``, checked: float64 (n_rows, 3),
    and /imu/turntable_angles (n_rows, 2) or None (a dataset without a turntable)."""
    from .dataset import DatasetFormatError
    try:
        out = tuple(h.dataset(f"/imu/{k}", "f8", (n_rows, 3)) for k in ("dtheta", "dv"))
        ang = h.dataset("/imu/turntable_angles", "f8", (n_rows, 2)) \
            if h.has("/imu/turntable_angles") else None
        return out + (ang,)
    except DatasetFormatError as e:
        raise _record_error(path, e) from None


class _StoredAngles:
    """A dataset's truth with its stored encoder readings (/imu/turntable_angles at the
    output samples, ``angles`` (n_out, 2)) in q_s_b_measured: the body attitude of the
    navigation goes through the angles the dataset holds."""

    def __init__(self, truth, tt, angles, dt, every):
        self.truth, self.tt, self.angles, self.dt, self.every = truth, tt, angles, dt, every

    def __getattr__(self, name):             # the vehicle (a baro stream's) and the rest
        return getattr(self.truth, name)

    def states(self, t):
        st = self.truth.states(t)
        a = self.angles[np.rint(t / (self.dt * self.every)).astype(np.int64)]
        st["q_s_b_measured"] = self.tt.q_s_b_nominal(a[:, 0], a[:, 1])
        return st


def _dataset(path, scenario, overrides, init):
    """A rins dataset's /imu navigated with its own scenario (module docstring):
    (scenario, run(sink, progress) -> Result). The file is read through the guarded
    reader (``rins.io.hdf5``) and a logged trajectory comes from its stored copy
    (/trajectory_log), never from the file its scenario names."""
    from .dataset import DatasetFormatError, stored_scenario
    with _open_dataset(path) as h:
        if not all(h.has(f"/imu/{k}") for k in ("dtheta", "dv")):
            raise ScenarioError(KEY, str(path), "a rins dataset with /imu/dtheta and /imu/dv "
                                                "(written by rins run --imu)")
        try:
            text = h.attr("/", "scenario", "str")
            raw = yaml.safe_load(text)
            if not isinstance(raw, dict):
                h.fail("/@scenario", "the YAML mapping of a scenario")
            extra = _scenario_raw(scenario)
            if "navigation" in extra:
                raw["navigation"] = extra["navigation"]
            sc = stored_scenario(h, overrides, yaml.safe_dump(raw, sort_keys=False))
        except (DatasetFormatError, yaml.YAMLError) as e:
            if isinstance(e, yaml.YAMLError):
                raise ScenarioError(KEY, str(path), "a scenario's YAML text at /@scenario") \
                    from None
            raise _record_error(path, e) from None
        n_rows = sc.n_steps + 1
        if h.file["imu/dv"].shape[0] != n_rows:
            raise ScenarioError(KEY, str(path), f"an /imu of {n_rows} samples for its "
                                                f"scenario; it has "
                                                f"{h.file['imu/dv'].shape[0]}")
        has_angles = _imu_datasets(h, path, n_rows)[2] is not None
        q_s_b0 = None
        if has_angles and init and any(k in init for k in ("heading", "pitch", "roll")):
            from .truth.turntable import from_config
            a0 = np.asarray(h.read(h.dataset("/imu/turntable_angles", "f8", (n_rows, 2)),
                                   sel=0), dtype=float)
            q_s_b0 = from_config(sc.turntable.config()).q_s_b_nominal(a0[0], a0[1])
    if n_rows < sc.navigation.samples + 1:
        raise ScenarioError(KEY, str(path), "a record of at least one update")
    truth, earth = build_truth(sc)
    truth.configure(threads=1, read_ahead=False)
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    truth0 = truth.states(np.zeros(1))
    state = initial_state(earth, truth0, sc.navigation.initial_errors, ref)
    _apply_init(state, init, truth0, ref, q_s_b0)

    def run(sink=None, progress=False):
        # opened again (and checked again: the file may have changed meanwhile)
        with _open_dataset(path) as h:
            th_ds, dv_ds, ang_ds = _imu_datasets(h, path, n_rows)
            out_truth = truth
            if ang_ds is not None:
                from .truth.turntable import from_config
                every = sc.output_every
                try:
                    ang = np.asarray(h.read(ang_ds, sel=np.s_[::every]), dtype=float)
                except DatasetFormatError as e:
                    raise _record_error(path, e) from None
                if not np.isfinite(ang).all():
                    raise ScenarioError(KEY, str(path), "finite angles in "
                                                        "/imu/turntable_angles")
                out_truth = _StoredAngles(truth, from_config(sc.turntable.config()), ang,
                                          sc.dt, every)

            def rows(ds, sel):
                try:
                    return np.ascontiguousarray(h.read(ds, sel=sel))
                except DatasetFormatError as e:
                    raise _record_error(path, e) from None
            th0, dv0 = rows(th_ds, 0), rows(dv_ds, 0)
            return _navigate(sc, out_truth, earth, state.copy(),
                             lambda k, c: (rows(th_ds, np.s_[k:k + c]),
                                           rows(dv_ds, np.s_[k:k + c])),
                             (th0, dv0), sink, progress=progress, baro=True)
    return sc, run


class _RecordTruth:
    """A record's reference as the ``Truth`` the output rows read (``states`` only): the
    reference rows at the output times (NaN where it has none); the table angles of the
    output samples (``table.at``: the record's or the scheme's commanded; zero without a
    table) as turntable_angles and q_s_b_measured, q_s_n = q_b_n q_s_b of them."""

    def __init__(self, rec, site, table=None):
        self.rec, self.site, self.table = rec, site, table
        log = rec.reference
        self.times = None if log is None else log.t + (log.t0 - rec.t0)

    def states(self, t):
        n = t.shape[0]
        out = {k: np.full(n, np.nan) for k in ("lat", "lon", "dlat", "dlon", "h")}
        out["v_n"] = np.full((n, 3), np.nan)
        out["q_b_n"] = np.full((n, 4), np.nan)
        log = self.rec.reference
        if log is not None:
            i = np.clip(np.searchsorted(self.times, t - 1e-6), 0, self.times.shape[0] - 1)
            on = np.abs(self.times[i] - t) <= 1e-6
            j = i[on]
            out["dlat"][on] = (log.lat0 - self.site.latitude) + log.dlat[j]
            out["dlon"][on] = (log.lon0 - self.site.longitude) + log.dlon[j]
            out["lat"][on] = log.lat0 + log.dlat[j]
            out["lon"][on] = log.lon0 + log.dlon[j]
            out["h"][on] = log.h[j]
            if log.v_n is not None:
                out["v_n"][on] = log.v_n[j]
            out["q_b_n"][on] = quat_from_dcm(dcm_from_euler(log.heading[j], log.pitch[j],
                                                            log.roll[j]))
        if self.table is None:
            out["q_s_n"] = out["q_b_n"].copy()
            out["turntable_angles"] = np.zeros((n, 2))
            out["q_s_b_measured"] = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        else:
            ang = self.table.at(np.rint(t / self.rec.dt).astype(np.int64))
            q_sb = self.table.q_s_b(ang)
            out["turntable_angles"] = ang
            out["q_s_b_measured"] = q_sb
            out["q_s_n"] = quat_multiply(out["q_b_n"], q_sb)
        return out


def _scheme_turntable(extra, overrides, no_table):
    """(TurntableConfig, Turntable) of the --scenario's turntable block with the
    overrides on it (the body-fixed default without one, or with --turntable none)."""
    from .truth.turntable import from_config
    raw = {"name": "probe", "imu_rate": "100 Hz", "duration": "1 s"}
    if "turntable" in extra and not no_table:
        raw["turntable"] = extra["turntable"]
    ov = [o for o in overrides or () if o.split("=", 1)[0].strip().startswith("turntable")]
    cfg = parse_scenario(yaml.safe_dump(raw), () if no_table else ov).turntable
    return cfg, from_config(cfg.config())


def _resolved_navigation(scenario, extra):
    """The navigation block for a record: the moving vehicle's without a scenario file;
    the file's own, its 'auto' choices (algorithm, samples, midpoint) made as for the
    scenario itself (they depend on its motion, which a record does not carry), or, for a
    file that is not a whole scenario, as for the record (a vehicle without a motion)."""
    if "navigation" not in extra:
        return dict(MOVING_NAVIGATION)
    nav = dict(extra["navigation"] or {})
    auto = [k for k in ("algorithm", "samples", "midpoint") if nav.get(k, "auto") == "auto"]
    if auto:
        from .config import load_scenario
        try:
            full = load_scenario(scenario).navigation
        except ScenarioError:
            # a file of some blocks only: 'auto' then chooses for the record itself
            return nav
        for k in auto:
            nav[k] = getattr(full, k)
    return nav


def _record(path, layout, scenario, overrides, init, turntable=None):
    """A gnss-ins-sim, PSINS, CSV, HDF5 or layout-file record (module docstring):
    (scenario, run, record, note)."""
    from .dataset import has_turntable
    from .io.layout import DEFAULT_MAX_TABLE_RATE, is_layout_file
    from .io.imu_record import read_layout_record
    extra = _scenario_raw(scenario)
    no_table = turntable == "none"
    tcfg, tt = _scheme_turntable(extra, overrides, no_table)
    scheme_rate = peak_rate(tt)
    max_rate = TABLE_RATE_MARGIN * scheme_rate if scheme_rate > 0 else DEFAULT_MAX_TABLE_RATE
    noise = np.asarray(tcfg.encoder_noise, dtype=float)
    stream = layout if is_layout_file(layout) else None
    if stream is None and layout == "csv" and Path(path).is_file():
        # the rins CSV without a reference is read in blocks too (a record of any length)
        from .io.imu_record import csv_stream_layout
        stream = csv_stream_layout(path)
    if stream is not None:
        rec = read_layout_record(path, stream, stream=True, max_rate=max_rate, noise=noise)
        has_angles = rec.has_angles
    else:
        rec = read_record(path, layout)
        has_angles = rec.angles is not None
        if has_angles:
            check_table_steps(path, rec.angles, rec.dt, max_rate, noise)
    if no_table and has_angles:
        raise ScenarioError("--turntable", "none", "a record without table angles (this "
                            "one has them: its IMU turns on a table)")
    n_rows = rec.n
    raw = {"name": Path(path).stem or "record", "imu_rate": f"{1.0 / rec.dt!r} Hz"}
    if "earth" in extra:
        raw["earth"] = extra["earth"]
    if "turntable" in extra and not no_table:
        raw["turntable"] = extra["turntable"]
    if no_table:
        overrides = [o for o in overrides or ()
                     if not o.split("=", 1)[0].strip().startswith("turntable")]
    raw["navigation"] = _resolved_navigation(scenario, extra)
    raw["output"] = {"rate": (extra.get("output") or {}).get("rate", "1 Hz")}
    # the samples after sample 0, cut to whole output intervals (the sample interval as
    # the scenario rounds it, from a one-sample probe)
    probe = parse_scenario(yaml.safe_dump({**raw, "duration": f"{rec.dt!r} s",
                                           "navigation": {}, "turntable": {},
                                           "output": {"rate": raw["imu_rate"]}}))
    every = int(round(probe.imu_rate / _out_rate(raw, overrides)))
    n = (n_rows - 1) // every * every
    if n < 1:
        raise ScenarioError(KEY, str(path), f"a record of at least one output interval "
                                            f"({every} samples after the first); it has "
                                            f"{n_rows - 1}")
    start = {}
    if rec.reference is not None:
        tr = _RecordTruth(rec, None).times
        i = int(np.searchsorted(tr, -1e-6))
        if i < tr.shape[0] and abs(tr[i]) <= 1e-6:
            log = rec.reference
            start = {"lat": log.lat0 + log.dlat[i], "lon": log.lon0 + log.dlon[i],
                     "h": log.h[i], "heading": log.heading[i], "pitch": log.pitch[i],
                     "roll": log.roll[i]}
            if log.v_n is not None:
                start.update(vE=log.v_n[i, 0], vN=log.v_n[i, 1], vU=log.v_n[i, 2])
    start.update(init or {})
    missing = [k for k in ("lat", "lon", "h", "heading", "pitch", "roll") if k not in start]
    if missing:
        raise ScenarioError("--init", ", ".join(f"{k}=?" for k in missing),
                            "the initial " + ", ".join(missing) + " (the record has no "
                            "reference at its first sample)")
    missing = [k for k in VELOCITY if k not in start]
    if missing:
        # never a silent 0 m/s: a car at 10 m/s started at rest is 5.9 km off in 10 min
        raise ScenarioError("--init", ", ".join(f"{k}=?" for k in missing),
                            "the initial velocity " + ", ".join(missing) + " (the record "
                            "has no reference velocity at its first sample): give "
                            "--init 'vE=... m/s' for each, or --init at-rest "
                            "(--init 'velocity=0 m/s') for a start at rest")
    raw["site"] = {"latitude": f"{float(start['lat'])!r} rad",
                   "longitude": f"{float(start['lon'])!r} rad",
                   "height": f"{float(start['h'])!r} m"}
    raw["attitude"] = {k: f"{float(start[k])!r} rad" for k in ("heading", "pitch", "roll")}
    raw["duration"] = f"{n * probe.dt!r} s"
    sc = parse_scenario(yaml.safe_dump(raw, sort_keys=False), overrides, source=str(path))
    note = None
    table = None
    if has_angles:
        inner = bool(tt.scheme.moves_inner or (rec.angles is not None and
                                               np.any(rec.angles[:, 1] != 0.0))
                     or (rec.stream is not None and len(rec.stream.layout.table[0]) == 2))
        table = RecordTable(tt, "record", sc.dt, sc.output_every, sc.n_out, inner)
    elif has_turntable(sc.turntable):
        table = RecordTable(tt, "commanded", sc.dt, sc.output_every, sc.n_out,
                       tt.scheme.moves_inner)
        note = (f"the record has no table angles: the IMU turns with the scenario's "
                f"commanded turntable (scheme {sc.turntable.scheme}); give outer/inner "
                f"columns for the measured angles, or --turntable none for a body-fixed IMU")
    elif no_table and "turntable" in extra:
        note = "--turntable none: the IMU is body-fixed (the scenario's turntable is not used)"
    # the table-motion acceleration the navigation computer knows, removed as rins run
    # does (the record's dv being the sensors' raw output)
    lever = bool(sc.navigation.lever_arm_compensation and np.any(sc.turntable.lever_arm)
                 and table is not None)
    earth = _earth.from_scenario(sc.earth)
    truth = _RecordTruth(rec, sc.site, table)
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    v = np.array([start[k] for k in VELOCITY], dtype=float)
    q_b_n = quat_from_dcm(dcm_from_euler(sc.attitude.heading, sc.attitude.pitch,
                                         sc.attitude.roll))

    def run(sink=None, progress=False):
        seq = SequentialSamples(rec, table, lever)
        th0, dv0, ang0 = seq.take(1)
        # --init's attitude is the body's: the IMU's follows from the angles at sample 0
        q_s_n = q_b_n if table is None else \
            quat_multiply(q_b_n, table.q_s_b(table.at(np.zeros(1, dtype=np.int64))))
        truth0 = {"q_s_n": np.atleast_2d(q_s_n), "q_b_n": q_b_n[None], "v_n": v[None],
                  "dlat": np.zeros(1), "dlon": np.zeros(1), "h": np.array([sc.site.height])}
        state = initial_state(earth, truth0, sc.navigation.initial_errors, ref)

        def source(k, c):
            th, dv, _ = seq.take(c)
            return th, dv
        return _navigate(sc, truth, earth, state, source, (th0[0].copy(), dv0[0].copy()),
                         sink, progress=progress)
    return sc, run, rec, note


def _out_rate(raw, overrides):
    for o in overrides or ():
        if o.split("=", 1)[0].strip() == "output.rate":
            return parse_quantity(o.split("=", 1)[1].strip(), "frequency", "output.rate")
    return parse_quantity(raw["output"]["rate"], "frequency", "output.rate")


def prepare_record(path, *, scenario=None, overrides=(), init=None, layout=None,
                   turntable=None):
    """Read the record at ``path`` and set up its navigation (module docstring: initial
    state, sample 0, algorithm, table angles): returns (``Scenario`` of the output, run,
    has_reference) with run(sink=None, progress=False) -> ``Result`` (a sink as
    ``simulate``'s receives the output blocks) and ``run.note``: None or the one line
    that says which table attitude is used when the record carries no angles. scenario:
    a scenario file whose navigation block (earth, output and turntable too, for records
    other than rins datasets) is used; overrides: ``key=value`` items on the scenario;
    init: {name: SI value} (``parse_init``); layout: one of
    ``rins.io.imu_record.LAYOUTS`` or a layout file's path (None: detected); turntable:
    None, or 'none' for a body-fixed IMU whatever the scenario's turntable."""
    from .io.imu_record import detect_layout
    from .io.layout import is_layout_file
    if not is_layout_file(layout):
        layout = layout or detect_layout(path)
    if layout == "rins":
        if turntable == "none":
            raise ScenarioError("--turntable", "none", "a record other than a rins dataset "
                                "(a dataset's own scenario says where its IMU turns)")
        sc, run = _dataset(path, scenario, overrides, init)
        run.note = None
        return sc, run, True
    sc, run, rec, note = _record(path, layout, scenario, overrides, init, turntable)
    run.note = note
    return sc, run, rec.reference is not None


def mechanize_record(path, *, scenario=None, overrides=(), init=None, layout=None,
                     turntable=None, sink=None, progress=False):
    """Navigate the record at ``path`` (``prepare_record``'s arguments; module docstring):
    returns (``Result``, has_reference)."""
    sc, run, has_ref = prepare_record(path, scenario=scenario, overrides=overrides,
                                      init=init, layout=layout, turntable=turntable)
    return run(sink=sink, progress=progress), has_ref
