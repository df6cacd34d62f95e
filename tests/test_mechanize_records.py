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
    assert abs(np.corrcoef(noise[:, 0], noise[:, 1])[0, 1]) < 0.05
    from scipy import stats                      # Gaussian, by an independent test
    assert stats.kstest(noise[:, 0] / sigma, "norm").pvalue > 1e-3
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


LAYOUT = """time:  {column: time, unit: s}
gyro:  {columns: [gyro_x, gyro_y, gyro_z], unit: deg/s, kind: rate}
accel: {columns: [acc_x, acc_y, acc_z], unit: m/s^2, kind: rate}
frame: FRAME
table: {columns: [enc_outer, enc_inner], unit: deg}
"""
P_FRD = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])   # rfu <-> frd


@pytest.fixture(scope="module")
def rate_record(tmp_path_factory):
    """A 2 min run of the ship on the dual-axis table (2 arcsec encoder noise, ideal IMU)
    and the same record as a user's log: the IMU's point rates at the sample times in
    deg/s and m/s^2 of a forward-right-down body, the encoder angles in deg."""
    tmp = tmp_path_factory.mktemp("rate_record")
    from rins.simulation import build_truth
    sc, path = _run(tmp, SHIP, DUAL + [NOISE, "duration=2 min", "output.imu=true"])
    d = _read(path)
    truth, _ = build_truth(sc)
    t = d["imu"]["t"]
    w = np.empty((t.shape[0], 6))
    truth._point_rates(t, w)                   # omega_is^s, f^s at the sample ends
    ang = np.degrees(d["imu"]["turntable_angles"])
    csv = tmp / "log.csv"
    data = np.column_stack([t, np.degrees(w[:, :3] @ P_FRD), w[:, 3:] @ P_FRD, ang])
    np.savetxt(csv, data, delimiter=",", fmt="%.17g", comments="",
               header="time,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z,enc_outer,enc_inner")
    sc_file = tmp / "scenario.yaml"
    sc_file.write_text(sc.text)
    return sc, d, w, csv, sc_file


def _layout(tmp_path, frame="frd", text=LAYOUT):
    p = tmp_path / "layout.yaml"
    p.write_text(text.replace("FRAME", frame))
    return p


def test_user_log_through_a_layout_file(tmp_path, rate_record):
    """The acceptance item: the rates integrated by the trapezoid are off by -dt^3/12 times
    the rates' second derivative per sample, an attitude error of about dt^2/12 |d
    omega_is^s / dt| (docs/motion.md); the tilt it leaves gives a horizontal position
    error of at most g t^2 / 2 times it. Both bounds from the rates' own derivative
    (np.gradient, independent of the reader): the log navigates to the run's /nav
    within them; the same log read as if it were right-forward-up does not."""
    from rins.cli import main
    sc, d, w, csv, sc_file = rate_record
    dt = sc.dt
    eps = dt ** 2 / 12 * np.linalg.norm(np.gradient(w[:, :3], dt, axis=0), axis=1).max()
    T = sc.duration
    errs = {}
    for frame in ("frd", "rfu"):
        out = tmp_path / f"{frame}.h5"
        assert main(["mechanize", str(csv), "--layout", str(_layout(tmp_path, frame)),
                     "--scenario", str(sc_file), "-o", str(out), "-q",
                     *_args(_init_items(d["truth"], d["nav"]))]) == 0
        n, r = _read(out)["nav"], d["nav"]
        de = np.abs(np.angle(np.exp(1j * (n["euler"] - r["euler"])))).max()
        R = 6.378e6
        north = (n["lat"] - r["lat"]) * R
        east = (n["lon"] - r["lon"]) * R * np.cos(r["lat"])
        errs[frame] = (de, np.hypot(north, east).max())
    de, pos = errs["frd"]
    assert de < 2 * eps, (de, eps)
    assert pos < 9.8 * eps * T ** 2 / 2, (pos, 9.8 * eps * T ** 2 / 2)
    assert errs["rfu"][0] > 100 * eps and errs["rfu"][1] > 100 * pos, errs


def _log(tmp_path, header="time,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z,enc_outer,enc_inner",
         times=None, outer=None):
    times = times if times is not None else [k * 0.01 for k in range(301)]
    outer = outer if outer is not None else [0.06 * k for k in range(len(times))]
    p = tmp_path / "log.csv"
    p.write_text(header + "\n" + "".join(f"{t!r},0,0,0,0,0,-9.8,{a!r},0\n"
                                         for t, a in zip(times, outer)))
    return p


