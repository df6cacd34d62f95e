"""What every command shares: the exit statuses, the one-line error, the parser, the
common options, the output-path checks made before any work, the budget check, and the
guarded atomic write.

The conventions (docs/architecture.md, "Commands"):

* bad input (the scenario, an option, an input file, an output path that cannot be
  written) is one line on stderr, ``rins: error: ...``, naming what was given and what
  was expected, and exit status 2 (``EXIT_USAGE``); nothing is written. A command
  returns ``fail(message)`` or raises ``UsageError`` (or a ``ScenarioError``) for it;
* a failed write (full disk, I/O error) is one line naming the file and exit 1
  (``EXIT_FAIL``); ``rins validate`` exits 1 when a term fails its tolerance;
* a signal ends the command with one line and 128 + its number (``rins.cli`` and
  ``rins.commands.interrupts``);
* outputs are written to a temporary file in the output's folder and renamed over the
  output last; only a regular file is ever replaced (``--force``), never the command's
  inputs, a folder, a link or a device; folders made for an output go again when the
  command fails.
"""
import argparse
import os
import stat
import sys
from pathlib import Path

EXIT_OK = 0
EXIT_FAIL = 1
EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input to a command: its message is the whole ``rins: error:`` line's text."""


class Parser(argparse.ArgumentParser):
    """argparse with its errors on one ``rins: error:`` line (not usage + message)."""

    def error(self, message):
        raise UsageError(" ".join(message.split()))


def fail(message):
    """Print the one-line error and return EXIT_USAGE."""
    print(f"rins: error: {message}", file=sys.stderr)
    return EXIT_USAGE


def write_failed(path, exc, kept="nothing written"):
    """Print the one line of a failed write of ``path`` (an OSError) and return EXIT_FAIL."""
    reason = getattr(exc, "strerror", None) or str(exc)
    print(f"rins: error: cannot write '{path}': {reason}; {kept}", file=sys.stderr)
    return EXIT_FAIL


def add_scenario_args(p, json=False):
    """The positional scenario file, the repeatable ``--set KEY=VALUE`` and, with
    ``json``, ``--json``."""
    p.add_argument("scenario", help="scenario YAML file")
    add_set_arg(p)
    if json:
        add_json_arg(p)


def scenario(args):
    """The ``Scenario`` of ``args.scenario`` with its ``--set`` overrides (ScenarioError,
    one line, for any mistake in either)."""
    from ..config import load_scenario
    return load_scenario(args.scenario, args.overrides)


def add_set_arg(p):
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help='override a scenario key, e.g. --set duration="2 h" (repeatable)')


def add_quiet_arg(p, what="no progress bar, no summary"):
    """``-q/--quiet``: ``what`` it leaves out (every command has it)."""
    p.add_argument("-q", "--quiet", action="store_true", help=what)


def add_output_args(p, what, default):
    """``-o/--output`` (``what``, defaulting to ``default``), ``--force`` and ``-q``."""
    p.add_argument("-o", "--output", help=f"{what} (default {default})")
    p.add_argument("--force", action="store_true", help="overwrite an existing output file")
    add_quiet_arg(p)


def default_name(sc, pattern):
    """``pattern`` (e.g. ``results/{name}.h5``) filled with the scenario's name, which must
    be a plain file name; ScenarioError otherwise."""
    from ..exceptions import ScenarioError
    name = sc.name
    if not name or Path(name).name != name or name in (".", "..") or "\\" in name:
        raise ScenarioError("name", name, f"a plain file name (no folders) for the default "
                                          f"output {pattern.format(name='<name>')}, or give -o")
    return Path(pattern.format(name=name))


def output_path(given, *, default=None, inputs=(), force=False, suffixes=None,
                what="an HDF5 file path"):
    """The output file of a command, checked before any work; UsageError (one line) when
    it cannot be written. Returns (path, the folders the command will create, outermost
    first: ``remove_folders`` takes them away again on failure).

    given: the ``-o`` value or None (then ``default``, a Path); inputs: (label, path) of
    the files the command reads (``("scenario file", args.scenario)``), never replaced;
    suffixes: the endings the writer supports (None: any). Refused: an empty path, a
    folder, one of the inputs, a path below a file, a folder this user may not write, an
    existing output without ``force``, and with ``force`` anything that is not a regular
    file (a link, a device such as /dev/full, a FIFO, a socket), which a rename would
    replace."""
    if given is not None:
        if not given.strip():
            raise UsageError(f"--output: got '', expected {what}")
        if given.endswith(("/", "\\")):
            raise UsageError(f"--output: got '{given}', expected a file path, not a folder")
        if "\0" in given:
            raise UsageError(f"--output: got {given!r}, expected a path without NUL")
        out = Path(given)
    else:
        out = Path(default)
    try:
        st = os.lstat(out)
    except (FileNotFoundError, NotADirectoryError):   # a folder on the way is a file: below
        st = None
    except OSError as e:            # a loop of links, a name too long
        raise UsageError(f"output '{out}': {e.strerror}") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise UsageError(f"output '{out}' is a folder; expected {what}")
    if suffixes is not None and out.suffix.lower() not in suffixes:
        raise UsageError(f"output '{out}': expected a file ending in {', '.join(suffixes)}")
    if st is not None:
        for label, name in inputs:
            if name is not None and _same_file(out, name):
                raise UsageError(f"output '{out}' is the {label} itself; choose another -o")
        if not stat.S_ISREG(st.st_mode):
            kind = _kind(st.st_mode)
            raise UsageError(f"output '{out}' is {kind}, not a regular file; rins replaces "
                             "only regular files: choose another -o")
        if not force:
            raise UsageError(f"output '{out}' exists; pass --force to overwrite it")
    return out, _folders_to_make(out)


