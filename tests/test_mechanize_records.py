"""rins mechanize on rotating-IMU records (issue 22, sections 1 and 2): a run's /imu with
its encoder angles (/imu/turntable_angles) written as a bracketed-unit CSV with outer/inner
columns navigates to the run's /nav; the same record as a user's log (time, gyro_x ...,
deg/s, forward-right-down) through a layout file within the trapezoid's bound; a record
without angles and a scenario's turntable; --init's velocity never a silent 0; bad input one
line each."""
import math

import h5py
import numpy as np
import pytest

from rins.config import load_scenario
from rins.dataset import DatasetWriter
from rins.simulation import simulate
from tests.helpers import SCENARIOS, refused

SHIP = SCENARIOS / "ship-dual-axis.yaml"
STATIC = SCENARIOS / "paper-3.1-rotating.yaml"
# the two tables of the acceptance item, each with 2 arcsec of white encoder noise
CONTINUOUS = ["turntable.scheme=continuous", "turntable.rate=6 deg/s"]
DUAL = ["turntable.scheme=dual_axis_16"]
NOISE = "turntable.encoder.noise=[2 arcsec, 2 arcsec]"
# a one-axis table: no inner encoder (its inner angle is 0)
NOISE_1 = "turntable.encoder.noise=[2 arcsec, 0 arcsec]"


def _run(tmp_path, scenario, overrides, name="run.h5"):
    sc = load_scenario(scenario, overrides)
    path = tmp_path / name
    with DatasetWriter(path, sc, imu=True) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink)
    return sc, path


def _read(path):
    with h5py.File(path) as f:
        return {g: {k: f[g][k][()] for k in f[g] if isinstance(f[g][k], h5py.Dataset)}
                for g in f if isinstance(f[g], h5py.Group) and "t" in f[g]}


def write_imu_csv(path, imu, two_axis):
    """The agreed bracketed-unit CSV of a dataset's /imu (what ``rins export`` writes):
    t [s], dtheta_x..z [rad], dv_x..z [m/s], outer [rad] (and inner [rad]), '%.17g'."""
    cols = [imu["t"][:, None], imu["dtheta"], imu["dv"], imu["turntable_angles"][:, :1]]
    head = ["t [s]"] + [f"dtheta_{c} [rad]" for c in "xyz"] + [f"dv_{c} [m/s]" for c in "xyz"]
    head.append("outer [rad]")
    if two_axis:
        cols.append(imu["turntable_angles"][:, 1:])
        head.append("inner [rad]")
    np.savetxt(path, np.hstack(cols), delimiter=",", header=",".join(head), comments="",
               fmt="%.17g")
    return path


def _init_items(truth, nav=None):
    """--init of the run's truth at t = 0 (position, velocity, body attitude), in SI. With
    nav: the body attitude of the run's /nav at t = 0 instead: the run starts its IMU at the
    true q_s_n(0), and a record's navigation forms the IMU's attitude from the body's and
    the encoders' reading at sample 0, so the body attitude that gives the run's IMU
    attitude through that reading is the one the run itself reports at t = 0 (the truth's
    differs from it by the encoder noise of sample 0)."""
    e = [float(x) for x in (truth if nav is None else nav)["euler"][0]]
    v = [float(x) for x in truth["v_n"][0]]
    truth = {k: [float(truth[k][0])] for k in ("lat", "lon", "h")}
    return [f"lat={truth['lat'][0]!r} rad", f"lon={truth['lon'][0]!r} rad",
            f"h={truth['h'][0]!r} m", f"heading={e[0]!r} rad", f"pitch={e[1]!r} rad",
            f"roll={e[2]!r} rad", f"vE={v[0]!r} m/s", f"vN={v[1]!r} m/s", f"vU={v[2]!r} m/s"]


def _args(items):
    return [a for it in items for a in ("--init", it)]


