"""The winged-cone plant in C (``sources/``): a source FMU, Model Exchange and Co-Simulation, no Python.

The equations and the interface header are generated from :mod:`fmu_plant` (``python -m
hypersonic_cosim.builder.derive_c``, ``python -m hypersonic_cosim.builder.native_interface``); the build
(:mod:`hypersonic_cosim.builder.native_fmu`) packs the sources and compiles them for this platform.
"""