def output_folder(given, *, inputs=(), force=False, what="a folder for the files"):
    """The output folder of a command that writes several files (``rins export``),
    checked before any work as ``output_path`` checks a file; UsageError (one line) when
    it cannot be written. Returns (path, the folders above it the command will create,
    outermost first; the folder itself is made by the writer). Refused: an empty path, a
    path that is a file, a link, a device, one of the ``inputs`` ((label, path)), an
    existing folder that holds anything without ``force``, a path below a file, a parent
    folder this user may not write."""
    if given is None or not str(given).strip():
        raise UsageError(f"--output: got '{given or ''}', expected {what}")
    if "\0" in given:
        raise UsageError(f"--output: got {given!r}, expected a path without NUL")
    out = Path(given.rstrip("/\\") or given)
    try:
        st = os.lstat(out)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    except OSError as e:
        raise UsageError(f"output '{out}': {e.strerror}") from None
    if st is not None:
        for label, name in inputs:
            if name is not None and _same_file(out, name):
                raise UsageError(f"output '{out}' is the {label} itself; choose another -o")
        if not stat.S_ISDIR(st.st_mode):
            kind = "a file" if stat.S_ISREG(st.st_mode) else _kind(st.st_mode)
            raise UsageError(f"output '{out}' is {kind}, expected {what}: choose another -o")
        try:
            full = next(os.scandir(out), None) is not None
        except OSError as e:
            raise UsageError(f"output '{out}': {e.strerror}") from None
        if full and not force:
            raise UsageError(f"output folder '{out}' exists and is not empty; pass --force to "
                             "write into it (files of the same names are replaced)")
        if not os.access(out, os.W_OK | os.X_OK):
            raise UsageError(f"output '{out}': the folder is not writable")
    return out, _folders_to_make(out)


def _folders_to_make(out):
    """The folders above ``out`` that do not exist yet, outermost first; UsageError when
    the first that exists is not a writable folder, or a link on the way is broken."""
    missing, parent = [], out.parent
    while not parent.exists():
        if parent.is_symlink():
            raise UsageError(f"output '{out}': '{parent}' is a broken link")
        missing.append(parent)
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"output '{out}': '{parent}' is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"output '{out}': the folder '{parent}' is not writable")
    return missing[::-1]


