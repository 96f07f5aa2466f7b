"""Each constituent of the controller against its equation in the paper (and docs/derivation.md)."""
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hypersonic_cosim.fmu_controller.adaptation import weight_rates
from hypersonic_cosim.fmu_controller.control_law import compensated_gain, control, control_effort, known_model_control
from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
from hypersonic_cosim.fmu_controller.description import winged_cone
from hypersonic_cosim.fmu_controller.errors import InvalidInputError, InvalidParameterError
from hypersonic_cosim.fmu_controller.network import GaussianBasis
from hypersonic_cosim.fmu_controller.surfaces import known_term, sliding_surface, tracking_errors
from hypersonic_cosim.fmu_controller.switching import HysteresisSign, rho_switch, sliding_unit_vector
from mimo_plants import CoupledMasses, coupled_masses_params, sinusoid_reference

RNG = np.random.default_rng(11)


# -- surfaces (2.2)-(2.5) ---------------------------------------------------------------
def test_surfaces_match_method_examples():
    lam = 0.7
    e = RNG.normal(size=4)  # e, e', e'', e'''
    yd_top = 1.3
    # r = 3: S = e'' + 2 l e' + l^2 e,  v = -y_d''' + 2 l e'' + l^2 e'
    assert sliding_surface(e[:3], lam) == pytest.approx(e[2] + 2 * lam * e[1] + lam**2 * e[0])
    assert known_term(e[:3], yd_top, lam) == pytest.approx(-yd_top + 2 * lam * e[2] + lam**2 * e[1])
    # r = 4: S = e''' + 3 l e'' + 3 l^2 e' + l^3 e,  v = -y_d'''' + 3 l e''' + 3 l^2 e'' + l^3 e'
    assert sliding_surface(e, lam) == pytest.approx(e[3] + 3 * lam * e[2] + 3 * lam**2 * e[1] + lam**3 * e[0])
    assert known_term(e, yd_top, lam) == pytest.approx(-yd_top + 3 * lam * e[3] + 3 * lam**2 * e[2] + lam**3 * e[1])
    # r = 1: S = e, v = -y_d'
    assert sliding_surface(e[:1], lam) == e[0] and known_term(e[:1], yd_top, lam) == -yd_top


def test_surface_derivative_is_f_plus_v_plus_B_u():
    """dS/dt (central differences along a solve) = f + v + B u, eq. (2.5), on an independent plant."""
    plant, lam = CoupledMasses(), 1.7
    reference = sinusoid_reference((0.5, 0.4), (1.0, 0.6), 2)
    u = np.array([0.3, -0.2])
    path = solve_ivp(lambda t, x: plant.rates(x, u), (0, 3), [0.2, 0.1, -0.1, 0.0], rtol=1e-12, atol=1e-12,
                     dense_output=True).sol

    def surfaces(t):
        x, refs = path(t), reference(t)
        errors = [tracking_errors(y, r) for y, r in zip(plant.outputs(x), refs)]
        return (np.array([sliding_surface(e, lam) for e in errors]),
                np.array([known_term(e, r[-1], lam) for e, r in zip(errors, refs)]), x)

    for t in (0.5, 1.5, 2.5):
        h = 1e-4
        rate = (surfaces(t + h)[0] - surfaces(t - h)[0]) / (2 * h)
        _, v, x = surfaces(t)
        np.testing.assert_allclose(rate, plant.f(x) + v + plant.B(x) @ u, rtol=1e-6, atol=1e-8)


# -- hysteresis sign (4.2) ------------------------------------------------------------
@pytest.mark.parametrize("start, inputs, expected", [
    (1, [0.0, 0.6, 0.4, 0.0, -0.4, -0.6, -0.4, 0.4, 0.5, 0.51], [1, 1, 1, 1, 1, -1, -1, -1, -1, 1]),
    (-1, [0.0, 0.49, -0.5, -0.51, 0.5, 0.5000001], [-1, -1, -1, -1, -1, 1]),
    (1, [-10.0, 10.0, -0.3, 0.3], [-1, 1, 1, 1]),
])
def test_hysteresis_sign_over_scripted_sequences(start, inputs, expected):
    sign = HysteresisSign(delta=1.0, value=start)
    assert [sign.update(x) for x in inputs] == expected


def test_compensated_gain_never_below_half_delta():
    """|mu^c| >= delta_mu / 2 along any sequence of mu^a, through zero and back."""
    delta = 0.4
    sign = HysteresisSign(delta)
    for mu_a in np.concatenate([np.linspace(1, -1, 2001), np.linspace(-1, 1, 2001), RNG.normal(0, 0.3, 5000)]):
        assert abs(compensated_gain(mu_a, delta, sign.update(mu_a))) >= delta / 2 - 1e-15


def test_hysteresis_peek_does_not_change_memory():
    sign = HysteresisSign(1.0, 1)
    assert sign.peek(-2.0) == -1 and sign.value == 1


# -- sliding unit vector (4.3) and rho (4.8) ---------------------------------------
def test_sliding_unit_vector_is_continuous_at_the_boundary_layer():
    Phi = 0.8
    direction = np.array([0.6, -0.8])
    inside = sliding_unit_vector(direction * Phi * (1 - 1e-12), Phi)
    outside = sliding_unit_vector(direction * Phi * (1 + 1e-12), Phi)
    np.testing.assert_allclose(inside, outside, atol=1e-11)
    np.testing.assert_allclose(outside, direction, atol=1e-11)
    np.testing.assert_allclose(sliding_unit_vector(direction * 0.4, Phi), direction * 0.5)  # S / Phi inside
    assert np.linalg.norm(sliding_unit_vector(direction * 50, Phi)) == pytest.approx(1.0)


