"""The plant FMU's variable table: one row per FMI variable, the single source of its interface.

The adapter (:mod:`fmu_plant.plant_fmu`) registers its variables from this
table and maps each parameter to its field of
:class:`~fmu_plant.configuration.PlantConfiguration` (start values are that
record's defaults); the build step writes units, ranges, start values and the
model structure from it. FMI bounds are inclusive: where a parameter must be
strictly positive its ``min`` is 0 and the core's check refuses the 0 itself
at initialization. Units are names in the unit grammar (``fmi.units``).
"""
import math

from .aerodynamics import COEFFICIENT_SETS
from .configuration import PlantConfiguration
from .dynamics import STATE_NAMES
from .errors import InvalidParameterError
from .fmi.table import Variable, build_record, core_arguments, core_defaults
from .sensors import CHANNEL_UNITS, CHANNELS

SET_NAMES = tuple(COEFFICIENT_SETS)
_DEFAULTS = core_defaults(PlantConfiguration())
_STATE_UNITS = ("ft/s", "rad", "ft", "rad", "rad/s", "1", "1/s")


def _parameter(name, unit, description, field, index=None, minimum=None, maximum=None, kind="Real"):
    start = _DEFAULTS[(field, index)]
    if field == "vehicle.coefficient_set":
        start = SET_NAMES.index(start)  # the FMU takes the set's index
    return Variable(name, "parameter", unit, description, start, minimum, maximum, kind, core=(field, index))


def _vehicle(name, unit, description, minimum=0.0):
    return _parameter(name, unit, description, f"vehicle.{name}", minimum=minimum)


def _sensor_parameters():
    """Each sensor channel's noise, bias, lag and sample period (:mod:`fmu_plant.sensors`), channel by channel."""
    for k, (channel, unit) in enumerate(zip(CHANNELS, CHANNEL_UNITS)):
        output = f"{channel}_measured"
        yield _parameter(f"{channel}_noise", unit, f"Standard deviation of the white noise on {output}, per "
                         "sample (0: none)", "sensors.noise", k, minimum=0.0)
        yield _parameter(f"{channel}_bias", unit, f"Constant bias of {output}", "sensors.bias", k)
        yield _parameter(f"{channel}_lag", "s", f"Time constant of the first-order lag {output} reads {channel} "
                         "through (0: none)", "sensors.lag", k, minimum=0.0)
        yield _parameter(f"{channel}_sample_period", "s", f"Time between samples of {output}, held in between "
                         "(0: a sample at every communication point)", "sensors.sample_period", k, minimum=0.0)


_SET_LIST = ", ".join(f"{i}: {name}" for i, name in enumerate(SET_NAMES))

PARAMETERS = (
    _vehicle("mass", "slug", "Vehicle mass m"),
    _vehicle("pitch_inertia", "slug.ft2", "Pitch moment of inertia I_yy"),
    _vehicle("reference_area", "ft2", "Wing reference area S"),
    _vehicle("mean_chord", "ft", "Mean aerodynamic chord c"),
    _vehicle("elevator_effectiveness", "1/rad", "Elevator moment coefficient slope c_e"),
    _vehicle("engine_damping", "1", "Engine damping ratio zeta"),
    _vehicle("engine_frequency", "rad/s", "Engine natural frequency w_n"),
    _vehicle("density_factor", "1", "Factor on the atmosphere's density rho(h) (model uncertainty; 1: nominal)"),
    _vehicle("lift_factor", "1", "Factor on the lift coefficient C_L (1: nominal)"),
    _vehicle("drag_factor", "1", "Factor on the drag coefficient C_D (1: nominal)"),
    _vehicle("moment_factor", "1", "Factor on the airframe's pitching moment C_M(alpha) + C_M(q) (1: nominal)"),
    _vehicle("thrust_factor", "1", "Factor on the thrust coefficient C_T (1: nominal)"),
    _parameter("coefficient_set", "1", f"Aerodynamic coefficient set ({_SET_LIST})", "vehicle.coefficient_set",
               minimum=0, maximum=len(SET_NAMES) - 1, kind="Integer"),
    _parameter("trim_mach", "1", "Mach number of the trim the initial state is taken from", "trim_mach",
               minimum=0.0),
    _parameter("trim_altitude", "ft", "Altitude of the trim the initial state is taken from", "trim_altitude",
               minimum=0.0),
    *(_parameter(f"d{name}0", unit, f"Initial {name} minus its trim value", "initial_offset", k)
      for k, (name, unit) in enumerate(zip(STATE_NAMES, _STATE_UNITS))),
    _parameter("alpha_limit", "rad", "Largest |alpha| the model is trusted at; beyond it a step is refused",
               "alpha_limit", minimum=0.0, maximum=math.pi / 2),
    _parameter("elevator_limit", "rad", "Largest elevator deflection |delta_e| (commands beyond it are clipped)",
               "actuators.elevator_limit", minimum=0.0, maximum=math.pi / 2),
    _parameter("elevator_rate_limit", "rad/s", "Largest elevator rate (faster commands are followed at this rate)",
               "actuators.elevator_rate_limit", minimum=0.0),
    _parameter("elevator_fault_time", "s", "Time from which the elevator fault acts (elevator_fault_factor); the "
               "trim is the healthy elevator's", "fault.time", minimum=0.0),
    _parameter("elevator_fault_factor", "1", "Factor on the elevator effectiveness c_e from elevator_fault_time on "
               "(1: no fault; 0.3: effectiveness down 70 percent; 0: elevator lost)", "fault.factor", minimum=0.0,
               maximum=1.0),
    _parameter("throttle_min", "1", "Smallest throttle command reaching the engine (0: no negative thrust)",
               "actuators.throttle_min", minimum=0.0),
    _parameter("throttle_max", "1", "Largest throttle command reaching the engine (1: stoichiometric fuelling)",
               "actuators.throttle_max", minimum=0.0),
    *_sensor_parameters(),
    _parameter("noise_seed", "1", "Seed of the sensor noise (reproducible runs)", "sensors.seed", minimum=0,
               maximum=2**31 - 1, kind="Integer"),
    _parameter("max_substep", "s", "Largest internal RK4 step", "max_substep", minimum=0.0),
)

