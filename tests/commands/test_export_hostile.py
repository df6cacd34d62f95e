"""``rins export`` on hostile datasets: each class of ``tests.io.helpers`` on a group it
writes (/truth/h, and /imu/dv with the imu group) ends with one line, exit 2, no output
folder, the input unchanged, nothing of the other file in the message or a file."""
import pytest

from rins.cli import main
from tests.io.helpers import CLASSES, assert_refused, base_dataset, digest, make_hostile


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return base_dataset(tmp_path_factory.mktemp("export_hostile"))


@pytest.mark.parametrize("path, groups", [("/truth/h", "truth"), ("/imu/dv", "imu")])
@pytest.mark.parametrize("cls", list(CLASSES))
def test_export_refuses(base, tmp_path, capsys, cls, path, groups):
    bad = make_hostile(base, tmp_path / "bad.h5", cls, path)
    out = tmp_path / "out"
    inputs = {bad: digest(bad)}
    status = main(["export", str(bad), "-o", str(out), "--groups", groups, "-q"])
    line = assert_refused(status, capsys.readouterr().err, cls, tmp_path, inputs, out)
    assert path in line
