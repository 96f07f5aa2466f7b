"""Winged-cone generic hypersonic vehicle, longitudinal, with second-order engine.

Plain numpy/Python model core (no FMI import) and, in :mod:`fmu_plant.plant_fmu`,
the thin pythonfmu adapter that exports it as an FMI 2.0 co-simulation FMU.
US customary units throughout (ft, slug, s, lbf); every angle in radians.
"""
from importlib.util import find_spec

if find_spec(f"{__name__}.fmi") is None:  # a checkout or the product, not a built FMU: no copy of the runtime
    from hypersonic_cosim.fmu_runtime import lend
    lend(__name__)
