"""rins.io.export: a dataset's groups as CSV files, checked against the dataset read
directly with h5py (the values, the units, the frames), read back by trajectory.file and
rins mechanize (the round trips of docs/export.md), in gnss-ins-sim's layout against its
own names, streamed in blocks, written atomically."""
import math

import h5py
import numpy as np
import pytest
import yaml

from rins import earth as _earth
from rins.config import load_scenario, parse_scenario
from rins.dataset import DatasetWriter
from rins.exceptions import DatasetFormatError, ScenarioError
from rins.io import export as ex
from rins.io.trajectory_file import read_trajectory
from rins.simulation import simulate
from tests.helpers import SCENARIOS

SHIP = SCENARIOS / "ship-dual-axis.yaml"
CAR = SCENARIOS / "filter-car.yaml"
# navigation blocks written out (not 'auto'), so that the stored scenario's block means the
# same for a record navigated by rins mechanize (which has no trajectory to choose from)
PREVIOUS_SAMPLE = ["navigation.algorithm=previous_sample", "navigation.midpoint=false"]


def make_dataset(path, scenario, overrides, imu=True):
    sc = load_scenario(scenario, overrides + (["output.imu=true"] if imu else []))
    with DatasetWriter(path, sc, imu=imu) as w:
        simulate(sc, sink=w.sink, imu_sink=w.imu_sink if imu else None,
                 aiding_sink=w.aiding_sink)
    return sc


def read_csv(path):
    """(header cells, values) of an exported CSV, by numpy (not rins's reader)."""
    with open(path) as f:
        header = f.readline().rstrip("\n").split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def group(path, name):
    with h5py.File(path, "r") as f:
        return {k: f[name][k][()] for k in f[name] if isinstance(f[name][k], h5py.Dataset)}


@pytest.fixture(scope="module")
def car(tmp_path_factory):
    """60 s of the aided car (truth, nav, error, imu, the gnss stream), exported."""
    d = tmp_path_factory.mktemp("car")
    path = d / "car.h5"
    make_dataset(path, CAR, ["duration=60 s", "aiding.gnss.outages=[]"])
    ex.export_dataset(path, d / "out")
    return path, d / "out"


def test_every_group_reads_back_to_the_dataset(car):
    path, out = car
    names = sorted(p.name for p in out.iterdir())
    assert names == ["aiding-gnss.csv", "error.csv", "imu.csv", "nav-table.csv", "nav.csv",
                     "scenario.yaml", "truth-imu_errors.csv", "truth-table.csv", "truth.csv"]
    deg = math.pi / 180
    for g in ("truth", "nav"):
        d = group(path, g)
        header, v = read_csv(out / f"{g}.csv")
        assert header == ["t [s]", "lat [deg]", "lon [deg]", "h [m]", "heading [deg]",
                          "pitch [deg]", "roll [deg]", "vE [m/s]", "vN [m/s]", "vU [m/s]"]
        np.testing.assert_array_equal(v[:, 0], d["t"])
        np.testing.assert_allclose(v[:, 1] * deg, d["lat"], rtol=4e-16, atol=0)
        np.testing.assert_allclose(v[:, 2] * deg, d["lon"], rtol=4e-16, atol=0)
        np.testing.assert_array_equal(v[:, 3], d["h"])
        np.testing.assert_allclose(v[:, 4:7] * deg, d["euler"], rtol=4e-16, atol=1e-300)
        np.testing.assert_array_equal(v[:, 7:10], d["v_n"])
        header, v = read_csv(out / f"{g}-table.csv")
        # a one-axis table (the car's none): the outer angle only
        assert header == ["t [s]", "outer [deg]", "q_s_n_w [1]", "q_s_n_x [1]", "q_s_n_y [1]",
                          "q_s_n_z [1]"]
        np.testing.assert_array_equal(v[:, 2:], d["q_s_n"])
    d = group(path, "error")
    header, v = read_csv(out / "error.csv")
    assert header[:4] == ["t [s]", "phi_E [deg]", "phi_N [deg]", "phi_U [deg]"]
    assert header[-3:] == ["north [m]", "east [m]", "horizontal [m]"] and len(header) == 16
    np.testing.assert_allclose(v[:, 1:4] * deg, d["phi"], rtol=4e-16, atol=1e-300)
    np.testing.assert_array_equal(v[:, 4:7], d["dv"])
    np.testing.assert_array_equal(v[:, 15], d["horizontal"])
    d = group(path, "imu")
    header, v = read_csv(out / "imu.csv")
    # the car's IMU turns on a one-axis table: its encoder angles beside the increments
    assert header == ["t [s]", "dtheta_x [rad]", "dtheta_y [rad]", "dtheta_z [rad]",
                      "dv_x [m/s]", "dv_y [m/s]", "dv_z [m/s]", "outer [rad]"]
    # radians and m/s as stored: '%.17g' reads back to the same bits
    np.testing.assert_array_equal(v[:, 0], d["t"])
    np.testing.assert_array_equal(v[:, 1:4], d["dtheta"])
    np.testing.assert_array_equal(v[:, 4:7], d["dv"])
    np.testing.assert_array_equal(v[:, 7], d["turntable_angles"][:, 0])
    with h5py.File(path, "r") as f:
        gn = {k: f["aiding/gnss"][k][()] for k in ("t", "lat", "lon", "h", "v_n")}
    header, v = read_csv(out / "aiding-gnss.csv")
    assert header == ["t [s]", "lat [deg]", "lon [deg]", "h [m]", "vE [m/s]", "vN [m/s]",
                      "vU [m/s]"]
    col = {h: v[:, i] for i, h in enumerate(header)}
    np.testing.assert_array_equal(col["t [s]"], gn["t"])
    np.testing.assert_allclose(col["lat [deg]"] * deg, gn["lat"], rtol=4e-16, atol=0)
    np.testing.assert_array_equal(col["vN [m/s]"], gn["v_n"][:, 1])
    with h5py.File(path, "r") as f:
        assert (out / "scenario.yaml").read_text().strip() == f.attrs["scenario"].strip()
    assert parse_scenario((out / "scenario.yaml").read_text()).duration == 60.0


