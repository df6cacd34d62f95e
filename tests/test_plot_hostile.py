"""``rins plot`` on hostile datasets (issue 21): each class of ``tests.io.helpers`` on an
error series it draws (/error/dh) ends with one line, exit 2, no report, the input
unchanged."""
import pytest

from rins.cli import main
from tests.io.helpers import CLASSES, assert_refused, base_dataset, digest, make_hostile


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return base_dataset(tmp_path_factory.mktemp("plot_hostile"))


@pytest.mark.parametrize("cls", list(CLASSES))
def test_plot_refuses(base, tmp_path, capsys, cls):
    bad = make_hostile(base, tmp_path / "bad.h5", cls, "/error/dh")
    out = tmp_path / "r.html"
    inputs = {bad: digest(bad)}
    status = main(["plot", str(bad), "-o", str(out)])
    line = assert_refused(status, capsys.readouterr().err, cls, tmp_path, inputs, out)
    assert "/error/dh" in line
