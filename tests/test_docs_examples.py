"""Every command example of the README and docs/ runs as written.

An example is a line of an indented code block that starts with ``rins `` and has
nothing to fill in: synopsis lines are left out, being not runnable as written (they hold
``[options]``, ``...`` or a placeholder in capitals: SCENARIO, DATASET.h5, KEY=VALUE,
outside quoted values).
The examples of one page run in order (a later one reads what an earlier one wrote), in
a fresh folder holding a copy of ``scenarios/``, as a new user's clone would be; each must
exit 0. The README must show a first use of every command."""
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rins.commands import COMMANDS

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PLACEHOLDER = re.compile(r"\b[A-Z][A-Z0-9_]{2,}\b")


def examples(page):
    """The example command lines of ``page``, in order (module docstring)."""
    out, in_code = [], False
    for line in page.read_text().splitlines():
        if line.startswith("```"):
            in_code = not in_code
            continue
        if not in_code and line.startswith("    ") and line.strip().startswith("rins ") \
                and not line.startswith("     "):
            cmd = line.strip()
            if " #" in cmd:
                cmd = cmd[:cmd.index(" #")].rstrip()
            bare = re.sub(r"'[^']*'|\"[^\"]*\"", "", cmd)   # values may hold YAML lists
            if "[" not in bare and "..." not in bare and not PLACEHOLDER.search(bare):
                out.append(cmd)
    return out


def test_the_readme_shows_a_first_use_of_every_command():
    used = {shlex.split(c)[1] for c in examples(ROOT / "README.md")}
    assert set(COMMANDS) <= used, sorted(set(COMMANDS) - used)


@pytest.mark.parametrize("page", [p for p in PAGES if examples(p)], ids=lambda p: p.name)
def test_the_examples_of_a_page_run_as_written(page, tmp_path):
    shutil.copytree(ROOT / "scenarios", tmp_path / "scenarios")
    (tmp_path / "results").mkdir()
    for cmd in examples(page):
        args = shlex.split(cmd)
        r = subprocess.run([sys.executable, "-m", "rins.cli", *args[1:]], cwd=tmp_path,
                           capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, f"{page.name}: {cmd}\n{r.stderr[-2000:]}"


def test_docs_scenario_lists_every_shipped_scenario():
    page = (ROOT / "docs" / "scenario.md").read_text()
    listed = set(re.findall(r"^\| `([\w.-]+\.yaml)` \|", page, re.M))
    shipped = {p.name for p in (ROOT / "scenarios").glob("*.yaml")}
    assert listed == shipped, (sorted(shipped - listed), sorted(listed - shipped))
