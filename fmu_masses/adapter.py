"""FMI 2.0 co-simulation adapter of the coupled masses (pythonfmu): a thin layer over fmu_masses.model.

A step the model refuses returns False (fmi2Discard) after its reason is
logged; invalid parameters raise at initialization with the reason logged.
"""
from pythonfmu import DefaultExperiment

from .fmi.slave import TableSlave
from .fmi.table import build_record, core_arguments
from .model import InvalidMassesParameter, MassesParameters, MassesSimulation, StepRefused
from .variables import VARIABLES


class CoupledMasses(TableSlave):
    """Two masses with cubic coupling springs, forces (u1, u2) in, positions and velocities out."""

    TABLE = VARIABLES
    description = ("Two masses with cubic coupling springs, M q'' = u - K q - k3 (q1 - q2)^3 [1, -1] - C q' - "
                   "g sin(q): a MIMO plant of relative degrees (2, 2) with B = M^-1")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._simulation = None
        self.initialize()

    def parameters_changed(self):
        self._simulation = None

    def initialize(self):
        if self._simulation is not None:
            return
        try:
            self._simulation = MassesSimulation(build_record(MassesParameters(),
                                                             core_arguments(self.TABLE, self.parameters)))
        except InvalidMassesParameter as error:
            self.report(f"invalid parameters: {error}")
            raise
        self.outputs[:] = self._simulation.state

    def refresh(self):
        if self._simulation is None:
            self.initialize()

    def step(self, current_time, step_size):
        try:
            self._simulation.step(self.inputs, step_size)
        except StepRefused as error:
            self.report(f"step at t = {current_time!r} s refused: {error}")
            return False
        self.outputs[:] = self._simulation.state
        return True

    def core_state(self):
        return None if self._simulation is None else list(self._simulation.state)

    def set_core_state(self, state):
        self._simulation = None
        if state is not None:
            self.initialize()
            self._simulation.state = tuple(state)
            self.outputs[:] = self._simulation.state
