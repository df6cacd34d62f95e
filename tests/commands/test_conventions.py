"""What every command shares at the command line: ``rins --version`` from the package's
metadata, and ``-q`` on every command."""
import importlib.metadata
import subprocess
import sys

import pytest

import rins
from rins.cli import build_parser
from rins.commands import COMMANDS


def test_version_is_the_installed_packages():
    r = subprocess.run([sys.executable, "-m", "rins.cli", "--version"], capture_output=True,
                       text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert r.stdout == f"rins {importlib.metadata.version('rins')}\n"
    assert importlib.metadata.version("rins") == rins.__version__


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_command_takes_quiet(name):
    sub = next(a for a in build_parser(name)._actions if a.dest == "command")
    options = {o for a in sub.choices[name]._actions for o in a.option_strings}
    assert {"-q", "--quiet"} <= options, (name, sorted(options))
