"""The reference generator FMU's variable table (fields: see fmu_build.model_description).

Outputs are functions of time only: none depends on an input (there are none).
"""
from collections import namedtuple

#: One FMI variable; the fields are those fmu_build.model_description reads (see there).
Variable = namedtuple("Variable", "name causality unit description min max type depends_on",
                      defaults=(None, None, "Real", ()))

PARAMETERS = (
    Variable("V_0", "parameter", "ft/s", "Velocity before the step (the plant's trim speed)", 0.0),
    Variable("velocity_step", "parameter", "ft/s", "Size of the velocity step"),
    Variable("velocity_step_time", "parameter", "s", "Time of the velocity step"),
    Variable("prefilter_bandwidth", "parameter", "rad/s", "omega of the step prefilter omega^n/(s + omega)^n (> 0)",
             0.0),
    Variable("prefilter_order", "parameter", "1", "Order n of the step prefilter (>= 3: V_d''' exists)", 3, 12,
             "Integer"),
    Variable("h_0", "parameter", "ft", "Altitude the sinusoid is centred on (the plant's trim altitude)", 0.0),
    Variable("altitude_amplitude", "parameter", "ft", "Amplitude of the altitude sinusoid"),
    Variable("altitude_frequency", "parameter", "rad/s", "Angular frequency of the altitude sinusoid", 0.0),
)

OUTPUTS = (
    Variable("V_d", "output", "ft/s", "Velocity command: prefiltered step"),
    Variable("V_d_dot", "output", "ft/s2", "First derivative of V_d (exact)"),
    Variable("V_d_ddot", "output", "ft/s3", "Second derivative of V_d (exact)"),
    Variable("V_d_dddot", "output", "ft/s4", "Third derivative of V_d (exact)"),
    Variable("h_d", "output", "ft", "Altitude command: h_0 + amplitude sin(frequency t)"),
    Variable("h_d_dot", "output", "ft/s", "First derivative of h_d (exact)"),
    Variable("h_d_ddot", "output", "ft/s2", "Second derivative of h_d (exact)"),
    Variable("h_d_dddot", "output", "ft/s3", "Third derivative of h_d (exact)"),
    Variable("h_d_ddddot", "output", "ft/s4", "Fourth derivative of h_d (exact)"),
)

VARIABLES = PARAMETERS + OUTPUTS
