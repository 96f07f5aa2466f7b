"""FMI 2.0 co-simulation adapter of the adaptive sliding controller (pythonfmu), for any description.

:func:`controller_slave` makes the pythonfmu class of a controller FMU from a
:class:`~fmu_controller.description.ControllerDescription`: its variables are
:func:`~fmu_controller.variables.controller_table` of the description, FMI's
calling sequence and transfers come from :class:`fmu_controller.fmi.slave.TableSlave`,
the algorithm from :class:`fmu_controller.controller.AdaptiveSlidingController`.
The FMU's pythonfmu script (written by the exporter, ``hypersonic_cosim.builder.export``)
is two lines: load the description shipped beside it, make the class.

Timing: the outputs are computed from the inputs whenever those change (the
commands depend on the inputs within a step, and the model structure says
so), so after initialization they already hold u(t0). ``doStep`` commits the
command of the inputs it holds and integrates the adaptive weights over the
step with those inputs held; the outputs then stay that command (a sampled
controller's hold) until an input is set. So whatever the host's order, the
plant receives the one sequence of committed commands the rate limit counts
from: a Gauss-Seidel host the command of the new inputs, a Jacobi host, which
reads the outputs before it sets the inputs, the command of the step before
(docs/derivation.md, section 10). A NaN or infinite input
keeps the last valid outputs, is logged, and makes the next ``doStep`` return
fmi2Discard; invalid design constants fail initialization (fmi2Fatal under
pythonfmu) with the reason logged.
"""
from operator import itemgetter

from pythonfmu import DefaultExperiment

from .controller import AdaptiveSlidingController
from .errors import ControllerError
from .fmi.slave import TableSlave
from .fmi.table import build_record, core_arguments, rows
from .variables import controller_table


def _picker(positions):
    """A function of the input list returning the entries at ``positions`` (a slice where they are contiguous)."""
    positions = tuple(positions)
    start, stop = positions[0], positions[0] + len(positions)
    if positions == tuple(range(start, stop)):
        return lambda values: values[start:stop]
    return lambda values, get=itemgetter(*positions): get(values) if len(positions) > 1 else (get(values),)


def _beyond_max_step(what, step, parameters):
    widened = parameters.Phi * (step / parameters.max_step)  # as the core's _fit_boundary_layer widens it
    return (f"{what} = {step!r} s exceeds max_step = {parameters.max_step!r} s, the largest step the design's "
            f"Phi = {parameters.Phi!r} holds for: the boundary layer is widened to Phi = {widened!r} (Phi times the "
            f"step over max_step, which keeps it stable), the steady tracking errors with it; for the design's "
            f"accuracy at this step set Phi and max_step (docs: the controller, 'The controller where it is dropped')")


class ControllerSlave(TableSlave):
    """The controller FMU over the core; ``LAYOUT`` and ``PARAMETERS`` are set per description."""

    LAYOUT = None
    PARAMETERS = None    #: the description's ControllerParameters: the record the FMU parameters replace
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=60.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        position = {v.name: i for i, v in enumerate(rows(self.TABLE, "input"))}
        layout = self.LAYOUT
        self._groups = (tuple(_picker(position[n] for n in names) for names in layout.measured),
                        tuple(_picker(position[n] for n in names) for names in layout.references),
                        _picker(position[n] for n in layout.network))
        self._positions = tuple(position.get(name) for name in layout.positions)  # None: no position input
        self._core = None
        self._started = False       # whether the networks' operating point is taken (start_at)
        self._terms = None          # what the current inputs determine (surfaces, Gaussians), or None
        self._signals = None        # the evaluation at the current inputs and weights, or None
        self._held = False          # the outputs hold the command the last step committed (inputs unchanged)
        self._input_error = None    # why the current inputs cannot be evaluated

    def parameters_changed(self):
        self._core = None

    def inputs_changed(self):
        self._terms = self._signals = None
        self._held = False

    def initialize(self):
        if self._core is not None:
            return
        try:
            parameters = build_record(self.PARAMETERS, core_arguments(self.TABLE, self.parameters))
            self._core = AdaptiveSlidingController(parameters)
        except ControllerError as error:
            self.report(f"invalid parameters: {error}")
            raise
        if parameters.first_step > parameters.max_step * (1 + 1e-9):
            self.warn(_beyond_max_step("first_step", parameters.first_step, parameters))
        self._terms = self._signals = None


    def _grouped_inputs(self):
        values = self.inputs
        measured, references, network = self._groups
        return [pick(values) for pick in measured], [pick(values) for pick in references], network(values)

    def refresh(self):
        """Outputs from the current inputs; on invalid inputs keep the last valid outputs and remember why.

        After a step the outputs hold the committed command until an input is set. A step at unchanged
        inputs (a host that sets none between steps) evaluates them again, surfaces included: they
        depend on the core's state too (the filters' y^, the blend's clock, the protection's last
        excess).
        """
        if self._signals is not None or self._held:
            return
        self.initialize()
        if self._terms is None:
            try:
                if not self._started:
                    # Until the first step the networks' operating point follows the inputs; the first doStep
                    # fixes it at the inputs it holds (the state the loop starts from). Not at initialization:
                    # a host may connect only from its first step on (fmu-manipulation-toolbox's container
                    # leaves every input at 0 until then).
                    positions = tuple(None if i is None else self.inputs[i] for i in self._positions)
                    self._core.start_at(self._grouped_inputs()[2], positions)
                self._terms = self._core.input_terms(*self._grouped_inputs())
            except ControllerError as error:
                if self._input_error != str(error):
                    self.report(str(error))
                self._input_error = str(error)
                return
        self._input_error = None
        self._signals = s = self._core.law(self._terms)
        self.outputs[:] = (*s.u, *[e[0] for e in s.errors], *s.S, s.S_norm, *s.v, *s.f_a, s.mu_a, s.mu_c,
                           float(s.sign), s.rho, s.u_bar, float(s.limited))

    def step(self, current_time, step_size):
        self._held = False
        self.refresh()
        if self._input_error is not None:
            self.report(f"step at t = {current_time!r} s refused: {self._input_error}")
            return False
        if not self._started and step_size > self._core.params.max_step * (1 + 1e-9):
            self.warn(_beyond_max_step("the host's communication step", step_size, self._core.params))
        self._core.advance(self._signals, step_size)
        self._started = True  # the operating point of the first step stays
        self._terms = self._signals = None  # the new state changes the terms and the law at the same inputs ...
        self._held = True     # ... but the outputs hold the committed command until the inputs change
        return True

    def core_state(self):
        # weights, hysteresis memory, the networks' centre and the held outputs as fresh JSON-ready objects
        if self._core is None:
            return None
        return {"core": self._core.get_state(), "started": self._started,
                "held": list(self.outputs) if self._held else None}

    def set_core_state(self, state):
        self._core = None
        self._terms = self._signals = None
        self._input_error = None
        self._started = self._held = False
        if state is not None:
            self.initialize()
            self._core.set_state(state["core"])
            self._started = state["started"]
            if state["held"] is not None:
                self.outputs[:] = state["held"]
                self._held = True


def controller_slave(description):
    """The pythonfmu class of the controller FMU for ``description``, named by its ``model_name``."""
    layout = controller_table(description)
    attributes = {"TABLE": layout.table, "LAYOUT": layout, "PARAMETERS": description.parameters(),
                  "description": description.description, "__module__": __name__}
    return type(description.model_name, (ControllerSlave,), attributes)
