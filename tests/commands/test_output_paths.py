"""The output-path checks every command makes before any work (``rins.commands.base.
output_path``): only a regular file is ever replaced, and only with ``--force``; never a
device, a FIFO, a link, a folder or the command's own input. Each refusal is one line,
exit 2, with the node and every input as they were and nothing left behind."""
import hashlib
import os
import stat

import pytest

from tests.helpers import SCENARIOS
from tests.helpers import refused as _refused

ROTATING = SCENARIOS / "paper-3.1-rotating.yaml"


def _scenario(folder, sweep=False):
    p = folder / "s.yaml"
    p.write_text(ROTATING.read_text() + ("\nsweep: {runs: 2}\n" if sweep else ""))
    return p


# command -> (its arguments before -o, given the folder) ; the inputs it must not touch
COMMANDS = {
    "run": lambda d: ["run", str(_scenario(d)), "--set", "duration=60 s", "-q"],
    "sweep": lambda d: ["sweep", str(_scenario(d, sweep=True)), "--set", "duration=60 s",
                        "--workers", "1", "-q"],
    "allan": lambda d: ["allan", str(_scenario(d)), "--set", "duration=60 s"],
    "filter": lambda d: ["filter", str(_input(d)), "-q"],
    "mechanize": lambda d: ["mechanize", str(_input(d)), "-q"],
    "plot": lambda d: ["plot", str(_input(d))],
}
SUFFIX = {"allan": ".png", "plot": ".png"}


def _input(folder):
    p = folder / "in.h5"
    p.write_bytes(b"an input that is never read: the output is refused first" * 10)
    return p


def _digests(folder):
    out = {}
    for p in sorted(folder.rglob("*")):
        st = os.lstat(p)
        kind = stat.S_IFMT(st.st_mode)
        out[p.name] = (kind, hashlib.sha256(p.read_bytes()).hexdigest()
                       if stat.S_ISREG(st.st_mode) else os.readlink(p) if p.is_symlink() else "")
    return out


def _node(folder, kind, suffix):
    p = folder / f"node-{kind}{suffix}"
    if kind == "fifo":
        os.mkfifo(p)
    elif kind == "device":
        if os.geteuid() != 0:
            pytest.skip("making a device node needs root")
        os.mknod(p, 0o666 | stat.S_IFCHR, os.makedev(1, 3))     # as /dev/null
    elif kind == "link":
        (folder / "target").write_bytes(b"the link's target")
        p.symlink_to(folder / "target")
    return p


@pytest.mark.parametrize("kind, phrase", [("device", "a character device"),
                                          ("fifo", "a FIFO"), ("link", "a link")])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_force_never_replaces_what_is_not_a_regular_file(command, kind, phrase, tmp_path,
                                                         monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    args = COMMANDS[command](tmp_path)
    node = _node(tmp_path, kind, SUFFIX.get(command, ".h5"))
    before = _digests(tmp_path)
    _refused(args + ["-o", str(node), "--force"], capsys, phrase, "not a regular file")
    assert _digests(tmp_path) == before


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_the_input_is_never_the_output_and_nothing_is_left(command, tmp_path, monkeypatch,
                                                           capsys):
    monkeypatch.chdir(tmp_path)
    args = COMMANDS[command](tmp_path)
    own = args[1]
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    keep = tmp_path / ("keep" + SUFFIX.get(command, ".h5"))
    keep.write_bytes(b"precious results")
    before = _digests(tmp_path)
    if SUFFIX.get(command) is None or own.endswith(SUFFIX[command]):
        _refused(args + ["-o", own, "--force"], capsys, "itself")
    _refused(args + ["-o", str(keep)], capsys, "exists; pass --force")
    _refused(args + ["-o", "adir", "--force"], capsys, "is a folder")
    _refused(args + ["-o", "afile/x" + SUFFIX.get(command, ".h5")], capsys,
             "is a file, not a folder")
    _refused(args + ["-o", ""], capsys, "--output")
    assert _digests(tmp_path) == before          # no temporary file, no new folder


def test_a_dataset_named_like_its_report_is_not_replaced_by_it(tmp_path, monkeypatch, capsys):
    # rins plot's default output is the dataset's name with .png: for d.png, itself
    monkeypatch.chdir(tmp_path)
    d = tmp_path / "d.png"
    d.write_bytes(b"a dataset with an odd name")
    _refused(["plot", str(d), "--force"], capsys, "itself")
    _refused(["plot", str(d), "-o", str(d), "--force"], capsys, "itself")
    assert d.read_bytes() == b"a dataset with an odd name"


def test_allan_keeps_an_existing_figure_without_force(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    s = _scenario(tmp_path)
    (tmp_path / "a.png").write_bytes(b"keep")
    _refused(["allan", str(s), "--set", "duration=60 s", "-o", "a.png"], capsys, "--force")
    assert (tmp_path / "a.png").read_bytes() == b"keep"
    _refused(["allan", str(s), "--set", "duration=60 s", "-o", "a.txt"], capsys,
             "expected a file ending in .png")


def test_an_io_error_of_a_file_is_not_blamed_on_standard_output(monkeypatch, capsys):
    # every errno OSError was reported as standard output's
    import errno
    from rins.cli import main
    from rins.commands import theory

    def failing(args):
        raise OSError(errno.EIO, "Input/output error")    # no file name: h5py's way
    monkeypatch.setattr(theory, "main", failing)
    assert main(["theory", str(ROTATING)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Input/output error" in err and "standard output" not in err


@pytest.fixture
def full_disk(tmp_path):
    """A folder on a 300 KiB tmpfs (root only; skipped where mounting is not allowed)."""
    import subprocess
    folder = tmp_path / "full"
    folder.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", "size=300k", "tmpfs",
                                            str(folder)], capture_output=True).returncode:
        pytest.skip("needs root and a tmpfs mount")
    try:
        yield folder
    finally:
        subprocess.run(["umount", str(folder)], capture_output=True)


@pytest.mark.parametrize("command, estimate, extra", [
    ("filter", "estimate_filter", []),
    ("mechanize", "estimate_mechanize", ["--set", "output.rate=100 Hz"])])
def test_a_full_disk_under_a_command_is_one_line_and_nothing_written(
        full_disk, tmp_path, monkeypatch, capsys, command, estimate, extra):
    # before, under the filter: 133 lines of h5py's tracebacks, then SIGSEGV (or SIGBUS)
    # at the close
    from rins.cli import main
    from rins.commands import resources
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(SCENARIOS / "filter-static.yaml"), "--set", "duration=10 min",
                 "--imu", "-o", "d.h5", "-q"]) == 0
    # the estimate (an upper bound) would refuse the disk first: the disk fills meanwhile
    real = getattr(resources, estimate)
    monkeypatch.setattr(resources, estimate,
                        lambda *a: resources.Estimate(real(*a).memory, 0.0, 1, 1.0))
    (full_disk / "keep.h5").write_bytes(b"kept" * 1000)
    capsys.readouterr()
    status = main([command, "d.h5", "-o", str(full_disk / "keep.h5"), "--force", "-q",
                   *extra])
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1 and "No space left on device" in err, err
    assert (full_disk / "keep.h5").read_bytes() == b"kept" * 1000
    assert sorted(p.name for p in full_disk.iterdir()) == ["keep.h5"]


