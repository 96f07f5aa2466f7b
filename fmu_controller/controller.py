"""The adaptive sliding controller: its state (weights, hysteresis memory) and its two operations.

* :meth:`AdaptiveSlidingController.evaluate` computes the command and the
  diagnostics from one set of inputs, without changing the state (an FMU
  recomputes its outputs whenever its inputs are set).
* :meth:`AdaptiveSlidingController.advance` integrates the adaptive weights
  over a communication step with the inputs held (RK4) and commits the
  hysteresis sign used at the step's start.

Inputs of both: ``outputs[i]`` = (y_i, ..., y_i^(r_i - 1)), ``references[i]`` =
(y_d,i, ..., y_d,i^(r_i)), ``network_input`` = the state the networks take.
"""
import math
from typing import NamedTuple

import numpy as np

from .adaptation import weight_rates
from .control_law import compensated_gain, control, control_effort, known_model_control
from .errors import InvalidInputError
from .network import GaussianBasis
from .parameters import ControllerParameters
from .reductions import dot, matvec, norm, quadratic_form
from .surfaces import known_term, sliding_surface, tracking_errors
from .switching import HysteresisSign, rho_switch, sliding_direction


class Signals(NamedTuple):
    """Everything one evaluation computes (all arrays of length m unless noted)."""

    u: np.ndarray          #: the command
    S: np.ndarray          #: sliding surfaces
    S_norm: float          #: ||S||
    v: np.ndarray          #: known term
    errors: tuple          #: per output, (e, ..., e^(r-1))
    f_a: np.ndarray        #: estimate of f
    mu_a: float            #: estimate of mu
    mu_c: float            #: mu^a + delta_mu sgn_h(mu^a)
    sign: int              #: sgn_h(mu^a)
    u_bar: float           #: total control effort
    rho: float             #: sigma-modification switch
    g_f: np.ndarray        #: f basis at the network input (N_f,)
    g_mu: np.ndarray       #: mu basis at the network input (N_mu,)


def _check_finite(name, values):
    for k, value in enumerate(values):
        if not math.isfinite(value):
            raise InvalidInputError(f"input {name}[{k}] = {float(value)!r} is not finite")


