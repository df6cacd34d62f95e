"""Shared test helpers: paths of the repository and its shipped scenarios, the check of a
command's one-line refusal."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def refused(args, capsys, *phrases):
    """Run ``rins.cli.main(args)`` in this process and check its refusal: exit 2, one
    ``rins: error:`` line on stderr holding each of ``phrases``; the seconds it took."""
    import time
    from rins.cli import main
    t0 = time.monotonic()
    status = main([str(a) for a in args])
    err = capsys.readouterr().err
    assert status == 2, (status, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rins: error: "), err
    for p in phrases:
        assert p in lines[0], lines[0]
    return time.monotonic() - t0
