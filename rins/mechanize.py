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
  heading, pitch and roll in ``init`` (velocity 0 by default).

The algorithm is the ``navigation`` block of the scenario: for a rins dataset its own (a
``scenario`` file's navigation block or ``overrides`` such as
``navigation.algorithm=ignagni`` change it), so that on the dataset's own ``/imu`` the
result is its ``/nav`` bit for bit; for other records that block of ``scenario`` (its
earth and output blocks too), by default the moving-vehicle one: free vertical channel,
Ignagni 2-sample coning/sculling with mid-update Earth rates, 1 Hz output.

The output is a ``rins.simulation.Result`` (``/truth`` the reference, ``/nav``, ``/error``
in the layout of ``rins run``) written by ``rins.dataset.DatasetWriter``, atomically;
without a reference /truth and /error hold NaN. Record layouts: ``rins.io.imu_record``.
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
from .rotations import dcm_from_euler, quat_conj, quat_from_dcm, quat_multiply
from .simulation import DEFAULT_CHUNK, BaroFeed, Navigator, _OutputRows, build_truth

INIT_KINDS = {"lat": "angle", "lon": "angle", "h": "length", "heading": "angle",
              "pitch": "angle", "roll": "angle", "vE": "velocity", "vN": "velocity",
              "vU": "velocity"}
# the navigation block of a record without a scenario: a moving vehicle's (the
# defaults "auto" choose for one in rins.config.scenario)
MOVING_NAVIGATION = {"vertical": "free", "algorithm": "ignagni", "midpoint": True}


def parse_init(items):
    """{name: SI value} of ``--init`` items 'lat=30 deg' (ScenarioError on '--init')."""
    out = {}
    for item in items or ():
        if "=" not in item:
            raise ScenarioError("--init", item, "KEY=VALUE with KEY one of "
                                                f"{', '.join(INIT_KINDS)}, e.g. 'lat=30 deg'")
        k, v = (s.strip() for s in item.split("=", 1))
        if k not in INIT_KINDS:
            raise ScenarioError("--init", item, f"a key of {', '.join(INIT_KINDS)}")
        out[k] = parse_quantity(v, INIT_KINDS[k], f"--init {k}")
        if k == "lat" and not abs(out[k]) <= MAX_LATITUDE:
            raise ScenarioError(f"--init {k}", v, "a latitude within +-89.99 deg (the "
                                "navigation frame is undefined at the poles)")
        if k == "pitch" and not abs(out[k]) < math.pi / 2:
            raise ScenarioError(f"--init {k}", v, "a pitch within +-90 deg")
    return out


def _apply_init(state, init, truth0, ref):
    """The state (in place) with the quantities of ``init`` replacing the reference's."""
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
        q_s_b = quat_multiply(quat_conj(truth0["q_b_n"][0]), truth0["q_s_n"][0])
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
    """/imu/dtheta and /imu/dv of the open dataset ``h``, checked: float64 (n_rows, 3)."""
    from .dataset import DatasetFormatError
    try:
        return tuple(h.dataset(f"/imu/{k}", "f8", (n_rows, 3)) for k in ("dtheta", "dv"))
    except DatasetFormatError as e:
        raise _record_error(path, e) from None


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
        _imu_datasets(h, path, n_rows)
    if n_rows < sc.navigation.samples + 1:
        raise ScenarioError(KEY, str(path), "a record of at least one update")
    truth, earth = build_truth(sc)
    truth.configure(threads=1, read_ahead=False)
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    truth0 = truth.states(np.zeros(1))
    state = initial_state(earth, truth0, sc.navigation.initial_errors, ref)
    _apply_init(state, init, truth0, ref)

    def run(sink=None, progress=False):
        # opened again (and checked again: the file may have changed meanwhile)
        with _open_dataset(path) as h:
            th_ds, dv_ds = _imu_datasets(h, path, n_rows)

            def rows(ds, sel):
                try:
                    return np.ascontiguousarray(h.read(ds, sel=sel))
                except DatasetFormatError as e:
                    raise _record_error(path, e) from None
            th0, dv0 = rows(th_ds, 0), rows(dv_ds, 0)
            return _navigate(sc, truth, earth, state.copy(),
                             lambda k, c: (rows(th_ds, np.s_[k:k + c]),
                                           rows(dv_ds, np.s_[k:k + c])),
                             (th0, dv0), sink, progress=progress, baro=True)
    return sc, run