INIT = ["--init", "lat=30 deg", "--init", "lon=108 deg", "--init", "h=0 m",
        "--init", "heading=0 deg", "--init", "pitch=0 deg", "--init", "roll=0 deg",
        "--init", "at-rest"]


@pytest.mark.parametrize("change, phrases", [
    # an unknown column
    (lambda L: L.replace("gyro_y,", "gyro_q,"), ["log.csv", "gyro_q", "gyro.columns"]),
    # a unit that is not an angular rate (rate) or angle (increment)
    (lambda L: L.replace("unit: deg/s", "unit: m/s"), ["layout.yaml", "gyro.unit", "angular rate"]),
    (lambda L: L.replace("unit: deg/s, kind: rate", "unit: deg/s, kind: increment"),
     ["layout.yaml", "gyro.unit", "a unit of angle"]),
    # a frame name unknown
    (lambda L: L.replace("FRAME", "xyz"), ["layout.yaml", "frame", "'xyz'", "rfu"]),
    # a layout file with an unknown key
    (lambda L: L + "gyros: {columns: [a, b, c]}\n", ["layout.yaml", "unknown key 'gyros'"]),
    (lambda L: L.replace("kind: rate}", "kind: rate, scale: 2}", 1), ["gyro.scale", "unknown"]),
])
def test_bad_layouts_one_line(tmp_path, capsys, change, phrases):
    log = _log(tmp_path)
    lay = _layout(tmp_path, "frd", change(LAYOUT))
    out = tmp_path / "o.h5"
    out.write_bytes(b"keep")
    refused(["mechanize", log, "--layout", lay, "-o", out, "--force", *INIT], capsys, *phrases)
    assert out.read_bytes() == b"keep"


@pytest.mark.parametrize("make, phrases", [
    # time not increasing (line 5 of the file)
    (lambda p: _log(p, times=[0, 0.01, 0.02, 0.02] + [0.01 * k for k in range(4, 301)]),
     ["increasing times", "'time'", "line 5"]),
    # a table column stepping 30 deg in one 0.01 s sample (the table's maximum rate:
    # 1.5 x the 10 deg/s of the scenario's dual_axis_16)
    (lambda p: _log(p, outer=[0.0] * 100 + [30.0] * 201), ["enc_outer", "steps", "line 102",
                                                          "max_rate 15 deg/s"]),
])
def test_bad_logs_one_line(tmp_path, capsys, make, phrases):
    log = make(tmp_path)
    sc_file = tmp_path / "s.yaml"
    sc_file.write_text((SHIP).read_text())
    out = tmp_path / "o.h5"
    refused(["mechanize", log, "--layout", _layout(tmp_path), "--scenario", sc_file,
             "-o", out, *INIT], capsys, *phrases)
    assert not out.exists()


def test_a_log_that_fits_no_layout_lists_them(tmp_path, capsys):
    log = _log(tmp_path)
    refused(["mechanize", log, "-o", tmp_path / "o.h5", *INIT], capsys, "gnss-ins-sim",
            "PSINS", "bracketed-unit CSV", "--layout FILE.yaml", "time,gyro_x")


def test_layout_names_and_read_record(tmp_path, rate_record):
    """read_record takes a layout file as its layout (rins allan's way); whitespace, comments, no header and a rate instead of a
    time column read the same numbers."""
    from rins.io.imu_record import read_record
    sc, d, w, csv, _ = rate_record
    a = read_record(csv, str(_layout(tmp_path)))
    assert a.dtheta.shape == (sc.n_steps + 1, 3) and a.angles.shape == (sc.n_steps + 1, 2)
    assert a.dt == pytest.approx(sc.dt, rel=1e-12)
    np.testing.assert_allclose(a.angles, d["imu"]["turntable_angles"], rtol=0, atol=1e-15)
    # the trapezoid of the rates, in rins's body axes
    np.testing.assert_allclose(a.dtheta[1:], 0.5 * (w[1:, :3] + w[:-1, :3]) * sc.dt,
                               rtol=0, atol=1e-16)
    txt = tmp_path / "log.txt"
    rows = np.loadtxt(csv, delimiter=",", skiprows=1)
    with open(txt, "w") as f:
        f.write("% logged by a test\n")
        for r in rows:
            f.write(" ".join(f"{float(x)!r}" for x in r[1:]) + "\n")
    lay = tmp_path / "l2.yaml"
    lay.write_text("time: {rate: 100 Hz}\n"
                   "gyro: {columns: [1, 2, 3], unit: deg/s}\n"
                   "accel: {columns: [4, 5, 6], unit: m/s^2}\n"
                   "frame: ned\ntable: {columns: [7, 8], unit: deg}\n"
                   "delimiter: whitespace\ncomment: '%'\nheader: false\n")
    b = read_record(txt, str(lay))
    np.testing.assert_allclose(b.dtheta, a.dtheta, rtol=0, atol=1e-18)
    np.testing.assert_allclose(b.dv, a.dv, rtol=0, atol=1e-15)