def test_blocks_give_the_same_files(car, tmp_path, monkeypatch):
    """Streamed in blocks of 7 rows (a block boundary inside every group) the files are
    byte for byte those of the default blocks."""
    path, out = car
    monkeypatch.setattr(ex, "BLOCK_ROWS", 7)
    ex.export_dataset(path, tmp_path / "small")
    for p in out.iterdir():
        assert (tmp_path / "small" / p.name).read_bytes() == p.read_bytes(), p.name


def _logged_scenario(sc0, path):
    # as tests/truth/test_logged.py: the scenario with its motion from the file
    raw = yaml.safe_load(sc0.text)
    raw.pop("site")
    raw.pop("attitude")
    raw["trajectory"] = {"file": str(path)}
    return parse_scenario(yaml.safe_dump(raw))


def test_truth_read_back_as_a_logged_trajectory_closes(tmp_path):
    """/truth of 5 min of the ship at 10 Hz exported and navigated error-free as
    trajectory.file: the closure of tests/truth/test_logged.py (navigation on the smoothed
    path within 1 mm; on the original truth within 1 mm)."""
    sc0 = make_dataset(tmp_path / "ship.h5", SHIP, ["duration=5 min", "output.rate=10 Hz",
                                                    "imu.preset=none"], imu=False)
    ex.export_dataset(tmp_path / "ship.h5", tmp_path / "out", groups=("truth",))
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "scenario.yaml", "truth-imu_errors.csv", "truth-table.csv", "truth.csv"]
    truth = group(tmp_path / "ship.h5", "truth")
    log = read_trajectory(tmp_path / "out" / "truth.csv")
    np.testing.assert_allclose(log.lat0 + log.dlat, truth["lat"], rtol=1e-15, atol=0)
    np.testing.assert_array_equal(log.v_n, truth["v_n"])
    sc = _logged_scenario(sc0, tmp_path / "out" / "truth.csv")
    r = simulate(sc)
    assert r.error["horizontal"].max() < 1e-3
    assert np.abs(r.error["dh"]).max() < 1e-3
    assert np.abs(r.nav["lat"] - truth["lat"]).max() * 6.4e6 < 1e-3


def _init(truth):
    """--init of the run's truth at t = 0 (SI)."""
    return {"lat": truth["lat"][0], "lon": truth["lon"][0], "h": truth["h"][0],
            "heading": truth["euler"][0, 0], "pitch": truth["euler"][0, 1],
            "roll": truth["euler"][0, 2], "vE": truth["v_n"][0, 0], "vN": truth["v_n"][0, 1],
            "vU": truth["v_n"][0, 2]}


