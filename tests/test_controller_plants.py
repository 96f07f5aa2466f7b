"""The controller core on an independent MIMO plant, with and without adaptation, and through mu^a = 0.

The loop is the sampled one an FMU master runs (1 ms, command held over the step).
"""
import numpy as np
import pytest

from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
from mimo_plants import CoupledMasses, coupled_masses_params, run_sampled_loop, sinusoid_reference

REFERENCE = sinusoid_reference((0.5, 0.4), (1.0, 0.6), order=2)
X0 = (0.3, 0.0, -0.2, 0.0)  # m, m/s: 0.3 m and 0.2 m off the references at t = 0
DURATION = 30.0




def _residual_bound(params):
    """lambda_i^(-r_i+1) Phi: where the theorem puts |e_i| eventually."""
    return params.Phi / np.array(params.bandwidths) ** (np.array(params.relative_degrees) - 1)


def _late_errors(log):
    return np.abs(log["errors"][log["t"] >= DURATION - 5.0]).max(axis=0)


@pytest.fixture(scope="module")
def adaptive_run():
    controller = AdaptiveSlidingController(coupled_masses_params())
    return run_sampled_loop(controller, CoupledMasses(), REFERENCE, X0, DURATION)


def test_second_plant_converges_into_residual_set(adaptive_run):
    assert np.all(_late_errors(adaptive_run) < _residual_bound(coupled_masses_params()))
    assert np.abs(adaptive_run["errors"][0]).max() > 0.25  # it started far off


def test_adaptation_is_what_gets_it_there(adaptive_run):
    frozen = run_sampled_loop(AdaptiveSlidingController(coupled_masses_params()), CoupledMasses(), REFERENCE, X0,
                              DURATION, adapt=False)
    without, with_ = _late_errors(frozen), _late_errors(adaptive_run)
    assert np.all(without > 4 * with_), (without, with_)
    assert np.any(without > _residual_bound(coupled_masses_params()))


@pytest.mark.parametrize("mu_initial, hysteresis_initial", [(0.0, 1), (-0.5, 1), (-0.5, -1)])
def test_no_singularity_when_mu_estimate_starts_at_or_below_zero(mu_initial, hysteresis_initial):
    params = coupled_masses_params(mu_initial=mu_initial, hysteresis_initial=hysteresis_initial)
    log = run_sampled_loop(AdaptiveSlidingController(params), CoupledMasses(), REFERENCE, X0, DURATION)
    assert np.all(np.isfinite(log["u"]))
    assert np.abs(log["u"]).max() < 500.0  # N: |mu^c| >= delta_mu / 2 bounds the division
    mu_c = log["mu_a"] + params.delta_mu * log["sign"]
    assert np.abs(mu_c).min() >= params.delta_mu / 2
    assert log["mu_a"].max() > 0.1  # the special sigma-modification raised mu^a off zero ...
    if mu_initial < 0:
        assert set(log["sign"]) == {-1, 1}  # ... through the switching band
    assert np.all(_late_errors(log) < _residual_bound(params))  # and the loop recovered