def test_rho_regions_and_continuity():
    b, delta, Delta = 10.0, 1.0, 2.0
    lower, upper = b - delta - Delta, b - delta  # 7, 9
    for mu in (0.0, 3.0, -7.0, lower):
        assert rho_switch(mu, b, delta, Delta) == 1.0
    for mu in (upper, 9.5, -100.0, 20.0):
        assert rho_switch(mu, b, delta, Delta) == 0.0
    assert rho_switch(8.0, b, delta, Delta) == pytest.approx(0.5)
    assert rho_switch(-8.0, b, delta, Delta) == pytest.approx(0.5)
    grid = np.linspace(-12, 12, 24001)
    values = np.array([rho_switch(m, b, delta, Delta) for m in grid])
    assert np.max(np.abs(np.diff(values))) <= (grid[1] - grid[0]) / Delta + 1e-12  # Lipschitz 1/Delta: continuous


# -- adaptive laws (4.6)-(4.7) -------------------------------------------------------
def test_weights_frozen_inside_the_dead_zone():
    g_f, g_mu = RNG.uniform(0, 1, 5), RNG.uniform(0, 1, 3)
    S = np.array([0.3, -0.4])  # ||S|| = 0.5
    theta_f_rate, theta_mu_rate = weight_rates(S, g_f, g_mu, -2.0, 1.0, (1.0, 2.0), 3.0, 0.5, Phi=0.5, S_norm=0.5)
    assert not np.any(theta_f_rate) and not np.any(theta_mu_rate)
    theta_f_rate, theta_mu_rate = weight_rates(S, g_f, g_mu, -2.0, 1.0, (1.0, 2.0), 3.0, 0.5, Phi=0.4999,
                                               S_norm=0.5)
    # theta_f,i' = k_f,i S_i g_f: k_f = (1, 2), S = (0.3, -0.4)
    np.testing.assert_allclose(theta_f_rate, np.outer([0.3, -0.8], g_f))
    # theta_mu' = k_mu ||S|| (u_bar + rho sigma_mu |u_bar|) g_mu = 3 * 0.5 * (-2 + 0.5 * 2) g_mu
    np.testing.assert_allclose(theta_mu_rate, 3.0 * 0.5 * (-1.0) * g_mu)


def test_advance_leaves_weights_unchanged_inside_dead_zone():
    params = coupled_masses_params(Phi=10.0)
    controller = AdaptiveSlidingController(params)
    controller.set_weights(np.array(controller.theta_f) + 0.1, controller.theta_mu)
    before = controller.get_state()
    signals = controller.evaluate([np.array([0.1, 0.0]), np.array([0.0, 0.2])],
                                  [np.zeros(3), np.zeros(3)], np.zeros(4))
    assert signals.S_norm <= params.Phi
    controller.advance(signals, 0.01)
    after = controller.get_state()
    for name in ("theta_f", "theta_mu", "hysteresis", "centre", "integral"):  # the adaptive state
        assert after[name] == before[name]


# -- control law (4.4)-(4.5) and the known-model law (2.8)/(2.10) -----------------
def test_control_law_equals_known_model_law_with_exact_estimates():
    params = coupled_masses_params(sigma_v=0.0, sigma_f=0.0, delta_mu=0.0, Phi=0.01)
    controller = AdaptiveSlidingController(params)
    plant = CoupledMasses()
    for _ in range(20):
        x = RNG.normal(size=4)
        refs = [RNG.normal(size=3), RNG.normal(size=3)]
        ours, law_2_8 = controller.known_model_command(plant.outputs(x), refs, plant.f(x), plant.B(x))
        # (2.10) written out: u = -[S_e^T (f + v) + k_PD ||S||] / mu * S_e
        _, S, v, _ = controller._surfaces(plant.outputs(x), refs)
        S_e = S / np.linalg.norm(S)
        mu = S_e @ plant.B(x) @ S_e
        law_2_10 = -(S_e @ (plant.f(x) + v) + params.k_pd * np.linalg.norm(S)) / mu * S_e
        assert np.linalg.norm(S) > params.Phi
        np.testing.assert_allclose(ours, law_2_10, rtol=1e-12)
        np.testing.assert_allclose(law_2_8, law_2_10, rtol=1e-12)


def test_control_effort_formula():
    S, f_a, v = np.array([3.0, -4.0]), np.array([1.0, 2.0]), np.array([-0.5, 0.25])
    mu_c = 2.5
    expected = -((0.6 * 0.5 - 0.8 * 2.25) + 1.5 * 5 + 0.1 * math.hypot(-0.5, 0.25) + 0.2 * math.sqrt(5)) / mu_c
    assert control_effort(S / 5.0, 5.0, f_a, v, math.hypot(-0.5, 0.25), mu_c, k_pd=1.5, sigma_v=0.1,
                          sigma_f=0.2) == pytest.approx(expected)
    np.testing.assert_allclose(control(expected, S, Phi=1.0), expected * S / 5)
    assert not any(known_model_control(np.zeros(2), f_a, v, np.eye(2), 1.0))


