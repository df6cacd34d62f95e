"""The ``rins`` program: the parser table and the dispatch to one module a command.

Each command is a module of ``rins.commands`` (``COMMANDS`` there is the table: name and
one-line summary); only the module of the command asked for is imported, so that a
command's start-up pays for that command alone (as pip's ``commands/__init__.py``). The
conventions every command keeps (``rins.commands.base``): bad input is one line on stderr,
``rins: error: ...``, and exit status 2, with nothing written; a failed write one line and
exit 1; a signal one line and 128 + its number (130 SIGINT, 143 SIGTERM, 129 SIGHUP). In
every case the temporary file is removed and an existing output is left as it was: the
replacing rename is the last thing a command does.
"""
import difflib
import gc
import sys

from .commands import COMMANDS, load
from .commands.base import EXIT_FAIL, Parser, UsageError, fail
from .commands.interrupts import Interrupted, SignalGuard


def build_parser(command=None):
    """The ``rins`` parser: every command with its summary; the options of ``command``
    only (its module imported), the others' when they are asked for."""
    p = Parser(prog="rins", description="Rotation-modulated SINS simulator")
    p.add_argument("--version", action="version", version=f"rins {_version()}",
                   help="print the installed rins's version and exit")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name, summary in COMMANDS.items():
        sp = sub.add_parser(name, help=summary, description=summary)
        if name == command:
            load(name).add_arguments(sp)
    return p


def _version():
    """The installed package's version (its metadata), else the source's ``__version__``."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("rins")
    except PackageNotFoundError:
        from . import __version__
        return __version__


def _command_name(argv):
    """The command word of ``argv``: its first item that is not an option."""
    for item in map(str, argv):
        if not item.startswith("-"):
            return item
    return None


def main(argv=None, *, command=False):
    """Run the command line ``argv`` (``sys.argv[1:]`` by default); the exit status.
    command: the ``rins`` program itself (``console``), which imports pint as
    ``_import_pint`` says."""
    # the handlers first: a signal during start-up (imports, loading the numba cache)
    # ends the program with one line as well
    stdout, sys.stdout = sys.stdout, _Stdout(sys.stdout)
    with SignalGuard(at_exit="ignore") as guard:
        try:
            if command:
                _import_pint()
            status = _dispatch(argv, guard)
            sys.stdout.flush()           # a full device fails here, not at shutdown
            return status
        except Interrupted as e:
            print(f"rins: interrupted ({e.name}); no output written", file=sys.stderr)
            return e.exit_status
        except OSError as e:
            if not sys.stdout.failed:
                # an input or output file the command did not turn into its own line
                where = f" ('{e.filename}')" if e.filename else ""
                print(f"rins: error: {e.strerror or e}{where}", file=sys.stderr)
                return EXIT_FAIL
            _drop_stdout()
            if isinstance(e, BrokenPipeError):      # output piped into e.g. head
                return 0
            # printing the report failed (e.g. /dev/full)
            print(f"rins: error: cannot write to standard output: {e.strerror}",
                  file=sys.stderr)
            return EXIT_FAIL
        except Exception:
            if guard.received is None:
                raise
            # the signal's exception was turned into another on its way (numpy's import
            # makes an ImportError of whatever stops it): the signal is what happened
            e = Interrupted(guard.received)
            print(f"rins: interrupted ({e.name}); no output written", file=sys.stderr)
            return e.exit_status
        finally:
            sys.stdout = stdout


class _Stdout:
    """``sys.stdout`` noting whether a write or flush of it failed: only then is an
    OSError standard output's (a full /dev/full, a closed pipe), not a file's."""

    def __init__(self, stream):
        self._stream = stream
        self.failed = False

    def write(self, text):
        try:
            return self._stream.write(text)
        except OSError:
            self.failed = True
            raise

    def flush(self):
        try:
            return self._stream.flush()
        except OSError:
            self.failed = True
            raise

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _drop_stdout():
    """Point stdout at /dev/null, so that the interpreter's final flush of what could not
    be written does not print a traceback at exit."""
    import os
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def _dispatch(argv, guard):
    from .exceptions import ResourceLimit, ScenarioError
    argv = [str(a) for a in (sys.argv[1:] if argv is None else argv)]
    name = _command_name(argv)
    if name is not None and name not in COMMANDS:
        close = difflib.get_close_matches(name, COMMANDS, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return fail(f"argument command: invalid choice: '{name}' (choose from "
                    f"{', '.join(COMMANDS)}){hint}")
    try:
        args = build_parser(name).parse_args(argv)
    except UsageError as e:
        return fail(str(e))
    args.guard = guard
    try:
        return load(args.command).main(args)
    except (ScenarioError, UsageError, ResourceLimit) as e:
        # ResourceLimit: an API's own memory check (read_dataset, simulate) under a command
        return fail(str(e))
    except KeyboardInterrupt:            # a SIGINT the guard could not catch
        print("rins: interrupted (SIGINT); no output written", file=sys.stderr)
        return 130


def _import_pint():
    """The program's choice for pint, imported when a unit is first read that the unit
    memo does not hold (``rins.config.units.pint_without_dask``)."""
    from .config.units import pint_without_dask
    pint_without_dask()


def console(argv=None):
    """The ``rins`` command: ``main`` (on ``sys.argv`` by default), then the exit without the
    interpreter's last garbage collection (its objects frozen): that collection visits
    every object numba's compiler left, 0.4 s of a cold run's exit on this machine
    (``python -m tools.cold_start``). Files are closed by then; exit handlers still run."""
    status = main(argv, command=True)
    gc.freeze()
    return status


if __name__ == "__main__":
    sys.exit(console())
