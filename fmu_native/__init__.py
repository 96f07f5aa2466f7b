"""The generic FMI 2.0 layer in C of the native FMUs (data only, no Python): ``fmi2_functions.c`` below the model
interface ``fmi2_model.h``, and ``model_repr.h`` (Python's repr of a double, for messages).

A native model is a small C file that defines its instance data, its description ``MODEL`` and the functions
``fmi2_model.h`` lists, and includes ``fmi2_functions.c`` at its end; :mod:`hypersonic_cosim.builder.native_fmu`
copies these files into each native FMU's ``sources/``, so no FMU carries a copy of the wrapper.
"""