def test_turntable_angles_are_the_encoders_readings(tmp_path):
    """/imu/turntable_angles: the true angles plus 2 arcsec of white noise per sample, and
    at the output samples the very readings the run's body attitude went through."""
    sc, path = _run(tmp_path, SHIP, ["duration=1 min", NOISE, "output.rate=10 Hz"])
    d = _read(path)
    ang = d["imu"]["turntable_angles"]
    assert ang.shape == (sc.n_steps + 1, 2)
    from rins.truth.turntable import from_config
    tt = from_config(sc.turntable.config())
    a, b = tt.angles(d["imu"]["t"])
    noise = ang - np.column_stack([a, b])
    sigma = math.radians(2 / 3600)
    assert np.std(noise[:, 0]) == pytest.approx(sigma, rel=0.05)
    assert np.std(noise[:, 1]) == pytest.approx(sigma, rel=0.05)
    assert abs(np.corrcoef(noise[1:, 0], noise[:-1, 0])[0, 1]) < 0.05
    # the run's nav body attitude = q_s_n (nav) through the stored angles at its rows
    from rins.rotations import euler_from_quat, quat_conj, quat_multiply
    every = sc.output_every
    q_sb = tt.q_s_b_nominal(ang[::every, 0], ang[::every, 1])
    q_bn = quat_multiply(d["nav"]["q_s_n"], quat_conj(q_sb))
    e = np.stack(euler_from_quat(q_bn), -1)
    assert np.abs(np.angle(np.exp(1j * (e - d["nav"]["euler"])))).max() < 1e-12
    # a body-fixed IMU stores no angles
    _, p2 = _run(tmp_path, STATIC, ["duration=10 s", "turntable.scheme=none"], "fixed.h5")
    assert "turntable_angles" not in _read(p2)["imu"]


@pytest.mark.parametrize("table", ["continuous", "dual_axis_16"])
def test_rotating_record_with_angles_reproduces_nav(tmp_path, capsys, table):
    """The acceptance item: a run on a turning table with encoder noise, its /imu as the
    bracketed CSV with outer/inner columns, mechanized from the run's truth at t = 0: /nav
    equals the run's to 1e-9 of each quantity's scale (position in m of the Earth's radius,
    velocity of the speed, attitude of a radian). The scheme's geometry (outer z, inner x)
    comes from the run's scenario file."""
    from rins.cli import main
    over = (CONTINUOUS + [NOISE_1] if table == "continuous" else DUAL + [NOISE]) + \
        ["duration=3 min", "output.imu=true"]
    sc, path = _run(tmp_path, SHIP, over)
    d = _read(path)
    csv = write_imu_csv(tmp_path / "imu.csv", d["imu"], table == "dual_axis_16")
    sc_file = tmp_path / "scenario.yaml"
    sc_file.write_text(sc.text)
    out = tmp_path / "m.h5"
    assert main(["mechanize", str(csv), "-o", str(out), "-q", "--scenario", str(sc_file),
                 *_args(_init_items(d["truth"], d["nav"]))]) == 0
    assert capsys.readouterr().err == ""          # the record has angles: no note
    m = _read(out)
    n, r = m["nav"], d["nav"]
    assert n["t"].shape == r["t"].shape and np.abs(n["t"] - r["t"]).max() < 1e-9
    R = 6.4e6
    assert np.abs(n["lat"] - r["lat"]).max() * R < 1e-9 * R
    assert np.abs(n["lon"] - r["lon"]).max() * R < 1e-9 * R
    assert np.abs(n["h"] - r["h"]).max() < 1e-9 * R
    speed = np.abs(r["v_n"]).max()
    assert np.abs(n["v_n"] - r["v_n"]).max() < 1e-9 * speed
    de = np.angle(np.exp(1j * (n["euler"] - r["euler"])))
    assert np.abs(de).max() < 1e-9
    # the table turned (so the body attitude went through the angles): the IMU's heading
    # is far from the body's
    from rins.rotations import euler_from_quat
    imu_heading = euler_from_quat(n["q_s_n"])[0]
    assert np.abs(np.angle(np.exp(1j * (imu_heading - n["euler"][:, 0])))).max() > 1.0
    assert np.array_equal(n["turntable_angles"][:, 0],
                          d["imu"]["turntable_angles"][::sc.output_every, 0])
