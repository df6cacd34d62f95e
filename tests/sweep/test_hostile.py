"""A hostile SWEEP.h5 (issue 21): each class of ``tests.io.helpers`` on a summary column
(/summary/final_horizontal), through ``rins sweep --summary`` and ``rins plot``, ends
with one line, exit 2, nothing written, the input unchanged."""
import pytest

from rins.cli import main
from tests.io.helpers import CLASSES, assert_refused, digest, make_hostile
from tests.sweep.helpers import write


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sweep_hostile")
    out = tmp / "mc.h5"
    assert main(["sweep", str(write(tmp, "{runs: 3}", name="mc", duration="1 min")), "-o",
                 str(out), "--workers", "1", "-q"]) == 0
    return out


@pytest.mark.parametrize("command", ["summary", "plot"])
@pytest.mark.parametrize("cls", list(CLASSES))
def test_sweep_file_refused(sweep, tmp_path, capsys, cls, command):
    bad = make_hostile(sweep, tmp_path / "bad.h5", cls, "/summary/final_horizontal")
    inputs = {bad: digest(bad)}
    out = tmp_path / "r.png"
    args = ["sweep", str(bad), "--summary"] if command == "summary" else \
        ["plot", str(bad), "-o", str(out)]
    status = main(args)
    captured = capsys.readouterr()
    line = assert_refused(status, captured.err, cls, tmp_path, inputs, out)
    assert "/summary/final_horizontal" in line and "TOPSEC" not in captured.out


def test_good_sweep_file_reads(sweep, tmp_path, capsys):
    assert main(["sweep", str(sweep), "--summary"]) == 0
    assert main(["plot", str(sweep), "-o", str(tmp_path / "r.png")]) == 0


def test_mathtext_in_the_name_is_drawn_as_text(sweep, tmp_path):
    import h5py
    p = tmp_path / "m.h5"
    p.write_bytes(sweep.read_bytes())
    with h5py.File(p, "a") as f:
        f.attrs["name"] = "$\\frac{a$"
    assert main(["plot", str(p), "-o", str(tmp_path / "m.png")]) == 0
