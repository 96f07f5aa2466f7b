"""Reference commands with exact derivatives, for controllers that track y_d up to y_d^(r).

Plain Python cores (:mod:`fmu_reference.commands`, the winged cone's two commands, and
:mod:`fmu_reference.signals`, the channels of a reference description; no FMI import) and, in
:mod:`fmu_reference.adapter`, the thin pythonfmu adapter that exports them as FMI 2.0
co-simulation FMUs.
"""
from importlib.util import find_spec

if find_spec(f"{__name__}.fmi") is None:  # a checkout or the product, not a built FMU: no copy of the runtime
    from hypersonic_cosim.fmu_runtime import lend
    lend(__name__)
