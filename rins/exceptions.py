"""Errors raised for bad user input; the CLI prints ``rins: error: <str(e)>`` and exits 2."""

import reprlib

_MAX_VALUE_CHARS = 60
# bounded before it is built: a value may be an alias bomb or a 400-digit number
_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 3, 8, 8, 6
_REPR.maxstring, _REPR.maxlong, _REPR.maxother = 80, 40, 80


def short_repr(value):
    """One-line, length-capped repr of a value as the user wrote it (``'0.01 m'``, ``5``)."""
    text = " ".join(_REPR.repr(value).split())  # one line whatever the value holds
    if len(text) > _MAX_VALUE_CHARS:
        text = text[:_MAX_VALUE_CHARS - 3] + "..."
    return text


class ScenarioError(ValueError):
    """A scenario value is wrong: which key, what the user wrote, what was expected.

    ``str(e)`` is one line, e.g.::

        scenario key 'imu.gyro.bias': got '0.01 m', expected an angular rate such as '0.005 deg/h'
    """

    def __init__(self, key, value, expected):
        # args hold the constructor arguments so that the error pickles (process pools)
        super().__init__(key, value, expected)
        self.key = key
        self.value = value
        self.expected = expected

    def __str__(self):
        return f"scenario key '{self.key}': got {short_repr(self.value)}, expected {self.expected}"


class ScenarioFileError(ScenarioError):
    """The scenario file cannot be read at all (missing, not YAML, not a mapping).

    ``str(e)`` is one line: ``scenario file 'x.yaml': no such file``. ``key`` is None,
    ``value`` the path or source name, ``expected`` the problem.
    """

    def __init__(self, source, problem):
        ValueError.__init__(self, source, problem)
        self.key = None
        self.value = source
        self.expected = problem

    def __str__(self):
        return f"scenario file '{self.value}': {self.expected}"


class DatasetFormatError(ValueError):
    """A file that is not a rins dataset of a format this version reads; ``str(e)`` is one
    line naming the file and the attribute or path (``rins.dataset`` re-exports it)."""


class NonFiniteResult(ValueError):
    """A run produced a non-finite value: ``str(e)`` names the first time and quantity."""


class ResourceLimit(MemoryError):
    """A computation refused before it starts because what it would hold in memory is
    above the limit the caller set; ``str(e)`` is one line: the estimate, the limit and
    what to do (``rins.simulation.simulate``, ``rins.montecarlo.simulate_batch``)."""


#: the default ``max_memory`` of ``simulate``, ``simulate_batch`` and ``read_dataset`` [B]
MAX_MEMORY = 8 * 2**30


def check_memory(what, need, limit, advice):
    """Raise ``ResourceLimit`` when ``need`` bytes are above ``limit`` bytes."""
    if need > limit:
        raise ResourceLimit(f"{what} would hold about {need / 2**30:.3g} GiB in memory, above "
                            f"max_memory = {limit / 2**30:.3g} GiB; {advice}")
