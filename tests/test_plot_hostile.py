"""``rins plot`` on hostile datasets (issue 21): each class of ``tests.io.helpers`` on an
error series it draws (/error/dh) ends with one line, exit 2, no report, the input
unchanged; the HTML report shows a file name as text, never as markup."""
import base64
import html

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


@pytest.mark.parametrize("name", ["<img src=x onerror=alert(1)>.h5",
                                  "a'onmouseover='alert(1)'b.h5", "x&amp;<script>y.h5"])
def test_html_report_escapes_the_file_name(base, tmp_path, name):
    src = tmp_path / name
    src.write_bytes(base.read_bytes())
    out = tmp_path / "r.html"
    assert main(["plot", str(src), "-o", str(out)]) == 0
    page = out.read_text()
    # the page without its embedded image: only the markup rins wrote
    head, rest = page.split("base64,", 1)
    tail = rest.split("'", 1)[1]
    markup = head + tail
    assert name not in markup and html.escape(name, quote=True) in markup
    assert "<script>" not in markup and "<img src=x" not in markup
    assert markup.count("<img ") == 1 and markup.count("<h1>") == 1
    assert markup.count("'") == 5     # charset's, alt's and src's opening one: rins's own
    base64.b64decode(rest.split("'", 1)[0])          # the image is intact