class AdaptiveSlidingController:
    """Robust adaptive sliding controller for an m-output plant of relative degrees r_i."""

    def __init__(self, params: ControllerParameters):
        self.params = params.check()
        p = params
        self.f_basis = GaussianBasis(p.f_nodes, p.f_width, p.network_centre, p.network_scale)
        self.mu_basis = GaussianBasis(p.mu_nodes, p.mu_width, p.network_centre, p.network_scale)
        self.theta_f = np.zeros((p.outputs, self.f_basis.size))
        self.theta_mu = np.zeros(self.mu_basis.size)
        self.hysteresis = HysteresisSign(p.delta_mu, p.hysteresis_initial)
        self._k_f = np.asarray(p.k_f, dtype=float)

    # -- surfaces ---------------------------------------------------------
    def _surfaces(self, outputs, references):
        p = self.params
        errors, S, v = [], np.empty(p.outputs), np.empty(p.outputs)
        for i, (r, lam) in enumerate(zip(p.relative_degrees, p.bandwidths)):
            if len(outputs[i]) != r or len(references[i]) != r + 1:
                raise InvalidInputError(f"output {i}: expected {r} measured derivatives and {r + 1} reference "
                                        f"derivatives, got {len(outputs[i])} and {len(references[i])}")
            _check_finite(f"y{i + 1}", outputs[i])
            _check_finite(f"y_d{i + 1}", references[i])
            e = tracking_errors(outputs[i], references[i])
            errors.append(e)
            S[i] = sliding_surface(e, lam)
            v[i] = known_term(e, references[i][r], lam)
        return tuple(errors), S, v

    # -- the law ----------------------------------------------------------
    def _effort(self, S, v, f_a, mu_a, sign):
        p = self.params
        mu_c = compensated_gain(mu_a, p.delta_mu, sign)
        return control_effort(S, f_a, v, mu_c, p.k_pd, p.sigma_v, p.sigma_f), mu_c

    def _estimates(self, theta_f, theta_mu, g_f, g_mu):
        return matvec(theta_f, g_f), self.params.mu_initial + dot(theta_mu, g_mu)

    def evaluate(self, outputs, references, network_input):
        """The command and diagnostics at these inputs; the state is not changed."""
        p = self.params
        errors, S, v = self._surfaces(outputs, references)
        _check_finite("network_input", network_input)
        g_f, g_mu = self.f_basis(network_input), self.mu_basis(network_input)
        f_a, mu_a = self._estimates(self.theta_f, self.theta_mu, g_f, g_mu)
        sign = self.hysteresis.peek(mu_a)
        u_bar, mu_c = self._effort(S, v, f_a, mu_a, sign)
        rho = rho_switch(mu_a, p.b, p.delta_mu, p.Delta)
        return Signals(control(u_bar, S, p.Phi), S, norm(S), v, errors, f_a, mu_a, mu_c, sign,
                       u_bar, rho, g_f, g_mu)

    def known_model_command(self, outputs, references, f, B):
        """Estimators off: the law (4.4)-(4.5) with f^a = f and mu^a = S_e^T B S_e, and law (2.8).

        Returns (u of (4.4) with the exact estimates, u of (2.8)); with sigma_v =
        sigma_f = delta_mu = 0 and ||S|| > Phi the two coincide.
        """
        _, S, v = self._surfaces(outputs, references)
        S_e = sliding_direction(S)
        mu = quadratic_form(S_e, B)
        sign = self.hysteresis.peek(mu)
        u_bar, _ = self._effort(S, v, np.asarray(f, dtype=float), mu, sign)
        return control(u_bar, S, self.params.Phi), known_model_control(S, np.asarray(f), v, np.asarray(B),
                                                                       self.params.k_pd)

    # -- adaptation -------------------------------------------------------
    def weight_rates(self, signals, theta_f=None, theta_mu=None):
        """(theta_f', theta_mu') at the evaluated ``signals``, for the given (default: current) weights."""
        p = self.params
        theta_f = self.theta_f if theta_f is None else theta_f
        theta_mu = self.theta_mu if theta_mu is None else theta_mu
        f_a, mu_a = self._estimates(theta_f, theta_mu, signals.g_f, signals.g_mu)
        u_bar, _ = self._effort(signals.S, signals.v, f_a, mu_a, signals.sign)
        rho = rho_switch(mu_a, p.b, p.delta_mu, p.Delta)
        return weight_rates(signals.S, signals.g_f, signals.g_mu, u_bar, rho, self._k_f, p.k_mu, p.sigma_mu, p.Phi)

    def advance(self, signals, dt):
        """Integrate the weights over ``dt`` [s] with the inputs of ``signals`` held; commit sgn_h."""
        self.hysteresis.value = signals.sign
        if signals.S_norm <= self.params.Phi:
            return  # dead zone: frozen
        f0, m0 = self.theta_f, self.theta_mu
        k1 = self.weight_rates(signals, f0, m0)
        k2 = self.weight_rates(signals, f0 + 0.5 * dt * k1[0], m0 + 0.5 * dt * k1[1])
        k3 = self.weight_rates(signals, f0 + 0.5 * dt * k2[0], m0 + 0.5 * dt * k2[1])
        k4 = self.weight_rates(signals, f0 + dt * k3[0], m0 + dt * k3[1])
        self.theta_f = f0 + dt / 6.0 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
        self.theta_mu = m0 + dt / 6.0 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])

    # -- state ------------------------------------------------------------
    def get_state(self):
        """The whole internal state as plain, JSON-ready data."""
        return {"theta_f": self.theta_f.tolist(), "theta_mu": self.theta_mu.tolist(),
                "hysteresis": self.hysteresis.value}

    def set_state(self, state):
        self.theta_f = np.array(state["theta_f"], dtype=float).reshape(self.theta_f.shape)
        self.theta_mu = np.array(state["theta_mu"], dtype=float).reshape(self.theta_mu.shape)
        self.hysteresis.value = int(state["hysteresis"])