@pytest.mark.parametrize("size", [0.1, 10.0])  # ||S|| in units of Phi: inside the boundary layer and outside it
def test_the_linear_feedback_adds_minus_k_lin_S_over_b_inside_the_layer_as_outside(size):
    """Section 17: the command with k_lin is the paper's minus k_lin,i S_i / b, whatever ||S|| / Phi, and
    k_lin = 0 is the paper's command bit for bit."""
    k_lin = (0.3, 1.7)
    paper = AdaptiveSlidingController(coupled_masses_params(Phi=1.0))
    linear = AdaptiveSlidingController(coupled_masses_params(Phi=1.0, k_lin=k_lin))
    off = AdaptiveSlidingController(coupled_masses_params(Phi=1.0, k_lin=(0.0, 0.0)))
    outputs = [np.array([0.3, -0.2]), np.array([-0.1, 0.4])]
    references = [np.zeros(3), np.zeros(3)]
    base = paper.evaluate(outputs, references, np.zeros(4))
    scale = size / base.S_norm  # the errors scaled: S scales with them (the surfaces are linear in e)
    outputs = [scale * y for y in outputs]
    ours, theirs = (c.evaluate(outputs, references, np.zeros(4)) for c in (linear, paper))
    assert (ours.S_norm < 1.0) == (size < 1.0)
    b = linear.params.b
    np.testing.assert_allclose(np.subtract(ours.u, theirs.u), [-k * s / b for k, s in zip(k_lin, theirs.S)],
                               rtol=1e-12)
    assert off.evaluate(outputs, references, np.zeros(4)).u == theirs.u


@pytest.mark.parametrize("size", [0.1, 0.6, 1.0, 10.0])  # ||S|| in units of Phi: inside the layer, its edge, outside
def test_the_in_layer_feedback_is_linear_inside_the_layer_and_zero_from_its_edge(size):
    """Section 18, at the first evaluation (S~ = S): the command with k_layer is the paper's minus
    k_layer,i k_PD (1 - ||S|| / Phi) S_i / mu^c inside the boundary layer and the paper's, bit for bit, from
    its edge on; k_layer = 0 is the paper's command bit for bit."""
    k_layer = (0.8, 2.5)
    paper = AdaptiveSlidingController(coupled_masses_params(Phi=1.0))
    in_layer = AdaptiveSlidingController(coupled_masses_params(Phi=1.0, k_layer=k_layer, layer_filter=0.05))
    off = AdaptiveSlidingController(coupled_masses_params(Phi=1.0, k_layer=(0.0, 0.0), layer_filter=0.05))
    outputs = [np.array([0.3, -0.2]), np.array([-0.1, 0.4])]
    references = [np.zeros(3), np.zeros(3)]
    base = paper.evaluate(outputs, references, np.zeros(4))
    outputs = [size / base.S_norm * y for y in outputs]  # S scales with the errors
    ours, theirs = (c.evaluate(outputs, references, np.zeros(4)) for c in (in_layer, paper))
    p = in_layer.params
    weight = max(0.0, 1.0 - theirs.S_norm / p.Phi) * p.k_pd / theirs.mu_c
    np.testing.assert_allclose(np.subtract(ours.u, theirs.u), [-k * weight * s for k, s in zip(k_layer, theirs.S)],
                               rtol=1e-12, atol=1e-15)
    if size >= 1.0:
        assert ours.u == theirs.u
    assert off.evaluate(outputs, references, np.zeros(4)).u == theirs.u


def test_the_in_layer_feedback_takes_the_surfaces_through_a_first_order_low_pass():
    """Section 18: with the surfaces held, S~ approaches S as the backward Euler step of T S~' = S - S~,
    S~_k = S + (S~_0 - S) (T / (T + h))^k, within O(h / T) of the exact exp(-t / T); it is saved and restored
    with the state."""
    T, h = 0.05, 1e-3
    controller = AdaptiveSlidingController(coupled_masses_params(Phi=1.0, k_layer=(1.0, 1.0), layer_filter=T))
    references = [np.zeros(3), np.zeros(3)]
    small = [np.array([0.03, -0.02]), np.array([-0.01, 0.04])]
    first = controller.evaluate(small, references, np.zeros(4))
    assert first.S_filtered == first.S  # S itself before the first step
    controller.advance(first, h, adapt=False)
    held = [2.0 * y for y in small]  # S doubles and is then held
    S0, S = np.array(first.S), np.array(controller.evaluate(held, references, np.zeros(4)).S)
    for k in range(1, 101):
        signals = controller.evaluate(held, references, np.zeros(4))
        np.testing.assert_allclose(signals.S_filtered, S + (S0 - S) * (T / (T + h)) ** k, rtol=1e-12)
        np.testing.assert_allclose(signals.S_filtered, S + (S0 - S) * math.exp(-k * h / T),
                                   atol=2 * h / T * np.abs(S - S0).max())
        controller.advance(signals, h, adapt=False)
    saved = controller.get_state()
    again = AdaptiveSlidingController(controller.params)
    again.set_state(saved)
    assert again.evaluate(held, references, np.zeros(4)).S_filtered \
        == controller.evaluate(held, references, np.zeros(4)).S_filtered


