"""FMI 2.0 co-simulation adapter of the adaptive sliding controller (pythonfmu).

A thin layer: variables come from :mod:`fmu_controller.variables`, the
algorithm from :class:`fmu_controller.controller.AdaptiveSlidingController`.
Loaded by pythonfmu as the top-level module ``controller_fmu`` (unique among
the project's FMUs), hence absolute imports.

Timing: the outputs are computed from the inputs whenever those change (the
commands depend on the inputs within a step, and the model structure says
so), so after initialization they already hold u(t0). ``doStep`` integrates the
adaptive weights over the step with the inputs held. A NaN or infinite input
keeps the last valid outputs, is logged, and makes the next ``doStep`` return
fmi2Discard; invalid design constants fail initialization (fmi2Fatal under
pythonfmu) with the reason logged. Reasons also go to standard error, since
pythonfmu passes log messages to the host only while debug logging is on.
"""
import sys
from dataclasses import fields

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from fmu_controller.controller import AdaptiveSlidingController as ControllerCore
from fmu_controller.errors import ControllerError
from fmu_controller.parameters import ControllerParameters
from fmu_controller.variables import (INPUTS, MEASURED_H, MEASURED_V, NETWORK_INPUTS, OUTPUTS, PARAMETERS,
                                      REFERENCE_H, REFERENCE_V)

_TYPES = {"Real": Real, "Integer": Integer}
_INPUT_INDEX = {v.name: i for i, v in enumerate(INPUTS)}
# positions in the input list of each group the core takes, resolved once rather than per evaluation
_GROUPS = tuple(tuple(_INPUT_INDEX[n] for n in names)
                for names in (MEASURED_V, MEASURED_H, REFERENCE_V, REFERENCE_H, NETWORK_INPUTS))
_OUTPUT_NAMES = tuple(v.name for v in OUTPUTS)
_VECTORS = ("f_nodes", "mu_nodes", "net_centre", "net_scale")
_VECTOR_FIELDS = {"f_nodes": "f_nodes", "mu_nodes": "mu_nodes", "net_centre": "network_centre",
                  "net_scale": "network_scale"}
_PAIRS = {"bandwidths": ("lambda_V", "lambda_h"), "k_f": ("k_f_V", "k_f_h")}
# input start values: a level cruise at the network's centre, reference equal to the measurement
_START = {"V_d": "V", "h_d": "h"}


def _default_parameters():
    defaults = ControllerParameters()
    values = {}
    for field_name, names in _PAIRS.items():
        values.update(zip(names, getattr(defaults, field_name)))
    for prefix in _VECTORS:
        values.update({f"{prefix}[{k + 1}]": x for k, x in enumerate(getattr(defaults, _VECTOR_FIELDS[prefix]))})
    plain = {f.name for f in fields(ControllerParameters)} - set(_PAIRS) - set(_VECTOR_FIELDS.values())
    values.update({name: getattr(defaults, name) for name in plain if name != "relative_degrees"})
    return values


def _core_parameters(values):
    """ControllerParameters for the winged-cone loop (relative degrees 3 and 4) from FMU parameter values."""
    dimension = len(NETWORK_INPUTS)
    arguments = {field_name: tuple(values[n] for n in names) for field_name, names in _PAIRS.items()}
    for prefix in _VECTORS:
        arguments[_VECTOR_FIELDS[prefix]] = tuple(values[f"{prefix}[{k + 1}]"] for k in range(dimension))
    flat = {v.name for v in PARAMETERS} - {n for names in _PAIRS.values() for n in names}
    arguments.update({name: values[name] for name in flat if "[" not in name})
    return ControllerParameters(relative_degrees=(3, 4), **arguments)