def assert_same_navigation(a, b, earth):
    """/nav ``a`` against ``b`` to 1e-9 of each quantity's scale: position on the ground
    against the distance covered (at least 1 m), height against its range (at least 1 m),
    velocity against the largest speed (at least 1 m/s), attitude against 1 rad."""
    r_m, r_n = _earth.radii_array(earth, np.sin(b["lat"]))
    north = (a["lat"] - b["lat"]) * r_m
    east = (a["lon"] - b["lon"]) * r_n * np.cos(b["lat"])
    covered = max(1.0, np.hypot((b["lat"] - b["lat"][0]) * r_m,
                                (b["lon"] - b["lon"][0]) * r_n * np.cos(b["lat"])).max())
    assert np.hypot(north, east).max() <= 1e-9 * covered
    assert np.abs(a["h"] - b["h"]).max() <= 1e-9 * max(1.0, np.ptp(b["h"]))
    assert np.abs(a["v_n"] - b["v_n"]).max() <= 1e-9 * max(1.0, np.abs(b["v_n"]).max())
    de = (a["euler"] - b["euler"] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(de).max() <= 1e-9


def test_imu_exported_and_mechanized_reproduces_nav(tmp_path):
    """2 min of the ship without turntable, tactical FOG errors: imu.csv navigated by
    rins mechanize with the exported scenario.yaml and --init from the run's truth at
    t = 0 gives the run's /nav."""
    from rins.mechanize import mechanize_record
    sc = make_dataset(tmp_path / "run.h5", SHIP, ["duration=2 min", "turntable.scheme=none",
                                                  "imu.preset=tactical_fog"] + PREVIOUS_SAMPLE)
    ex.export_dataset(tmp_path / "run.h5", tmp_path / "out", groups="imu")
    header, _ = read_csv(tmp_path / "out" / "imu.csv")
    assert "outer [rad]" not in header
    truth, nav = group(tmp_path / "run.h5", "truth"), group(tmp_path / "run.h5", "nav")
    res, has_ref = mechanize_record(tmp_path / "out" / "imu.csv",
                                    scenario=tmp_path / "out" / "scenario.yaml",
                                    init=_init(truth))
    assert not has_ref
    # mechanize takes the sample interval from the record's times (to ~1e-14 of 0.01 s)
    np.testing.assert_allclose(res.t, nav["t"], rtol=1e-12, atol=0)
    assert_same_navigation(res.nav, nav, _earth.from_scenario(sc.earth))
    # and the check can fail: an increment changed by 1e-9 rad moves the attitude beyond it
    text = (tmp_path / "out" / "imu.csv").read_text().splitlines()
    cells = text[50].split(",")
    cells[3] = repr(float(cells[3]) + 1e-8)
    text[50] = ",".join(cells)
    (tmp_path / "bad.csv").write_text("\n".join(text) + "\n")
    res, _ = mechanize_record(tmp_path / "bad.csv", scenario=tmp_path / "out" / "scenario.yaml",
                              init=_init(truth))
    with pytest.raises(AssertionError):
        assert_same_navigation(res.nav, nav, _earth.from_scenario(sc.earth))


def add_table_angles(path, sc):
    """Add /imu/turntable_angles (N, 2) [rad] to a dataset that lacks it (the measured
    encoder angles the records helper stores): the scheme's angles at every sample, the
    run's own encoder readings (/nav/turntable_angles) at the output rows."""
    from rins.truth.turntable import from_config
    with h5py.File(path, "a") as f:
        if "turntable_angles" in f["imu"]:
            return f["imu/turntable_angles"][()]
        t = f["imu/t"][()]
        a, b = from_config(sc.turntable.config()).angles(t)
        angles = np.column_stack([a, b])
        t_out = f["nav/t"][()]
        rows = np.searchsorted(t, t_out)
        assert np.array_equal(t[rows], t_out)
        angles[rows] = f["nav/turntable_angles"][()]
        f["imu"].create_dataset("turntable_angles", data=angles)
        return angles


@pytest.mark.parametrize("scheme, noise, inner", [
    ("continuous", "[20 arcsec, 0 arcsec]", False),
    ("continuous", "[20 arcsec, 20 arcsec]", True),     # the inner encoder's reading moves
    ("dual_axis_16", "[20 arcsec, 20 arcsec]", True)])
def test_table_angle_columns(tmp_path, scheme, noise, inner):
    """imu.csv carries outer [rad] (and inner [rad] where the inner reading is not 0: a
    two-axis table, or an inner encoder with noise) from /imu/turntable_angles, as
    stored."""
    over = ["duration=20 s", "imu.preset=none", f"turntable.scheme={scheme}",
            "turntable.rate=6 deg/s", f"turntable.encoder.noise={noise}"]
    sc = make_dataset(tmp_path / "run.h5", SHIP, over + PREVIOUS_SAMPLE)
    angles = add_table_angles(tmp_path / "run.h5", sc)
    ex.export_dataset(tmp_path / "run.h5", tmp_path / "out", groups="imu,truth")
    header, v = read_csv(tmp_path / "out" / "imu.csv")
    assert header[7:] == (["outer [rad]", "inner [rad]"] if inner else ["outer [rad]"])
    np.testing.assert_array_equal(v[:, 7:], angles[:, :len(header) - 7])
    th, _ = read_csv(tmp_path / "out" / "truth-table.csv")
    assert ("inner [deg]" in th) == inner


@pytest.mark.parametrize("scheme", ["continuous", "dual_axis_16"])
def test_rotating_imu_exported_and_mechanized_reproduces_nav(tmp_path, scheme):
    """A run on a turning table (6 deg/s, encoder noise) exported with its table angles and
    mechanized with the stored scenario and --init at t = 0: /nav (position, velocity,
    body attitude) equals the run's to 1e-9 of each quantity's scale. The run starts its
    IMU at the true IMU attitude, and mechanize turns the --init body attitude into the
    IMU's through the encoders' reading at sample 0, so the body attitude given is the
    run's own at t = 0 (/nav row 0: the true IMU attitude seen through those encoders);
    position and velocity are the truth's."""
    from rins.mechanize import mechanize_record
    over = ["duration=2 min", "imu.preset=tactical_fog", f"turntable.scheme={scheme}",
            "turntable.rate=6 deg/s", "turntable.encoder.noise=[20 arcsec, 20 arcsec]"]
    sc = make_dataset(tmp_path / "run.h5", SHIP, over + PREVIOUS_SAMPLE)
    with h5py.File(tmp_path / "run.h5", "r") as f:
        assert "turntable_angles" in f["imu"]         # stored by the run itself
    ex.export_dataset(tmp_path / "run.h5", tmp_path / "out", groups="imu")
    truth, nav = group(tmp_path / "run.h5", "truth"), group(tmp_path / "run.h5", "nav")
    init = _init(truth)
    init.update(heading=nav["euler"][0, 0], pitch=nav["euler"][0, 1], roll=nav["euler"][0, 2])
    res, _ = mechanize_record(tmp_path / "out" / "imu.csv",
                              scenario=tmp_path / "out" / "scenario.yaml", init=init)
    assert_same_navigation(res.nav, nav, _earth.from_scenario(sc.earth))


# gnss-ins-sim's own names (gnss_ins_sim/sim/ins_data_manager.py legends and output units,
# sim_data.py's 'legend (unit)' headers), written here from its source, not from rins
GNSS_INS_SIM = {
    "time.csv": ["time (sec)"],
    "gyro-0.csv": ["gyro_x (deg/s)", "gyro_y (deg/s)", "gyro_z (deg/s)"],
    "accel-0.csv": ["accel_x (m/s^2)", "accel_y (m/s^2)", "accel_z (m/s^2)"],
    "ref_pos.csv": ["ref_pos_lat (deg)", "ref_pos_lon (deg)", "ref_pos_alt (m)"],
    "ref_vel.csv": ["ref_vel_x (m/s)", "ref_vel_y (m/s)", "ref_vel_z (m/s)"],
    "ref_att_euler.csv": ["ref_Yaw (deg)", "ref_Pitch (deg)", "ref_Roll (deg)"],
    "pos-algo0_0.csv": ["pos_lat (deg)", "pos_lon (deg)", "pos_alt (m)"],
    "vel-algo0_0.csv": ["vel_x (m/s)", "vel_y (m/s)", "vel_z (m/s)"],
    "att_euler-algo0_0.csv": ["Yaw (deg)", "Pitch (deg)", "Roll (deg)"],
}


def test_gnss_ins_sim_layout(tmp_path):
    """A run whose output rate is its IMU rate in gnss-ins-sim's results layout: its names,
    the forward-right-down rates, NED velocities; read back by rins's gnss-ins-sim reader
    (rins.io.imu_record) to the reference and increments of the dataset."""
    from rins.io.imu_record import read_gnss_ins_sim
    make_dataset(tmp_path / "run.h5", SHIP, ["duration=10 s", "turntable.scheme=none",
                                             "output.rate=100 Hz"] + PREVIOUS_SAMPLE)
    ex.export_dataset(tmp_path / "run.h5", tmp_path / "sim", groups="imu,truth,nav,error",
                      layout="gnss-ins-sim")
    out = tmp_path / "sim"
    for name, header in GNSS_INS_SIM.items():
        assert read_csv(out / name)[0] == header, name
    assert (out / "error.csv").exists() and (out / "scenario.yaml").exists()
    imu, truth = group(tmp_path / "run.h5", "imu"), group(tmp_path / "run.h5", "truth")
    _, gyro = read_csv(out / "gyro-0.csv")
    _, accel = read_csv(out / "accel-0.csv")
    _, vel = read_csv(out / "ref_vel.csv")
    dt = 0.01
    # FRD: x forward = rins's y, y right = rins's x, z down = -z
    np.testing.assert_allclose(np.radians(gyro[:, 0]) * dt, imu["dtheta"][:, 1], rtol=1e-14,
                               atol=1e-20)
    np.testing.assert_allclose(np.radians(gyro[:, 2]) * dt, -imu["dtheta"][:, 2], rtol=1e-14,
                               atol=1e-20)
    np.testing.assert_allclose(accel[:, 1] * dt, imu["dv"][:, 0], rtol=1e-14, atol=1e-20)
    np.testing.assert_array_equal(vel, truth["v_n"][:, [1, 0, 2]] * [1, 1, -1])
    rec = read_gnss_ins_sim(out)
    log = rec.reference
    np.testing.assert_allclose(log.lat0 + log.dlat, truth["lat"], rtol=1e-15, atol=0)
    np.testing.assert_allclose(log.v_n, truth["v_n"], rtol=0, atol=1e-15)
    assert rec.dtheta.shape == imu["dtheta"].shape


def test_gnss_ins_sim_layout_needs_one_time_base(car, tmp_path):
    path, _ = car
    with pytest.raises(ScenarioError, match="one time base"):
        ex.export_dataset(path, tmp_path / "sim", layout="gnss-ins-sim")
    assert not (tmp_path / "sim").exists()
    ex.export_dataset(path, tmp_path / "sim", layout="gnss-ins-sim",
                      groups="truth,nav,aiding")
    assert read_csv(tmp_path / "sim" / "gps-0.csv")[0] == [
        "gps_lat (deg)", "gps_lon (deg)", "gps_alt (m)", "gps_vN (m/s)", "gps_vE (m/s)",
        "gps_vD (m/s)"]
    assert read_csv(tmp_path / "sim" / "gps_time.csv")[0] == ["gps_time (sec)"]


def test_bad_requests_name_what_is_wrong(car, tmp_path):
    path, _ = car
    with pytest.raises(ScenarioError, match="--groups: got 'tru'"):
        ex.export_dataset(path, tmp_path / "a", groups="tru")
    with pytest.raises(ScenarioError, match="--layout: got 'psins'"):
        ex.export_dataset(path, tmp_path / "a", layout="psins")
    p = tmp_path / "plain.h5"
    with h5py.File(p, "w") as f:
        f["x"] = np.zeros(3)
    with pytest.raises(DatasetFormatError, match="not a rins dataset"):
        ex.export_dataset(p, tmp_path / "a")
    make_dataset(tmp_path / "noimu.h5", SHIP, ["duration=10 s"], imu=False)
    with pytest.raises(DatasetFormatError, match="no group /imu"):
        ex.export_dataset(tmp_path / "noimu.h5", tmp_path / "a", groups="imu")
    assert not (tmp_path / "a").exists()


def test_a_failure_leaves_nothing(car, tmp_path, monkeypatch):
    """A failure in the middle (a full disk, here a raising formatter after two blocks):
    no folder made, no temporary folder left; an existing folder's files unchanged."""
    path, _ = car
    calls = {"n": 0}
    real = ex._format

    def failing(block):
        calls["n"] += 1
        if calls["n"] > 2:
            raise OSError(28, "No space left on device")
        return real(block)
    monkeypatch.setattr(ex, "_format", failing)
    with pytest.raises(OSError):
        ex.export_dataset(path, tmp_path / "new")
    assert list(tmp_path.iterdir()) == []
    keep = tmp_path / "keep"
    keep.mkdir()
    (keep / "truth.csv").write_text("mine\n")
    calls["n"] = 0
    with pytest.raises(OSError):
        ex.export_dataset(path, keep, force=True)
    assert (keep / "truth.csv").read_text() == "mine\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep"]
    assert [p.name for p in keep.iterdir()] == ["truth.csv"]
