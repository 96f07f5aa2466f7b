"""The adaptive sliding controller's core in C (``sources/controller_core.c``), the same algorithm as
fmu_controller's Python core to rounding, for native controller FMUs that run in any FMI host with libc
and libm only. Its interface header is generated per controller description by
``python -m hypersonic_cosim.builder.controller_c DESCRIPTION OUT_DIR``."""
