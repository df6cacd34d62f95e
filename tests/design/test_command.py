"""``rins design``: the refusals (one line, exit 2, nothing written), the --json object,
DESIGN.h5, and the Monte Carlo equal, run for run, to ``rins sweep`` of the winner."""
import json

import numpy as np
import pytest

from tests.helpers import refused

BUDGET = """
name: small-design
duration: 1 h
imu_rate: 10 Hz
site: {latitude: 30 deg}
imu:
  gyro: {bias: [0.01 deg/h, 0.01 deg/h, 0.002 deg/h], scale_factor: [0 ppm, 0 ppm, 20 ppm],
         arw: 0.001 deg/sqrt(h)}
  accel: {bias: 20 ug}
output: {rate: 1 Hz}
seed: 5
design:
  table: {axes: 1, max_rate: 10 deg/s, max_accel: 20 deg/s^2, min_dwell: 5 s}
  families: [continuous, four_position]
  metric: final_horizontal
  confirm: {runs: 3}
  finalists: 2
"""


def write(tmp_path, text=BUDGET, name="budget.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("change, phrases", [
    ("families: [continuous, spiral]", ("design.families", "spiral", "continuous")),
    ("metric: cep99", ("design.metric", "cep99", "final_horizontal")),
    ("families: [dual_axis_16]", ("design.table.axes", "dual_axis_16")),
    ("confirm: {runs: 0}", ("design.confirm.runs", "0")),
    ("colour: blue", ("design.colour", "table")),
])
def test_bad_design_block_is_one_line(tmp_path, capsys, change, phrases):
    key = change.split(":")[0]
    lines = [ln for ln in BUDGET.splitlines() if not ln.strip().startswith(key + ":")]
    text = "\n".join(lines) + f"\n  {change}\n"
    out = tmp_path / "d.h5"
    refused(["design", write(tmp_path, text), "-o", out], capsys, *phrases)
    assert not out.exists() and not out.with_suffix(".png").exists()


def test_a_rate_limit_no_family_meets(tmp_path, capsys):
    text = BUDGET.replace("max_rate: 10 deg/s", "max_rate: 0.1 deg/s")
    refused(["design", write(tmp_path, text), "-o", tmp_path / "d.h5"], capsys,
            "design.table.max_rate", "0.1 deg/s", "0.5 deg/s")


def test_a_budget_with_no_error(tmp_path, capsys):
    text = BUDGET.replace("""  gyro: {bias: [0.01 deg/h, 0.01 deg/h, 0.002 deg/h], scale_factor: [0 ppm, 0 ppm, 20 ppm],
         arw: 0.001 deg/sqrt(h)}
  accel: {bias: 20 ug}""", "  preset: none")
    refused(["design", write(tmp_path, text), "-o", tmp_path / "d.h5"], capsys, "imu",
            "no error at all")


def test_no_design_block(tmp_path, capsys):
    text = BUDGET.split("design:")[0]
    refused(["design", write(tmp_path, text), "-o", tmp_path / "d.h5"], capsys, "design",
            "a design block")


def test_existing_output_is_kept(tmp_path, capsys):
    out = tmp_path / "d.h5"
    out.write_bytes(b"keep")
    refused(["design", write(tmp_path), "-o", out], capsys, "exists", "--force")
    assert out.read_bytes() == b"keep"


def test_design_json_h5_and_the_sweep_of_the_winner(tmp_path, capsys):
    """The --json object exactly as the issue gives it, best Monte Carlo first; DESIGN.h5
    and its figure; the winner's runs equal ``rins sweep`` of its turntable block on the
    same seeds, bit for bit."""
    import h5py
    import yaml
    from rins.cli import main
    budget = write(tmp_path)
    out = tmp_path / "d.h5"
    assert main(["design", str(budget), "-o", str(out), "--json", "--workers", "1"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert set(obj) == {"metric", "ranking"} and obj["metric"] == "final_horizontal"
    assert len(obj["ranking"]) == 2
    for r in obj["ranking"]:
        assert set(r) == {"turntable", "predicted", "predicted_sigma", "monte_carlo",
                          "monte_carlo_interval", "dominant"}
        lo, hi = r["monte_carlo_interval"]
        assert lo <= r["monte_carlo"] <= hi
    mcs = [r["monte_carlo"] for r in obj["ranking"]]
    assert mcs == sorted(mcs)
    winner = obj["ranking"][0]["turntable"]
    assert isinstance(winner["rate"], str) and winner["rate"].endswith("deg/s")
    assert out.exists() and out.with_suffix(".png").stat().st_size > 1000
    assert not (tmp_path / "d.h5.partial").exists()
    with h5py.File(out) as h:
        assert h.attrs["format"] == "rins-design 1"
        mine = h["finalists/runs/0/final_horizontal"][()]
    # the winner through rins sweep, its block pasted into the budget
    raw = yaml.safe_load(BUDGET)
    raw.pop("design")
    raw["turntable"] = winner
    raw["sweep"] = {"runs": 3}
    sw = tmp_path / "winner.yaml"
    sw.write_text(yaml.safe_dump(raw))
    assert main(["sweep", str(sw), "-o", str(tmp_path / "s.h5"), "--workers", "1", "-q"]) == 0
    with h5py.File(tmp_path / "s.h5") as h:
        theirs = h["summary/final_horizontal"][()]
    assert np.array_equal(mine, theirs)
    assert np.mean(theirs) == obj["ranking"][0]["monte_carlo"]


def test_report_says_the_axis_bias_stays(tmp_path, capsys):
    from rins.cli import main
    out = tmp_path / "d.h5"
    text = BUDGET.replace("confirm: {runs: 3}", "confirm: {runs: 1}").replace(
        "finalists: 2", "finalists: 1")
    assert main(["design", str(write(tmp_path, text)), "-o", str(out), "--workers", "1",
                 "-q"]) == 0
    assert main(["design", str(write(tmp_path, text)), "-o", str(out), "--workers", "1",
                 "--force"]) == 0
    text_out = capsys.readouterr().out
    assert "no single-axis scheme removes it" in text_out
    assert "turntable:\n  scheme:" in text_out


def test_confirmation_resumes_from_its_journal(tmp_path, monkeypatch):
    """A confirmation whose runs are all in the journal computes none of them again and
    gives the same metrics."""
    import yaml
    from rins.config import load_scenario
    from rins.config.design import read_design
    from rins.design import search as s
    from rins.sweep import runner
    budget = write(tmp_path, BUDGET.replace("confirm: {runs: 3}", "confirm: {runs: 2}"))
    sc = load_scenario(budget)
    design = read_design(yaml.safe_load(budget.read_text()))
    finals = s.finalists(s.search(sc, design), 1)
    first = s.confirm(sc, design, finals, journal_folder=tmp_path / "j")[0].monte_carlo
    computed = []
    real = runner.execute

    def counting(scf, runs, *a, **k):
        computed.extend(runs)
        return real(scf, runs, *a, **k)
    monkeypatch.setattr(runner, "execute", counting)
    again = s.confirm(sc, design, finals, journal_folder=tmp_path / "j")[0].monte_carlo
    assert computed == [] and again == first
