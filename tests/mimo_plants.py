"""Small two-output test plants for the controller core, and loops that drive them.

* :class:`SpanPlant`: q'' = f(x) + B(x) u with f and mu *exactly* in the
  controller's network span (no approximation error), B = mu*(x) I + skew, so
  that S^T B S = mu*(x) ||S||^2 for every S. Used for the Lyapunov test.
* :class:`CoupledMasses`: two masses with cubic coupling springs and a
  symmetric positive definite input matrix (B = M^-1): an independent plant
  that satisfies Assumption 1 and lies in no network's span.
Both have y = (q1, q2), relative degrees (2, 2), x = (q1, q1', q2, q2').
"""
import math
from dataclasses import replace

import numpy as np

from hypersonic_cosim.fmu_controller.description import DESCRIPTIONS, load_description
from hypersonic_cosim.fmu_controller.network import GaussianBasis
from hypersonic_cosim.fmu_masses.model import MassesParameters, input_output_form
from hypersonic_cosim.fmu_masses.model import rates as masses_rates


def sinusoid_reference(amplitudes, frequencies, order):
    """y_d,i(t) = A_i sin(w_i t) and its derivatives up to ``order``: a function of t."""
    def reference(t):
        rows = []
        for a, w in zip(amplitudes, frequencies):
            rows.append(np.array([a * w**k * math.sin(w * t + k * math.pi / 2) for k in range(order + 1)]))
        return rows
    return reference


class SpanPlant:
    def __init__(self, params, seed=3, skew=0.5):
        rng = np.random.default_rng(seed)
        self.f_basis = GaussianBasis(params.f_nodes, params.f_width, params.network_centre, params.network_scale)
        self.mu_basis = GaussianBasis(params.mu_nodes, params.mu_width, params.network_centre, params.network_scale)
        self.theta_f = rng.uniform(-2.0, 2.0, size=(2, self.f_basis.size))
        self.theta_mu = rng.uniform(0.0, 1.0, size=self.mu_basis.size)
        self.mu_0 = params.mu_initial
        self.skew = skew

    def f(self, x):
        return self.theta_f @ self.f_basis(x)

    def mu(self, x):
        return self.mu_0 + self.theta_mu @ self.mu_basis(x)

    def B(self, x):
        return np.array([[self.mu(x), self.skew], [-self.skew, self.mu(x)]])

    def rates(self, x, u):
        acceleration = self.f(x) + self.B(x) @ u
        return np.array([x[1], acceleration[0], x[3], acceleration[1]])

    @staticmethod
    def outputs(x):
        return [np.array([x[0], x[1]]), np.array([x[2], x[3]])]


class CoupledMasses:
    """The coupled masses of :mod:`hypersonic_cosim.fmu_masses.model` (the plant FMU's core), on numpy arrays."""

    def __init__(self, params=None):
        self.params = (params or MassesParameters()).check()
        self.B_matrix = np.array(self.params.inverse_mass())

    def f(self, x):
        return np.array(input_output_form(tuple(x), self.params)[0])

    def B(self, x):
        return self.B_matrix

    def rates(self, x, u):
        return np.array(masses_rates(tuple(x), tuple(u), self.params))

    outputs = staticmethod(SpanPlant.outputs)


def coupled_masses_params(**changes):
    """The constants of ``fmu_controller/descriptions/coupled_masses.toml`` (B = M^-1 has (B + B^T)/2
    eigenvalues 0.47 and 1.16 1/kg, so b = 0.4; the networks take x = (q1, q1', q2, q2')), without its force
    limits: the core's law alone."""
    record = load_description(DESCRIPTIONS / "coupled_masses.toml").parameters()
    return replace(record, **{"command_min": (), "command_max": (), "command_rate": (), **changes})


def rk4(rates, x, u, dt):
    k1 = rates(x, u)
    k2 = rates(x + 0.5 * dt * k1, u)
    k3 = rates(x + 0.5 * dt * k2, u)
    k4 = rates(x + dt * k3, u)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def run_sampled_loop(controller, plant, reference, x0, duration, dt=1e-3, adapt=True):
    """The discrete-time loop an FMU master runs: u(t_k) held over [t_k, t_k+1]; returns a log dict."""
    x = np.array(x0, dtype=float)
    log = {name: [] for name in ("t", "x", "u", "S_norm", "mu_a", "sign", "errors")}
    for k in range(round(duration / dt)):
        t = k * dt
        signals = controller.evaluate(plant.outputs(x), reference(t), x)
        for name, value in (("t", t), ("x", x), ("u", signals.u), ("S_norm", signals.S_norm),
                            ("mu_a", signals.mu_a), ("sign", signals.sign),
                            ("errors", [e[0] for e in signals.errors])):
            log[name].append(value)
        x = rk4(plant.rates, x, np.array(signals.u), dt)
        if adapt:
            controller.advance(signals, dt)
    return {name: np.array(values) for name, values in log.items()}
