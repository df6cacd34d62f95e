"""The aiding streams made from the truth (see ``rins.aiding``).

Epochs: sensor j measures at t = k / rate, k = 1, 2, ..., up to the duration (a rate that
divides the IMU rate puts every epoch on an IMU sample time); the GNSS drops the epochs of
its outages, ZUPTs and position fixes keep only the epochs at standstill (ground speed
below ``STILL_SPEED``).

Each sensor has its own random stream, ``numpy.random.Generator(PCG64)`` seeded by
``SeedSequence(seed, spawn_key=(AIDING_KEY, j))``: its noise does not depend on the other
sensors, on the IMU's noise (``rins.sensors``, xoshiro streams of its own) or on the
blocking (the draws are made epoch after epoch in the same order).

Models (truth quantities from ``Vehicle.navigation_states``; ENU, SI):

* gnss: the antenna at r + C_b^n l^b, its velocity v^n + C_b^n (omega_eb^b x l^b)
  (omega_eb^b = omega_nb^b + C_n^b omega_en^n), plus white noise of position_noise [m,
  E, N, U, turned into lat/lon/h] and velocity_noise [m/s];
* baro: h + b(t) + noise, the bias b a random walk from ``bias`` with density
  ``bias_drift`` [m/sqrt(s)];
* odometer: (1 + scale_factor) times the forward speed (body y of C_n^b v^n) + noise;
* zupt: v^n = 0 + noise (3 axes), at standstill;
* position: lat/lon/h of the truth + noise [m, E, N, U], at standstill.
"""
import numpy as np

from .. import earth as _earth
from ..rotations import dcm_from_quat, quat_conj, quat_multiply, rotvec_from_quat

BLOCK = 65536            # epochs per generated block
STILL_SPEED = 1e-9       # m/s: the vehicle stands still below this ground speed
AIDING_KEY = 0x41494400  # "AID": the SeedSequence spawn key of the aiding streams
_DIFF_STEP = 1e-3        # s: central difference of the body attitude (lever-arm velocity)

# sensor -> value name -> (units, frame, description)
STREAM_META = {
    "gnss": {"lat": ("rad", "-", "GNSS antenna latitude (measured)"),
             "lon": ("rad", "-", "GNSS antenna longitude (measured)"),
             "h": ("m", "-", "GNSS antenna height above the ellipsoid (measured)"),
             "v_n": ("m/s", "n (ENU)", "GNSS antenna ground velocity E, N, U (measured)")},
    "baro": {"h": ("m", "-", "barometric height (measured: truth + bias + noise)")},
    "odometer": {"speed": ("m/s", "b", "forward (body y) speed (measured)")},
    "zupt": {"v_n": ("m/s", "n (ENU)", "zero-velocity pseudo-measurement E, N, U "
                                      "(0 + noise; the vehicle stands still)")},
    "position": {"lat": ("rad", "-", "known-position fix: latitude (measured)"),
                 "lon": ("rad", "-", "known-position fix: longitude (measured)"),
                 "h": ("m", "-", "known-position fix: height (measured)")},
}
# sensor -> the config fields stored as attributes of /aiding/<sensor>, with their units
NOISE_ATTRS = {
    "gnss": {"rate": "Hz", "position_noise": "m (E, N, U)", "velocity_noise": "m/s (E, N, U)",
             "lever_arm": "m (body x, y, z)", "outages": "s (start, duration)"},
    "baro": {"rate": "Hz", "noise": "m", "bias": "m", "bias_drift": "m/sqrt(s)"},
    "odometer": {"rate": "Hz", "noise": "m/s", "scale_factor": "1"},
    "zupt": {"rate": "Hz", "noise": "m/s"},
    "position": {"rate": "Hz", "noise": "m (E, N, U)"},
}
_ORDER = ("gnss", "baro", "odometer", "zupt", "position")


def epochs(rate, duration):
    """Measurement times [s] k / rate, k = 1 .. floor(duration * rate)."""
    n = int(np.floor(duration * rate * (1 + 1e-12)))
    return np.arange(1, n + 1) / rate


def rng_for(seed, sensor):
    """The random generator of one aiding sensor of a run with ``seed``."""
    ss = np.random.SeedSequence(int(seed), spawn_key=(AIDING_KEY, _ORDER.index(sensor)))
    return np.random.Generator(np.random.PCG64(ss))


def _offset_lat_lon_h(earth, lat, h, enu):
    """lat, lon, h changes [rad, rad, m] of a small ENU offset (N, 3) [m] at (lat, h)."""
    lat = np.broadcast_to(lat, enu.shape[:1])
    r_m, r_n = _earth.radii_array(earth, np.sin(lat))
    return enu[:, 1] / (r_m + h), enu[:, 0] / ((r_n + h) * np.cos(lat)), enu[:, 2]


