"""The plant's constants against the sources (docs/plant-model.md, the seed's section 5): each one pinned.

A changed constant of the model fails here even where its effect on a trajectory is small.
"""
import math

import numpy as np
import pytest

from hypersonic_cosim.fmu_plant import scalar_ops
from hypersonic_cosim.fmu_plant.aerodynamics import mach15_fit, mach_dependent
from hypersonic_cosim.fmu_plant.atmosphere import DENSITY_SCALE_HEIGHT, SEA_LEVEL_DENSITY, density, speed_of_sound
from hypersonic_cosim.fmu_plant.dynamics import EARTH_MU, EARTH_RADIUS
from hypersonic_cosim.fmu_plant.vehicle import VehicleParameters

#: docs/plant-model.md, "Constants" (m, I_yy, S, c, c_e) and the engine's usual zeta, w_n
SOURCE = dict(mass=9375.0, pitch_inertia=7.0e6, reference_area=3603.0, mean_chord=80.0,
              elevator_effectiveness=0.0292, engine_damping=0.7, engine_frequency=5.0)


def test_vehicle_constants_are_the_sources():
    vehicle = VehicleParameters()
    assert {name: getattr(vehicle, name) for name in SOURCE} == SOURCE
    assert (vehicle.density_factor, vehicle.lift_factor, vehicle.drag_factor, vehicle.moment_factor,
            vehicle.thrust_factor) == (1.0,) * 5  # the nominal model
    assert vehicle.coefficient_set == "mach_dependent"  # the seed's set


def test_earth_and_atmosphere_are_the_sources():
    assert (EARTH_RADIUS, EARTH_MU) == (20_903_500.0, 1.39e16)
    assert (SEA_LEVEL_DENSITY, DENSITY_SCALE_HEIGHT) == (0.00238, 24_000.0)
    assert density(110_000.0, math) == pytest.approx(2.4325e-5, rel=1e-4)  # docs/plant-model.md: 2.4325e-5 slug/ft3
    assert speed_of_sound(110_000.0) == pytest.approx(1004.019, abs=1e-9)  # 8.99e-9 h^2 - 9.16e-4 h + 996


def _plant_md_mach_dependent(alpha, mach, beta, delta_e, c_e):
    """docs/plant-model.md's Mach-dependent set, written out again from the page."""
    c_l = alpha * (0.493 + 1.91 / mach)
    c_d = 0.0082 * (171 * alpha**2 + 1.15 * alpha + 1) * (0.0012 * mach**2 - 0.054 * mach + 1)
    c_t = 0.0105 * (1 + 17 / mach) * ((1 + 0.15) * beta if beta < 1 else 1 + 0.15 * beta)
    c_m_alpha = 1e-4 * (0.06 - math.exp(-mach / 3)) * (-6565 * alpha**2 + 6875 * alpha + 1)
    c_m_q_rate = (-0.025 * mach + 1.37) * (-6.83 * alpha**2 + 0.303 * alpha - 0.23)
    return c_l, c_d, c_t, c_m_alpha, c_m_q_rate, c_e * (delta_e - alpha)


@pytest.mark.parametrize("alpha, mach, beta, delta_e", [(0.03, 15.0, 0.17, -0.007), (-0.1, 12.0, 0.9, 0.2),
                                                        (0.17, 18.0, 1.3, -0.3)])
def test_mach_dependent_coefficients_are_plant_md(alpha, mach, beta, delta_e):
    ours = mach_dependent(alpha, mach, beta, delta_e, 0.0292, scalar_ops)
    assert ours == pytest.approx(_plant_md_mach_dependent(alpha, mach, beta, delta_e, 0.0292), rel=1e-13, abs=1e-16)


def _quadratic(coefficient_set, index):
    """(a2, a1, a0) of one coefficient of a set, as a polynomial in alpha at Mach 15 (exact from 3 points)."""
    alphas = np.array([-0.1, 0.0, 0.1])
    values = [coefficient_set(a, 15.0, 0.5, 0.0, 0.0292, scalar_ops)[index] for a in alphas]
    return np.polyfit(alphas, values, 2)


@pytest.mark.parametrize("index, name", [(0, "C_L"), (1, "C_D"), (3, "C_M(alpha)"), (4, "C_M(q) / (c q / 2V)")])
def test_mach15_fit_is_the_mach_dependent_set_at_mach_15_as_published(index, name):
    """docs/plant-model.md: the fit is the Mach-dependent set at M = 15 with each polynomial coefficient rounded for
    publication (-0.035 for -0.034966 is the coarsest: 0.1 %); every coefficient agrees to 0.2 %."""
    fit, full = _quadratic(mach15_fit, index), _quadratic(mach_dependent, index)
    for ours, theirs in zip(fit, full):
        assert ours == pytest.approx(theirs, rel=2e-3, abs=1e-12), (name, fit, full)
