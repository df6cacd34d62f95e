"""``rins plot``: the figure of a dataset, written and readable, and its one-line errors."""
import base64

import pytest

from tests.helpers import SCENARIOS


def _written(folder, scenario, duration):
    """A run of ``scenario`` over ``duration``, written to ``folder``/run.h5."""
    from rins.config import load_scenario
    from rins.dataset import write_dataset
    from rins.simulation import simulate
    path = folder / "run.h5"
    write_dataset(path, simulate(load_scenario(SCENARIOS / scenario, [f"duration={duration}"])))
    return path


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return _written(tmp_path_factory.mktemp("plot"), "ship-dual-axis.yaml", "5 min")


def test_png_and_html_reports_open_as_images(run_cli, tmp_path, dataset):
    import matplotlib.image as mpimg
    r = run_cli("plot", dataset, "-o", "r.png")
    assert r.returncode == 0, r.stderr
    img = mpimg.imread(tmp_path / "r.png")
    assert img.shape[0] > 500 and img.shape[1] > 500 and img.std() > 0.01   # not blank
    r = run_cli("plot", dataset, "-o", "r.html")
    assert r.returncode == 0, r.stderr
    html = (tmp_path / "r.html").read_text()
    data = html.split("base64,")[1].split("'")[0]
    assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_refuses_with_one_line(run_cli, tmp_path, dataset):
    for args, phrase in ((["nothere.h5"], "no such file"),
                         ([dataset, "-o", "r.txt"], "expected a file ending in"),
                         ([SCENARIOS / "exact-level.yaml", "-o", "r.png"], "cannot be read as HDF5")):
        r = run_cli("plot", *args)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert phrase in r.stderr and "Traceback" not in r.stderr
    (tmp_path / "keep.png").write_bytes(b"keep")
    r = run_cli("plot", dataset, "-o", "keep.png")
    assert r.returncode == 2 and "exists" in r.stderr
    assert (tmp_path / "keep.png").read_bytes() == b"keep"


def test_a_name_with_dollars_is_drawn_as_text(run_cli, tmp_path):
    # '$' starts matplotlib's mathtext: an unbalanced formula failed with an empty message
    from rins import parse_scenario, simulate, write_dataset
    sc = parse_scenario("name: 'a $x^$ b'\nduration: 60 s\n")
    write_dataset(tmp_path / "d.h5", simulate(sc))
    r = run_cli("plot", tmp_path / "d.h5", "-o", tmp_path / "d.png")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "d.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_report_made_meanwhile_is_not_replaced(tmp_path, dataset, monkeypatch, capsys):
    # two `rins plot`s on one output: the second silently replaced the first
    from rins import plot
    from rins.cli import main
    out = tmp_path / "r.png"
    real = plot.figure

    def slow(path):               # the other command writes its report meanwhile
        fig = real(path)
        out.write_bytes(b"the first report")
        return fig
    monkeypatch.setattr(plot, "figure", slow)
    assert main(["plot", str(dataset), "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot write" in err and str(out) in err, err
    assert out.read_bytes() == b"the first report"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith("r.")) == ["r.png"]


def _angle_panel(fig):
    return [a for a in fig.axes if a.get_ylabel().startswith("turntable angle")][0]


@pytest.fixture(scope="module")
def single_axis(tmp_path_factory):
    return _written(tmp_path_factory.mktemp("plot1"), "paper-3.1-rotating.yaml", "1 h")


def test_the_angles_are_wrapped_with_their_rate_and_the_inner_only_for_two_axes(
        dataset, single_axis):
    import matplotlib.pyplot as plt
    import numpy as np
    from rins.plot import figure
    for path, lines in ((single_axis, 1), (dataset, 2)):
        fig = figure(path)
        a = _angle_panel(fig)
        assert len(a.get_lines()) == lines, path
        for line in a.get_lines():
            y = np.asarray(line.get_ydata(), float)
            assert np.nanmin(y) >= 0 and np.nanmax(y) < 360 and np.isnan(y).any() == (
                np.nanmax(y) - np.nanmin(y) > 180)
        labels = [t.get_text() for t in a.get_legend().get_texts()]
        if lines == 1:
            # the paper's table: 5 deg/s about z, counter-clockwise (docs/schemes.md), 50
            # revolutions in 1 h: the first four drawn, over 4 x 72 s
            assert labels == ["outer (alpha), 5 deg/s"], labels
            assert a.get_title(loc="right") == "the first revolutions of 50"
            x = np.asarray(a.get_lines()[0].get_xdata(), float)
            assert a.get_xlabel() == "time [min]" and np.nanmax(x) == pytest.approx(4.8, 0.02)
        plt.close(fig)


def test_legends_sit_outside_the_data_and_the_title_says_what_was_run(single_axis):
    import matplotlib.pyplot as plt
    from rins.plot import figure
    fig = figure(single_axis)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    assert "(1 h at 100 Hz, turntable continuous 5 deg/s)" in fig._suptitle.get_text()
    for a in fig.axes:
        leg = a.get_legend()
        if leg is not None:
            assert leg.get_window_extent(renderer).y0 >= a.get_window_extent(renderer).y1 - 1
    plt.close(fig)


def test_every_axis_says_its_unit_with_any_multiplier_in_its_label(dataset):
    import matplotlib.pyplot as plt
    from rins.constants import ARCSEC_RAD
    from rins.axes import angle_unit as _angle_unit
    from rins.plot import figure
    assert _angle_unit([30 * ARCSEC_RAD])[1] == "arcsec"
    assert _angle_unit([-600 * ARCSEC_RAD])[1] == "arcmin"
    assert _angle_unit([36000 * ARCSEC_RAD])[1] == "deg"
    fig = figure(dataset)           # the error-free ship: errors of 1e-5 arcsec and less
    for a in [x for ax in fig.axes for x in (ax, *ax.child_axes)]:
        label = a.get_ylabel()
        assert label.endswith("]") and "[" in label, label
        assert not (a.yaxis.offsetText.get_visible() and a.yaxis.offsetText.get_text()), label
    assert any(a.get_ylabel().startswith("level misalignment [1e-") for a in fig.axes)
    plt.close(fig)
