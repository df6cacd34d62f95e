"""IMU grade presets (``imu.preset``): datasheet values written as a scenario would write
them, each with where it comes from. docs/sensors.md has the table with its sources.

A preset fills the ``imu.gyro.*`` / ``imu.accel.*`` keys the scenario does not write; a
key written beside the preset overrides it (``rins.config.scenario``). Values marked
``assumed`` are not on the datasheet (correlation times, random walks, some
repeatabilities): they are typical of the class and should be replaced by the user's own
Allan analysis. A datasheet tolerance given as +-x (not as 1 sigma) is read as 3 sigma.

Sources: [MPU] InvenSense MPU-6000/6050 Product Specification rev. 3.4 (2013);
[ADIS] Analog Devices ADIS16488A data sheet; [KVH] KVH DSP-1750 data sheet;
[paper] the paper's 0.005 deg/h gyro bias (Hu et al.), with the angle random walk and
accelerometer bias of a navigation-grade FOG system from [class]; [class] grade figures of Groves, Principles of GNSS, Inertial and Multisensor
Integrated Navigation Systems, 2nd ed. (2013), ch. 4.
"""

# name -> {"gyro": {key: (value, source)}, "accel": {...}, "about": text}
GRADES = {
    "consumer_mems": {
        "about": "consumer MEMS, MPU-6050 class [MPU]",
        "gyro": {"arw": ("0.3 deg/sqrt(h)", "MPU: 0.005 deg/s/sqrt(Hz)"),
                 "bias_instability": ("20 deg/h", "assumed (not on the datasheet)"),
                 "bias_correlation_time": ("300 s", "assumed; floor over 6-600 s"),
                 "bias_random_walk": ("30 deg/h/sqrt(h)", "assumed"),
                 "turn_on_bias": ("6.7 deg/s", "MPU: zero-rate offset +-20 deg/s as 3 sigma"),
                 "g_sensitivity": ("360 deg/h/g", "MPU: linear acceleration 0.1 deg/s/g")},
        "accel": {"vrw": ("400 ug/sqrt(Hz)", "MPU: noise density 400 ug/sqrt(Hz)"),
                  "bias_instability": ("100 ug", "assumed (not on the datasheet)"),
                  "bias_correlation_time": ("1 h", "assumed; floor over 72 s-2 h"),
                  "turn_on_bias": ("17 mg", "MPU: zero-g offset +-50 mg (x, y) as 3 sigma")},
    },
    "tactical_mems": {
        "about": "industrial/tactical MEMS, ADIS16488 class [ADIS]",
        "gyro": {"arw": ("0.26 deg/sqrt(h)", "ADIS: angular random walk"),
                 "bias_instability": ("5.1 deg/h", "ADIS: in-run bias stability"),
                 "bias_correlation_time": ("1 h", "assumed; floor over 72 s-2 h"),
                 "bias_random_walk": ("2 deg/h/sqrt(h)", "assumed"),
                 "turn_on_bias": ("0.2 deg/s", "ADIS: bias repeatability"),
                 "g_sensitivity": ("32.4 deg/h/g", "ADIS: linear acceleration effect 0.009 deg/s/g"),
                 "quantization": ("3.353e-7 deg", "ADIS: 32-bit delta angle, +-720 deg / 2^31")},
        "accel": {"vrw": ("0.029 m/s/sqrt(h)", "ADIS: velocity random walk"),
                  "bias_instability": ("100 ug", "ADIS: in-run bias stability 0.1 mg"),
                  "bias_correlation_time": ("30 min", "assumed; floor over 0.32 s-3 h"),
                  "bias_model": ("flicker_wide", "its VRW meets the floor at 0.55 s"),
                  "turn_on_bias": ("16 mg", "ADIS: bias repeatability"),
                  "quantization": ("9.313e-8 m/s", "ADIS: 32-bit delta velocity, +-200 m/s / 2^31")},
    },
    "tactical_fog": {
        "about": "tactical FOG IMU, KVH DSP-1750 class [KVH]",
        "gyro": {"arw": ("0.012 deg/sqrt(h)", "KVH: angle random walk"),
                 "bias_instability": ("0.05 deg/h", "KVH: bias instability"),
                 "bias_correlation_time": ("600 s", "assumed; floor over 12-1200 s"),
                 "turn_on_bias": ("1 deg/h", "assumed")},
        "accel": {"vrw": ("120 ug/sqrt(Hz)", "KVH: velocity random walk 0.12 mg/sqrt(Hz)"),
                  "bias_instability": ("50 ug", "KVH: bias instability 0.05 mg"),
                  "bias_correlation_time": ("30 min", "assumed; floor over 36 s-1 h"),
                  "turn_on_bias": ("1 mg", "assumed")},
    },
    "navigation": {
        "about": "navigation grade (the paper's 0.005 deg/h) [paper]",
        "gyro": {"arw": ("0.002 deg/sqrt(h)", "class: navigation-grade FOG"),
                 "bias_instability": ("0.005 deg/h", "paper: its gyro bias"),
                 "bias_correlation_time": ("6 h", "assumed; floor over 7 min-12 h"),
                 "turn_on_bias": ("0.005 deg/h", "assumed")},
        "accel": {"vrw": ("5 ug/sqrt(Hz)", "assumed (quartz pendulous class)"),
                  "bias_instability": ("20 ug", "class: navigation-grade accelerometer"),
                  "bias_correlation_time": ("1 h", "assumed; floor over 0.64 s-6 h"),
                  "bias_model": ("flicker_wide", "its VRW meets the floor at 0.14 s"),
                  "turn_on_bias": ("20 ug", "assumed")},
    },
    "strategic": {
        "about": "strategic grade [class]",
        "gyro": {"arw": ("0.0001 deg/sqrt(h)", "class"),
                 "bias_instability": ("0.0002 deg/h", "class"),
                 "bias_correlation_time": ("3 h", "assumed; floor over 3.6 min-6 h"),
                 "turn_on_bias": ("0.0002 deg/h", "assumed")},
        "accel": {"vrw": ("1 ug/sqrt(Hz)", "class"),
                  "bias_instability": ("1 ug", "class"),
                  "bias_correlation_time": ("3 h", "assumed; floor over 1.9 s-18 h"),
                  "bias_model": ("flicker_wide", "its VRW meets the floor at 2.3 s"),
                  "turn_on_bias": ("1 ug", "assumed")},
    },
}

NAMES = ("none",) + tuple(GRADES)


def preset_values(name):
    """{"gyro": {key: value}, "accel": {key: value}} of grade ``name`` (empty for none)."""
    if name == "none":
        return {"gyro": {}, "accel": {}}
    g = GRADES[name]
    return {s: {k: v for k, (v, _) in g[s].items()} for s in ("gyro", "accel")}