def test_gaussian_basis_is_the_seeds_form():
    basis = GaussianBasis(nodes=(3, 2), width=0.7, centre=(10.0, -1.0), scale=(2.0, 0.5))
    assert basis.size == 6
    x = np.array([11.0, -1.2])
    z = np.array([0.5, -0.4])
    expected = [math.exp(-math.pi * 0.49 * ((z[0] - a) ** 2 + (z[1] - c) ** 2)) for a in (-1, 0, 1) for c in (-1, 1)]
    np.testing.assert_allclose(basis(x), expected, rtol=1e-14)


# -- parameters and inputs -----------------------------------------------------------


@pytest.mark.parametrize("changes, reason", [
    (dict(k_pd=0.0), "k_pd = 0.0 must be > 0"),
    (dict(Phi=-1.0), "Phi = -1.0 must be > 0"),
    (dict(sigma_v=-0.1), "sigma_v = -0.1 must be >= 0"),
    # between the reconstruction's old bound 2 delta_mu + Delta = 0.15 and the paper's 2 (delta_mu + eps_mu) + Delta
    (dict(b=0.2), "b = 0.2 must exceed 2 (delta_mu + eps_mu) + Delta = 0.25"),
    (dict(eps_mu=0.16), "b = 0.4 must exceed 2 (delta_mu + eps_mu) + Delta = 0.47"),
    (dict(k_f=(1.0,)), "k_f = (1.0,) must hold 2 values > 0"),
    (dict(f_nodes=(3, 1, 0, 1)), "f_nodes = (3, 1, 0, 1) must be integers >= 1"),
    (dict(network_scale=(1.0, 0.0, 1.0, 1.0)), "network_scale = (1.0, 0.0, 1.0, 1.0) must be > 0"),
    (dict(mu_width=math.nan), "mu_width = nan is not finite"),
    (dict(hysteresis_initial=0), "hysteresis_initial = 0 must be +1 or -1"),
    (dict(k_I=(0.5, -0.1)), "k_I = (0.5, -0.1) must hold 2 values >= 0"),
    (dict(k_lin=(0.5, -0.1)), "k_lin = (0.5, -0.1) must hold 2 values >= 0"),
    (dict(k_lin=(0.5,)), "k_lin = (0.5,) must hold 2 values >= 0"),
    (dict(k_layer=(0.5, -0.1)), "k_layer = (0.5, -0.1) must hold 2 values >= 0"),
    (dict(layer_filter=-0.01), "layer_filter = -0.01 must be >= 0"),
    (dict(command_min=(0.0, 0.0)), "command_min and command_max must be given together (or neither: no range)"),
    (dict(command_min=(0.0, 1.0), command_max=(1.0, 1.0)),
     "command_min = (0.0, 1.0) must be below command_max = (1.0, 1.0)"),
    (dict(command_rate=(1.0,)), "command_rate = (1.0,) must hold 2 values"),
    (dict(command_rate=(1.0, -1.0)), "command_rate = (1.0, -1.0) must be >= 0 (0: no rate limit)"),
    (dict(max_step=0.0), "max_step = 0.0 s must be > 0"),
    (dict(centre_at_start=(1, 0, 2, 0)), "centre_at_start = (1, 0, 2, 0) must hold 4 values 0 or 1"),
    (dict(centre_reference=(1, 0, 3, 0)),
     "centre_reference = (1, 0, 3, 0) must hold 4 output numbers in 0..2 (0: no reference followed)"),
    (dict(output_filter=(0.3, -0.1)), "output_filter = (0.3, -0.1) must hold 2 values >= 0 [1/s]"),
    (dict(output_filter=(0.3,)), "output_filter = (0.3,) must hold 2 values >= 0 [1/s]"),
    (dict(output_lead=(0.01, -0.01)), "output_lead = (0.01, -0.01) must hold 2 values >= 0 [s]"),
    (dict(centre_reference=(1, 2)), "centre_reference = (1, 2) must hold 4 output numbers in 0..2 (0: no reference "
                                    "followed)"),
])
def test_invalid_parameters_are_refused_with_reason(changes, reason):
    with pytest.raises(InvalidParameterError) as error:
        coupled_masses_params(**changes).check()
    assert str(error.value) == reason


def test_default_parameters_are_admissible():
    params = winged_cone().parameters().check()
    assert params.saer < 1 / 3  # keeps sigma's below one (Remark 2)


@pytest.mark.parametrize("where", ["y", "y_d", "network_input"])
def test_non_finite_inputs_are_refused_naming_the_input(where):
    controller = AdaptiveSlidingController(coupled_masses_params())
    outputs, refs, z = [np.zeros(2), np.zeros(2)], [np.zeros(3), np.zeros(3)], np.zeros(4)
    {"y": outputs[1], "y_d": refs[1], "network_input": z}[where][1] = math.nan
    name = {"y": r"y2\[1\]", "y_d": r"y_d2\[1\]", "network_input": r"network_input\[1\]"}[where]
    with pytest.raises(InvalidInputError, match=rf"input {name} = nan is not finite"):
        controller.evaluate(outputs, refs, z)


# -- the discrete-time core: weights over a step, hysteresis memory ---------------------------------------
def _outside_the_layer(controller, x):
    """Inputs with ||S|| > Phi (the weights adapt) for the coupled-masses parameters at state ``x``."""
    outputs = [np.array([x[0], x[1]]), np.array([x[2], x[3]])]
    references = [np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.0])]
    signals = controller.evaluate(outputs, references, x)
    assert signals.S_norm > controller.params.Phi
    return signals


