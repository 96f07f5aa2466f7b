"""The winged-cone controller's design constants against the plant they are for (Assumption 1, docs/derivation.md 9).

S^T B S >= b ||S||^2 needs lambda_min((B + B^T)/2) >= b over the workspace: checked at
every flight condition of the envelope grid that trims, below stoichiometric fuelling
(beta < 1, where the throttle limit beta_c <= 1 keeps the engine but for its lag's overshoot).
"""
import itertools
import math

import numpy as np
import pytest

from hypersonic_cosim.closed_loop.envelope import ALTITUDES, MACHS
from hypersonic_cosim.fmu_controller.description import winged_cone
from hypersonic_cosim.fmu_plant.derivatives import input_output_form
from hypersonic_cosim.fmu_plant.errors import PlantError
from hypersonic_cosim.fmu_plant.trim import trim
from hypersonic_cosim.fmu_plant.vehicle import VehicleParameters

#: the workspace about each trim: V [ft/s], h [ft], alpha [deg], q [rad/s], beta [-]
WORKSPACE = dict(dV=(-100.0, 0.0, 100.0), dh=(-300.0, 0.0, 300.0), dalpha=(-2.0, 0.0, 2.0, 4.0),
                 q=(-0.05, 0.0, 0.05), beta=(0.0, 0.5, 0.99))
#: measured: the smallest lambda_min over it, at Mach 12 / 120,000 ft, alpha = trim + 4 deg [ft/s4]
SMALLEST = 301.7


def _lambda_min(vehicle, state):
    B = np.array(input_output_form(state, vehicle)[1])
    return np.linalg.eigvalsh((B + B.T) / 2).min()


def _smallest_over_the_workspace(vehicle, point):
    smallest = math.inf
    for dV, dh, dalpha, q, beta in itertools.product(*WORKSPACE.values()):
        x = list(point.state)
        x[0] += dV
        x[2] += dh
        x[3] += math.radians(dalpha)
        x[4], x[5] = q, beta
        smallest = min(smallest, _lambda_min(vehicle, x))
    return smallest


def _trims(vehicle):
    """{(Mach, altitude [ft]): the trim} at every condition of the envelope grid that trims (11: not Mach 10 at
    120,000 ft)."""
    trims = {}
    for mach, altitude in itertools.product(MACHS, ALTITUDES):
        try:
            trims[mach, altitude] = trim(vehicle, mach, altitude)
        except PlantError:
            continue
    return trims


def test_b_is_below_the_plants_gain_over_the_envelope():
    vehicle, params = VehicleParameters(), winged_cone().parameters()
    smallest = {where: _smallest_over_the_workspace(vehicle, point) for where, point in _trims(vehicle).items()}
    assert len(smallest) == 11
    lowest = min(smallest.values())
    assert lowest == pytest.approx(SMALLEST, rel=1e-3) and min(smallest, key=smallest.get) == (12.0, 120_000.0)
    assert params.b < lowest and params.b > 2 * (params.delta_mu + params.eps_mu) + params.Delta


def test_above_stoichiometric_the_gain_falls_below_b():
    """beta >= 1: the thrust slope falls from 0.02576 to 0.00336 per unit beta (7.7 x), and lambda_min with it;
    the README says so beside the choice of b."""
    vehicle, params = VehicleParameters(), winged_cone().parameters()
    point = trim(vehicle, 15.0, 110_000.0)
    below, above = list(point.state), list(point.state)
    below[5], above[5] = 0.99, 1.0
    assert _lambda_min(vehicle, below) > params.b > _lambda_min(vehicle, above)


def test_the_linear_feedback_keeps_the_lyapunov_derivative_negative_at_every_trimmed_condition():
    """Section 17: with K = diag(k_lin) the PD terms give V' its -S^T (k_PD I + (B K + K B^T) / (2 b)) S; from
    the winged cone's input-output form at trim, that matrix's smallest eigenvalue is at least 0.985 1/s at the
    default k_lin at every condition that trims, and it is positive definite up to k_lin,h = 39 1/s (not at 40:
    Mach 10 / 100,000 ft's B_12 = -147 against B_22 = 1,063 ft/s4 per rad)."""
    vehicle, p = VehicleParameters(), winged_cone().parameters()
    assert p.k_lin == (0.0, 0.6)
    gains = [np.array(input_output_form(np.array(point.state), vehicle)[1]) for point in _trims(vehicle).values()]
    assert len(gains) == 11

    def smallest(k_lin):
        matrices = [p.k_pd * np.eye(2) + (B @ np.diag(k_lin) + (B @ np.diag(k_lin)).T) / (2.0 * p.b) for B in gains]
        return min(np.linalg.eigvalsh(M).min() for M in matrices)

    assert smallest(p.k_lin) == pytest.approx(0.985, abs=5e-4)
    assert smallest((0.0, 39.0)) > 0.0 > smallest((0.0, 40.0))