def _same_file(a, b):
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _kind(mode):
    for test, kind in ((stat.S_ISLNK, "a link"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return kind
    return "not a regular file"


def add_json_arg(p):
    p.add_argument("--json", action="store_true", help="print one JSON object")


def failed(exc, out, missing):
    """The exit status of a command whose work towards ``out`` raised ``exc`` (called in
    its ``except BaseException``): the folders made for it removed, then one line for a
    failed write (1: a full disk, an I/O error, the output made by another command
    meanwhile) or a non-finite result (2);
    anything else (a signal, a bug) raised again."""
    from ..exceptions import NonFiniteResult
    remove_folders(missing)
    if isinstance(exc, OSError):    # a full disk, or the output appeared meanwhile
        return write_failed(out, exc)
    if isinstance(exc, NonFiniteResult):
        return fail(str(exc))
    raise exc


def make_folders(missing):
    """Create the folders ``output_path`` found missing (outermost first)."""
    for d in missing:
        d.mkdir(exist_ok=True)


def remove_folders(missing):
    """Remove again the folders made for an output (innermost first) while they are
    empty: a failed command leaves nothing behind."""
    for d in reversed(missing):
        try:
            d.rmdir()
        except OSError:
            break


#: a command estimated to take longer says so first (on stderr, unless -q)
NOTE_SECONDS = 600


def workers_error(args):
    """The one line for ``--workers`` / ``--scheduler`` out of range or given together
    (the commands that run many runs: sweep, design), or None."""
    if args.workers is not None and args.scheduler is not None:
        return ("--workers and --scheduler: give one (the scheduler's cluster has its own "
                "workers)")
    cores = os.cpu_count() or 1
    if args.workers is not None and not 1 <= args.workers <= cores:
        # more processes than cores only add memory (each holds a run): for more, a cluster
        return (f"--workers: got {args.workers}, expected a number of processes from 1 to "
                f"{cores} (this machine's cores; more: --scheduler)")
    return None


def add_budget_args(p):
    """``--max-memory``, ``--max-disk`` and ``--max-time``: the limits ``check_budget``
    holds the command's estimate to."""
    p.add_argument("--max-memory", default="8 GiB", metavar="SIZE",
                   help="refuse a command that needs more memory (default 8 GiB)")
    p.add_argument("--max-disk", default=None, metavar="SIZE",
                   help="refuse a command that writes more (default: the free space)")
    p.add_argument("--max-time", default="12 h", metavar="TIME",
                   help="refuse a command estimated to take longer (default 12 h; 'none': "
                        "no limit)")


def check_budget(est, out, args, hint):
    """Refuse, before any work, a command whose estimate ``est`` (``resources.Estimate``)
    exceeds the limits of ``add_budget_args`` (on ``args``): memory, disk where ``out``
    goes (None: nothing written; the free space at most) and time; ``hint``: what to
    lower, said in the message."""
    import shutil
    from .resources import format_bytes, format_seconds, parse_bytes
    try:
        max_memory = parse_bytes(args.max_memory, "--max-memory")
        max_disk = None if args.max_disk is None else parse_bytes(args.max_disk, "--max-disk")
    except ValueError as e:
        raise UsageError(str(e)) from None
    max_time = None
    if str(args.max_time).strip().lower() != "none":
        from ..config.units import parse_quantity
        max_time = parse_quantity(args.max_time, "time", "--max-time")
    if est.total_memory > max_memory:
        raise UsageError(f"the command needs about {format_bytes(est.total_memory)} of memory"
                         + (f" ({est.processes} processes)" if est.processes > 1 else "") + ", "
                         f"above --max-memory {args.max_memory}; raise --max-memory or {hint}")
    if out is not None:
        parent = Path(out).parent
        while not parent.exists():
            parent = parent.parent
        free = shutil.disk_usage(parent).free
        limit = free if max_disk is None else min(free, max_disk)
        if est.disk > limit:
            what = "free on the disk" if max_disk is None else f"--max-disk {args.max_disk}"
            raise UsageError(f"the command writes up to {format_bytes(est.disk)}, above the "
                             f"{format_bytes(limit)} {what}; {hint}")
    if max_time is not None and est.seconds > max_time:
        raise UsageError(f"the command would take about {format_seconds(est.seconds)} on this "
                         f"machine, above --max-time {args.max_time}; raise --max-time or "
                         f"{hint}")
    if est.seconds > NOTE_SECONDS and not getattr(args, "quiet", False):
        print(f"rins: note: the command will take about {format_seconds(est.seconds)} on this "
              f"machine (an estimate; --max-time {args.max_time} limits it)", file=sys.stderr)


def stored_scenario(path):
    """The scenario stored in the rins dataset at ``path``, for an estimate before the
    work, read through the guarded reader (``rins.dataset.open_dataset``; a logged
    trajectory from the dataset's own copy, never the file it names); None when the file
    cannot tell (the command's reader then says why, in one line)."""
    from ..dataset import open_dataset, stored_scenario as read
    try:
        with open_dataset(path) as h:
            return read(h)
    except Exception:               # not a rins dataset, a damaged one: for the reader to say
        return None


def write_atomically(guard, writer, work):
    """Run ``work()`` between a writer's ``__enter__`` and its committing ``__exit__``
    under the signal guard: the writer's temporary file is removed on any failure and
    the rename is the last step, after which a signal changes nothing. ``writer`` has
    ``__enter__``, ``finish`` and ``__exit__`` (``rins.dataset.DatasetWriter``); returns
    what ``work`` returns."""
    writer.before_commit = guard.raise_if_received
    try:
        with guard.protected():
            writer.__enter__()
        value = work()
        with guard.protected():
            writer.finish()
        guard.check()               # the last moment a signal can stop the rename
    except BaseException as exc:
        with guard.protected():
            writer.__exit__(type(exc), exc, exc.__traceback__)
        raise
    with guard.protected(final=True):      # the rename: a signal now changes nothing
        writer.__exit__(None, None, None)
    return value


class atomic_file:
    """``with atomic_file(out) as tmp:`` write ``tmp`` (a path in ``out``'s folder ending in
    ``out``'s suffix, so that writers that choose the format by the suffix choose the
    same); on success it is renamed over ``out`` with the umask's permissions, on any
    failure removed."""

    def __init__(self, out):
        self.out = Path(out)

    def __enter__(self):
        import tempfile
        fd, self.tmp = tempfile.mkstemp(prefix=f".{self.out.name}.", suffix=f".tmp{self.out.suffix}",
                                        dir=self.out.parent)
        os.close(fd)
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            from ..dataset import share
            try:
                share(self.tmp)
                os.replace(self.tmp, self.out)
                return False
            except BaseException:
                Path(self.tmp).unlink(missing_ok=True)
                raise
        Path(self.tmp).unlink(missing_ok=True)
        return False
