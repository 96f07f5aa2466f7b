"""The controller core on an independent MIMO plant, with and without adaptation, and through mu^a = 0.

The loop is the sampled one an FMU master runs (1 ms, command held over the step).
"""
import numpy as np
import pytest

from fmu_controller.controller import AdaptiveSlidingController
from fmu_controller.parameters import ControllerParameters
from mimo_plants import CoupledMasses, run_sampled_loop, sinusoid_reference

REFERENCE = sinusoid_reference((0.5, 0.4), (1.0, 0.6), order=2)
X0 = (0.3, 0.0, -0.2, 0.0)  # m, m/s: 0.3 m and 0.2 m off the references at t = 0
DURATION = 30.0


def _params(**changes):
    # B = M^-1 has (B + B^T)/2 eigenvalues 0.47 and 1.16 1/kg: b = 0.4
    values = dict(relative_degrees=(2, 2), bandwidths=(2.0, 2.0), k_pd=2.0, sigma_v=0.2, sigma_f=0.2, sigma_mu=2.0,
                  delta_mu=0.05, Delta=0.05, b=0.4, eps_mu=0.05, Phi=0.05, k_f=(20.0, 20.0), k_mu=0.5,
                  mu_initial=0.8, f_nodes=(3, 1, 3, 1), f_width=0.5, mu_nodes=(1, 1, 1, 1), mu_width=0.5,
                  network_centre=(0.0,) * 4, network_scale=(1.0, 2.0, 1.0, 2.0))
    values.update(changes)
    return ControllerParameters(**values)


def _residual_bound(params):
    """lambda_i^(-r_i+1) Phi: where the theorem puts |e_i| eventually."""
    return params.Phi / np.array(params.bandwidths) ** (np.array(params.relative_degrees) - 1)


def _late_errors(log):
    return np.abs(log["errors"][log["t"] >= DURATION - 5.0]).max(axis=0)


@pytest.fixture(scope="module")
def adaptive_run():
    return run_sampled_loop(AdaptiveSlidingController(_params()), CoupledMasses(), REFERENCE, X0, DURATION)


def test_second_plant_converges_into_residual_set(adaptive_run):
    assert np.all(_late_errors(adaptive_run) < _residual_bound(_params()))
    assert np.abs(adaptive_run["errors"][0]).max() > 0.25  # it started far off


def test_adaptation_is_what_gets_it_there(adaptive_run):
    frozen = run_sampled_loop(AdaptiveSlidingController(_params()), CoupledMasses(), REFERENCE, X0, DURATION,
                              adapt=False)
    without, with_ = _late_errors(frozen), _late_errors(adaptive_run)
    assert np.all(without > 4 * with_), (without, with_)
    assert np.any(without > _residual_bound(_params()))


@pytest.mark.parametrize("mu_initial, hysteresis_initial", [(0.0, 1), (-0.5, 1), (-0.5, -1)])
def test_no_singularity_when_mu_estimate_starts_at_or_below_zero(mu_initial, hysteresis_initial):
    params = _params(mu_initial=mu_initial, hysteresis_initial=hysteresis_initial)
    log = run_sampled_loop(AdaptiveSlidingController(params), CoupledMasses(), REFERENCE, X0, DURATION)
    assert np.all(np.isfinite(log["u"]))
    assert np.abs(log["u"]).max() < 500.0  # N: |mu^c| >= delta_mu / 2 bounds the division
    mu_c = log["mu_a"] + params.delta_mu * log["sign"]
    assert np.abs(mu_c).min() >= params.delta_mu / 2
    assert log["mu_a"].max() > 0.1  # the special sigma-modification raised mu^a off zero ...
    if mu_initial < 0:
        assert set(log["sign"]) == {-1, 1}  # ... through the switching band
    assert np.all(_late_errors(log) < _residual_bound(params))  # and the loop recovered
