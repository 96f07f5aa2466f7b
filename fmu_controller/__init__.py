"""Robust adaptive sliding controller for MIMO nonlinear systems (Xu & Mirmirani, AIAA 2001-4168).

Plain numpy algorithm core (no FMI import, no import of any plant model) and,
in :mod:`fmu_controller.controller_fmu`, the thin pythonfmu adapter that exports
it as an FMI 2.0 co-simulation FMU for the two-output winged-cone loop.
Equation numbers in docstrings are the paper's; ``docs/derivation.md`` derives
the adaptive laws and lists what is reconstructed.
"""
from importlib.util import find_spec

if find_spec(f"{__name__}.fmi") is None:  # a checkout or the product, not a built FMU: no copy of the runtime
    from hypersonic_cosim.fmu_runtime import lend
    lend(__name__)
