"""FMI 2.0 co-simulation adapter of the reference commands (pythonfmu).

Outputs are the commands and their exact derivatives at the FMU's current
time. Time comes from the step count: while the master steps on a fixed grid
(every doStep starts at t0 + n h with the same h, up to the last bits of the
master's own representation of time: libcosim counts integer nanoseconds,
Ecos sums its steps) the time after a step is t0 + (n + 1) h, the same number
our master and the direct loop compute; otherwise it is
currentCommunicationPoint + communicationStepSize.
The FMU's pythonfmu script (written by the build step,
:mod:`hypersonic_cosim.builder.package`) imports the class from here; an
exported reference's script (:mod:`hypersonic_cosim.builder.reference_export`)
makes its class with :func:`described_reference`.
"""
from pythonfmu import DefaultExperiment

from .commands import ReferenceParameters
from .fmi.slave import TableSlave
from .fmi.table import Variable, build_record, core_arguments
from .signals import Channel, FilteredInput, Sine
from .variables import VARIABLES

# An exported reference's script takes the names its embedded channels and table are written with from here: FMUs
# of this package in one process share its modules (sys.modules), and an FMU whose package another FMU imported
# first, from a folder removed since, can import nothing more of it; whatever loads the adapter loads these too.
__all__ = ["ReferenceGenerator", "DescribedReference", "described_reference", "Channel", "FilteredInput", "Sine",
           "Variable"]


def _close(a, b, scale=None):
    """Equal but for how masters represent t0 + n h: integer nanoseconds, or a running sum whose rounding
    grows with n (about 4e-10 s after 60,000 steps of 1 ms); 1e-6 of a step is far below any real offset."""
    return abs(a - b) <= 1e-6 * abs(scale if scale is not None else b)


class ReferenceGenerator(TableSlave):
    """Velocity step through a linear prefilter and altitude sinusoid, each with exact derivatives."""

    TABLE = VARIABLES
    description = ("Reference commands with exact derivatives: V_d, a prefiltered step (up to V_d'''), "
                   "and h_d = h_0 + A sin(omega t) (up to h_d'''')")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.start_time = self._time = 0.0
        self._grid = None          # (h, steps taken) while the master keeps a fixed grid
        self._commands = None
        self.initialize()

    def parameters_changed(self):
        self._commands = None

    def _build(self):
        if self._commands is None:
            try:
                parameters = build_record(ReferenceParameters(), core_arguments(self.TABLE, self.parameters))
                self._commands = parameters.commands()
            except ValueError as error:
                self.report(f"invalid parameters: {error}")
                raise

    def initialize(self):
        self._build()
        self._time, self._grid = self.start_time, None
        self._refresh_outputs()

    def refresh(self):
        if self._commands is None:  # parameters set in initialization mode
            self._build()
            self._refresh_outputs()

    def _refresh_outputs(self):
        velocity, altitude = self._commands
        self.outputs[:] = (*velocity.derivatives(self._time), *altitude.derivatives(self._time))

    def step(self, current_time, step_size):
        h, steps = self._grid if self._grid is not None else (step_size, 0)
        on_grid = (_close(step_size, h) and _close(current_time, self.start_time + steps * h, h)
                   and (self._grid is not None or steps == 0))
        if on_grid:
            self._grid = (h, steps + 1)
            self._time = self.start_time + (steps + 1) * h
        else:
            self._grid = None  # off the fixed grid: from now on the master's own times
            self._time = current_time + step_size
        self._refresh_outputs()
        return True

    def core_state(self):
        return {"time": self._time, "start": self.start_time, "grid": None if self._grid is None else list(self._grid)}

    def set_core_state(self, state):
        self._commands = None
        self._build()
        self.start_time, self._time = state["start"], state["time"]
        self._grid = None if state["grid"] is None else tuple(state["grid"])
        self._refresh_outputs()


class DescribedReference(ReferenceGenerator):
    """A reference of a description (``hypersonic-cosim export-reference``): its channels (fmu_reference.signals)
    instead of the two commands, every number fixed at export (no parameters); the generator's time keeping."""

    CHANNELS = ()

    def _build(self):
        self._commands = self.CHANNELS

    def _refresh_outputs(self):
        self.outputs[:] = [value for channel in self._commands for value in channel.values(self._time)]


def described_reference(model_name, description, table, channels):
    """The pythonfmu class ``model_name`` of the reference whose outputs are ``table``'s rows, channel after channel
    with its derivatives, and their values ``channels`` (fmu_reference.signals.Channel)."""
    return type(model_name, (DescribedReference,), {"TABLE": table, "CHANNELS": channels,
                                                    "description": description, "__module__": __name__})
