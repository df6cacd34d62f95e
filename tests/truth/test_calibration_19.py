"""The ``calibration_19`` preset against its source: PSINS'
demos/test_system_calibration_19pos.m turns the IMU about its own axes (attrottt:
C <- C rv2m(U angle)); after each of its 18 turns the gimbal (outer y, inner z) must hold
the attitude that product of turns gives, and the timing must be PSINS' holds."""
import math

import numpy as np
import pytest

from rins.truth import schemes as S
from rins.truth import turntable as TT
from tests.helpers import refused

# the rows of PSINS' paras table: (U, angle deg), as printed in the source
PSINS_19 = [((0, 1, 0), 90), ((0, 1, 0), 90), ((0, 1, 0), 90), ((0, 1, 0), -90),
            ((0, 1, 0), -90), ((0, 1, 0), -90), ((0, 0, 1), 90), ((1, 0, 0), 90),
            ((1, 0, 0), 90), ((1, 0, 0), 90), ((-1, 0, 0), 90), ((-1, 0, 0), 90),
            ((-1, 0, 0), 90), ((0, 0, 1), 90), ((0, 0, 1), 90), ((0, 0, -1), 90),
            ((0, 0, -1), 90), ((0, 0, -1), 90)]


def _turntable(**params):
    return TT.from_config({"scheme": "calibration_19", "outer_axis": "y", "inner_axis": "z",
                           **params})


def _rodrigues(u, a):
    """R(u, a) by Rodrigues' formula (PSINS' rv2m), independent of schemes.rotation_about."""
    u = np.asarray(u, float) / np.linalg.norm(u)
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * K @ K


def test_each_position_is_psins_product_of_imu_axis_turns():
    mech = _turntable()
    ends = [t0 + dur for t0, dur, mv in mech.scheme.segments if "dwell" in mv][1:]
    assert len(ends) == 18
    C = np.eye(3)
    positions = [C]
    for (u, ang), t_end in zip(PSINS_19, ends):
        C = C @ _rodrigues(u, math.radians(ang))
        positions.append(C)
        np.testing.assert_allclose(mech.C_s_b(np.array([t_end - 1.0]))[0], C, atol=1e-12)
    # 19 positions, the last the first again; gravity (an IMU axis's direction) visits +-x,
    # +-y, +-z of the IMU, which is what separates biases from scale factors
    np.testing.assert_allclose(positions[-1], np.eye(3), atol=1e-12)
    up = {tuple(np.round(P.T @ [0, 0, 1]).astype(int)) for P in positions}
    assert len(up) == 6


def test_timing_is_psins_holds_and_turns():
    """PSINS holds T0 before and T1 = T0 after each 9 s turn (70 s around the first, 20 s
    around the others); our turns take |A|/w + ta at 10 deg/s."""
    w, a = math.radians(10), math.radians(10)
    sch = S.preset("calibration_19", rate=w, accel=a)
    ta = 1.875 * w / a
    turn = (math.pi / 2) / w + ta
    holds = 70 + 90 + 16 * 40 + 20
    assert sch.period == pytest.approx(18 * turn + holds, rel=1e-12)
    assert sch.net_angles == (0.0, 0.0)
    dw = [d for _, d, mv in sch.segments if "dwell" in mv]
    assert dw == [70.0, 90.0] + [40.0] * 16 + [20.0]
    sch = S.preset("calibration_19", dwell=5.0, first_dwell=0.0)
    assert [d for _, d, mv in sch.segments if "dwell" in mv] == [5.0] + [10.0] * 16 + [5.0]


def test_two_axis_z_x_gimbal_cannot_hold_the_positions():
    """Why the preset is written for outer y / inner z: the second position Ry(90 deg) is
    no Rz(a) Rx(b) (its x axis goes to -z, which Rz(a) Rx(b) x = Rz(a) x never does)."""
    C = _rodrigues((0, 1, 0), math.pi / 2)
    assert np.allclose(C @ [1, 0, 0], [0, 0, -1])
    a = np.linspace(0, 2 * math.pi, 721)
    assert np.min(np.abs(np.stack([np.cos(a), np.sin(a), 0 * a], 1) @ [0, 0, -1] + 1)) == 1.0


def test_other_axes_refused(tmp_path, capsys):
    sc = tmp_path / "s.yaml"
    sc.write_text("name: c\nduration: 10 s\nturntable: {scheme: calibration_19, axis: z}\n")
    out = tmp_path / "o.h5"
    refused(["run", sc, "-o", out], capsys, "turntable.axis", "calibration_19")
    assert not out.exists()
    with pytest.raises(ValueError, match="inner_axis"):
        TT.from_config({"scheme": "calibration_19", "outer_axis": "y", "inner_axis": "x"})


def test_calibration_19_takes_its_gimbal_axes_unless_written():
    # the preset's turns are about the IMU's own axes only on an outer y, inner z gimbal:
    # a scenario that writes no axes gets them; one that writes others is refused
    from rins.config import parse_scenario
    from rins.exceptions import ScenarioError
    text = "name: c\nduration: 10 s\nturntable: {scheme: calibration_19%s}\n"
    sc = parse_scenario(text % "")
    assert (sc.turntable.axis, sc.turntable.inner_axis) == ("y", "z")
    with pytest.raises(ScenarioError, match="turntable.axis"):
        parse_scenario(text % ", axis: z")
