"""The plant FMU's variable table: one row per FMI variable.

FMI bounds are inclusive: where a parameter must be strictly positive its
``min`` is 0 and the core's check refuses the 0 itself at initialization.

The adapter (:mod:`fmu_plant.plant_fmu`) registers its variables from this
table and the build step (``build_fmus.py``) writes units, ranges, display
units and the model structure from it, so the two cannot drift apart.
Units are the names defined in the build step's unit catalogue.
"""
import math
from collections import namedtuple

from .aerodynamics import COEFFICIENT_SETS

#: One FMI variable; the fields are those fmu_build.model_description reads (see there).
Variable = namedtuple("Variable", "name causality unit description min max type depends_on",
                      defaults=(None, None, "Real", ()))


_SET_NAMES = ", ".join(f"{i}: {name}" for i, name in enumerate(COEFFICIENT_SETS))

PARAMETERS = (
    Variable("mass", "parameter", "slug", "Vehicle mass m", 0.0),
    Variable("pitch_inertia", "parameter", "slug.ft2", "Pitch moment of inertia I_yy", 0.0),
    Variable("reference_area", "parameter", "ft2", "Wing reference area S", 0.0),
    Variable("mean_chord", "parameter", "ft", "Mean aerodynamic chord c", 0.0),
    Variable("elevator_effectiveness", "parameter", "1/rad", "Elevator moment coefficient slope c_e", 0.0),
    Variable("engine_damping", "parameter", "1", "Engine damping ratio zeta", 0.0),
    Variable("engine_frequency", "parameter", "rad/s", "Engine natural frequency w_n", 0.0),
    Variable("coefficient_set", "parameter", "1", f"Aerodynamic coefficient set ({_SET_NAMES})",
             0, len(COEFFICIENT_SETS) - 1, "Integer"),
    Variable("trim_mach", "parameter", "1", "Mach number of the trim the initial state is taken from", 0.0),
    Variable("trim_altitude", "parameter", "ft", "Altitude of the trim the initial state is taken from", 0.0),
    Variable("dV0", "parameter", "ft/s", "Initial V minus trim V"),
    Variable("dgamma0", "parameter", "rad", "Initial flight-path angle (trim: 0)"),
    Variable("dh0", "parameter", "ft", "Initial altitude minus trim altitude"),
    Variable("dalpha0", "parameter", "rad", "Initial angle of attack minus trim angle of attack"),
    Variable("dq0", "parameter", "rad/s", "Initial pitch rate (trim: 0)"),
    Variable("dbeta0", "parameter", "1", "Initial throttle setting minus trim throttle setting"),
    Variable("dbeta_dot0", "parameter", "1/s", "Initial throttle-setting rate (trim: 0)"),
    Variable("alpha_limit", "parameter", "rad", "Largest |alpha| the model is trusted at; beyond it a step is refused",
             0.0, math.pi / 2),
    Variable("max_substep", "parameter", "s", "Largest internal RK4 step", 0.0),
)

CALCULATED_PARAMETERS = (
    Variable("V_trim", "calculatedParameter", "ft/s", "Trim speed (trim_mach times the speed of sound)", 0.0),
    Variable("alpha_trim", "calculatedParameter", "rad", "Trim angle of attack"),
    Variable("beta_trim", "calculatedParameter", "1", "Trim throttle setting (and throttle command)"),
    Variable("delta_e_trim", "calculatedParameter", "rad", "Trim elevator deflection"),
)

INPUTS = (
    Variable("beta_c", "input", "1", "Throttle command (engine input), held over a step"),
    Variable("delta_e", "input", "rad", "Elevator deflection, held over a step"),
)

# The outputs are functions of the state only: none depends on an input within a step.
OUTPUTS = (
    Variable("V", "output", "ft/s", "True airspeed", 0.0),
    Variable("gamma", "output", "rad", "Flight-path angle", -math.pi, math.pi),
    Variable("h", "output", "ft", "Altitude", 0.0),
    Variable("alpha", "output", "rad", "Angle of attack", -math.pi / 2, math.pi / 2),
    Variable("q", "output", "rad/s", "Pitch rate"),
    Variable("beta", "output", "1", "Throttle setting (engine state)"),
    Variable("beta_dot", "output", "1/s", "Rate of the throttle setting (engine state)"),
    Variable("V_dot", "output", "ft/s2", "First time derivative of V (Lie derivative, input-free)"),
    Variable("V_ddot", "output", "ft/s3", "Second time derivative of V (Lie derivative, input-free)"),
    Variable("h_dot", "output", "ft/s", "First time derivative of h (Lie derivative, input-free)"),
    Variable("h_ddot", "output", "ft/s2", "Second time derivative of h (Lie derivative, input-free)"),
    Variable("h_dddot", "output", "ft/s3", "Third time derivative of h (Lie derivative, input-free)"),
    Variable("Mach", "output", "1", "Mach number", 0.0),
    Variable("qbar", "output", "lbf/ft2", "Dynamic pressure", 0.0),
    Variable("lift", "output", "lbf", "Lift force"),
    Variable("drag", "output", "lbf", "Drag force"),
    Variable("thrust", "output", "lbf", "Thrust force"),
)

VARIABLES = PARAMETERS + CALCULATED_PARAMETERS + INPUTS + OUTPUTS