def test_a_disk_filled_before_the_sweep_assembly_is_one_line_and_the_runs_kept(
        full_disk, tmp_path, monkeypatch, capsys):
    # the journal fits, then something else fills the disk: h5py's write of SWEEP.h5 fails
    from rins.cli import main
    from rins.commands import resources
    from rins.sweep import output
    real, estimate = output.assemble, resources.estimate_sweep
    monkeypatch.setattr(resources, "estimate_sweep",
                        lambda *a: resources.Estimate(estimate(*a).memory, 0.0, 1, 1.0))

    def fill_then_assemble(*a, **kw):
        with open(full_disk / "filler", "wb") as f:
            try:
                while True:
                    f.write(b"\0" * 4096)
                    f.flush()
            except OSError:
                pass
        return real(*a, **kw)

    monkeypatch.setattr(output, "assemble", fill_then_assemble)
    sc = _scenario(tmp_path, sweep=True)
    out = full_disk / "s.h5"
    capsys.readouterr()
    status = main(["sweep", str(sc), "--set", "duration=60 s", "--workers", "1", "-q",
                   "-o", str(out)])
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1, err
    assert "No space left on device" in err and "runs are kept" in err, err
    assert not out.exists()
    assert sorted(p.name for p in full_disk.iterdir()) == ["filler", "s.h5.partial"]
    # the space back, the same command assembles from the journal without a run
    (full_disk / "filler").unlink()
    monkeypatch.setattr(output, "assemble", real)
    assert main(["sweep", str(sc), "--set", "duration=60 s", "--workers", "1", "-q",
                 "-o", str(out)]) == 0
    assert out.exists() and not (full_disk / "s.h5.partial").exists()


def test_hdf5s_own_failed_write_in_the_sweep_assembly_is_one_line(tmp_path, monkeypatch,
                                                                 capsys):
    # HDF5 reports a failed write of its own (full disk, I/O error) as RuntimeError
    from rins.cli import main
    from rins.sweep import output

    def failing(*a, **kw):
        raise RuntimeError("Can't write data (file write failed)")

    monkeypatch.setattr(output, "_ds", failing)
    sc = _scenario(tmp_path, sweep=True)
    capsys.readouterr()
    status = main(["sweep", str(sc), "--set", "duration=60 s", "--workers", "1", "-q",
                   "-o", str(tmp_path / "s.h5")])
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1 and "HDF5 write failed" in err, err
    assert "runs are kept" in err and not (tmp_path / "s.h5").exists()
    assert not list(tmp_path.glob("s.h5.*.tmp"))


def test_a_full_disk_under_export_is_one_line_and_the_folder_as_it_was(full_disk, tmp_path,
                                                                       monkeypatch, capsys):
    from rins.cli import main
    from rins.commands import resources
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(SCENARIOS / "filter-static.yaml"), "--set", "duration=10 min",
                 "--imu", "-o", "d.h5", "-q"]) == 0
    real = resources.estimate_export
    monkeypatch.setattr(resources, "estimate_export",
                        lambda *a, **k: resources.Estimate(real(*a, **k).memory, 0.0, 1, 1.0))
    folder = full_disk / "csv"
    folder.mkdir()
    (folder / "truth.csv").write_bytes(b"kept")
    capsys.readouterr()
    status = main(["export", "d.h5", "-o", str(folder), "--groups", "truth,imu", "--force",
                   "-q"])
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1 and "No space left on device" in err, err
    assert sorted(p.name for p in full_disk.iterdir()) == ["csv"]
    assert sorted(p.name for p in folder.iterdir()) == ["truth.csv"]
    assert (folder / "truth.csv").read_bytes() == b"kept"