CALCULATED_PARAMETERS = (
    Variable("V_trim", "calculatedParameter", "ft/s", "Trim speed (trim_mach times the speed of sound)", min=0.0),
    Variable("alpha_trim", "calculatedParameter", "rad", "Trim angle of attack"),
    Variable("beta_trim", "calculatedParameter", "1", "Trim throttle setting (and throttle command)"),
    Variable("delta_e_trim", "calculatedParameter", "rad", "Trim elevator deflection"),
)

#: Input start values: the commands that hold the default configuration's trim.
_TRIM_COMMANDS = PlantConfiguration().start()[0].inputs
INPUTS = (
    Variable("beta_c", "input", "1", "Throttle command (engine input), held over a step", _TRIM_COMMANDS[0]),
    Variable("delta_e", "input", "rad", "Elevator deflection, held over a step", _TRIM_COMMANDS[1]),
)

# The outputs are functions of the state only: none depends on an input within a step.
OUTPUTS = (
    Variable("V", "output", "ft/s", "True airspeed", min=0.0),
    Variable("gamma", "output", "rad", "Flight-path angle", min=-math.pi, max=math.pi),
    Variable("h", "output", "ft", "Altitude", min=0.0),
    Variable("alpha", "output", "rad", "Angle of attack", min=-math.pi / 2, max=math.pi / 2),
    Variable("q", "output", "rad/s", "Pitch rate"),
    Variable("beta", "output", "1", "Throttle setting (engine state)"),
    Variable("beta_dot", "output", "1/s", "Rate of the throttle setting (engine state)"),
    Variable("V_dot", "output", "ft/s2", "First time derivative of V (Lie derivative, input-free)"),
    Variable("V_ddot", "output", "ft/s3", "Second time derivative of V (Lie derivative, input-free)"),
    Variable("h_dot", "output", "ft/s", "First time derivative of h (Lie derivative, input-free)"),
    Variable("h_ddot", "output", "ft/s2", "Second time derivative of h (Lie derivative, input-free)"),
    Variable("h_dddot", "output", "ft/s3", "Third time derivative of h (Lie derivative, input-free)"),
    Variable("Mach", "output", "1", "Mach number", min=0.0),
    Variable("qbar", "output", "lbf/ft2", "Dynamic pressure", min=0.0),
    Variable("lift", "output", "lbf", "Lift force"),
    Variable("drag", "output", "lbf", "Drag force"),
    Variable("thrust", "output", "lbf", "Thrust force"),
    Variable("delta_e_actual", "output", "rad", "Elevator deflection applied (within the deflection and rate limits)"),
    Variable("beta_c_actual", "output", "1", "Throttle command applied (within [throttle_min, throttle_max])"),
    *(Variable(f"{channel}_measured", "output", unit, f"{channel} as its sensor reads it: through the lag "
               f"{channel}_lag, sampled every {channel}_sample_period, plus {channel}_bias and white noise of "
               f"{channel}_noise") for channel, unit in zip(CHANNELS, CHANNEL_UNITS)),
)

VARIABLES = PARAMETERS + CALCULATED_PARAMETERS + INPUTS + OUTPUTS


def configuration_from(values):
    """The :class:`PlantConfiguration` of the FMU's parameter ``values`` {name: value} (defaults for the others):
    what the FMU runs, for the tools that need the same plant outside the FMU (a campaign's metrics)."""
    values = {**{v.name: v.start for v in PARAMETERS}, **values}
    arguments = core_arguments(PARAMETERS, values)
    index = arguments["vehicle.coefficient_set"]
    if index not in range(len(SET_NAMES)):
        raise InvalidParameterError(f"coefficient_set = {index!r} is not one of 0..{len(SET_NAMES) - 1}")
    arguments["vehicle.coefficient_set"] = SET_NAMES[index]
    return build_record(PlantConfiguration(), arguments)
