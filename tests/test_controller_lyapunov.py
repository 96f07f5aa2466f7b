"""Lyapunov function (4.9) along the continuous-time closed loop with a plant in the networks' span.

With f and mu exactly representable (tests/mimo_plants.SpanPlant) and no
approximation error, docs/derivation.md section 5 gives, outside the dead zone,
dV/dt <= -(1 - d) k_PD ||S||^2 with d = delta_mu / |mu^c|, when
sigma_v, sigma_f > d / (1 - d) and rho = 0. Checked two ways: dV/dt evaluated
from the true plant at every sample, and V(t) itself non-increasing between
samples outside the dead zone (to the solver's accuracy).
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
from hypersonic_cosim.fmu_controller.parameters import ControllerParameters
from mimo_plants import SpanPlant, sinusoid_reference

PARAMS = ControllerParameters(
    relative_degrees=(2, 2), bandwidths=(1.0, 1.0), k_pd=2.0, sigma_v=0.3, sigma_f=0.3, sigma_mu=0.5,
    delta_mu=0.2, Delta=0.2, b=4.0, eps_mu=0.0, Phi=0.05, k_f=(10.0, 10.0), k_mu=5.0, mu_initial=5.0,
    f_nodes=(2, 2, 2, 2), f_width=0.5, mu_nodes=(2, 1, 2, 1), mu_width=0.5,
    network_centre=(0.0, 0.0, 0.0, 0.0), network_scale=(1.0, 1.0, 1.0, 1.0))
REFERENCE = sinusoid_reference((0.5, 0.3), (1.0, 0.7), order=2)


@pytest.fixture(scope="module")
def closed_loop():
    controller = AdaptiveSlidingController(PARAMS)
    plant = SpanPlant(PARAMS)
    shape = np.shape(controller.theta_f)
    n_f = np.size(controller.theta_f)

    def unpack(y):
        return y[:4], y[4:4 + n_f].reshape(shape), y[4 + n_f:]

    def signals_at(t, y):
        x, theta_f, theta_mu = unpack(y)
        controller.set_weights(theta_f, theta_mu)
        return x, controller.evaluate(plant.outputs(x), REFERENCE(t), x)

    def rhs(t, y):
        x, signals = signals_at(t, y)
        theta_f_rate, theta_mu_rate = controller.weight_rates(signals)
        return np.concatenate([plant.rates(x, np.array(signals.u)), np.ravel(theta_f_rate), theta_mu_rate])

    y0 = np.concatenate([[0.3, 0.0, -0.2, 0.0], np.zeros(n_f), np.zeros(np.size(controller.theta_mu))])
    times = np.linspace(0.0, 40.0, 8001)
    solution = solve_ivp(rhs, (0.0, 40.0), y0, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=times)
    assert solution.success
    return controller, plant, unpack, signals_at, solution


def _lyapunov(controller, plant, theta_f, theta_mu, S):
    p = controller.params
    weight_error = sum(np.sum((theta_f[i] - plant.theta_f[i]) ** 2) / (2 * p.k_f[i]) for i in range(2))
    return 0.5 * S @ S + weight_error + np.sum((theta_mu - plant.theta_mu) ** 2) / (2 * p.k_mu)


def test_lyapunov_derivative_outside_dead_zone(closed_loop):
    controller, plant, unpack, signals_at, solution = closed_loop
    p = controller.params
    checked = 0
    for t, y in zip(solution.t, solution.y.T):
        x, s = signals_at(t, y)
        assert s.sign == 1 and s.rho == 0.0  # the regime of the bound: mu^a stays above b - delta_mu
        if s.S_norm <= p.Phi:
            continue
        _, theta_f, theta_mu = unpack(y)
        theta_f_rate, theta_mu_rate = (np.array(r) for r in controller.weight_rates(s))
        S, v, f_a = np.array(s.S), np.array(s.v), np.array(s.f_a)
        S_rate = plant.f(x) + v + plant.B(x) @ np.array(s.u)  # dS/dt = f + v + B u with the true plant
        V_rate = (S @ S_rate
                  + sum((theta_f[i] - plant.theta_f[i]) @ theta_f_rate[i] / p.k_f[i] for i in range(2))
                  + (theta_mu - plant.theta_mu) @ theta_mu_rate / p.k_mu)
        # the derivation's closed form (eps = 0): the adaptive laws cancel the
        # parameter-error terms exactly, whatever their sign; a wrong sign leaves
        # -2 u_bar ||S|| theta~^T g (or -2 S^T theta~_f^T g_f) behind
        norm_v, norm_f = np.sqrt(v @ v), np.sqrt(f_a @ f_a)
        expected = (-p.k_pd * s.S_norm**2 - p.sigma_v * norm_v * s.S_norm - p.sigma_f * norm_f * s.S_norm
                    - p.delta_mu * s.sign * s.u_bar * s.S_norm
                    + s.rho * p.sigma_mu * abs(s.u_bar) * s.S_norm * (s.mu_a - plant.mu(x)))
        assert V_rate == pytest.approx(expected, rel=1e-9, abs=1e-12), t
        d = p.delta_mu / abs(s.mu_c)
        assert p.sigma_v > d / (1 - d) and p.sigma_f > d / (1 - d)
        bound = -(1 - d) * p.k_pd * s.S_norm**2
        assert V_rate <= bound + 1e-9 * abs(bound), (t, V_rate, bound)
        checked += 1
    assert checked > 100  # the loop really spent time outside the dead zone


def test_lyapunov_function_non_increasing_outside_dead_zone(closed_loop):
    controller, plant, unpack, signals_at, solution = closed_loop
    values, outside = [], []
    for t, y in zip(solution.t, solution.y.T):
        _, s = signals_at(t, y)
        _, theta_f, theta_mu = unpack(y)
        values.append(_lyapunov(controller, plant, theta_f, theta_mu, np.array(s.S)))
        outside.append(s.S_norm > controller.params.Phi)
    values, outside = np.array(values), np.array(outside)
    both = outside[:-1] & outside[1:]
    increase = np.diff(values)[both]
    assert both.sum() > 100
    assert increase.max() <= 1e-9 * values.max(), increase.max()


def test_tracking_converges_into_the_residual_set(closed_loop):
    """|e_i| -> lambda_i^(-r_i+1) Phi (= Phi here: r = 2, lambda = 1)."""
    controller, plant, unpack, signals_at, solution = closed_loop
    late = solution.t >= 30.0
    errors = np.array([[e[0] for e in signals_at(t, y)[1].errors]
                       for t, y in zip(solution.t[late], solution.y.T[late])])
    bound = controller.params.Phi / np.array(controller.params.bandwidths) ** (np.array((2, 2)) - 1)
    assert np.all(np.abs(errors) <= bound), np.abs(errors).max(axis=0)
