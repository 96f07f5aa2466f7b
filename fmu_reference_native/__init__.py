"""The reference generator in C (``sources/``): a source FMU, Co-Simulation, no Python.

``reference_core.c`` is :mod:`fmu_reference.commands` (the prefiltered steps and the sinusoid with their exact
derivatives) in the same operations in the same order, ``reference_fmi2.c`` the model file on the generic FMI
2.0 layer (``fmu_native/``) with the Python adapter's time keeping, and ``reference_interface_generated.h`` the
interface generated from :data:`fmu_reference.variables.VARIABLES` (``python -m
hypersonic_cosim.builder.native_interface``); the build (:mod:`hypersonic_cosim.builder.native_fmu`) packs the
sources and compiles them for this platform and for win64.
"""
