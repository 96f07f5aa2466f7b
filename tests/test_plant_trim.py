"""Trim and linearisation of the plant against docs/plant-model.md's published values."""
import numpy as np
import pytest

from hypersonic_cosim.fmu_plant.aerodynamics import COEFFICIENT_SETS
from hypersonic_cosim.fmu_plant.derivatives import jacobians
from hypersonic_cosim.fmu_plant.dynamics import rates
from hypersonic_cosim.fmu_plant.errors import InvalidParameterError
from hypersonic_cosim.fmu_plant.trim import trim
from hypersonic_cosim.fmu_plant.vehicle import VehicleParameters

# docs/plant-model.md: "Expect about alpha 0.0312 rad, beta 0.176, delta_e -0.0069 rad" at
# V_0 = 15,060 ft/s (Mach 15 with a(110,000 ft) = 1004.0 ft/s), h_0 = 110,000 ft
PUBLISHED_TRIM = {"alpha": (0.0312, 5e-5), "beta": (0.176, 5e-4), "delta_e": (-0.0069, 5e-5)}


@pytest.fixture(params=list(COEFFICIENT_SETS))
def vehicle(request):
    return VehicleParameters(coefficient_set=request.param)


def test_trim_residuals_below_1e_9(vehicle):
    point = trim(vehicle)
    V_dot, gamma_dot, _, _, q_dot, _, _ = rates(point.state, point.inputs, vehicle)
    assert max(abs(V_dot), abs(gamma_dot), abs(q_dot)) < 1e-9
    assert point.residual == pytest.approx((V_dot, gamma_dot, q_dot), abs=0)


def test_trim_matches_published_values(vehicle):
    point = trim(vehicle)
    V, gamma, h, alpha, q, beta, beta_dot = point.state
    assert V == pytest.approx(15060.0, abs=0.5)
    assert (gamma, q, beta_dot, h) == (0.0, 0.0, 0.0, 110_000.0)
    assert point.inputs[0] == beta  # engine at rest
    for name, value in (("alpha", alpha), ("beta", beta), ("delta_e", point.inputs[1])):
        expected, tolerance = PUBLISHED_TRIM[name]
        assert value == pytest.approx(expected, abs=tolerance), name


@pytest.mark.parametrize("mach, altitude", [(15.0, 110_000.0), (12.0, 100_000.0), (18.0, 120_000.0)])
def test_newton_trim_agrees_with_scipy_root(vehicle, mach, altitude):
    """The plant's own Newton solve against scipy.optimize.root (hybr) on the same residual."""
    from scipy.optimize import root
    point = trim(vehicle, mach, altitude)
    V = point.state[0]

    def residual(z):
        return np.take(rates((V, 0.0, altitude, z[0], 0.0, z[1], 0.0), (z[1], z[2]), vehicle), (0, 1, 4))

    theirs = root(residual, (0.0315, 0.183, -0.0066), method="hybr", options={"xtol": 1e-14})
    ours = (point.state[3], point.state[5], point.inputs[1])
    np.testing.assert_allclose(ours, theirs.x, rtol=1e-9, atol=1e-12)


def test_no_trim_is_refused_with_the_residual():
    reason = (r"no trim at Mach 10, 120,000 ft: Newton's method left the residual V' = -0.00841 ft/s2, "
              r"gamma' = -0.000274 rad/s, q' = -0.00293 rad/s2 \(each must be within \+-1e-09\)")
    with pytest.raises(InvalidParameterError, match=reason):
        trim(VehicleParameters(), 10.0, 120_000.0)


def test_often_quoted_trim_is_not_a_trim():
    """docs/plant-model.md: (0.0315, 0.183, -0.0066) is not an exact trim of these equations."""
    vehicle = VehicleParameters()
    x = (15 * 1004.019, 0.0, 110_000.0, 0.0315, 0.0, 0.183, 0.0)
    V_dot, gamma_dot, *_ = rates(x, (0.183, -0.0066), vehicle)
    assert abs(V_dot) > 1e-2 or abs(gamma_dot) > 1e-5


def test_both_coefficient_sets_agree_at_mach_15():
    """The constant set is the Mach-dependent set at M = 15, rounded: their trims nearly coincide."""
    a, b = (trim(VehicleParameters(coefficient_set=name)) for name in COEFFICIENT_SETS)
    np.testing.assert_allclose(a.state, b.state, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(a.inputs, b.inputs, rtol=1e-3, atol=1e-5)


def test_short_period_is_statically_unstable(vehicle):
    """One real eigenvalue > 0 whose mode is the short period (alpha and q dominated)."""
    point = trim(vehicle)
    A, _ = jacobians(point.state, point.inputs, vehicle)
    values, vectors = np.linalg.eig(A)
    # scale rows to comparable units so the mode shape compares state by state
    scale = np.array([1e-3, 1.0, 1e-4, 1.0, 1.0, 1.0, 1.0])
    unstable = [i for i, v in enumerate(values) if v.real > 0.1]
    assert len(unstable) == 1
    i = unstable[0]
    assert abs(values[i].imag) == 0.0
    shape = np.abs(vectors[:, i].real * scale)
    assert np.argmax(shape) in (3, 4)  # alpha or q
    assert 0.5 < values[i].real < 1.0  # 0.715 1/s for both sets
    # the remaining eigenvalues: engine pair, stable short-period root, slow phugoid
    # and altitude modes (the Mach-dependent set's altitude mode is +4.6e-4 1/s)
    assert all(v.real < 1e-3 for j, v in enumerate(values) if j != i)


def test_trim_refuses_impossible_conditions():
    with pytest.raises(InvalidParameterError, match="Mach"):
        trim(VehicleParameters(), mach=-1.0)
    with pytest.raises(InvalidParameterError, match="altitude"):
        trim(VehicleParameters(), altitude=float("nan"))
