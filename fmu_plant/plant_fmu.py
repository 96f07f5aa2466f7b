"""FMI 2.0 co-simulation adapter of the winged-cone plant (pythonfmu).

A thin layer: variables come from :mod:`fmu_plant.variables`, physics from
:class:`fmu_plant.simulation.PlantSimulation`. Loaded by pythonfmu as the
top-level module ``plant_fmu`` (unique among the project's FMUs, which share
``sys.modules`` when they run in one interpreter), hence absolute imports.

Status mapping (pythonfmu): a step refused by the core returns False, which the
FMU reports as fmi2Discard after logging the reason at error level; invalid
parameters raise at initialization, which pythonfmu reports as fmi2Fatal with
the reason in the log (pythonfmu cannot return fmi2Error from Python).
pythonfmu forwards log messages to the host only while debug logging is on,
so every reason is also written to standard error, where a user sees it
whatever the host's logging settings.
"""
import sys
from dataclasses import fields

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from fmu_plant.aerodynamics import COEFFICIENT_SETS
from fmu_plant.errors import PlantError
from fmu_plant.simulation import DEFAULT_ALPHA_LIMIT, DEFAULT_MAX_SUBSTEP, PlantSimulation
from fmu_plant.trim import trim
from fmu_plant.variables import CALCULATED_PARAMETERS, INPUTS, OUTPUTS, PARAMETERS
from fmu_plant.vehicle import VehicleParameters

_SET_NAMES = tuple(COEFFICIENT_SETS)
_VEHICLE_FIELDS = tuple(f.name for f in fields(VehicleParameters) if f.name != "coefficient_set")
_OFFSETS = ("dV0", "dgamma0", "dh0", "dalpha0", "dq0", "dbeta0", "dbeta_dot0")
_TYPES = {"Real": Real, "Integer": Integer}


def _default_parameters():
    vehicle = VehicleParameters()
    values = {name: getattr(vehicle, name) for name in _VEHICLE_FIELDS}
    values.update(coefficient_set=_SET_NAMES.index(vehicle.coefficient_set), trim_mach=15.0,
                  trim_altitude=110_000.0, alpha_limit=DEFAULT_ALPHA_LIMIT, max_substep=DEFAULT_MAX_SUBSTEP)
    values.update(dict.fromkeys(_OFFSETS, 0.0))
    return values


class HypersonicPlant(Fmi2Slave):
    """Winged-cone hypersonic vehicle, longitudinal, Mach 15 / 110,000 ft trim by default."""

    author = "hypersonic-cosim"
    description = ("Winged-cone generic hypersonic vehicle, longitudinal, with second-order engine "
                   "(Wang & Stengel 2000); outputs V, h and their derivatives up to relative degree - 1")
    # open loop the vehicle holds its trim; 1 ms is the controller's communication step
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._parameters = _default_parameters()
        self._simulation = None
        self._trim = None
        self._build()  # defaults are valid: inputs start at the computed trim
        self._inputs = list(self._trim.inputs)
        self._outputs = [0.0] * len(OUTPUTS)
        self._refresh_outputs()
        trim_values = {"V_trim": lambda: self._trim.state[0], "alpha_trim": lambda: self._trim.state[3],
                       "beta_trim": lambda: self._trim.inputs[0], "delta_e_trim": lambda: self._trim.inputs[1]}
        for v in PARAMETERS:
            self._register(v, Fmi2Causality.parameter, lambda n=v.name: self._parameters[n],
                           lambda value, n=v.name: self._set_parameter(n, value), Fmi2Variability.fixed)
        for v in CALCULATED_PARAMETERS:
            self._register(v, Fmi2Causality.calculatedParameter, trim_values[v.name], None, Fmi2Variability.fixed)
        for i, v in enumerate(INPUTS):
            self._register(v, Fmi2Causality.input, lambda i=i: self._inputs[i],
                           lambda value, i=i: self._inputs.__setitem__(i, value))
        for i, v in enumerate(OUTPUTS):
            self._register(v, Fmi2Causality.output, lambda i=i: self._outputs[i], None)

    def _register(self, variable, causality, getter, setter, variability=Fmi2Variability.continuous):
        kind = _TYPES[variable.type]
        if kind is Integer:
            variability = Fmi2Variability.fixed
        self.register_variable(kind(variable.name, causality=causality, variability=variability,
                                    description=variable.description, getter=getter, setter=setter))

    def _set_parameter(self, name, value):
        self._parameters[name] = value
        self._simulation = None  # rebuilt, with the trim, when next needed

    def _build(self):
        """Trim and initial state from the parameters; raises PlantError naming what is wrong."""
        values = self._parameters
        index = values["coefficient_set"]
        if index not in range(len(_SET_NAMES)):
            raise PlantError(f"coefficient_set = {index!r} is not one of 0..{len(_SET_NAMES) - 1}")
        vehicle = VehicleParameters(**{n: values[n] for n in _VEHICLE_FIELDS}, coefficient_set=_SET_NAMES[index])
        self._trim = trim(vehicle.check(), values["trim_mach"], values["trim_altitude"])
        start = [x + values[d] for x, d in zip(self._trim.state, _OFFSETS)]
        self._simulation = PlantSimulation(vehicle, start, values["alpha_limit"], values["max_substep"])

    def _ensure_built(self):
        if self._simulation is None:
            try:
                self._build()
            except PlantError as error:
                self._report(f"invalid parameters: {error}")
                raise
            self._refresh_outputs()

    def _refresh_outputs(self):
        sim = self._simulation
        self._outputs[:] = (*sim.state, *sim.output_derivatives(), *sim.flight_condition())

    def _report(self, message):
        self.log(message, Fmi2Status.error)
        print(f"{self.instance_name}: {message}", file=sys.stderr)

    def enter_initialization_mode(self):
        self._ensure_built()

    def exit_initialization_mode(self):
        self._ensure_built()

    def get_real(self, vrs):
        # outputs and calculated parameters must reflect parameters set in initialization mode
        self._ensure_built()
        return super().get_real(vrs)

    def do_step(self, current_time, step_size):
        try:
            self._simulation.step(self._inputs, step_size)
        except PlantError as error:
            self._report(f"step at t = {current_time!r} s refused: {error}")
            return False
        self._refresh_outputs()
        return True

    def _get_fmu_state(self):
        # the whole internal state, as fresh JSON-ready objects (the caller keeps the reference)
        sim = self._simulation
        return {"parameters": dict(self._parameters), "inputs": list(self._inputs),
                "state": None if sim is None else list(sim.state)}

    def _set_fmu_state(self, state):
        self._parameters = dict(state["parameters"])
        self._inputs = list(state["inputs"])
        self._simulation = None
        if state["state"] is not None:
            self._build()
            self._simulation.state = tuple(state["state"])
            self._refresh_outputs()
