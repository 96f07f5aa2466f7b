"""The derived output derivatives, input-output form and Jacobians against independent references.

References: central finite differences along a high-accuracy scipy solve
(DOP853, rtol 1e-13), the closed forms of B in docs/plant-model.md, finite differences of
the equations of motion, and sympy's own regeneration of the committed module.
"""
import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hypersonic_cosim.fmu_plant.aerodynamics import COEFFICIENT_SETS
from hypersonic_cosim.fmu_plant.derivatives import input_output_form, jacobians, output_derivatives
from hypersonic_cosim.fmu_plant.dynamics import forces, rates
from hypersonic_cosim.fmu_plant.trim import trim
from hypersonic_cosim.fmu_plant.vehicle import VehicleParameters

STATE_SCALE = np.array([1e4, 1.0, 1e5, 1.0, 1.0, 1.0, 1.0])  # ft/s, rad, ft, rad, rad/s, -, 1/s


@pytest.fixture(params=list(COEFFICIENT_SETS))
def vehicle(request):
    return VehicleParameters(coefficient_set=request.param)


@pytest.fixture
def trajectory(vehicle):
    """A perturbed open-loop trajectory with constant inputs, solved to rtol 1e-13 (5 s)."""
    point = trim(vehicle)
    inputs = (point.inputs[0] + 0.05, point.inputs[1] + 2e-4)
    x0 = np.add(point.state, [5.0, 1e-3, 20.0, 2e-3, 1e-3, 1e-2, 2e-2])
    solution = solve_ivp(lambda t, x: rates(x, inputs, vehicle), (0.0, 5.0), x0, method="DOP853",
                         rtol=1e-13, atol=1e-13 * STATE_SCALE, dense_output=True)
    assert solution.success
    return solution.sol, inputs


def _chain(x, inputs, vehicle):
    """(V, V', V'', V''') and (h, h', h'', h''', h'''') from the derived functions."""
    V_1, V_2, h_1, h_2, h_3 = output_derivatives(x, vehicle)
    f, B = input_output_form(x, vehicle)
    top = f + B @ np.asarray(inputs)
    return np.array([x[0], V_1, V_2, top[0]]), np.array([x[2], h_1, h_2, h_3, top[1]])


def test_each_derivative_is_the_time_derivative_of_the_one_below(trajectory, vehicle):
    """d/dt of level k (4th-order central differences in time) equals level k+1."""
    path, inputs = trajectory
    step = 5e-3  # s

    def levels(t):
        return np.concatenate(_chain(path(t), inputs, vehicle))

    times = np.linspace(0.5, 4.5, 17)
    exact = np.array([levels(t) for t in times])
    rate = np.array([(-levels(t + 2 * step) + 8 * levels(t + step) - 8 * levels(t - step) + levels(t - 2 * step))
                     / (12 * step) for t in times])
    # V: levels 0..3 (indices 0-3); h: levels 0..4 (indices 4-8)
    for lower in (0, 1, 2, 4, 5, 6, 7):
        scale = np.max(np.abs(exact[:, lower + 1]))
        error = np.max(np.abs(rate[:, lower] - exact[:, lower + 1]))
        assert error < 1e-6 * scale, (lower, error, scale)


def test_first_derivatives_are_the_equations_of_motion_under_any_input(vehicle):
    x = np.add(trim(vehicle).state, [5.0, 0.02, 20.0, 2e-3, 1e-3, 1e-2, 2e-2])
    V_1, _, h_1, _, _ = output_derivatives(x, vehicle)
    for inputs in ((0.9, 0.1), (0.0, -0.1)):
        F = rates(x, inputs, vehicle)
        assert V_1 == pytest.approx(F[0], rel=1e-12)
        assert h_1 == pytest.approx(F[2], rel=1e-12)


def _workspace_samples(vehicle, count=400, seed=1):
    """Random states over the seed's workspace: |V - V_0| < 100 ft/s, |h - h_0| < 300 ft,
    |alpha| < 10 deg, |gamma| < 30 deg; q, beta (below the thrust kink at 1), beta_dot around cruise."""
    rng = np.random.default_rng(seed)
    low, high = _workspace_box(vehicle)
    return rng.uniform(low, high, size=(count, 7))


def _workspace_box(vehicle):
    V_0, _, h_0, *_ = trim(vehicle).state
    low = [V_0 - 100, -math.radians(30), h_0 - 300, -math.radians(10), -0.2, 0.0, -1.0]
    high = [V_0 + 100, math.radians(30), h_0 + 300, math.radians(10), 0.2, 0.99, 1.0]
    return low, high


