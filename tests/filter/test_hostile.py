"""``rins filter`` on hostile datasets (issue 21): each class of ``tests.io.helpers`` on
the truth it copies into its output (/truth/h) and on the increments it navigates
(/imu/dv) ends with one line, exit 2, no output, the input unchanged."""
import pytest

from rins.cli import main
from tests.io.helpers import CLASSES, assert_refused, base_dataset, digest, make_hostile


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return base_dataset(tmp_path_factory.mktemp("filter_hostile"))


@pytest.mark.parametrize("path", ["/truth/h", "/imu/dv"])
@pytest.mark.parametrize("cls", list(CLASSES))
def test_filter_refuses(base, tmp_path, capsys, cls, path):
    bad = make_hostile(base, tmp_path / "bad.h5", cls, path)
    out = tmp_path / "est.h5"
    inputs = {bad: digest(bad)}
    status = main(["filter", str(bad), "-o", str(out), "-q"])
    line = assert_refused(status, capsys.readouterr().err, cls, tmp_path, inputs, out)
    assert path in line


def test_filter_reads_the_good_file(base, tmp_path):
    assert main(["filter", str(base), "-o", str(tmp_path / "est.h5"), "-q"]) == 0