def _step_error(dt):
    """|advance(dt) - DOP853 on the weights' ODE (4.7), inputs held| and the size of the change."""
    controller = AdaptiveSlidingController(coupled_masses_params(k_mu=1.0, k_f=(20.0, 20.0)))
    x = np.array([0.8, -0.5, -0.6, 0.4])
    signals = _outside_the_layer(controller, x)
    shape, n_f = np.shape(controller.theta_f), np.size(controller.theta_f)

    def rates(t, y):
        f_rate, mu_rate = controller.weight_rates(signals, y[:n_f].reshape(shape), y[n_f:])
        return np.concatenate([np.ravel(f_rate), mu_rate])

    start = np.concatenate([np.ravel(controller.theta_f), controller.theta_mu])
    exact = solve_ivp(rates, (0.0, dt), start, method="DOP853", rtol=1e-13, atol=1e-15).y[:, -1]
    controller.advance(signals, dt)
    ours = np.concatenate([np.ravel(controller.theta_f), controller.theta_mu])
    return np.abs(ours - exact).max(), np.abs(exact - start).max()


def test_one_step_of_the_weights_is_fourth_order_accurate():
    """advance() against DOP853 with the inputs held (mu^a falls from 0.80 to 0.76, rho stays 0: a smooth
    stretch): the error of one step is below 1e-5 of the change and falls 2^5 = 32 times (order 4) when the
    step is halved. An explicit Euler step is off by 5e-2 of the change and falls 4 times."""
    error, change = _step_error(0.05)
    half, _ = _step_error(0.025)
    assert change > 0.5 and error < 1e-5 * change
    assert error / half > 20.0


def test_advance_commits_the_hysteresis_sign():
    """sgn_h is the controller's memory (4.2): a sign switched at one step holds inside the band at the next."""
    params = coupled_masses_params()
    controller = AdaptiveSlidingController(params)
    x = np.array([0.0, 0.0, 0.0, 0.0])
    outputs, references = [np.zeros(2), np.zeros(2)], [np.zeros(3), np.zeros(3)]
    g_mu = np.array(controller.mu_basis(x))

    def set_mu_a(value):  # theta_mu along g_mu so that mu^a = mu_initial + theta_mu . g_mu = value
        controller.set_weights(controller.theta_f, (value - params.mu_initial) * g_mu / (g_mu @ g_mu))

    set_mu_a(-0.8 * params.delta_mu)  # below -delta_mu / 2
    signals = controller.evaluate(outputs, references, x)
    assert signals.sign == -1 and signals.S_norm <= params.Phi  # in the dead zone: only the sign changes
    controller.advance(signals, 1e-3)
    set_mu_a(0.0)  # inside the band: the previous value holds
    assert controller.evaluate(outputs, references, x).sign == -1
    set_mu_a(0.8 * params.delta_mu)
    assert controller.evaluate(outputs, references, x).sign == 1



def test_with_the_layer_gain_phi_is_kept_at_least_g_over_each_differentiators_bandwidth():
    """Phi >= G / omega_i, omega_i = (L_i / e_i)^(1/(n_i+1)) at the mean innovation e_i (docs/derivation.md,
    section 12), and e_i the mean of |y - z_0| over INNOVATION_TIME: counted by hand for the winged cone's
    orders 3 (V) and 4 (h) at L = 2,000, and a state carrying the innovation gives back the same layer."""
    from hypersonic_cosim.fmu_controller.parameters import INNOVATION_TIME
    p = replace(winged_cone().parameters(), measurement=1, Phi=30.0, layer_gain=25000.0)
    core = AdaptiveSlidingController(p)
    assert core.Phi == 30.0  # no innovation yet
    core.innovation = (2000.0 * 1e-12, 2000.0 * 1e-10)  # omega = 1e3 and 1e2 1/s: G / omega = 25 and 250
    core._fit_boundary_layer()
    assert core.Phi == pytest.approx(250.0, rel=1e-12)
    restored = AdaptiveSlidingController(p)
    restored.set_state(core.get_state())
    assert restored.Phi == core.Phi
    core.innovation = (2000.0 * 1e-12, 0.0)
    core._fit_boundary_layer()
    assert core.Phi == 30.0  # G / omega_V = 25 < 30
    # the mean innovation: a constant |y - z_0| = 1 ft from the first sample on, 1 - exp(-t / T) after t
    trim = (15060.0, 0.0, 110000.0, 0.03, 0.0, 0.18, 0.0)
    outputs, references = ((15060.0, 0.0, 0.0), (110000.0, 0.0, 0.0, 0.0)), ((15060.0, 0.0, 0.0, 0.0),
                                                                          (110000.0, 0.0, 0.0, 0.0, 0.0))
    core = AdaptiveSlidingController(p)
    core.advance(core.evaluate(outputs, references, trim), 1e-3)  # the differentiators start at the first sample
    for _ in range(500):
        core.differentiators[1].z = (110001.0, *core.differentiators[1].z[1:])  # the estimate 1 ft above
        core.advance(core.evaluate(outputs, references, trim), 1e-3)
    assert core.innovation[1] == pytest.approx(1.0 - math.exp(-0.5 / INNOVATION_TIME), rel=1e-9)


