"""The seed's section-5 result in the direct loop over the cores (plant treated as unknown), pinned.

|h - h_d| < 1 ft for t >= 25 s and |V - V_d| < 1 ft/s for t >= 20 s over 60 s, every
state inside the seed's workspace, the commands inside the actuators' limits and
free of chatter; the baselines, the integral option, a perturbed vehicle and a
second flight condition. Each figure is pinned to what was measured (README):
a 5 % change of either tracking error fails.
"""
import math

import numpy as np
import pytest

from hypersonic_cosim.closed_loop.metrics import CHATTER_LIMIT, of_direct

#: measured on the paper scenario, actuator limits on (20 deg, 100 deg/s, beta_c in [0, 1])
#: name: (max |V - V_d| t >= 20 s [ft/s], max |h - h_d| t >= 25 s [ft], max |delta_e| [deg],
#:        largest beta_c [-], time limited [s])
MEASURED = {
    "adaptive": (0.4791, 0.06299, 8.526, 0.7588, 0.162),
    "known": (1.315, 0.1763, 12.00, 0.6812, 0.205),
    "frozen": (33.61, 4.384, 8.526, 0.2892, 0.089),
    "integral": (0.05207, 0.01195, 10.50, 0.8723, 0.220),
    "perturbed": (0.5072, 0.08603, 8.677, 0.8559, 0.178),
    "mach12_100kft": (0.5313, 0.01643, 8.982, 0.7397, 0.088),
}
#: the elevator's step-to-step change after 20 s [deg], measured: 5.7e-5 to 9.1e-5
CHATTER_MEASURED = 1e-4
PIN = 0.05


@pytest.fixture
def figures(direct_runs):
    return {name: of_direct(direct_runs[name]) for name in MEASURED}


@pytest.mark.parametrize("name", list(MEASURED))
def test_tracking_figures_are_pinned(figures, name):
    f = figures[name]
    print(f"{name}: {f}")
    velocity, altitude = MEASURED[name][:2]
    assert f["velocity_error"] == pytest.approx(velocity, rel=PIN)
    assert f["altitude_error"] == pytest.approx(altitude, rel=PIN)


@pytest.mark.parametrize("name", ["adaptive", "integral", "perturbed", "mach12_100kft"])
def test_the_adaptive_loop_meets_the_spec(direct_runs, figures, name):
    assert figures[name]["velocity_error"] < 1.0 and figures[name]["altitude_error"] < 1.0
    assert direct_runs[name]["time"][-1] == pytest.approx(60.0) and "failure" not in direct_runs[name]


def test_the_integral_option_beats_the_paper(figures):
    """Issue 9, item 4: 0.1 ft/s and 0.1 ft with the actuator limits on (the paper's law: about 0.48 ft/s)."""
    assert figures["integral"]["velocity_error"] <= 0.1 and figures["integral"]["altitude_error"] <= 0.1
    assert figures["adaptive"]["velocity_error"] > 0.1  # the paper's law alone does not: the option is needed


def test_baselines(figures):
    """The known model tracks h, and V to the boundary layer's offset (README: 1.3 ft/s with Phi = 10, its
    S_e^T (f + v) smaller than the adaptive estimate's); without adaptation the same law does not track."""
    assert figures["known"]["altitude_error"] < 1.0
    assert figures["frozen"]["velocity_error"] > 10.0  # V settles tens of ft/s below the command


@pytest.mark.parametrize("name", list(MEASURED))
def test_commands_stay_inside_the_actuators_and_do_not_chatter(figures, name):
    f = figures[name]
    max_elevator, max_throttle, time_limited = MEASURED[name][2:]
    assert f["max_elevator_deg"] == pytest.approx(max_elevator, rel=PIN) and f["max_elevator_deg"] <= 20.0
    assert f["max_elevator_rate_deg_s"] <= 100.0 * (1 + 1e-9)  # the rate limit, never more
    assert 0.0 <= f["throttle_min"] and f["throttle_max"] == pytest.approx(max_throttle, rel=PIN)
    assert f["throttle_max"] <= 1.0
    assert f["time_limited_s"] == pytest.approx(time_limited, rel=PIN, abs=2e-3)  # 2 steps of 1 ms
    assert f["chatter_deg"] < CHATTER_MEASURED < CHATTER_LIMIT


def test_limits_are_met_only_in_the_first_second(direct_runs):
    """The command is held by a limit only in the opening transient (the sine's 31 ft/s initial climb-rate
    error with untrained networks), never in the steady phase the spec judges."""
    result = direct_runs["adaptive"]
    limited_times = result["time"][result["limited"] != 0]
    assert limited_times.size and limited_times.max() < 1.0


def test_states_stay_in_the_workspace(direct_runs):
    result = direct_runs["adaptive"]
    V_0, h_0 = result["V"][0], result["h"][0]
    assert np.abs(result["V"] - V_0).max() < 100.0
    assert np.abs(result["h"] - h_0).max() < 300.0
    assert np.abs(result["alpha"]).max() < math.radians(10.0)
    assert np.abs(result["gamma"]).max() < math.radians(30.0)
