"""Winged-cone generic hypersonic vehicle, longitudinal, with second-order engine.

Plain numpy/Python model core (no FMI import) and, in :mod:`fmu_plant.plant_fmu`,
the thin pythonfmu adapter that exports it as an FMI 2.0 co-simulation FMU.
US customary units throughout (ft, slug, s, lbf); every angle in radians.
"""
