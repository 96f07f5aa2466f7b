"""The plant's stepping against a high-accuracy scipy solve, and its envelope checks."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hypersonic_cosim.fmu_plant.dynamics import rates
from hypersonic_cosim.fmu_plant.errors import EnvelopeError, InvalidInputError, InvalidParameterError
from hypersonic_cosim.fmu_plant.simulation import PlantSimulation
from hypersonic_cosim.fmu_plant.trim import trim
from hypersonic_cosim.fmu_plant.vehicle import VehicleParameters

STATE_SCALE = np.array([1e4, 1.0, 1e5, 1.0, 1.0, 1.0, 1.0])
#: Stated agreement with solve_ivp (DOP853, rtol 1e-13: a solve at rtol 1e-10
#: is itself off by 7e-8 ft/s in V, 7e-7 ft in h and 5e-9 in beta_dot, more
#: than the RK4 steps here) over 10 s, per state:
#: V ft/s, gamma rad, h ft, alpha rad, q rad/s, beta -, beta_dot 1/s.
TOLERANCE = np.array([1e-8, 1e-12, 1e-7, 1e-10, 1e-10, 1e-11, 1e-10])


@pytest.fixture
def vehicle():
    return VehicleParameters()


def _open_loop_inputs(point):
    # a throttle step and a small elevator step: the unstable short period grows
    # alpha from 1.8 to 5.75 deg in 10 s, inside the 10 deg limit
    return (point.inputs[0] + 0.05, point.inputs[1] + 2e-5)


@pytest.mark.parametrize("communication_step", [1e-3, 2e-2])
def test_open_loop_matches_solve_ivp_over_10_s(vehicle, communication_step):
    point = trim(vehicle)
    inputs = _open_loop_inputs(point)
    steps = round(10.0 / communication_step)
    times = communication_step * np.arange(1, steps + 1)  # time from the step count
    reference = solve_ivp(lambda t, x: rates(x, inputs, vehicle), (0.0, 10.0), point.state, method="DOP853",
                          rtol=1e-13, atol=1e-13 * STATE_SCALE, t_eval=times)
    plant = PlantSimulation(vehicle, point.state)
    ours = []
    for _ in range(steps):
        plant.step(inputs, communication_step)
        ours.append(plant.state)
    error = np.max(np.abs(np.array(ours) - reference.y.T), axis=0)
    print(f"largest error per state: {error}")
    assert np.all(error < TOLERANCE), error
    assert math.degrees(max(abs(x[3]) for x in ours)) > 5.0  # the trajectory really left trim


def test_trim_is_held(vehicle):
    point = trim(vehicle)
    plant = PlantSimulation(vehicle, point.state)
    for _ in range(10_000):
        plant.step(point.inputs, 1e-3)
    np.testing.assert_allclose(plant.state, point.state, rtol=0, atol=1e-9)


def test_non_finite_input_is_refused_and_state_kept(vehicle):
    point = trim(vehicle)
    plant = PlantSimulation(vehicle, point.state)
    for bad in (float("nan"), float("inf")):
        with pytest.raises(InvalidInputError, match=r"delta_e = (nan|inf)"):
            plant.step((point.inputs[0], bad), 1e-3)
    assert plant.state == point.state


def test_a_step_far_below_the_substep_is_one_substep_and_a_huge_one_is_refused(vehicle):
    point = trim(vehicle)
    plant = PlantSimulation(vehicle, point.state)
    plant.step(point.inputs, 1e-13)  # one substep of 1e-13 s (not zero substeps and a division by zero)
    np.testing.assert_allclose(plant.state, point.state, rtol=0, atol=1e-9)
    with pytest.raises(InvalidInputError, match=r"step size = 1e\+300 s needs more than 1e\+09 substeps"):
        plant.step(point.inputs, 1e300)


def test_alpha_beyond_limit_refuses_step_and_keeps_last_state(vehicle):
    point = trim(vehicle)
    plant = PlantSimulation(vehicle, point.state, alpha_limit=math.radians(3.0))
    inputs = _open_loop_inputs(point)
    with pytest.raises(EnvelopeError, match=r"alpha = .* beyond the limit"):
        for _ in range(20_000):
            last = plant.state
            plant.step(inputs, 1e-3)
    assert plant.state == last
    assert abs(plant.state[3]) <= math.radians(3.0)


def test_negative_alpha_beyond_the_limit_is_refused(vehicle):
    """The limit is on |alpha|: a nose-down excursion is refused like a nose-up one."""
    point = trim(vehicle)
    plant = PlantSimulation(vehicle, point.state, alpha_limit=math.radians(3.0))
    inputs = (point.inputs[0], point.inputs[1] - 2e-5)  # elevator nose down: the unstable mode drives alpha < 0
    with pytest.raises(EnvelopeError, match=r"alpha = -.* beyond the limit"):
        for _ in range(40_000):
            last = plant.state
            plant.step(inputs, 1e-3)
    assert plant.state == last and plant.state[3] < 0.0
    with pytest.raises(InvalidParameterError, match=r"initial state: alpha = -0.1 rad is beyond the limit"):
        PlantSimulation(vehicle, (*point.state[:3], -0.1, *point.state[4:]), alpha_limit=math.radians(3.0))


def test_descent_below_ground_is_refused(vehicle):
    # 100 ft up, diving at 30 deg: the ground is 0.013 s away
    state = (15_000.0, -math.radians(30), 100.0, 0.03, 0.0, 0.2, 0.0)
    plant = PlantSimulation(vehicle, state, alpha_limit=math.pi / 2)
    with pytest.raises(EnvelopeError, match=r"h = -.* below ground"):
        plant.step((0.2, 0.0), 0.1)
    assert plant.state == state


def test_non_positive_speed_is_refused(vehicle):
    with pytest.raises(InvalidParameterError, match=r"V = -1.0 ft/s must be > 0"):
        PlantSimulation(vehicle, (-1.0, 0.0, 110_000.0, 0.03, 0.0, 0.2, 0.0))
    # climbing vertically at 10 ft/s with the engine off: gravity stops it within 0.32 s
    state = (10.0, math.pi / 2, 110_000.0, 0.0, 0.0, 0.0, 0.0)
    plant = PlantSimulation(vehicle, state, alpha_limit=math.pi / 2)
    with pytest.raises(EnvelopeError, match=r"V = -.* ft/s must be > 0"):
        plant.step((0.0, 0.0), 1.0)
    assert plant.state == state


@pytest.mark.parametrize("field, value", [("mass", 0.0), ("pitch_inertia", -1.0), ("engine_frequency", math.nan),
                                          ("engine_damping", -0.1), ("coefficient_set", "cubic")])
def test_invalid_vehicle_parameters_are_refused(field, value):
    with pytest.raises(InvalidParameterError, match=field):
        VehicleParameters(**{field: value}).check()