def test_the_boundary_layer_widens_with_a_step_beyond_max_step_and_narrows_back():
    """Phi in use is the design's up to max_step and Phi h / max_step beyond (docs/derivation.md, section 7):
    the step over the layer's width, which the boundary layer's recursion is stable by, stays the design's.
    The width a step's evaluation used is the one its dead zone uses; the next evaluation takes the new step's."""
    p = winged_cone().parameters()
    core = AdaptiveSlidingController(p)
    assert (p.first_step, p.max_step, core.Phi) == (1e-3, 5e-3, p.Phi)
    trim = (15060.0, 0.0, 110000.0, 0.03, 0.0, 0.18, 0.0)
    outputs, references = ((15060.0, 0.0, 0.0), (110000.0, 0.0, 0.0, 0.0)), ((15060.0, 0.0, 0.0, 0.0),
                                                                          (110000.0, 0.0, 0.0, 0.0, 0.0))
    core.start_at(trim)
    for step, widening in ((1e-2, 2.0), (8e-3, 1.6), (5e-3, 1.0), (2.5e-4, 1.0), (1e-2, 2.0)):
        signals = core.evaluate(outputs, references, trim)
        core.advance(signals, step)
        assert core.Phi == pytest.approx(p.Phi * widening, rel=1e-15), step
    restored = AdaptiveSlidingController(p)
    restored.set_state(core.get_state())  # the width follows the step the state holds
    assert restored.Phi == core.Phi


def test_a_centre_on_the_reference_follows_the_flight():
    """With V and h centred on V_d and h_d (the default, docs/derivation.md section 9) the Gaussians of a vehicle
    on its reference are those of the start wherever the flight has gone (+1,000 ft/s, +2,000 ft: Gaussians of
    e^-78 and e^-35 of their peak with the start's centre); a reference that leads the vehicle by 100 ft/s moves
    them as an offset of 100 ft/s from the start does."""
    followed = winged_cone().parameters()
    assert followed.centre_reference == (1, 0, 2, 0, 0, 0, 0)
    fixed = replace(followed, centre_reference=())
    trim = (15060.0, 0.0, 110000.0, 0.03, 0.0, 0.18, 0.0)

    def basis(parameters, V, h, V_d, h_d):
        core = AdaptiveSlidingController(parameters)
        core.start_at(trim)
        outputs, references = ((V, 0.0, 0.0), (h, 0.0, 0.0, 0.0)), ((V_d, 0.0, 0.0, 0.0), (h_d, 0.0, 0.0, 0.0, 0.0))
        terms = core.input_terms(outputs, references, (V, *trim[1:2], h, *trim[3:]))
        return terms.g_f + terms.g_mu

    at_start = basis(followed, 15060.0, 110000.0, 15060.0, 110000.0)
    assert basis(followed, 16060.0, 112000.0, 16060.0, 112000.0) == at_start
    assert basis(fixed, 15060.0, 110000.0, 15060.0, 110000.0) == at_start
    assert max(basis(fixed, 16060.0, 112000.0, 16060.0, 112000.0)) < 1e-15
    assert basis(followed, 15060.0, 110000.0, 15160.0, 110000.0) == basis(fixed, 14960.0, 110000.0, 15060.0,
                                                                           110000.0)


def _filtered(kappa, altitudes, step):
    """The complementary filters' (h^, h'^, h''^)(k+1) along ``altitudes`` (h and its first three derivatives at
    each t_k), through the core's own step (the V channel held at rest)."""
    core = AdaptiveSlidingController(replace(winged_cone().parameters(), output_filter=(kappa, kappa)))
    estimates = []
    for h in altitudes:
        core.filtered = core._filter_step(((15060.0, 0.0, 0.0), tuple(h)), step)
        estimates.append(core.filtered[1])
    return np.array(estimates)


def test_the_complementary_filter_passes_an_exact_signal_without_lag_and_its_noise_through_kappa():
    """y^_i(k+1) = y^_i(k) + sum_j h^j/j! y^(i+j)(k) + kappa h (y^(i)(k) - y^_i(k)) for i < r - 1
    (docs/derivation.md, section 12): a cubic with its exact derivatives is carried exactly in every order (the
    Taylor sum of order i is exact to degree r - 1 - i, the degree of the cubic's i-th derivative), whatever
    kappa; white noise of sigma on any filtered order with the others at rest leaves sigma sqrt(kappa h / (2 -
    kappa h)) on its estimate (the first-order recursion's stationary variance), and an offset decays as
    (1 - kappa h)^k."""
    step = 1e-3
    t = np.arange(3001) * step
    cubic = np.column_stack([30.0 * t - 4.0 * t**2 + 0.5 * t**3, 30.0 - 8.0 * t + 1.5 * t**2, -8.0 + 3.0 * t,
                             np.full_like(t, 3.0)])
    for kappa in (0.3, 3.0):
        assert np.abs(_filtered(kappa, cubic[:-1], step) - cubic[1:, :3]).max() < 1e-11
    # kappa h = 0.03 (a 33-step time constant): 9,000 independent samples of the noise, its std within 5 %
    kappa, sigma = 30.0, 2.0
    noise = np.random.default_rng(7).normal(0.0, sigma, 300_000)
    expected = sigma * math.sqrt(kappa * step / (2 - kappa * step))  # 0.247 of 2
    for order in (0, 2):
        samples = np.zeros((noise.size, 4))
        samples[:, order] = noise
        estimates = _filtered(kappa, samples, step)
        assert np.std(estimates[1000:, order]) == pytest.approx(expected, rel=0.05), order
    kappa = 0.3
    core = AdaptiveSlidingController(replace(winged_cone().parameters(), output_filter=(kappa, kappa)))
    core.filtered = ((15060.0, 0.0), (1.0, 0.0, 0.0))  # h^ 1 ft above a measurement at rest at 0
    for _ in range(1000):
        core.filtered = core._filter_step(((15060.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0)), step)
    assert core.filtered[1][0] == pytest.approx((1 - kappa * step) ** 1000, rel=1e-12)