def _coefficient_slopes(x, vehicle):
    """L_alpha, D_alpha [lbf/rad], T_beta [lbf], T [lbf], by central differences of forces()."""
    def at(**change):
        state = list(x)
        for index, delta in change.items():
            state[int(index[1:])] += delta
        return forces(state, (0.0, 0.0), vehicle)

    d = 1e-6
    lift_p, drag_p, *_ = at(s3=d)
    lift_m, drag_m, *_ = at(s3=-d)
    thrust_p = at(s5=d)[2]
    thrust_m = at(s5=-d)[2]
    return (lift_p - lift_m) / (2 * d), (drag_p - drag_m) / (2 * d), (thrust_p - thrust_m) / (2 * d), at()[2]


def test_gain_matrix_matches_plant_md_closed_forms(vehicle):
    for x in _workspace_samples(vehicle, count=50):
        V, gamma, h, alpha, q, beta, beta_dot = x
        L_a, D_a, T_b, T = _coefficient_slopes(x, vehicle)
        qbar = forces(x, (0.0, 0.0), vehicle)[5]
        m, wn = vehicle.mass, vehicle.engine_frequency
        k_de = (qbar * vehicle.reference_area * vehicle.mean_chord * vehicle.elevator_effectiveness
                / vehicle.pitch_inertia)
        closed = np.array([
            [T_b * wn**2 * math.cos(alpha) / m, -(T * math.sin(alpha) + D_a) * k_de / m],
            [T_b * wn**2 * math.sin(alpha + gamma) / m,
             (T * math.cos(alpha + gamma) + L_a * math.cos(gamma) - D_a * math.sin(gamma)) * k_de / m],
        ])
        _, B = input_output_form(x, vehicle)
        np.testing.assert_allclose(B, closed, rtol=1e-7, atol=1e-9 * np.max(np.abs(closed)))


#: The bound on the smallest eigenvalue of (B + B^T)/2 the README reports [ft/s^4, per unit input].
README_GAIN_BOUND = 500.0


def test_symmetric_part_of_gain_is_positive_definite_on_workspace(vehicle):
    """Assumption 1: (B + B^T)/2 > 0 on the workspace, sampled at random and at the box's 128 corners
    (where the smallest values lie: alpha = 10 deg, gamma = -30 deg, beta = 0)."""
    low, high = _workspace_box(vehicle)
    corners = itertools.product(*zip(low, high))
    states = [*_workspace_samples(vehicle, 3000), *corners]
    smallest = min(np.linalg.eigvalsh((B + B.T) / 2).min() for B in (input_output_form(x, vehicle)[1] for x in states))
    print(f"{vehicle.coefficient_set}: smallest eigenvalue of (B + B^T)/2 = {smallest:.6g}")
    assert smallest > README_GAIN_BOUND


def test_jacobians_match_finite_differences(vehicle):
    point = trim(vehicle)
    x = np.add(point.state, [3.0, 1e-3, 50.0, 1e-2, 1e-2, 0.1, 0.1])
    u = np.add(point.inputs, [0.1, 0.01])
    A, Bu = jacobians(x, u, vehicle)
    steps = 1e-6 * np.maximum(np.abs(x), 1.0)
    for j in range(7):
        e = np.zeros(7)
        e[j] = steps[j]
        column = (np.array(rates(x + e, u, vehicle)) - np.array(rates(x - e, u, vehicle))) / (2 * steps[j])
        np.testing.assert_allclose(A[:, j], column, rtol=1e-6, atol=1e-9 * np.max(np.abs(column)) + 1e-15)
    for j in range(2):
        e = np.zeros(2)
        e[j] = 1e-6
        column = (np.array(rates(x, u + e, vehicle)) - np.array(rates(x, u - e, vehicle))) / 2e-6
        np.testing.assert_allclose(Bu[:, j], column, rtol=1e-6, atol=1e-12)


def test_generated_module_is_up_to_date():
    """The committed module and its Cython declarations are what sympy derives from the equations of motion today."""
    pytest.importorskip("sympy", reason="the derive extra (sympy) is not installed")
    from hypersonic_cosim.builder import derive
    assert derive.GENERATED.read_text() == derive.generate(), "run: python -m hypersonic_cosim.builder.derive"
    assert derive.DECLARATIONS.read_text() == derive.generate_declarations(), \
        "run: python -m hypersonic_cosim.builder.derive"
