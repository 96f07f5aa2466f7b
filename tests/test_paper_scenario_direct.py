"""The seed's section-5 result in the direct loop over the cores (plant treated as unknown), pinned.

|h - h_d| < 1 ft for t >= 25 s and |V - V_d| < 1 ft/s for t >= 20 s over 60 s, every
state inside the seed's workspace, the commands inside the actuators' limits and
free of chatter; the baselines, the paper's law (the default's options off), a
perturbed vehicle and a second flight condition. Each figure is pinned to what was measured (README):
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
    "adaptive": (0.03392, 0.01315, 0.7645, 0.8144, 0.004),
    "known": (1.810, 0.2412, 0.7445, 0.5932, 0.004),
    "frozen": (4.728, 0.1828, 0.7810, 0.4573, 0.004),
    "papers_law": (0.4791, 0.06299, 8.526, 0.7588, 0.162),
    "perturbed": (0.03745, 0.01649, 1.087, 0.9156, 0.006),
    "mach12_100kft": (0.04089, 0.002307, 1.062, 0.7881, 0.001),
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


@pytest.mark.parametrize("name", ["adaptive", "papers_law", "perturbed", "mach12_100kft"])
def test_the_adaptive_loop_meets_the_spec(direct_runs, figures, name):
    assert figures[name]["velocity_error"] < 1.0 and figures[name]["altitude_error"] < 1.0
    assert direct_runs[name]["time"][-1] == pytest.approx(60.0) and "failure" not in direct_runs[name]


def test_the_default_beats_the_papers_law(figures):
    """Issue 9, item 4: 0.1 ft/s and 0.1 ft with the actuator limits on, which the default's integral term gives
    (the paper's law: about 0.48 ft/s)."""
    assert figures["adaptive"]["velocity_error"] <= 0.1 and figures["adaptive"]["altitude_error"] <= 0.1
    assert figures["papers_law"]["velocity_error"] > 0.1  # the paper's law alone does not: the options are needed


def test_baselines(figures):
    """The known model tracks h, and V to 1.8 ft/s (its S_e^T (f + v) smaller than the adaptive estimate's, the
    integral term holds the trim there at a larger S); without adaptation the same law misses V by 4.7 ft/s."""
    assert figures["known"]["altitude_error"] < 1.0 < figures["known"]["velocity_error"]
    assert figures["frozen"]["velocity_error"] > 4.0  # the integral term alone leaves V ft/s below the command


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
    """The command is held by a limit only in the opening transient (4 ms, where the paper's law's, with the
    sine's 31 ft/s initial climb-rate error and no blend, took 0.162 s), never in the steady phase the spec
    judges."""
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