class AdaptiveSlidingController(Fmi2Slave):
    """Robust adaptive sliding controller (Xu & Mirmirani 2001) for the (V, h) winged-cone loop."""

    author = "hypersonic-cosim"
    description = ("Robust adaptive sliding controller of Xu & Mirmirani (AIAA 2001-4168): commands "
                   "(beta_c, delta_e) so that (V, h) track (V_d, h_d), plant treated as unknown")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._parameters = _default_parameters()
        centre = dict(zip(NETWORK_INPUTS, ControllerParameters().network_centre))
        self._inputs = [centre.get(_START.get(v.name, v.name), 0.0) for v in INPUTS]
        self._outputs = [0.0] * len(OUTPUTS)
        self._core = None
        self._signals = None        # the evaluation at the current inputs, or None when they changed
        self._input_error = None    # why the current inputs cannot be evaluated
        for v in PARAMETERS:
            self._register(v, Fmi2Causality.parameter, lambda n=v.name: self._parameters[n],
                           lambda value, n=v.name: self._set_parameter(n, value))
        for i, v in enumerate(INPUTS):
            self._register(v, Fmi2Causality.input, lambda i=i: self._inputs[i],
                           lambda value, i=i: self._set_input(i, value))
        for i, v in enumerate(OUTPUTS):
            self._register(v, Fmi2Causality.output, lambda i=i: self._outputs[i], None)

    def _register(self, variable, causality, getter, setter):
        kind = _TYPES[variable.type]
        if causality == Fmi2Causality.parameter:
            variability = Fmi2Variability.fixed
        elif variable.name == "sgn_h":
            variability = Fmi2Variability.discrete
        else:
            variability = Fmi2Variability.continuous
        self.register_variable(kind(variable.name, causality=causality, variability=variability,
                                    description=variable.description, getter=getter, setter=setter))

    def _set_parameter(self, name, value):
        self._parameters[name] = value
        self._core = None

    def _set_input(self, index, value):
        self._inputs[index] = value
        self._signals = None

    def _report(self, message):
        self.log(message, Fmi2Status.error)
        print(f"{self.instance_name}: {message}", file=sys.stderr)

    def _ensure_built(self):
        if self._core is None:
            try:
                self._core = ControllerCore(_core_parameters(self._parameters))
            except ControllerError as error:
                self._report(f"invalid parameters: {error}")
                raise
            self._signals = None

    def _grouped_inputs(self):
        values = self._inputs
        y_V, y_h, yd_V, yd_h, network = ([values[i] for i in group] for group in _GROUPS)
        return [y_V, y_h], [yd_V, yd_h], network

    def _evaluate(self):
        """Outputs from the current inputs; on invalid inputs keep the last valid outputs and remember why."""
        self._ensure_built()
        if self._signals is not None:
            return
        try:
            s = self._core.evaluate(*self._grouped_inputs())
        except ControllerError as error:
            if self._input_error != str(error):
                self._report(str(error))
            self._input_error = str(error)
            return
        self._input_error = None
        self._signals = s
        self._outputs[:] = (*s.u, s.errors[0][0], s.errors[1][0], *s.S, s.S_norm, *s.v, *s.f_a, s.mu_a, s.mu_c,
                            float(s.sign), s.rho, s.u_bar)

    def enter_initialization_mode(self):
        self._ensure_built()

    def exit_initialization_mode(self):
        self._evaluate()

    def get_real(self, vrs):
        self._evaluate()
        return super().get_real(vrs)

    def do_step(self, current_time, step_size):
        self._evaluate()
        if self._input_error is not None:
            self._report(f"step at t = {current_time!r} s refused: {self._input_error}")
            return False
        self._core.advance(self._signals, step_size)
        self._signals = None  # the new weights change the outputs at the same inputs
        return True

    def _get_fmu_state(self):
        # the whole internal state as fresh JSON-ready objects: weights, hysteresis memory, inputs, parameters
        return {"parameters": dict(self._parameters), "inputs": list(self._inputs),
                "core": None if self._core is None else self._core.get_state()}

    def _set_fmu_state(self, state):
        self._parameters = dict(state["parameters"])
        self._inputs = list(state["inputs"])
        self._core = None
        self._input_error = None
        if state["core"] is not None:
            self._ensure_built()
            self._core.set_state(state["core"])
