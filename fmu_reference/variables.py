"""The reference generator FMU's variable table (fields: see fmu_reference.fmi.table.Variable).

Parameters map to :class:`~fmu_reference.commands.ReferenceParameters`, whose
defaults are their start values. Outputs are functions of time only: none
depends on an input (there are none).
"""
from .commands import ReferenceParameters
from .fmi.table import Variable, core_defaults

_DEFAULTS = core_defaults(ReferenceParameters())


def _parameter(name, unit, description, minimum=None, maximum=None, kind="Real"):
    return Variable(name, "parameter", unit, description, _DEFAULTS[(name, None)], minimum, maximum, kind,
                    core=(name, None))


PARAMETERS = (
    _parameter("V_0", "ft/s", "Velocity before the step (the plant's trim speed)", 0.0),
    _parameter("velocity_step", "ft/s", "Size of the velocity step"),
    _parameter("velocity_step_time", "s", "Time of the velocity step"),
    _parameter("prefilter_bandwidth", "rad/s",
               "omega of the velocity step's prefilter omega^n/(s + omega)^n (> 0)", 0.0),
    _parameter("prefilter_order", "1", "Order n of the velocity step's prefilter (>= 3: V_d''' exists)", 3, 12,
               "Integer"),
    _parameter("h_0", "ft", "Altitude the sinusoid is centred on (the plant's trim altitude)", 0.0),
    _parameter("altitude_amplitude", "ft", "Amplitude of the altitude sinusoid"),
    _parameter("altitude_frequency", "rad/s", "Angular frequency of the altitude sinusoid", 0.0),
    _parameter("altitude_step", "ft", "Size of the altitude step: a climb (> 0), a descent (< 0), none (0)"),
    _parameter("altitude_step_time", "s", "Time of the altitude step"),
    _parameter("altitude_prefilter_bandwidth", "rad/s",
               "omega of the altitude step's prefilter omega^n/(s + omega)^n (> 0)", 0.0),
    _parameter("altitude_prefilter_order", "1",
               "Order n of the altitude step's prefilter (>= 4: h_d'''' exists; >= 5: it is continuous)", 4, 12,
               "Integer"),
)

OUTPUTS = (
    Variable("V_d", "output", "ft/s", "Velocity command: prefiltered step"),
    Variable("V_d_dot", "output", "ft/s2", "First derivative of V_d (exact)"),
    Variable("V_d_ddot", "output", "ft/s3", "Second derivative of V_d (exact)"),
    Variable("V_d_dddot", "output", "ft/s4", "Third derivative of V_d (exact)"),
    Variable("h_d", "output", "ft", "Altitude command: h_0 + amplitude sin(frequency t) + prefiltered step"),
    Variable("h_d_dot", "output", "ft/s", "First derivative of h_d (exact)"),
    Variable("h_d_ddot", "output", "ft/s2", "Second derivative of h_d (exact)"),
    Variable("h_d_dddot", "output", "ft/s3", "Third derivative of h_d (exact)"),
    Variable("h_d_ddddot", "output", "ft/s4", "Fourth derivative of h_d (exact)"),
)

VARIABLES = PARAMETERS + OUTPUTS
