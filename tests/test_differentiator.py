"""Levant's differentiator in the Taylor-term discrete form, against analytic signals (docs/differentiator.md).

Each check names its reference: exactness on polynomials of degree n, the measured
accuracy on a sine (order 3, L = 2, 1 ms) and its order in the step, explicit Euler
written out here as the form it improves on, and the noise law of Levant 2003.
"""
import math

import numpy as np
import pytest

from hypersonic_cosim.fmu_controller.differentiator import GAINS, Differentiator, signed_power, taylor_step

OMEGA = 0.1 * math.pi  # rad/s: the paper's altitude sine


def _sine(t, k):
    """k-th derivative of 100 sin(omega t) [ft/s^k]."""
    return 100.0 * OMEGA**k * math.sin(OMEGA * t + k * math.pi / 2)


def _max_errors(order, lipschitz, tau, signal, start=20.0, stop=60.0, noise=None):
    """max |z_i - f^(i)| over [start, stop) for the differentiator fed ``signal(t, 0)`` (plus ``noise(k)``)."""
    d = Differentiator(order, lipschitz)
    d.start(signal(0.0, 0))  # derivatives 0: it must converge on its own
    errors = np.zeros(order + 1)
    for k in range(round(stop / tau)):
        t = k * tau
        if t >= start:
            errors = np.maximum(errors, np.abs(np.subtract(d.z, [signal(t, i) for i in range(order + 1)])))
        d.step(signal(t, 0) + (noise(k) if noise else 0.0), tau)
    return errors


def test_signed_power():
    assert signed_power(-8.0, 1 / 3) == pytest.approx(-2.0) and signed_power(4.0, 0.5) == 2.0
    assert signed_power(0.0, 0.0) == 0.0 and signed_power(-3.0, 0.0) == -1.0


def test_the_gains_are_the_literatures():
    assert GAINS[2] == (1.1, 2.12, 2.0) and GAINS[3] == (1.1, 3.06, 4.16, 3.0)
    assert GAINS[4] == (1.1, 4.57, 9.30, 10.03, 5.0)


#: measured: the largest |z_i - f^(i)| / (L tau^(n+1-i)) on the polynomials below, per order (i = 0 ... n)
POLYNOMIAL_NU = {1: (1.10, 1.10), 2: (3.72, 3.80, 2.20), 3: (8.25, 9.82, 6.94, 2.20),
                 4: (27.9, 51.8, 29.8, 8.26, 1.10)}


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_a_polynomial_of_degree_n_stays_within_the_sampling_bound(order):
    """f^(n+1) = 0, started on the polynomial: the Taylor terms carry z along it, and what is left is the
    sign term's chatter, nu_i L tau^(n+1-i), for ever (a wrong Taylor term would drift away with t)."""
    coefficients = np.random.default_rng(order).uniform(-2, 2, order + 1)
    polynomial = np.polynomial.Polynomial(coefficients)
    derivatives = [polynomial.deriv(i) if i else polynomial for i in range(order + 1)]
    d = Differentiator(order, 1.0)
    d.start(polynomial(0.0), [p(0.0) for p in derivatives[1:]])
    tau = 1e-2
    scale = np.array([tau ** (order + 1 - i) for i in range(order + 1)])  # L = 1
    worst = np.zeros(order + 1)
    for k in range(1, 301):
        d.step(polynomial((k - 1) * tau), tau)
        worst = np.maximum(worst, np.abs(np.subtract(d.z, [p(k * tau) for p in derivatives])) / scale)
    np.testing.assert_allclose(worst, POLYNOMIAL_NU[order], rtol=0.01)


def test_sine_accuracy_is_the_measured_one():
    """Order 3, L = 2, tau = 1 ms, 20 to 60 s (docs/differentiator.md: about 3e-8, 2e-5, 9e-3 in h', h'', h''')."""
    errors = _max_errors(3, 2.0, 1e-3, _sine)
    print(f"|z_i - h^(i)|: {errors}")
    assert errors[1] == pytest.approx(2.65e-8, rel=0.05)
    assert errors[2] == pytest.approx(2.04e-5, rel=0.05)
    assert errors[3] == pytest.approx(8.96e-3, rel=0.05)