def _led_errors(lead, phase, measurement=0):
    """The core's tracking errors (references at 0: the orders it takes) of V and h sines seen through a
    first-order lag of 20 ms in every order, the lead ``lead`` [s] on both, the filters off; the measured
    orders as the core takes them (``measurement``: 0 all, 2 all but the highest); and the truth."""
    tau, w = 0.02, 0.1 * math.pi  # [s], [rad/s]
    lagged = 1.0 / math.sqrt(1.0 + (w * tau) ** 2), math.atan(w * tau)  # the lag's gain and phase at w

    def orders(amplitude, r, gain=1.0, delay=0.0):  # A w^k sin(w t - delay + k pi/2), k < r
        return tuple(gain * amplitude * w**k * math.sin(phase - delay + k * math.pi / 2) for k in range(r))

    core = AdaptiveSlidingController(replace(winged_cone().parameters(), output_filter=(0.0, 0.0),
                                             output_lead=(lead, lead), measurement=measurement))
    for d in core.differentiators:  # estimates of 7 units/s above the highest measured order, as after a sample
        d.z = (0.0, 7.0, *(0.0,) * (d.order - 1))
    measured = (orders(50.0, 3, *lagged), orders(100.0, 4, *lagged))
    terms = core.evaluate(measured, ((0.0,) * 4, (0.0,) * 5), (15060.0, 0.0, 110000.0, 0.03, 0.0, 0.18, 0.0)).terms
    return terms.errors, (orders(50.0, 3), orders(100.0, 4)), measured


@pytest.mark.parametrize("phase", [0.0, 1.0, 2.5])
def test_the_lead_takes_back_a_first_order_lag_in_every_order_below_the_highest(phase):
    """A first-order lag tau y_m' + y_m = y in every order gives back y^(k) = y_m^(k) + tau y_m^(k+1) exactly
    (docs/derivation.md, section 12): with the lead tau the orders below the highest are the truth; the highest
    is taken as it comes (nothing above it leads it). Without the lead they are off by about w tau of the
    signal."""
    led, truth, _ = _led_errors(0.02, phase)
    for taken, true in zip(led, truth):
        assert taken[:-1] == pytest.approx(true[:-1], rel=1e-12, abs=1e-9)
    plain, _, _ = _led_errors(0.0, phase)
    assert max(abs(a - b) for y, t in zip(plain, truth) for a, b in zip(y[:-1], t[:-1])) > 1e-3


def test_with_the_highest_estimated_the_highest_measured_order_is_taken_as_measured():
    """measurement = 2: the differentiators' estimates lead nothing, so the order they differentiate (V', h'')
    stays as measured (led by its own estimate it would feed the differentiator its output) and the orders
    below it are led by the measured ones above them."""
    led, truth, measured = _led_errors(0.02, 1.0, measurement=2)
    for taken, true, raw in zip(led, truth, measured):
        n = len(true) - 1  # the measured orders
        assert taken[:n - 1] == pytest.approx(true[:n - 1], rel=1e-12, abs=1e-9)
        assert taken[n - 1] == raw[n - 1]


@pytest.mark.parametrize("r, a", [(1, 0.7), (3, 0.7), (4, 0.7), (4, 2.5), (5, 0.1)])
def test_the_blend_starts_at_the_errors_and_solves_its_equation(r, a):
    """p = exp(-a t) sum_j c_j t^j through p^(n)(0) = e^(n)(0), n < r (docs/derivation.md, section 15): its
    derivatives against central differences, (d/dt + a)^r p = sum_k C(r, k) a^(r-k) p^(k) = 0 at every t,
    and p(t) -> 0."""
    from hypersonic_cosim.fmu_controller.surfaces import blend_coefficients, blend_derivatives
    initial = (3.0, -31.4, 2.5, 0.7, -4.0)[:r]
    c = blend_coefficients(initial, a)
    assert blend_derivatives(c, a, 0.0)[:r] == pytest.approx(initial, rel=1e-12, abs=1e-12)
    for t in (0.0, 0.3, 1.7, 6.0):
        p = blend_derivatives(c, a, t)
        scale = max(abs(x) for x in p) + 1.0
        assert abs(math.fsum(math.comb(r, k) * a ** (r - k) * p[k] for k in range(r + 1))) < 1e-12 * scale
        if t > 0.0:
            step = 1e-5
            ahead, behind = blend_derivatives(c, a, t + step), blend_derivatives(c, a, t - step)
            for n in range(r):
                assert (ahead[n] - behind[n]) / (2 * step) == pytest.approx(p[n + 1], rel=1e-6, abs=1e-6 * scale)
    assert abs(blend_derivatives(c, a, 200.0 / a)[0]) < 1e-30


