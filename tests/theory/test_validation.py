"""The linear theory (rins.theory) judged by the nonlinear simulation (issue acceptance).

Independent routes: the simulation integrates exact increments through the full
quaternion mechanization; the theory is Eq. (1) with constants derived from it.
"""
import json

import numpy as np
import pytest

from rins import theory, validate
from rins import load_scenario, simulate

from tests.helpers import SCENARIOS

ARCSEC = np.pi / 648000
DPH = np.pi / 180 / 3600
UG = 9.80665e-6
STATIC = SCENARIOS / "paper-3.1-static.yaml"
ROTATING = SCENARIOS / "paper-3.1-rotating.yaml"

# Level, heading 0, no rotation: s = b = n, so the paper's inputs map to sensor errors as
# d_f = +nabla, d_omega = -eps (theory.inputs_from_sensor_errors).
SINGLE_INPUTS = {
    "dfE": ["imu.accel.bias=[50 ug, 0 ug, 0 ug]"],
    "dfN": ["imu.accel.bias=[0 ug, 50 ug, 0 ug]"],
    "dwE": ["imu.gyro.bias=[-0.005 deg/h, 0 deg/h, 0 deg/h]"],
    "dwN": ["imu.gyro.bias=[0 deg/h, -0.005 deg/h, 0 deg/h]"],
    "dwU": ["imu.gyro.bias=[0 deg/h, 0 deg/h, -0.005 deg/h]"],
}


@pytest.mark.parametrize("inp", list(SINGLE_INPUTS))
def test_constant_terms_of_each_input(inp):
    sc = load_scenario(STATIC, ["imu.gyro.bias=0 deg/h"] + SINGLE_INPUTS[inp])
    pred = theory.predict_for_scenario(sc)
    # the scenario really is the paper's single input
    u = np.zeros(6)
    u[theory.INPUT_NAMES.index(inp)] = 50 * UG if inp.startswith("df") else 0.005 * DPH
    np.testing.assert_allclose(pred["u"], u, atol=1e-20)
    rep = validate.validate(sc)
    checked = 0
    for name, e in rep["states"].items():
        if e["const_rel_diff"] is not None:
            assert e["const_rel_diff"] < 0.01, (inp, name, e)
            checked += 1
    d = rep["states"]["dlam"]
    if abs(d["slope_theory"]) * 216000 > 0.01 * ARCSEC:
        assert d["slope_rel_diff"] < 0.01, (inp, d)
        checked += 1
    assert checked >= 2


@pytest.mark.parametrize("path", [STATIC, ROTATING])
def test_time_series_match_within_one_percent(path):
    rep = validate.validate(load_scenario(path))
    for name, e in rep["states"].items():
        assert e["series_rel_diff"] <= 0.01, (path.name, name, e["series_rel_diff"])


def test_gyro_sign_convention_is_decided_by_the_simulation():
    # flipping the sign of the gyro input would make the phiU constant change sign:
    # the simulation must agree with -eps, not +eps
    sc = load_scenario(STATIC, ["imu.gyro.bias=[0.005 deg/h, 0 deg/h, 0 deg/h]"])
    rep = validate.validate(sc)["states"]["phiU"]
    assert rep["const_theory"] < 0 and rep["const_sim"] < 0
    assert rep["const_rel_diff"] < 0.01


ATTITUDES = [(0, 0, 0), (90, 0, 0), (30, 3, 5), (210, -2, 4), (120, 5, 0), (300, 0, -3)]


@pytest.mark.parametrize("hpr", ATTITUDES)
def test_attitude_grid_against_eq12(hpr):
    """Constant heading error, latitude error and longitude rate for z drift under rotation."""
    h, p, r = hpr
    sc = load_scenario(ROTATING, ["imu.gyro.bias=[0 deg/h, 0 deg/h, 0.005 deg/h]",
                                  f"attitude.heading={h} deg", f"attitude.pitch={p} deg",
                                  f"attitude.roll={r} deg"])
    pred = theory.predict_for_scenario(sc)
    # the prediction rests on Eq. (12): the period-averaged drift is C_b^n[:, 2] eps_z
    np.testing.assert_allclose(pred["eps_n"], theory.eq12(*np.radians(hpr), 0.005 * DPH),
                               rtol=1e-9, atol=1e-22)
    res = simulate(sc)
    freqs = validate.fit_frequencies(pred["lat"], pred["R"], pred["g"], pred["omega_c"])
    c_head, _ = validate.fit_terms(res.t, res.error["euler"][:, 0], freqs)
    c_lat, _ = validate.fit_terms(res.t, res.error["dlat"], freqs)
    _, s_lon = validate.fit_terms(res.t, res.error["dlon"], freqs)
    for sim, th, floor in ((c_head, pred["heading_error"], 0.01 * ARCSEC),
                           (c_lat, pred["dL"], 0.01 * ARCSEC),
                           (s_lon, pred["dlam_slope"], 0.01 * ARCSEC / res.t[-1])):
        if abs(th) < floor:
            assert abs(sim) < floor, (hpr, sim, th)
        else:
            assert abs(sim - th) <= 0.01 * abs(th), (hpr, sim, th)