def test_the_error_falls_as_tau_to_the_n_plus_1_minus_i():
    """Levant 2003: |z_i - f^(i)| <= nu_i L tau^(n+1-i): doubling the step multiplies the error by 2^(n+1-i)."""
    fine, coarse = _max_errors(3, 2.0, 1e-3, _sine), _max_errors(3, 2.0, 2e-3, _sine)
    for i in (1, 2, 3):
        assert coarse[i] / fine[i] == pytest.approx(2 ** (4 - i), rel=0.1), i


def test_the_taylor_form_beats_explicit_euler_by_five_orders_in_h_dot():
    """Explicit Euler (only the j = 1 term), written out here: a lag error of the order of the step."""
    n, L, tau = 3, 2.0, 1e-3
    z, worst = [0.0, 0.0, 0.0, 0.0], 0.0
    for k in range(60_000):
        t = k * tau
        if t >= 20.0:
            worst = max(worst, abs(z[1] - _sine(t, 1)))
        e = z[0] - _sine(t, 0)
        z = [z[i] - tau * GAINS[n][n - i] * L ** ((i + 1) / (n + 1)) * signed_power(e, (n - i) / (n + 1))
             + (tau * z[i + 1] if i < n else 0.0) for i in range(n + 1)]
    taylor = _max_errors(3, L, tau, _sine)[1]
    assert worst == pytest.approx(4.93e-3, rel=0.05) and taylor < 1e-5 * worst


def test_one_step_is_the_stated_recursion():
    """z_i(k+1) = z_i(k) - tau lambda_(n-i) L^((i+1)/(n+1)) floor(e)^((n-i)/(n+1)) + sum tau^j/j! z_(i+j)(k)."""
    z, f, L, tau = (1.0, -0.5, 0.25, 2.0), 0.9, 3.0, 0.1
    g = GAINS[3]
    e = z[0] - f
    expected = (1.0 - tau * g[3] * L**0.25 * e**0.75 + tau * -0.5 + tau**2 / 2 * 0.25 + tau**3 / 6 * 2.0,
                -0.5 - tau * g[2] * L**0.5 * e**0.5 + tau * 0.25 + tau**2 / 2 * 2.0,
                0.25 - tau * g[1] * L**0.75 * e**0.25 + tau * 2.0,
                2.0 - tau * g[0] * L)
    np.testing.assert_allclose(taylor_step(z, f, L, tau, g), expected, rtol=1e-15)


def test_noise_error_grows_at_most_as_levant_says():
    """Noise of amplitude eps: |z_i - f^(i)| <= mu_i L^(i/(n+1)) eps^((n+1-i)/(n+1)) (Levant 2003), a worst case:
    a 100 times larger noise multiplies the error by at most 100^((n+1-i)/(n+1)); uniform noise, order 2,
    L = 1, 1 ms, measured exponents 0.80, 0.45, 0.13 against the bound's 1, 2/3, 1/3."""
    def signal(t, k):
        return 0.005 * _sine(t, k)  # 0.5 sin(omega t)

    errors = {}
    for eps in (1e-3, 1e-1):
        rng = np.random.default_rng(5)
        errors[eps] = _max_errors(2, 1.0, 1e-3, signal, noise=lambda k, e=eps, r=rng: e * r.uniform(-1, 1))
    # measured: the exponents, and error / eps^((n+1-i)/(n+1)) at eps = 0.1 (below the worst case's mu_i ~ 1)
    for i, measured, constant in zip(range(3), (0.800, 0.451, 0.134), (0.132, 0.172, 0.126)):
        bound = (3 - i) / 3
        exponent = math.log(errors[1e-1][i] / errors[1e-3][i]) / math.log(100.0)
        assert exponent == pytest.approx(measured, abs=0.01) and exponent < bound, (i, exponent)
        assert errors[1e-1][i] / 0.1 ** bound == pytest.approx(constant, rel=0.05), i


def test_invalid_differentiators_are_refused():
    with pytest.raises(ValueError, match="order 5 must be one of"):
        Differentiator(5, 1.0)
    with pytest.raises(ValueError, match="L = 0.0 must be finite and > 0"):
        Differentiator(2, 0.0)
