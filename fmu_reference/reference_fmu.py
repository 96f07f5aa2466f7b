"""FMI 2.0 co-simulation adapter of the reference commands (pythonfmu).

Outputs are the commands and their exact derivatives at the FMU's current
time. Time comes from the step count: while the master steps on a fixed grid
(every doStep starts at t0 + n h with the same h, up to the last bits of the
master's own representation of time: libcosim counts integer nanoseconds,
Ecos sums its steps) the time after a step is t0 + (n + 1) h, the same number
our master and the direct loop compute; otherwise it is
currentCommunicationPoint + communicationStepSize.
Loaded by pythonfmu as the top-level module ``reference_fmu``.
"""
import math
import sys

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from fmu_reference.commands import PrefilteredStep, SinusoidCommand
from fmu_reference.variables import OUTPUTS, PARAMETERS

_TYPES = {"Real": Real, "Integer": Integer}
_DEFAULTS = dict(V_0=15_060.285, velocity_step=50.0, velocity_step_time=0.0, prefilter_bandwidth=1.0,
                 prefilter_order=4, h_0=110_000.0, altitude_amplitude=100.0, altitude_frequency=0.1 * math.pi)


def _close(a, b, scale=None):
    """Equal but for how masters represent t0 + n h: integer nanoseconds, or a running sum whose rounding
    grows with n (about 4e-10 s after 60,000 steps of 1 ms); 1e-6 of a step is far below any real offset."""
    return abs(a - b) <= 1e-6 * abs(scale if scale is not None else b)


class ReferenceGenerator(Fmi2Slave):
    """Velocity step through a linear prefilter and altitude sinusoid, each with exact derivatives."""

    author = "hypersonic-cosim"
    description = ("Reference commands with exact derivatives: V_d, a prefiltered step (up to V_d'''), "
                   "and h_d = h_0 + A sin(omega t) (up to h_d'''')")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._parameters = dict(_DEFAULTS)
        self._commands = None
        self._start = 0.0
        self._grid = None          # (h, steps taken) while the master keeps a fixed grid
        self._time = 0.0
        self._outputs = [0.0] * len(OUTPUTS)
        for v in PARAMETERS:
            self.register_variable(_TYPES[v.type](
                v.name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                description=v.description, getter=lambda n=v.name: self._parameters[n],
                setter=lambda value, n=v.name: self._set_parameter(n, value)))
        for i, v in enumerate(OUTPUTS):
            self.register_variable(Real(v.name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                                        description=v.description, getter=lambda i=i: self._outputs[i]))

    def _set_parameter(self, name, value):
        self._parameters[name] = value
        self._commands = None

    def _ensure_built(self):
        if self._commands is not None:
            return
        p = self._parameters
        try:
            if not p["prefilter_bandwidth"] > 0:
                raise ValueError(f"prefilter_bandwidth = {p['prefilter_bandwidth']!r} must be > 0")
            velocity = PrefilteredStep(p["V_0"], p["velocity_step"], p["velocity_step_time"],
                                       p["prefilter_bandwidth"], int(p["prefilter_order"]), order=3)
            altitude = SinusoidCommand(p["h_0"], p["altitude_amplitude"], p["altitude_frequency"], order=4)
        except ValueError as error:
            message = f"invalid parameters: {error}"
            self.log(message, Fmi2Status.error)
            print(f"{self.instance_name}: {message}", file=sys.stderr)
            raise
        self._commands = (velocity, altitude)
        self._refresh()

    def _refresh(self):
        velocity, altitude = self._commands
        self._outputs[:] = (*velocity.derivatives(self._time), *altitude.derivatives(self._time))

    def setup_experiment(self, start_time, stop_time, tolerance):
        self._start = self._time = start_time

    def enter_initialization_mode(self):
        self._ensure_built()

    def exit_initialization_mode(self):
        self._ensure_built()

    def get_real(self, vrs):
        self._ensure_built()
        return super().get_real(vrs)

    def do_step(self, current_time, step_size):
        h, steps = self._grid if self._grid is not None else (step_size, 0)
        on_grid = (_close(step_size, h) and _close(current_time, self._start + steps * h, h)
                   and (self._grid is not None or steps == 0))
        if on_grid:
            self._grid = (h, steps + 1)
            self._time = self._start + (steps + 1) * h
        else:
            self._grid = None  # off the fixed grid: from now on the master's own times
            self._time = current_time + step_size
        self._refresh()
        return True

    def _get_fmu_state(self):
        return {"parameters": dict(self._parameters), "time": self._time, "start": self._start,
                "grid": None if self._grid is None else list(self._grid)}

    def _set_fmu_state(self, state):
        self._parameters = dict(state["parameters"])
        self._start, self._time = state["start"], state["time"]
        self._grid = None if state["grid"] is None else tuple(state["grid"])
        self._commands = None
        self._ensure_built()  # outputs at the restored time, ready for the next get or doStep
