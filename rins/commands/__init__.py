"""The commands of ``rins``: one module a command, each read the same way.

``COMMANDS`` is the table ``rins.cli`` builds its parser from: a command's name is the
name of its module here, with its one-line summary. A command module holds

* its usage and exit statuses in its docstring;
* ``add_arguments(parser)``: its options (``base.add_scenario_args``,
  ``base.add_output_args`` for the shared ones);
* ``main(args) -> int``: parse nothing more, check the output before any work
  (``base.output_path``), call the library, print, and return the exit status.

Only the module of the command asked for is imported, so that a command's start-up pays
for that command alone. The shared pieces are in ``base`` (exit statuses, the one-line
error, output paths, budgets, the guarded atomic write); the process machinery beside
them: ``interrupts`` (the signal guard), ``resources`` (what a run needs) and ``warmup``
(the compile helper of a cold start). A new command: copy a neighbour, add its row here.
"""
from importlib import import_module

#: name -> the one-line summary shown by ``rins --help``; the module is ``commands.<name>``
COMMANDS = {
    "run": "simulate a scenario into an HDF5 dataset",
    "theory": "linear-theory constant terms for a scenario",
    "validate": "nonlinear simulation against the linear theory",
    "allan": "Allan deviation, intervals and fitted terms of a scenario's IMU at rest, a dataset or a record",
    "sweep": "Monte Carlo runs and parameter sweeps into SWEEP.h5 (the scenario's sweep "
             "block; docs/sweep.md)",
    "filter": "closed-loop Kalman filter of a dataset's IMU and aiding streams",
    "mechanize": "navigate a recorded IMU stream (rins.mechanize)",
    "plot": "figures of a dataset's errors and turntable angles",
    "export": "a dataset's groups as CSV files (bracketed-unit or gnss-ins-sim layout)",
    "calibrate": "the IMU's deterministic errors from a calibration run on the table "
                 "into CAL.yaml (docs/calibration.md)",
    "design": "the rotation scheme for an IMU error budget: search, rank, Monte Carlo "
              "confirmation (docs/design.md)",
}


def load(name):
    """The module of command ``name`` (a key of ``COMMANDS``)."""
    if name not in COMMANDS:
        raise KeyError(name)
    return import_module(f"{__name__}.{name}")
