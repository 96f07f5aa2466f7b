"""The closed loop over the plant, controller and reference cores, stepped like the co-simulation.

At each communication point t_k = k h: the controller reads y(t_k) and
y_d(t_k), its command u(t_k) drives the plant over [t_k, t_k+1] (held), and the
controller's weights are integrated over the same step: the Gauss-Seidel
order of the master, with no extra delay.

``mode``: ``"adaptive"`` (the paper's controller), ``"frozen"`` (no adaptation:
weights stay at their initial values) or ``"known"`` (estimators off: f and B
of the plant core handed to the law, the known-model baseline).
"""
import numpy as np

from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
from hypersonic_cosim.fmu_plant.derivatives import input_output_form
from hypersonic_cosim.fmu_plant.errors import PlantError

#: Columns of the result: plant state, references, commands and controller diagnostics.
COLUMNS = ("time", "V", "gamma", "h", "alpha", "q", "beta", "beta_dot", "V_d", "h_d",
           "beta_c", "delta_e", "S_norm", "mu_a", "f_a_V", "f_a_h", "rho", "sgn_h", "limited")


def controller_inputs(plant, t, velocity, altitude):
    """What the controller reads at time t: (measured outputs and derivatives, commanded derivatives, network
    input), as the SSP system wires them: V, h, h_dot, V_dot and h_ddot as the sensors read them (plant.measured:
    the true values by default, fmu_plant.sensors), V_ddot and h_dddot the plant's own; V and h among the network
    inputs."""
    outputs = plant.outputs()
    V, h, h_1, V_1, h_2 = plant.measured(outputs)
    V_2, h_3 = outputs[1], outputs[4]
    return ([V, V_1, V_2], [h, h_1, h_2, h_3]), (velocity.derivatives(t), altitude.derivatives(t)), \
        _network(plant.state, V, h)


def _network(x, V, h):
    """The state ``x`` the networks take, with ``V`` and ``h`` as their sensors read them."""
    return (V, x[1], h, *x[3:])


def network_input(plant):
    """The state the networks take: the plant's, with V and h as their sensors read them."""
    return _network(plant.state, *plant.measured()[:2])


def start(controller, plant):
    """The controller at the plant's starting point: the networks centred on the state they read there, the
    first command's rate limit counted from the elevator's deflection (the throttle has no rate limit)."""
    controller.start_at(network_input(plant), (None, plant.elevator))


def run(scenario, mode="adaptive"):
    """Run ``scenario``; returns {column: array} sampled at every communication point.

    A run whose plant leaves the model's validity stops there: the rows up to it, and
    ``"failure"``, the plant's reason.
    """
    if mode not in ("adaptive", "frozen", "known"):
        raise ValueError(f"mode {mode!r} is not adaptive, frozen or known")
    _, plant = scenario.plant.start()
    controller = AdaptiveSlidingController(scenario.controller)
    start(controller, plant)
    velocity, altitude = scenario.reference.commands()
    steps = round(scenario.duration / scenario.step)
    rows = np.empty((steps + 1, len(COLUMNS)))
    for k in range(steps + 1):
        t = k * scenario.step  # time from the step count
        measured, commanded, network = controller_inputs(plant, t, velocity, altitude)
        signals = controller.evaluate(measured, commanded, network)
        u, x = signals.u, plant.state
        if mode == "known":
            f, B = input_output_form(x, scenario.vehicle)
            u_law = controller.known_model_command(measured, commanded, f, B)[0]
            u = controller.limited(u_law)
            signals = signals._replace(u=u, u_law=u_law, limited=u != u_law)
        rows[k] = (t, *x, commanded[0][0], commanded[1][0], *u, signals.S_norm, signals.mu_a, *signals.f_a,
                   signals.rho, signals.sign, float(signals.limited))
        if k == steps:
            break
        try:
            plant.step(tuple(u), scenario.step)
        except PlantError as error:
            return {**dict(zip(COLUMNS, rows[:k + 1].T)), "failure": f"at t = {t + scenario.step:.3f} s: {error}"}
        controller.advance(signals, scenario.step, adapt=mode == "adaptive")
    return dict(zip(COLUMNS, rows.T))
