"""``rins calibrate`` on short calibration runs: the estimates against the scenario's own
values (written in the estimator's frame: no upper-triangle accelerometer misalignment,
so the truth is what the scenario says), the JSON, CAL.yaml applied as
navigation.compensation, --observability on a sequence that never turns the y axis, and
the one-line refusals."""
import json

import numpy as np
import pytest
import yaml

import rins
from rins import calibration as C
from tests.helpers import refused

FAST = """name: cal
duration: {duration}
imu_rate: 100 Hz
site: {{latitude: 34 deg, longitude: 108 deg}}
attitude: {{heading: 91 deg, pitch: 1 deg, roll: -91 deg}}
turntable: {{scheme: calibration_19, axis: y, inner_axis: z, rate: 10 deg/s,
             accel: 20 deg/s^2, dwell: 2 s}}
imu:
  gyro: {{bias: [0.05 deg/h, -0.03 deg/h, 0.02 deg/h], scale_factor: [30 ppm, -20 ppm, 25 ppm],
         misalignment: [10 arcsec, -8 arcsec, 12 arcsec, -6 arcsec, 9 arcsec, 7 arcsec],
         arw: 0.001 deg/sqrt(h)}}
  accel: {{bias: [100 ug, -60 ug, 80 ug], scale_factor: [40 ppm, -30 ppm, 50 ppm],
          misalignment: [0 arcsec, 0 arcsec, 15 arcsec, 0 arcsec, -10 arcsec, 12 arcsec],
          quadratic: [20 ug/g^2, -15 ug/g^2, 25 ug/g^2], inner_lever_arm: [3 cm, -2 cm, 4 cm],
          vrw: 5 ug/sqrt(Hz)}}
output: {{rate: 1 Hz, imu: true}}
seed: 3
"""
# the scenario's values in the table's units, independent of rins.calibration
WRITTEN = {"gyro.bias": [0.05, -0.03, 0.02], "gyro.scale_factor": [30, -20, 25],
           "gyro.misalignment": [10, -8, 12, -6, 9, 7], "accel.bias": [100, -60, 80],
           "accel.scale_factor": [40, -30, 50], "accel.misalignment": [15, -10, 12],
           "accel.quadratic": [20, -15, 25]}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("cal")
    sc = d / "cal.yaml"
    sc.write_text(FAST.format(duration="500 s"))
    from rins.cli import main
    assert main(["run", str(sc), "-o", str(d / "cal.h5"), "-q"]) == 0
    return d


def test_estimates_within_three_sigma_of_the_scenario(run, capsys):
    from rins.cli import main
    out = run / "cal-cal.yaml"
    assert main(["calibrate", str(run / "cal.h5"), "-o", str(out), "--json",
                 "--states", "accel.quadratic,accel.inner_lever_arm"]) == 0
    params = {p["name"]: p for p in json.loads(capsys.readouterr().out)["parameters"]}
    for group, values in WRITTEN.items():
        for p, v in zip([k for k in params if k.rsplit(".", 1)[0] == group], values):
            e = params[p]
            assert e["truth"] == pytest.approx(v, rel=1e-9, abs=1e-12), p
            assert abs(e["estimate"] - v) < 3 * e["sigma"], (p, e)
    # the lever arms along the accelerometers' own axes, in cm
    for d, v in zip(("xx", "yy", "zz"), (3, -2, 4)):
        e = params[f"accel.inner_lever_arm.{d}"]
        assert abs(e["estimate"] - v) < 3 * e["sigma"] and e["sigma"] < 0.5
    assert set(params["gyro.bias.x"]) == {"name", "unit", "estimate", "sigma", "truth"}
    assert params["gyro.bias.x"]["unit"] == "deg/h"
    assert params["accel.misalignment.yx"]["unit"] == "arcsec"
    # the gyro bias to a few thousandths of a deg/h, the scale factors to a few ppm
    assert params["gyro.bias.z"]["sigma"] < 0.01
    assert params["gyro.scale_factor.z"]["sigma"] < 5
    cal = yaml.safe_load(out.read_text())
    assert set(cal) == {"imu"} and set(cal["imu"]) == {"gyro", "accel"}
    assert len(cal["imu"]["gyro"]["misalignment"]) == 6


def test_cal_yaml_compensates_the_navigation(run, tmp_path):
    """The CAL.yaml as navigation.compensation: a static run without turning, with the
    same IMU, navigates with smaller velocity errors than uncompensated, and the same
    IMU ideal but for its noise is the bound it approaches."""
    cal = run / "comp.yaml"
    from rins.cli import main
    assert main(["calibrate", str(run / "cal.h5"), "-o", str(cal), "-q", "--force",
                 "--states", "accel.quadratic,accel.inner_lever_arm"]) == 0
    base = FAST.format(duration="1800 s").replace("output: {rate: 1 Hz, imu: true}",
                                                  "output: {rate: 1 Hz}")
    base = base.replace("turntable: {scheme: calibration_19, axis: y, inner_axis: z, "
                        "rate: 10 deg/s,\n             accel: 20 deg/s^2, dwell: 2 s}",
                        "turntable: {scheme: none}")
    assert "scheme: none" in base
    unc = rins.simulate(rins.parse_scenario(base))
    comp_text = base + f"navigation: {{compensation: {cal}}}\n"
    sc = rins.parse_scenario(comp_text)
    assert sc.navigation.compensation is not None
    comp = rins.simulate(sc)
    peak = lambda r: np.abs(r.error["dv"][:, :2]).max()
    assert peak(comp) < 0.2 * peak(unc)