def test_theory_cli_json_keys(run_cli):
    r = run_cli("theory", ROTATING, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for k in ("phiE", "phiN", "phiU", "dVE", "dVN", "dL", "dlam_const", "dlam_slope"):
        assert isinstance(d[k], float)
    # 0.005 deg/h on z with rotation at level: the longitude drifts at sin(L) eps_z
    assert d["dlam_slope"] == pytest.approx(np.sin(np.radians(30)) * 0.005 * DPH, rel=1e-9)


def test_validate_cli(run_cli):
    r = run_cli("validate", ROTATING, "--json", "--set", "duration=48 h")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["states"]) == set(theory.AUG_STATE_NAMES)
    assert d["verdict"] == "pass"
    for e in d["states"].values():
        assert {e["const_verdict"], e["slope_verdict"]} <= {"pass"}, e
    r = run_cli("validate", ROTATING, "--set", "duration=48 h")
    assert r.returncode == 0 and "verdict: PASS" in r.stdout


@pytest.mark.parametrize("overrides, phrase", [
    (["duration=10 min"], "at least 47.87 h"),
    (["duration=24 h"], "two sidereal days"),
    (["imu.gyro.arw=0.001 deg/sqrt(h)"], "stochastic inputs (imu.gyro.arw)"),
    (["navigation.vertical=free"], "navigation.vertical: fixed"),
    (["turntable.scheme=four_position"], "turntable.scheme"),
    (["turntable.lever_arm=[0.1 m, 0 m, 0 m]"], "does not model turntable.lever_arm"),
])
def test_validate_refuses_what_it_cannot_judge(run_cli, overrides, phrase):
    args = [a for o in overrides for a in ("--set", o)]
    r = run_cli("validate", ROTATING, *args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("rins: error: "), r.stderr
    assert phrase in r.stderr and "Traceback" not in r.stderr


def test_validate_reports_every_reason_at_once(run_cli):
    # before: the duration first, then, fixed, the stochastic inputs
    r = run_cli("validate", ROTATING, "--set", "duration=10 min", "--set",
                "imu.gyro.arw=0.001 deg/sqrt(h)", "--set", "navigation.vertical=free")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    for phrase in ("at least 47.87 h", "stochastic inputs (imu.gyro.arw)",
                   "navigation.vertical: fixed"):
        assert phrase in r.stderr, r.stderr


def test_quiet_validate_prints_the_verdict_alone_and_quiet_theory_nothing(run_cli):
    r = run_cli("validate", ROTATING, "--set", "duration=48 h", "-q")
    assert r.returncode == 0 and r.stdout == "verdict: PASS\n", r.stdout
    r = run_cli("theory", ROTATING, "-q")
    assert r.returncode == 0 and r.stdout == "" and r.stderr == "", (r.stdout, r.stderr)
    # a scenario outside the theory is still refused in one line
    r = run_cli("theory", ROTATING, "-q", "--set", "turntable.axis=x")
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr


def test_validate_fails_a_term_that_leaves_its_tolerance():
    """The verdict is computed, not printed: the same run, its latitude error scaled by
    1.03, fails dL (3 % off the theory's 24.8 arcsec, tolerance 1 %) and only that."""
    sc = load_scenario(STATIC)
    res = simulate(sc)
    good = validate.validate(sc, result=res)
    assert good["verdict"] == "pass"
    res.error["dlat"] = res.error["dlat"] * 1.03
    rep = validate.validate(sc, result=res)
    assert rep["verdict"] == "fail"
    failed = {(n, k) for n, e in rep["states"].items()
              for k in ("const_verdict", "slope_verdict", "series_verdict") if e[k] == "fail"}
    assert ("dL", "const_verdict") in failed
    assert {n for n, _ in failed} == {"dL"}
