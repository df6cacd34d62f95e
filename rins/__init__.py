"""rins: a simulator of rotation-modulated strapdown inertial navigation systems.

The pipeline, as ``rins.simulation.simulate`` runs it::

    scenario YAML                   rins.config       load_scenario: units, schema, checks
      -> truth (vehicle + turntable) rins.truth        vehicle, schemes, turntable
      -> exact ideal IMU increments  rins.truth        closed_form (static base) or general
                                                       (any vehicle on any scheme)
      -> sensor error model          rins.sensors      Eq. (10): bias, scale, misalignment, noise
      -> quaternion mechanization    rins.core         strapdown, strapdown_nsample (numba)
      -> errors against the truth    rins.nav          error_series: phi, dV, dL, dlambda, dh
      -> HDF5 dataset                rins.dataset      atomic, documented layout

and the paper's linear error theory beside it in ``rins.theory`` (``rins.validate``
compares the two). docs/architecture.md has one line per module.

Two layers. ``rins.core`` is the numba layer: every ``@njit`` kernel of the package and
the constant layout tables they read, on SI floats and float64 arrays in radians, pure,
allocating nothing per step, state in arrays so that runs stream in chunks. Everything
else is the Python layer: configuration and validation (``rins.config``), the objects
that build the kernels' tables (``rins.truth``, ``rins.numerics``, ``rins.sensors``),
files and reports. On top, the command line: ``rins.cli`` dispatches to one module a
command in ``rins.commands``, which the library never imports.

Conventions (docs/conventions.md is the one full statement):

* Frames: i inertial, e Earth-fixed, n local level East-North-Up, b body (x right,
  y forward, z up), s the IMU frame on the turntable, C_s^b = Rz(alpha) for a single
  axis about z (positive counter-clockwise seen from above), s = b at alpha = 0.
* ``C_a_b`` takes a-coordinates to b-coordinates (the paper's C_a^b); quaternions are
  Hamilton, scalar first, ``q_a_b`` the quaternion of ``C_a_b``. Names carry their frames:
  ``omega_ie_n`` is the rate of e relative to i in n coordinates.
* Attitude: heading psi from North towards East, pitch theta nose up, roll gamma right
  side down, C_b^n = Rz(-psi) Rx(theta) Ry(gamma).
* phi = [phi_E, phi_N, phi_U]: the small rotation from the true n frame to the computed
  one, C_n^{n'} = I - [phi x]. All errors are computed minus true.
* Sensor errors: omega_measured = (I + dK + dG) omega + eps + noise (a gyro reading too
  high has eps > 0).
* Units: SI and radians inside; engineering units only in scenario files and printed
  tables (``rins.constants`` holds the conversion factors, ``X_Y``: one X in Y).
"""
__version__ = "0.1.0"

# The API is loaded on first use (PEP 562): ``import rins.cli`` stays cheap, so the command
# line installs its signal handlers before numba, h5py and pint are imported.
_API = {"Scenario": "config", "load_scenario": "config", "parse_scenario": "config",
        "with_overrides": "config", "read_dataset": "dataset", "write_dataset": "dataset",
        "ScenarioError": "exceptions", "Result": "simulation", "simulate": "simulation"}

__all__ = sorted(_API) + ["__version__"]


def __getattr__(name):
    if name in _API:
        from importlib import import_module
        value = getattr(import_module(f".{_API[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'rins' has no attribute {name!r}")


def __dir__():
    return __all__