def test_record_without_angles_and_a_scenario_turntable(tmp_path, capsys):
    """The continuous-table run's /imu without its angle columns, with the run's scenario:
    the scheme's commanded angles (the true ones of an encoder-free table), said on one
    line, give the run's /nav; --turntable none says the IMU is body-fixed, and then the
    body heading turns with the table (6 deg/s) as the issue saw it."""
    from rins.cli import main
    sc, path = _run(tmp_path, SHIP, CONTINUOUS + ["duration=1 min", "output.imu=true"])
    d = _read(path)
    imu = dict(d["imu"])
    csv = tmp_path / "imu.csv"
    head = ["t [s]"] + [f"dtheta_{c} [rad]" for c in "xyz"] + [f"dv_{c} [m/s]" for c in "xyz"]
    np.savetxt(csv, np.hstack([imu["t"][:, None], imu["dtheta"], imu["dv"]]), delimiter=",",
               header=",".join(head), comments="", fmt="%.17g")
    sc_file = tmp_path / "s.yaml"
    sc_file.write_text(sc.text)
    init = _args(_init_items(d["truth"]))
    assert main(["mechanize", str(csv), "--scenario", str(sc_file), "-o",
                 str(tmp_path / "a.h5"), "-q", *init]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "commanded turntable" in err[0] and "continuous" in err[0], err
    n, r = _read(tmp_path / "a.h5")["nav"], d["nav"]
    assert np.abs(np.angle(np.exp(1j * (n["euler"] - r["euler"])))).max() < 1e-9
    assert np.abs(n["lat"] - r["lat"]).max() < 1e-9
    assert main(["mechanize", str(csv), "--scenario", str(sc_file), "--turntable", "none",
                 "-o", str(tmp_path / "b.h5"), "-q", *init]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "body-fixed" in err[0], err
    b = _read(tmp_path / "b.h5")["nav"]
    turn = np.unwrap(b["euler"][:, 0])
    rate = (turn[-1] - turn[0]) / sc.duration
    # heading counts clockwise, the table turns counter-clockwise seen from above
    assert rate == pytest.approx(-math.radians(6), rel=0.02)
    assert np.all(b["turntable_angles"] == 0)
    # --turntable none on a record with angles is a contradiction
    with_angles = write_imu_csv(tmp_path / "w.csv", d["imu"], False)
    refused(["mechanize", with_angles, "--turntable", "none", "-o", tmp_path / "c.h5", *init],
            capsys, "--turntable", "has them")


def test_hdf5_record_angles(tmp_path):
    """An HDF5 record's outer/inner datasets (with units) are its table angles."""
    from rins.mechanize import mechanize_record, parse_init
    sc, path = _run(tmp_path, SHIP, DUAL + [NOISE, "duration=1 min", "output.imu=true"])
    d = _read(path)
    rec = tmp_path / "rec.h5"
    with h5py.File(rec, "w") as f:
        f["t"] = d["imu"]["t"]
        f["t"].attrs["units"] = "s"
        for i, c in enumerate("xyz"):
            f[f"dtheta_{c}"] = d["imu"]["dtheta"][:, i]
            f[f"dtheta_{c}"].attrs["units"] = "rad"
            f[f"dv_{c}"] = d["imu"]["dv"][:, i]
            f[f"dv_{c}"].attrs["units"] = "m/s"
        for j, name in enumerate(("outer", "inner")):
            f[name] = np.degrees(d["imu"]["turntable_angles"][:, j])
            f[name].attrs["units"] = "deg"
    (tmp_path / "s.yaml").write_text(sc.text)
    res, ref = mechanize_record(rec, scenario=tmp_path / "s.yaml",
                                init=parse_init(_init_items(d["truth"], d["nav"])))
    assert not ref
    de = np.angle(np.exp(1j * (res.nav["euler"] - d["nav"]["euler"])))
    assert np.abs(de).max() < 1e-9


def test_lever_arm_compensation_from_the_angles(tmp_path, capsys):
    """A 10 cm lever arm on the dual-axis table (static base): the record holds the sensors' raw dv (the
    run's /imu/dv_true of an ideal IMU: the lever-arm term still in it) and the angles;
    the term rebuilt from the angles' central differences and removed navigates near the
    run's /nav (which removed the exact integral of the commanded term); without the
    compensation the solution is much further off; with the commanded angles (no angle
    columns) as near."""
    from rins.cli import main
    # (a lever arm is modelled on a static vehicle only)
    sc, path = _run(tmp_path, STATIC, DUAL + ["duration=2 min", "output.imu=true",
                                              "turntable.lever_arm=[0.1 m, 0.05 m, 0.02 m]"])
    d = _read(path)
    imu = dict(d["imu"], dv=d["imu"]["dv_true"])
    assert np.abs(d["imu"]["dv_true"] - d["imu"]["dv"]).max() > 1e-5     # the term is there
    csv = write_imu_csv(tmp_path / "imu.csv", imu, True)
    sc_file = tmp_path / "s.yaml"
    sc_file.write_text(sc.text)
    init = _args(_init_items(d["truth"], d["nav"]))
    R = 6.378e6
    errs = {}
    plain = tmp_path / "plain.csv"
    np.savetxt(plain, np.loadtxt(csv, delimiter=",", skiprows=1)[:, :7], delimiter=",",
               fmt="%.17g", comments="", header=",".join(
                   ["t [s]"] + [f"dtheta_{c} [rad]" for c in "xyz"] +
                   [f"dv_{c} [m/s]" for c in "xyz"]))
    for name, rec, extra in (("angles", csv, []), ("commanded", plain, []),
                             ("off", csv, ["--set", "navigation.lever_arm_compensation=false"])):
        out = tmp_path / f"{name}.h5"
        assert main(["mechanize", str(rec), "--scenario", str(sc_file), "-o", str(out), "-q",
                     *extra, *init]) == 0
        capsys.readouterr()
        n, r = _read(out)["nav"], d["nav"]
        errs[name] = max(np.abs(n["lat"] - r["lat"]).max(), np.abs(n["lon"] - r["lon"]).max()) * R
    assert errs["off"] > 0.1, errs                       # metres without it
    assert errs["angles"] < 1e-3 * errs["off"], errs
    assert errs["commanded"] < 1e-3 * errs["off"], errs


def test_bracketed_csv_table_jump_and_hdf5_through_a_layout(tmp_path, capsys, rate_record):
    """A bracketed CSV's outer column jumping 30 deg in a sample is refused (no scenario:
    the 400 deg/s default maximum allows 4 deg at 100 Hz); the log's columns as 1-d HDF5
    datasets read through the same layout file give the CSV's numbers."""
    rows = ["t [s],wx [deg/s],wy [deg/s],wz [deg/s],ax [m/s^2],ay [m/s^2],az [m/s^2],"
            "outer [deg]"]
    rows += [f"{k * 0.01!r},0,0,0,0,0,9.8,{0.0 if k < 50 else 30.0}" for k in range(301)]
    p = tmp_path / "r.csv"
    p.write_text("\n".join(rows) + "\n")
    refused(["mechanize", p, "-o", tmp_path / "o.h5", *INIT], capsys,
            "'outer [deg]' steps 30 deg", "line 52", "max_rate 400 deg/s", "r.csv")
    assert not (tmp_path / "o.h5").exists()
    from rins.io.imu_record import read_record
    sc, d, w, csv, _ = rate_record
    lay = _layout(tmp_path)
    a = read_record(csv, str(lay))
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    names = open(csv).readline().strip().split(",")
    with h5py.File(tmp_path / "log.h5", "w") as f:
        for j, name in enumerate(names):
            f[name] = data[:, j]
    b = read_record(tmp_path / "log.h5", str(lay))
    assert np.array_equal(a.dtheta, b.dtheta) and np.array_equal(a.angles, b.angles)
