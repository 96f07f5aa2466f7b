"""The lag FMU's variable table."""
from .fmi.table import Variable, core_defaults
from .model import LagParameters

_DEFAULTS = core_defaults(LagParameters())

VARIABLES = (
    Variable("tau", "parameter", "s", "Time constant (> 0)", _DEFAULTS[("tau", None)], 0.0, core=("tau", None)),
    Variable("y0", "parameter", "1", "Initial output", _DEFAULTS[("y0", None)], core=("y0", None)),
    Variable("u", "input", "1", "Command, held over a step", 0.0),
    Variable("y", "output", "1", "The lagged command"),
)
