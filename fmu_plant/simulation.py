"""The plant's state and how it advances over one communication step.

:class:`PlantSimulation` is what one FMU instance wraps, and what a direct
(FMI-free) loop or a test drives: no global state, picklable, cheap to copy.
Inputs are held constant over a step (zero-order hold), which is how FMI 2.0
co-simulation inputs behave when the FMU cannot interpolate them.
"""
import math

from .actuators import Actuators, applied_throttle, moved_elevator
from .derivatives import outputs
from .dynamics import STATE_NAMES, rates
from .errors import EnvelopeError, InvalidInputError, InvalidParameterError
from .fault import ElevatorFault
from .sensors import Sensors, SensorSuite, true_signals
from .vehicle import VehicleParameters

#: Default largest |alpha| [rad] the model is trusted at: the seed's workspace, 10 deg.
DEFAULT_ALPHA_LIMIT = math.radians(10.0)
#: Default largest internal RK4 step [s]: well below the engine's 1/w_n = 0.2 s and
#: the short-period's 1/0.83 s (error against a 1e-10 solve: see tests).
DEFAULT_MAX_SUBSTEP = 1e-3
#: most substeps one communication step may take: a longer step is refused, not run for hours
MAX_SUBSTEPS = 10**9


def _stage(x, k, c):
    """x + c k for the seven states, written out (a loop over seven floats costs more than the arithmetic)."""
    return (x[0] + c * k[0], x[1] + c * k[1], x[2] + c * k[2], x[3] + c * k[3], x[4] + c * k[4], x[5] + c * k[5],
            x[6] + c * k[6])


def rk4_step(x, u, p, dt):
    """One classical Runge-Kutta step of length ``dt`` [s] with the input held."""
    half = 0.5 * dt
    k1 = rates(x, u, p)
    k2 = rates(_stage(x, k1, half), u, p)
    k3 = rates(_stage(x, k2, half), u, p)
    k4 = rates(_stage(x, k3, dt), u, p)
    sixth = dt / 6.0
    return tuple([xi + sixth * (a + 2.0 * (b + c) + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)])


