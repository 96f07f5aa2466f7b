"""The plant's actuators: elevator deflection and rate limits, the throttle command's range."""
import math
from dataclasses import replace

import pytest

from hypersonic_cosim.fmu_plant.actuators import Actuators
from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
from hypersonic_cosim.fmu_plant.errors import InvalidParameterError
from hypersonic_cosim.fmu_plant.simulation import PlantSimulation

STEP = 1e-3  # s, = the default largest substep: one applied deflection per step


def test_defaults_are_a_vehicles():
    """20 deg, 100 deg/s, beta_c in [0, 1]: no negative thrust, at most stoichiometric fuelling."""
    assert Actuators() == Actuators(math.radians(20.0), math.radians(100.0), 0.0, 1.0)


def test_elevator_follows_a_step_at_the_rate_limit_then_holds():
    point, plant = PlantConfiguration().start()
    start = point.inputs[1]
    assert plant.elevator == start  # the trim's deflection, before any command
    command = start + math.radians(10.0)
    for k in range(1, 151):
        plant.step((point.inputs[0], command), STEP)
        # 100 deg/s: the deflection moves 0.1 deg per 1 ms until it reaches the command
        assert plant.elevator == pytest.approx(min(command, start + math.radians(100.0) * k * STEP), abs=1e-15)


def test_commands_beyond_the_deflection_limit_are_clipped():
    point, plant = PlantConfiguration(actuators=Actuators(elevator_rate_limit=1e3)).start()
    plant.step((point.inputs[0], math.radians(30.0)), STEP)
    assert plant.elevator == math.radians(20.0)
    plant.step((point.inputs[0], -math.radians(45.0)), STEP)
    assert plant.elevator == -math.radians(20.0)


def test_the_dynamics_see_the_applied_deflection():
    """A rate-limited step equals, to the bit, a plant fed the staircase the rate limit applies."""
    point, limited = PlantConfiguration().start()
    _, free = PlantConfiguration(actuators=Actuators(elevator_rate_limit=1e6)).start()
    command = point.inputs[1] + math.radians(5.0)
    for _ in range(100):
        limited.step((point.inputs[0], command), STEP)
        free.step((point.inputs[0], limited.elevator), STEP)
        assert limited.state == free.state
    assert limited.elevator == pytest.approx(command, abs=1e-15)


@pytest.mark.parametrize("command, applied", [(-0.5, 0.0), (1.7, 1.0)])
def test_throttle_commands_outside_the_range_reach_the_engine_clipped(command, applied):
    point, outside = PlantConfiguration().start()
    _, inside = PlantConfiguration().start()
    for _ in range(200):
        outside.step((command, point.inputs[1]), STEP)
        inside.step((applied, point.inputs[1]), STEP)
    assert outside.throttle == applied and outside.state == inside.state


def test_a_throttle_cut_undershoots_zero_by_the_engine_lag_only():
    """beta_c never below 0 reaches the engine; beta, a second-order lag (zeta = 0.7), undershoots a cut from
    trim to 0 by the lag's overshoot, 4.6 % of the step (README: thrust then dips to -4.6 % of trim thrust;
    in the paper scenario beta stays >= 0.047)."""
    point, plant = PlantConfiguration().start()
    lowest = math.inf
    for _ in range(10_000):
        plant.step((-1.0, point.inputs[1]), STEP)
        lowest = min(lowest, plant.state[5])
    overshoot = math.exp(-0.7 * math.pi / math.sqrt(1 - 0.7**2))  # of a step of a second-order lag
    assert lowest == pytest.approx(-overshoot * point.inputs[0], rel=2e-3)


@pytest.mark.parametrize("changes, reason", [
    (dict(elevator_limit=0.0), "elevator_limit = 0.0 must be > 0"),
    (dict(elevator_rate_limit=-1.0), "elevator_rate_limit = -1.0 must be > 0"),
    (dict(throttle_min=1.0), "throttle range [1.0, 1.0] must satisfy 0 <= throttle_min < throttle_max"),
    (dict(throttle_max=math.nan), "throttle_max = nan must be finite"),
])
def test_invalid_actuators_are_refused(changes, reason):
    with pytest.raises(InvalidParameterError) as error:
        PlantConfiguration(actuators=replace(Actuators(), **changes)).start()
    assert str(error.value) == reason


def test_a_trim_the_actuators_cannot_hold_is_refused():
    with pytest.raises(InvalidParameterError, match=r"the trim's throttle command 0\.17\d+ is outside"):
        PlantConfiguration(actuators=Actuators(throttle_max=0.1)).start()
    point, _ = PlantConfiguration().start()
    with pytest.raises(InvalidParameterError, match="initial elevator deflection 0.5 rad is beyond elevator_limit"):
        PlantSimulation(PlantConfiguration().vehicle, point.state, elevator=0.5)