class _RecordTruth:
    """A record's reference as the ``Truth`` the output rows read (``states`` only): the
    reference rows at the output times (NaN where it has none), s = b, no turntable."""

    def __init__(self, rec, site):
        self.rec, self.site = rec, site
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
        out["q_s_n"] = out["q_b_n"].copy()
        out["turntable_angles"] = np.zeros((n, 2))
        out["q_s_b_measured"] = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        return out


def _record(path, layout, scenario, overrides, init):
    """A gnss-ins-sim, PSINS or CSV record (module docstring): (scenario, run, record)."""
    rec = read_record(path, layout)
    extra = _scenario_raw(scenario)
    n_rows = rec.dtheta.shape[0]
    raw = {"name": Path(path).stem or "record", "imu_rate": f"{1.0 / rec.dt!r} Hz"}
    if "earth" in extra:
        raw["earth"] = extra["earth"]
    raw["navigation"] = extra.get("navigation", MOVING_NAVIGATION)
    raw["output"] = {"rate": (extra.get("output") or {}).get("rate", "1 Hz")}
    # the samples after sample 0, cut to whole output intervals (the sample interval as
    # the scenario rounds it, from a one-sample probe)
    probe = parse_scenario(yaml.safe_dump({**raw, "duration": f"{rec.dt!r} s",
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
    raw["site"] = {"latitude": f"{float(start['lat'])!r} rad",
                   "longitude": f"{float(start['lon'])!r} rad",
                   "height": f"{float(start['h'])!r} m"}
    raw["attitude"] = {k: f"{float(start[k])!r} rad" for k in ("heading", "pitch", "roll")}
    raw["duration"] = f"{n * probe.dt!r} s"
    sc = parse_scenario(yaml.safe_dump(raw, sort_keys=False), overrides, source=str(path))
    earth = _earth.from_scenario(sc.earth)
    truth = _RecordTruth(rec, sc.site)
    ref = np.array([sc.site.latitude, sc.site.longitude, sc.site.height])
    v = np.array([start.get(k, 0.0) for k in ("vE", "vN", "vU")], dtype=float)
    q_b_n = quat_from_dcm(dcm_from_euler(sc.attitude.heading, sc.attitude.pitch,
                                         sc.attitude.roll))
    truth0 = {"q_s_n": q_b_n[None], "q_b_n": q_b_n[None], "v_n": v[None],
              "dlat": np.zeros(1), "dlon": np.zeros(1), "h": np.array([sc.site.height])}
    state = initial_state(earth, truth0, sc.navigation.initial_errors, ref)
    th, dv = rec.dtheta, rec.dv

    def run(sink=None, progress=False):
        return _navigate(sc, truth, earth, state.copy(),
                         lambda k, c: (np.ascontiguousarray(th[k:k + c]),
                                       np.ascontiguousarray(dv[k:k + c])),
                         (th[0].copy(), dv[0].copy()), sink, progress=progress)
    return sc, run, rec


def _out_rate(raw, overrides):
    for o in overrides or ():
        if o.split("=", 1)[0].strip() == "output.rate":
            return parse_quantity(o.split("=", 1)[1].strip(), "frequency", "output.rate")
    return parse_quantity(raw["output"]["rate"], "frequency", "output.rate")


def prepare_record(path, *, scenario=None, overrides=(), init=None, layout=None):
    """Read the record at ``path`` and set up its navigation (module docstring: initial
    state, sample 0, algorithm): returns (``Scenario`` of the output, run, has_reference)
    with run(sink=None, progress=False) -> ``Result`` (a sink as ``simulate``'s receives
    the output blocks). scenario: a scenario file whose navigation block (earth and
    output too, for records other than rins datasets) is used; overrides: ``key=value``
    items on the scenario; init: {name: SI value} (``parse_init``); layout: one of
    ``rins.io.imu_record.LAYOUTS`` (None: detected)."""
    from .io.imu_record import detect_layout
    layout = layout or detect_layout(path)
    if layout == "rins":
        sc, run = _dataset(path, scenario, overrides, init)
        return sc, run, True
    sc, run, rec = _record(path, layout, scenario, overrides, init)
    return sc, run, rec.reference is not None


def mechanize_record(path, *, scenario=None, overrides=(), init=None, layout=None,
                     sink=None, progress=False):
    """Navigate the record at ``path`` (``prepare_record``'s arguments; module docstring):
    returns (``Result``, has_reference)."""
    sc, run, has_ref = prepare_record(path, scenario=scenario, overrides=overrides,
                                      init=init, layout=layout)
    return run(sink=sink, progress=progress), has_ref
