"""The lag's FMU (pythonfmu): a thin layer over model.Lag."""
from pythonfmu import DefaultExperiment

from .fmi.slave import TableSlave
from .fmi.table import build_record, core_arguments
from .model import Lag, LagParameters, ToyError
from .variables import VARIABLES


class ToyLag(TableSlave):
    """A first-order lag."""

    TABLE = VARIABLES
    description = "A first-order lag y' = (u - y) / tau"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=1e-2)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._lag = None
        self.initialize()

    def parameters_changed(self):
        self._lag = None

    def initialize(self):
        if self._lag is None:
            self._lag = Lag(build_record(LagParameters(), core_arguments(self.TABLE, self.parameters)))
            self.outputs[:] = [self._lag.y]

    def refresh(self):
        self.initialize()

    def step(self, current_time, step_size):
        try:
            self._lag.step(self.inputs[0], step_size)
        except ToyError as error:
            self.report(f"step at t = {current_time!r} s refused: {error}")
            return False
        self.outputs[:] = [self._lag.y]
        return True

    def core_state(self):
        return None if self._lag is None else self._lag.y

    def set_core_state(self, state):
        self._lag = None
        if state is not None:
            self.initialize()
            self._lag.y = state
            self.outputs[:] = [state]