def test_the_blended_surfaces_start_at_zero_and_the_protection_enters_beyond_its_limit():
    """With the blend the surfaces are 0 before the first step whatever the errors (the law of y_d + p, which
    starts at the vehicle's state); beyond the protection limit S_h gains k dz(alpha) (section 16)."""
    p = winged_cone().parameters()
    assert p.blend_rate and p.protection_gain > 0
    trim = (15060.0, 0.0, 110000.0, 0.03, 0.0, 0.18, 0.0)
    outputs, references = ((15060.0, 0.0, 0.0), (110000.0, 0.0, 0.0, 0.0)), ((15110.0, 0.0, 0.0, 0.0),
                                                                          (110000.0, 31.4, 0.0, -3.1, 0.0))
    core = AdaptiveSlidingController(p)
    core.start_at(trim)
    blended = core.input_terms(outputs, references, trim)
    assert max(abs(s) for s in blended.S) < 1e-9
    plain = AdaptiveSlidingController(replace(p, blend_rate=(0.0, 0.0), protection_gain=0.0))
    plain.start_at(trim)
    assert min(abs(s) for s in plain.input_terms(outputs, references, trim).S) > 10.0
    beyond = (15060.0, 0.0, 110000.0, p.protection_limit + 0.01, 0.0, 0.18, 0.0)
    protected = AdaptiveSlidingController(replace(p, blend_rate=(0.0, 0.0)))
    protected.start_at(beyond)
    gained = protected.input_terms(outputs, references, beyond)
    assert gained.excess == pytest.approx(0.01, rel=1e-12)
    assert gained.S[1] - plain.input_terms(outputs, references, beyond).S[1] == pytest.approx(
        p.protection_gain * 0.01, rel=1e-9)


def test_the_protection_leads_alpha_by_its_backward_difference():
    """dz(alpha + tau alpha') (section 16), alpha' = (alpha_k - alpha_k-1) / h: before the first step the lead is 0;
    after a step on which alpha rose by 1e-4 rad in 1 ms (0.1 rad/s), 0.5 s of lead adds 0.05 rad, so the
    protection acts 0.05 rad below its limit; the known term gains k d/dt dz by the difference of dz."""
    p = winged_cone().parameters()
    assert p.protection_lead == 0.5
    outputs, references = ((15060.0, 0.0, 0.0), (110000.0, 0.0, 0.0, 0.0)), ((15060.0, 0.0, 0.0, 0.0),
                                                                          (110000.0, 0.0, 0.0, 0.0, 0.0))
    at = (15060.0, 0.0, 110000.0, p.protection_limit - 0.03, 0.0, 0.18, 0.0)
    core = AdaptiveSlidingController(replace(p, blend_rate=(0.0, 0.0)))
    core.start_at(at)
    first = core.input_terms(outputs, references, at)
    assert first.excess == 0.0 and first.protected == at[3]  # no rate yet: alpha 0.03 rad inside the limit
    core.advance(core.law(first), 1e-3)
    rising = (*at[:3], at[3] + 1e-4, *at[4:])
    second = core.input_terms(outputs, references, rising)
    expected = (at[3] + 1e-4 + 0.5 * 1e-4 / 1e-3) - p.protection_limit  # 0.0201 rad past the limit, led
    assert second.excess == pytest.approx(expected, rel=1e-9)
    unled = AdaptiveSlidingController(replace(p, blend_rate=(0.0, 0.0), protection_lead=0.0))
    unled.start_at(at)
    unled.advance(unled.law(unled.input_terms(outputs, references, at)), 1e-3)
    plain = unled.input_terms(outputs, references, rising)
    assert plain.excess == 0.0
    k = p.protection_gain
    assert second.S[1] - plain.S[1] == pytest.approx(k * expected, rel=1e-9)
    assert second.v[1] - plain.v[1] == pytest.approx(k * expected / 1e-3, rel=1e-9)


def test_the_led_protection_multiplies_the_elevators_gain_while_it_acts():
    """Section 16, "The gain": where it acts, d/dt k dz(alpha + tau alpha') holds k tau alpha'' and so k tau
    dq'/d(delta_e) of the elevator, beside S_h's own B_22. From the plant at trim (dq'/d(delta_e) by central
    differences of its equations of motion): 30.6 and 33.0 times B_22 at Mach 10 / 110,000 ft and Mach 12 /
    120,000 ft with the default gain and lead (76 and 83 at the former 5e4 ft/s3 per rad)."""
    from hypersonic_cosim.closed_loop.scenario import Scenario
    from hypersonic_cosim.fmu_plant.derivatives import input_output_form
    from hypersonic_cosim.fmu_plant.dynamics import rates
    from hypersonic_cosim.fmu_plant.trim import trim
    p, vehicle = winged_cone().parameters(), Scenario().vehicle
    for (mach, altitude), ratio in (((10.0, 110_000.0), 30.6), ((12.0, 120_000.0), 33.0)):
        point = trim(vehicle, mach, altitude)
        (beta_c, delta_e), d = point.inputs, 1e-6  # rad
        dq = (rates(point.state, (beta_c, delta_e + d), vehicle)[4]
              - rates(point.state, (beta_c, delta_e - d), vehicle)[4]) / (2.0 * d)  # 1/s2
        B = input_output_form(np.array(point.state), vehicle)[1]
        assert p.protection_gain * p.protection_lead * dq / B[1, 1] == pytest.approx(ratio, rel=0.01)