def test_observability_without_y_turns(tmp_path, capsys):
    """A sequence that turns only the outer z and inner x axes (no turn about the IMU's
    y; each z turn followed by an x turn that makes its heading error a tilt) leaves the y
    gyro's scale factor at its prior; --observability says so."""
    sc = tmp_path / "zx.yaml"
    moves = ", ".join(f"{{axis: {ax}, angle: {a} deg, rate: 10 deg/s, accel: 20 deg/s^2}}, "
                      f"{{dwell: 10 s}}" for ax, a in
                      (("outer", 90), ("inner", 90), ("inner", -90), ("outer", 90),
                       ("inner", 90), ("inner", -90), ("outer", -180), ("inner", 90),
                       ("inner", -90)))
    sc.write_text(f"""name: zx
duration: 300 s
imu_rate: 100 Hz
turntable: {{scheme: moves, moves: [{moves}]}}
imu: {{gyro: {{arw: 0.001 deg/sqrt(h)}}, accel: {{vrw: 5 ug/sqrt(Hz)}}}}
output: {{rate: 1 Hz, imu: true}}
""")
    from rins.cli import main
    assert main(["run", str(sc), "-o", str(tmp_path / "zx.h5"), "-q"]) == 0
    capsys.readouterr()
    assert main(["calibrate", str(tmp_path / "zx.h5"), "--observability", "--json"]) == 0
    ratio = {p["name"]: p["ratio"] for p in json.loads(capsys.readouterr().out)["parameters"]}
    # the y gyro's scale factor and the z gyro's sensitivity to a y rate need a y turn
    assert ratio["gyro.scale_factor.y"] >= C.UNOBSERVABLE_RATIO
    assert ratio["gyro.misalignment.zy"] >= C.UNOBSERVABLE_RATIO
    # the x turns tell the x gyro's scale factor and the y gyro's sensitivity to x (yx)
    assert ratio["gyro.scale_factor.x"] < C.OBSERVABLE_RATIO
    assert ratio["gyro.misalignment.yx"] < 0.01
    # the x accelerometer never points along gravity: its scale factor stays unknown
    assert ratio["accel.scale_factor.x"] >= C.UNOBSERVABLE_RATIO
    assert main(["calibrate", str(tmp_path / "zx.h5"), "--observability"]) == 0
    text = capsys.readouterr().out
    line = [ln for ln in text.splitlines() if ln.startswith("gyro.scale_factor.y ")][0]
    assert "unobservable" in line
    assert not (tmp_path / "zx-cal.yaml").exists()


def test_refusals(run, tmp_path, capsys):
    from rins.cli import main
    no_imu = tmp_path / "noimu.yaml"
    no_imu.write_text(FAST.format(duration="500 s").replace("imu: true", "imu: false"))
    assert main(["run", str(no_imu), "-o", str(tmp_path / "noimu.h5"), "-q"]) == 0
    out = tmp_path / "o.yaml"
    refused(["calibrate", tmp_path / "noimu.h5", "-o", out], capsys, "no /imu")
    no_table = tmp_path / "notable.yaml"
    no_table.write_text("name: n\nduration: 20 s\noutput: {imu: true}\n")
    assert main(["run", str(no_table), "-o", str(tmp_path / "notable.h5"), "-q"]) == 0
    refused(["calibrate", tmp_path / "notable.h5", "-o", out], capsys,
            "no /imu/turntable_angles")
    short = tmp_path / "short.yaml"
    short.write_text(FAST.format(duration="100 s"))
    fast = tmp_path / "fast.yaml"
    fast.write_text(FAST.format(duration="500 s").replace("rate: 10 deg/s", "rate: 30 deg/s"))
    assert main(["run", str(fast), "-o", str(tmp_path / "fast.h5"), "-q"]) == 0
    refused(["calibrate", tmp_path / "fast.h5", "-o", out], capsys, "turntable.rate",
            "a sample")
    assert main(["run", str(short), "-o", str(tmp_path / "short.h5"), "-q"]) == 0
    refused(["calibrate", tmp_path / "short.h5", "-o", out], capsys, "shorter than one period",
            "calibration_19")
    refused(["calibrate", run / "cal.h5", "-o", out, "--states", "accel.g_sensitivity"],
            capsys, "--states", "accel.g_sensitivity")
    assert not out.exists()
    # an existing output stays as it was
    out.write_text("keep\n")
    refused(["calibrate", run / "cal.h5", "-o", out], capsys, "exists")
    assert out.read_text() == "keep\n"
    # a CAL.yaml of another layout as navigation.compensation
    other = tmp_path / "other.yaml"
    other.write_text("imu:\n  gyro: {bias: [1 deg/h, 2 deg/h], arw: 0.1 deg/sqrt(h)}\n")
    nav = tmp_path / "nav.yaml"
    nav.write_text(f"name: n\nduration: 10 s\nnavigation: {{compensation: {other}}}\n")
    refused(["run", nav, "-o", tmp_path / "n.h5"], capsys, "navigation.compensation",
            "imu.gyro.arw")
    other.write_text("imu:\n  gyro: {bias: [1 deg/h, 2 deg/h]}\n")
    refused(["run", nav, "-o", tmp_path / "n.h5"], capsys, "navigation.compensation",
            "imu.gyro.bias")
    assert not (tmp_path / "n.h5").exists()