def _omega_en_n(earth, lat, h, v_n):
    r_m, r_n = _earth.radii_array(earth, np.sin(lat))
    return np.column_stack([-v_n[:, 1] / (r_m + h), v_n[:, 0] / (r_n + h),
                            v_n[:, 0] * np.tan(lat) / (r_n + h)])


def _gnss(cfg, vehicle, earth, t, rng):
    st = vehicle.navigation_states(t)
    lat, lon, h, v_n = st["lat"], st["lon"], st["h"], st["v_n"]
    if cfg.lever_arm.any():
        C_b_n = dcm_from_quat(st["q_b_n"])
        lat_off = _offset_lat_lon_h(earth, lat, h, C_b_n @ cfg.lever_arm)
        # omega_nb^b from the attitude's rate: C_b^n' = C_b^n [omega_nb^b x]
        lo = vehicle.navigation_states(np.maximum(t - _DIFF_STEP, vehicle.t_begin))["q_b_n"]
        hi = vehicle.navigation_states(np.minimum(t + _DIFF_STEP, vehicle.t_end))["q_b_n"]
        w_nb_b = rotvec_from_quat(quat_multiply(quat_conj(lo), hi)) / (2 * _DIFF_STEP)
        w_eb_b = w_nb_b + np.einsum("nji,nj->ni", C_b_n, _omega_en_n(earth, lat, h, v_n))
        v_n = v_n + np.einsum("nij,nj->ni", C_b_n, np.cross(w_eb_b, cfg.lever_arm))
        lat, lon, h = lat + lat_off[0], lon + lat_off[1], h + lat_off[2]
    n = t.shape[0]
    # draws in epoch order, position then velocity, so a block boundary changes nothing
    w = rng.standard_normal((n, 6))
    d = _offset_lat_lon_h(earth, lat, h, w[:, :3] * cfg.position_noise)
    return {"lat": lat + d[0], "lon": lon + d[1], "h": h + d[2],
            "v_n": v_n + w[:, 3:] * cfg.velocity_noise}


def _baro(cfg, vehicle, t, rng, state):
    h = vehicle.navigation_states(t)["h"]
    w = rng.standard_normal((t.shape[0], 2))
    step = np.sqrt(1.0 / cfg.rate) * cfg.bias_drift
    bias = state["bias"] + np.cumsum(w[:, 1] * step)
    state["bias"] = bias[-1]
    return {"h": h + bias + w[:, 0] * cfg.noise}


def _odometer(cfg, vehicle, t, rng):
    st = vehicle.navigation_states(t)
    v_b = np.einsum("nji,nj->ni", dcm_from_quat(st["q_b_n"]), st["v_n"])
    return {"speed": (1.0 + cfg.scale_factor) * v_b[:, 1]
            + rng.standard_normal(t.shape[0]) * cfg.noise}


def _still(vehicle, t):
    return np.linalg.norm(vehicle.navigation_states(t)["v_n"], axis=1) < STILL_SPEED


def streams(sc, vehicle, earth):
    """Yield (sensor, block) for every aiding sensor of scenario ``sc``, sensor after
    sensor, each in blocks of at most BLOCK epochs in time order: block = {"t": (m,),
    value name: (m,) or (m, 3)} (``STREAM_META``). vehicle: the run's ``Vehicle``
    (``rins.truth``); earth: the Earth parameter vector. Nothing is yielded for a
    sensor whose epochs are all dropped (outages, no standstill)."""
    aiding = sc.aiding
    if aiding is None:
        return
    for sensor in aiding.sensors:
        cfg = aiding[sensor]
        rng = rng_for(sc.seed, sensor)
        t_all = epochs(cfg.rate, sc.duration)
        state = {"bias": getattr(cfg, "bias", 0.0)}
        for a in range(0, t_all.shape[0], BLOCK):
            t = t_all[a:a + BLOCK]
            if sensor == "gnss":
                keep = np.ones(t.shape[0], bool)
                for start, length in cfg.outages:
                    keep &= ~((t >= start) & (t < start + length))
                t = t[keep]
                if t.shape[0]:
                    yield sensor, {"t": t, **_gnss(cfg, vehicle, earth, t, rng)}
            elif sensor == "baro":
                yield sensor, {"t": t, **_baro(cfg, vehicle, t, rng, state)}
            elif sensor == "odometer":
                yield sensor, {"t": t, **_odometer(cfg, vehicle, t, rng)}
            else:
                t = t[_still(vehicle, t)]
                if not t.shape[0]:
                    continue
                if sensor == "zupt":
                    yield sensor, {"t": t, "v_n": rng.standard_normal((t.shape[0], 3))
                                   * cfg.noise}
                else:
                    st = vehicle.navigation_states(t)
                    w = rng.standard_normal((t.shape[0], 3)) * cfg.noise
                    d = _offset_lat_lon_h(earth, st["lat"], st["h"], w)
                    yield sensor, {"t": t, "lat": st["lat"] + d[0], "lon": st["lon"] + d[1],
                                   "h": st["h"] + d[2]}
