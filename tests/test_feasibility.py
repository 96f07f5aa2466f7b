"""What a maneuver asks of the vehicle (hypersonic_cosim.closed_loop.feasibility) against the trim, the loop
that flies it and the thrust law by hand."""
from dataclasses import replace

import numpy as np
import pytest

from hypersonic_cosim.closed_loop import direct
from hypersonic_cosim.closed_loop.feasibility import SPACING, InfeasibleError, asked, flight_path, pull_up
from hypersonic_cosim.closed_loop.scenario import Scenario, at_flight_condition
from hypersonic_cosim.fmu_plant.dynamics import forces
from hypersonic_cosim.fmu_plant.trim import trim


def _maneuver(mach, altitude, **reference):
    s = at_flight_condition(Scenario(), mach, altitude)
    return replace(s, reference=replace(s.reference, **reference))


def test_level_flight_asks_the_trim_all_along():
    """No maneuver at Mach 12 / 110,000 ft: every sample is the trim, solved by the plant's own Newton method."""
    s = _maneuver(12.0, 110_000.0, altitude_amplitude=0.0, velocity_step=0.0)
    point = trim(s.vehicle, 12.0, 110_000.0)
    times, alpha, beta, delta_e = asked(s, 2.0)
    assert times == pytest.approx(np.arange(0.0, 2.0 + SPACING / 2, SPACING), abs=1e-12)
    assert np.abs(alpha - point.state[3]).max() < 1e-10
    assert np.abs(beta - point.inputs[0]).max() < 1e-9
    assert np.abs(delta_e - point.inputs[1]).max() < 1e-10


def test_the_flight_path_of_a_climb_at_constant_speed():
    """h' = V sin gamma, h'' = V cos(gamma) gamma' at V' = 0: 300 ft/s at 15,000 ft/s, 9.9 ft/s2."""
    V, gamma, V_dot, gamma_dot = flight_path((15_000.0, 0.0), (0.0, 300.0, 9.9))
    assert (V, V_dot) == (15_000.0, 0.0)
    assert gamma == pytest.approx(np.arcsin(0.02), rel=1e-15)
    assert gamma_dot == pytest.approx(9.9 / (15_000.0 * np.cos(gamma)), rel=1e-15)


def test_a_pull_up_no_solve_finds_names_its_residual():
    """A flight path the equations cannot meet (gamma' not a number) is refused with the residual, in units."""
    s = _maneuver(15.0, 110_000.0)
    with pytest.raises(InfeasibleError, match=r"no pull-up at V = 15060.3 ft/s, h = 110000 ft, gamma' = nan rad/s: "
                                              r"the residual V' .* ft/s2, gamma' nan rad/s, q' .* rad/s2"):
        pull_up(s.vehicle, s.reference.V_0, 110_000.0, 0.0, 0.0, float("nan"), (0.03, 0.18, -0.007))


def test_a_loop_that_tracks_flies_what_the_pull_up_asks():
    """The +-300 ft sine at Mach 15 / 110,000 ft, which the law tracks within 0.1 ft, in the direct loop: from
    25 s the flown alpha is the asked one within 0.002 deg (measured 0.0009 deg of a 5.03 deg swing) and the
    engine's beta within 0.003 (0.0014 of 0.156); the elevator within 0.12 deg (0.082 of 0.92 deg: the
    quasi-steady pull-up leaves out q' = alpha'' and the pitch damping of alpha')."""
    s = _maneuver(15.0, 110_000.0, altitude_amplitude=300.0)
    flown = direct.run(replace(s, duration=60.0))
    times, alpha, beta, delta_e = asked(s, 60.0)
    judged = times >= 25.0
    at = np.searchsorted(np.asarray(flown["time"]), times[judged] - 1e-9)
    assert np.degrees(np.abs(np.asarray(flown["alpha"])[at] - alpha[judged])).max() < 0.002
    assert np.abs(np.asarray(flown["beta"])[at] - beta[judged]).max() < 0.003
    assert np.degrees(np.abs(np.asarray(flown["delta_e"])[at] - delta_e[judged])).max() < 0.12
    assert np.degrees(np.ptp(alpha[judged])) == pytest.approx(5.03, rel=0.01)


def test_a_step_beyond_full_thrust_asks_its_multiple_of_full_thrust():
    """V +200 ft/s at Mach 15 / 110,000 ft asks 1.80 times full thrust at the step's peak acceleration: beta
    above 1 is the thrust asked over full thrust's, T(beta) / T(1), by the thrust law below full thrust
    carried on (thrust proportional to beta), from the plant's forces at the asked alpha and elevator."""
    s = _maneuver(15.0, 110_000.0, altitude_amplitude=0.0, velocity_step=200.0, velocity_step_time=5.0)
    times, alpha, beta, delta_e = asked(s, 12.0)
    k = int(np.argmax(beta))
    velocity, altitude = s.reference.commands()
    V, gamma, V_dot, _ = flight_path(velocity.derivatives(times[k]), altitude.derivatives(times[k]))
    state = (V, gamma, altitude.derivatives(times[k])[0], alpha[k], 0.0, 1.0, 0.0)
    _, drag, full_thrust, *_ = forces(state, (1.0, delta_e[k]), s.vehicle)
    # V' = (T cos alpha - D) / m - mu_E sin(gamma) / r^2 with gamma = 0 on a level step
    needed = (s.vehicle.mass * V_dot + drag) / np.cos(alpha[k])
    assert gamma == 0.0
    assert beta[k] == pytest.approx(needed / full_thrust, rel=1e-9)
    assert beta[k] == pytest.approx(1.80, rel=0.01)


def test_a_sine_asking_less_than_the_protection_flies_and_one_asking_more_is_held():
    """The +-300 ft sine at Mach 10 / 110,000 ft asks 9.49 deg, under the protection's 9.6: the default law
    flies it within the spec (0.887 ft/s, 0.178 ft, alpha at most 9.497 deg: the asked 9.49 and what the
    elevator's transients add). At 9.3 deg, under what it asks, the protection holds alpha (9.33 deg) and
    trades the altitude error for it (3.2 ft through the FMUs, the same bits)."""
    s = _maneuver(10.0, 110_000.0, altitude_amplitude=300.0, velocity_step=0.0)
    _, alpha, _, _ = asked(s, 60.0)
    assert np.degrees(alpha.max()) == pytest.approx(9.49, abs=0.005)
    assert alpha.max() < s.controller.protection_limit
    for limit, V_error, h_error, flown in ((s.controller.protection_limit, 0.887, 0.178, 9.497),
                                           (np.radians(9.3), None, 3.2, 9.33)):
        run = direct.run(replace(s, controller=replace(s.controller, protection_limit=limit)))
        t = np.asarray(run["time"])
        assert np.abs(np.asarray(run["h"]) - run["h_d"])[t >= 25.0].max() == pytest.approx(h_error, rel=0.02)
        if V_error is not None:
            assert np.abs(np.asarray(run["V"]) - run["V_d"])[t >= 20.0].max() == pytest.approx(V_error, rel=0.02)
        assert np.degrees(np.abs(run["alpha"]).max()) == pytest.approx(flown, abs=0.005)
