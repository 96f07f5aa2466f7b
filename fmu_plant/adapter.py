"""FMI 2.0 co-simulation adapter of the winged-cone plant (pythonfmu).

A thin layer: variables come from :mod:`fmu_plant.variables`, FMI's calling
sequence and transfers from :class:`fmu_plant.fmi.slave.TableSlave`, physics
from :class:`fmu_plant.configuration.PlantConfiguration`. The FMU's pythonfmu
script (written by the build step, :mod:`hypersonic_cosim.builder.package`) imports the class
from here.

A step refused by the core (a non-finite input, a state leaving the model's
validity) returns False, which pythonfmu reports as fmi2Discard, after the
reason is logged; the state stays where it was. Invalid parameters raise at
initialization (fmi2Fatal under pythonfmu) with the reason logged.
"""
import math

from pythonfmu import DefaultExperiment

from .errors import PlantError
from .fmi.slave import TableSlave
from .variables import VARIABLES, configuration_from

_TRIM_VALUES = {"V_trim": lambda p: p.state[0], "alpha_trim": lambda p: p.state[3],
                "beta_trim": lambda p: p.inputs[0], "delta_e_trim": lambda p: p.inputs[1]}


class HypersonicPlant(TableSlave):
    """Winged-cone hypersonic vehicle, longitudinal, Mach 15 / 110,000 ft trim by default."""

    TABLE = VARIABLES
    description = ("Winged-cone generic hypersonic vehicle, longitudinal, with second-order engine "
                   "(Wang & Stengel 2000); outputs V, h and their derivatives up to relative degree - 1")
    # open loop the vehicle holds its trim; 1 ms is the controller's communication step
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.start_time = 0.0  # fmi2SetupExperiment's, the core's time at initialization
        self._point = self._simulation = None
        self.initialize()  # the defaults are valid: outputs hold the trim from the start

    def _configuration(self):
        return configuration_from(self.parameters)

    def parameters_changed(self):
        self._simulation = None  # rebuilt, with the trim, at initialization

    def setup_experiment(self, start_time, stop_time, tolerance):
        super().setup_experiment(start_time, stop_time, tolerance)
        if self._simulation is not None and self._simulation.time != self.start_time:
            self._simulation = None  # rebuilt at initialization, from the new start time

    def initialize(self):
        if self._simulation is not None:
            return
        try:
            self._point, self._simulation = self._configuration().start(self.start_time)
        except PlantError as error:
            self.report(f"invalid parameters: {error}")
            raise
        self._refresh_outputs()

    def refresh(self):
        if self._simulation is None:  # parameters set in initialization mode: outputs of the new trim
            self.initialize()

    def _refresh_outputs(self):
        sim = self._simulation
        outputs = sim.outputs()
        self.outputs[:] = (*sim.state, *outputs, sim.elevator, sim.throttle, *sim.measured(outputs))

    def calculated(self, name):
        if self._simulation is None:
            try:
                self._point, self._simulation = self._configuration().start(self.start_time)
            except PlantError as error:
                self.refuse(f"{name} cannot be computed: invalid parameters: {error}")
                return math.nan
            self._refresh_outputs()
        return _TRIM_VALUES[name](self._point)

    def step(self, current_time, step_size):
        try:
            self._simulation.step(self.inputs, step_size)
        except PlantError as error:
            self.report(f"step at t = {current_time!r} s refused: {error}")
            return False
        self._refresh_outputs()
        return True

    def core_state(self):
        sim = self._simulation
        return None if sim is None else {"state": list(sim.state), "elevator": sim.elevator, "throttle": sim.throttle,
                                         "time": sim.time,
                                         "sensors": None if sim.sensors is None else sim.sensors.get_state()}

    def set_core_state(self, state):
        self._simulation = None
        if state is not None:
            self.initialize()
            sim = self._simulation
            sim.state, sim.elevator, sim.throttle = tuple(state["state"]), state["elevator"], state["throttle"]
            sim.time = state["time"]
            if sim.sensors is not None:
                sim.sensors.set_state(state["sensors"])
            self._refresh_outputs()
