"""An fmpy-based master for FMI 2.0 co-simulation FMUs wired by SSP 1.0.

It knows FMI and SSP only, never the models. The library API:

* :func:`simulate_ssp` runs a system and returns a structured numpy array
  (``time``, then ``component.variable``), as fmpy's ``simulate_fmu`` does;
* :class:`CoSimulation` is the same run as an object to step, read, set,
  reset and close;
* :func:`read_results` reads a results file (.arrows, .csv or .units.csv) back, and
  :func:`read_signals` its signals' units, descriptions and causalities.

Modules by concern: ``ssd`` (read and check a system description),
``resources`` (its files), ``units`` (SSP unit conversion), ``checks`` (the
system against its FMUs), ``schedule`` (the order values travel in),
``fmu`` (one FMU instance), ``transfers`` (the compiled propagation),
``simulation`` (initialization and the fixed-step loop), ``results``
(recording), ``formats`` (the results formats). The ``hypersonic-cosim`` command is
:mod:`hypersonic_cosim.cli`, above this package.
"""
from .errors import CoSimulationError, SystemDescriptionError

__all__ = ["CoSimulation", "CoSimulationError", "SystemDescriptionError", "read_results", "read_signals",
           "simulate_ssp"]
#: imported on first use (PEP 562): ``hypersonic-cosim`` starts light, and a Ctrl-C while numpy and fmpy load
#: reaches its handler instead of a traceback
_LAZY = {"CoSimulation": "simulation", "simulate_ssp": "simulation", "read_results": "results",
         "read_signals": "results"}


def __getattr__(name):
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