class PlantSimulation:
    """State of the winged-cone plant and its envelope checks.

    Parameters
    ----------
    params : VehicleParameters
    initial_state : sequence of 7 floats
        (V ft/s, gamma rad, h ft, alpha rad, q rad/s, beta -, beta_dot 1/s).
    alpha_limit : float
        Largest |alpha| [rad] before a step is refused as out of the model's validity.
    max_substep : float
        Largest internal integration step [s]; a communication step is cut into
        equal substeps no longer than this.
    actuators : Actuators
        Elevator and throttle limits (:mod:`fmu_plant.actuators`).
    elevator : float or None
        The elevator's deflection at the start [rad] (the trim's); None: wherever the first command puts it.
    sensors : Sensors
        The sensor suite's parameters (:mod:`fmu_plant.sensors`).
    fault : ElevatorFault
        The elevator fault (:mod:`fmu_plant.fault`); None: none.
    time : float
        The simulation's time at the start [s] (the FMU's start time); each step advances it by its size.
    """

    def __init__(self, params: VehicleParameters, initial_state, alpha_limit=DEFAULT_ALPHA_LIMIT,
                 max_substep=DEFAULT_MAX_SUBSTEP, actuators=None, elevator=None, sensors=None, fault=None,
                 time=0.0):
        params.check()
        sensors = (sensors or Sensors()).check()
        self.actuators = actuators = (actuators or Actuators()).check()
        if elevator is not None and not abs(elevator) <= actuators.elevator_limit:
            raise InvalidParameterError(f"initial elevator deflection {elevator!r} rad is beyond elevator_limit = "
                                        f"{actuators.elevator_limit!r} rad")
        self.elevator = elevator            #: the applied deflection [rad] (None before a command, if not given)
        #: the applied throttle command [-] (at the start: what holds the initial engine setting)
        self.throttle = applied_throttle(float(initial_state[5]), actuators)
        for name, value in (("alpha_limit", alpha_limit), ("max_substep", max_substep)):
            if not (math.isfinite(value) and value > 0):
                raise InvalidParameterError(f"{name} = {value!r} must be finite and > 0")
        self.fault = (fault or ElevatorFault()).check()
        if not math.isfinite(time):
            raise InvalidParameterError(f"start time = {time!r} s is not finite")
        self.time = float(time)  #: [s]: the start time plus the steps taken (a running sum, as a master's clock)
        self.params = params
        #: the vehicle from the fault's time on; a factor of 1 is no fault, never cuts a step (inf), and so
        #: leaves every run as it was without the fault
        self.faulty_params = self.fault.faulty(params)
        self.fault_time = self.fault.time if self.fault.factor != 1.0 else math.inf
        self.alpha_limit = alpha_limit
        self.max_substep = max_substep
        state = tuple(float(v) for v in initial_state)
        if len(state) != len(STATE_NAMES):
            raise InvalidParameterError(f"initial state has {len(state)} entries, expected {len(STATE_NAMES)}")
        try:
            self._check_envelope(state)
        except EnvelopeError as error:
            raise InvalidParameterError(f"initial state: {error}") from None
        self.state = state
        #: the sensor suite's state; None while every channel reads its true signal (nothing to keep)
        self.sensors = SensorSuite(sensors, time, self._true_signals()) if sensors.active() else None

    def _true_signals(self):
        return true_signals(self.state, self.outputs())

    def _check_envelope(self, x):
        """Raise :class:`EnvelopeError` naming the first state out of the model's validity."""
        if not math.isfinite(sum(x)):  # one test for the usual case, then the culprit
            for name, value in zip(STATE_NAMES, x):
                if not math.isfinite(value):
                    raise EnvelopeError(f"state {name} = {value!r} is not finite")
        V, _, h, alpha = x[:4]
        if V <= 0.0:
            raise EnvelopeError(f"V = {V!r} ft/s must be > 0")
        if h < 0.0:
            raise EnvelopeError(f"h = {h!r} ft is below ground (h >= 0)")
        if abs(alpha) > self.alpha_limit:
            raise EnvelopeError(f"alpha = {alpha!r} rad is beyond the limit |alpha| <= {self.alpha_limit!r} rad")

    def step(self, inputs, dt):
        """Advance by ``dt`` [s] with ``inputs`` = (beta_c, delta_e) held.

        On an invalid input or a state leaving the envelope the step is refused
        and the state stays where it was (the caller loses nothing).
        """
        for name, value in zip(("beta_c", "delta_e"), inputs):
            if not math.isfinite(value):
                raise InvalidInputError(f"input {name} = {value!r} is not finite")
        if not (math.isfinite(dt) and dt > 0):
            raise InvalidInputError(f"step size = {dt!r} s must be finite and > 0")
        throttle = applied_throttle(float(inputs[0]), self.actuators)  # plain floats: numpy scalars are slow here
        command = float(inputs[1])
        if dt > MAX_SUBSTEPS * self.max_substep:
            raise InvalidInputError(f"step size = {dt!r} s needs more than {MAX_SUBSTEPS:.0e} substeps of max_substep "
                                    f"= {self.max_substep!r} s")
        start, end, fault_time = self.time, self.time + dt, self.fault_time
        # a fault starting within the step is a substep boundary: before it the nominal vehicle, from it on the
        # faulty one, so the fault acts from its time whatever the communication points (a part only as long as
        # the time's rounding, 1e-18 s, where a step ends about at the fault, is one RK4 substep: harmless)
        if start < fault_time < end:
            parts = ((fault_time - start, self.params), (end - fault_time, self.faulty_params))
        else:
            parts = ((dt, self.params if start < fault_time else self.faulty_params),)
        x, elevator = self.state, self.elevator
        if elevator is None:
            elevator = min(max(command, -self.actuators.elevator_limit), self.actuators.elevator_limit)
        for length, params in parts:
            # equal substeps no longer than max_substep; the 1e-9: length = n max_substep is n, not n + 1
            substeps = max(1, math.ceil(length / self.max_substep - 1e-9))
            h = length / substeps
            for _ in range(substeps):
                elevator = moved_elevator(elevator, command, self.actuators, h)
                x = rk4_step(x, (throttle, elevator), params, h)
        self._check_envelope(x)
        self.state, self.elevator, self.throttle, self.time = x, elevator, throttle, end
        if self.sensors is not None:
            self.sensors.advance(end, dt, self._true_signals())

    def measured(self, outputs=None):
        """(V, h, h_dot, V_dot, h_ddot) as the sensors read them at the current point [ft/s, ft, ft/s, ft/s2,
        ft/s2] (``outputs``: :meth:`outputs` there, if at hand)."""
        truth = true_signals(self.state, self.outputs() if outputs is None else outputs)
        return truth if self.sensors is None else self.sensors.read(truth)

    def outputs(self):
        """(V', V'', h', h'', h''', Mach, qbar, lift, drag, thrust) at the current state, in one evaluation
        (:func:`fmu_plant.derivatives.outputs`)."""
        return outputs(self.state, self.params)  # none of them depends on c_e: the nominal vehicle's are the faulty's

    def output_derivatives(self):
        """(V', V'', h', h'', h''') at the current state [ft/s^2, ft/s^3, ft/s, ft/s^2, ft/s^3]."""
        return self.outputs()[:5]

    def flight_condition(self):
        """(Mach -, dynamic pressure lbf/ft^2, lift lbf, drag lbf, thrust lbf) at the current state."""
        return self.outputs()[5:]
