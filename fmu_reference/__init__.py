"""Reference commands with exact derivatives, for controllers that track y_d up to y_d^(r).

Plain Python core (:mod:`fmu_reference.commands`, no FMI import) and, in
:mod:`fmu_reference.reference_fmu`, the thin pythonfmu adapter that exports
it as an FMI 2.0 co-simulation FMU.
"""
from importlib.util import find_spec

if find_spec(f"{__name__}.fmi") is None:  # a checkout or the product, not a built FMU: no copy of the runtime
    from hypersonic_cosim.fmu_runtime import lend
    lend(__name__)
