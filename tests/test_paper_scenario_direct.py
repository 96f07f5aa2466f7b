"""The seed's section-5 result in the direct loop over the cores (plant treated as unknown).

|h - h_d| < 1 ft for t >= 25 s and |V - V_d| < 1 ft/s for t >= 20 s over 60 s, every
state inside the seed's workspace; and the two baselines the README reports.
"""
import math

import numpy as np
import pytest


@pytest.fixture
def runs(direct_runs):
    return direct_runs


def _errors(result):
    t = result["time"]
    return (np.abs(result["V"] - result["V_d"])[t >= 20.0].max(), np.abs(result["h"] - result["h_d"])[t >= 25.0].max())


def test_adaptive_controller_meets_the_tracking_spec(runs):
    result = runs["adaptive"]
    velocity_error, altitude_error = _errors(result)
    print(f"adaptive: max |V - V_d| (t >= 20 s) = {velocity_error:.4g} ft/s, "
          f"max |h - h_d| (t >= 25 s) = {altitude_error:.4g} ft")
    assert velocity_error < 1.0 and altitude_error < 1.0
    assert result["time"][-1] == pytest.approx(60.0)


def test_states_stay_in_the_workspace(runs):
    result = runs["adaptive"]
    V_0, h_0 = result["V"][0], result["h"][0]
    assert np.abs(result["V"] - V_0).max() < 100.0
    assert np.abs(result["h"] - h_0).max() < 300.0
    assert np.abs(result["alpha"]).max() < math.radians(10.0)
    assert np.abs(result["gamma"]).max() < math.radians(30.0)


def test_baselines(runs):
    """Known model (exact f and mu) also tracks; without adaptation the same law does not."""
    known, frozen = _errors(runs["known"]), _errors(runs["frozen"])
    print(f"known model: {known}; no adaptation: {frozen}")
    assert known[0] < 1.0 and known[1] < 1.0
    assert frozen[0] > 10.0  # V settles tens of ft/s below the command
