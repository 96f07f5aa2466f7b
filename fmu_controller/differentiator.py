"""Levant's robust exact differentiator, in the discrete form with Taylor terms (Livne & Levant 2014).

For a sampled signal f_k = f(k tau) whose (n+1)-th derivative is bounded by L,
the states z_0 ... z_n converge in finite time to f, f', ..., f^(n), and stay
within nu_i L tau^(n+1-i) of them without noise (Levant 2003), and within
mu_i L^(i/(n+1)) eps^((n+1-i)/(n+1)) with noise of amplitude eps. Notation:
floor(x)^a = |x|^a sign(x) (:func:`signed_power`).

The discrete form (one step of sample time tau, :func:`taylor_step`):

    z_i(k+1) = z_i(k) - tau lambda_(n-i) L^((i+1)/(n+1)) floor(z_0(k) - f_k)^((n-i)/(n+1))
               + sum_(j=1)^(n-i) tau^j / j! z_(i+j)(k),                            i = 0 ... n-1
    z_n(k+1) = z_n(k) - tau lambda_0 L sign(z_0(k) - f_k)

The Taylor terms make the prediction of z_i over a step exact for a polynomial
of degree n, so the error left is the sliding-mode correction's, of the order
of L tau^(n+1-i); explicit Euler (only the j = 1 term) adds a lag error of the
order of the step. Plain floats: the orders used are 2 and 3.
"""
import math
from math import factorial

#: lambda_0 ... lambda_n of the non-recursive form, per order n (Levant 2005; docs/differentiator.md)
GAINS = {
    1: (1.1, 1.5),
    2: (1.1, 2.12, 2.0),
    3: (1.1, 3.06, 4.16, 3.0),
    4: (1.1, 4.57, 9.30, 10.03, 5.0),
}


def signed_power(x, a):
    """floor(x)^a = |x|^a sign(x); 0 at x = 0 for every a >= 0."""
    return math.copysign(abs(x) ** a, x) if x else 0.0


def taylor_step(z, sample, lipschitz, tau, gains):
    """The states after one sample time ``tau`` [s] from ``z`` = (z_0, ..., z_n) and the sample f_k.

    ``lipschitz`` is L >= sup |f^(n+1)| [units of f per s^(n+1)]; ``gains`` = (lambda_0, ..., lambda_n).
    """
    n = len(z) - 1
    error = z[0] - sample
    powers = tuple(tau ** j / factorial(j) for j in range(n + 1))  # tau^j / j!
    stepped = []
    for i in range(n + 1):  # i = n: no Taylor term, the exponent 0 makes the correction lambda_0 L sign(e)
        taylor = math.fsum(powers[j] * z[i + j] for j in range(1, n - i + 1))
        correction = tau * gains[n - i] * lipschitz ** ((i + 1) / (n + 1)) * signed_power(error, (n - i) / (n + 1))
        stepped.append(z[i] - correction + taylor)
    return tuple(stepped)


class Differentiator:
    """One signal's differentiator of order n: estimates (f, f', ..., f^(n)) from its samples."""

    __slots__ = ("order", "lipschitz", "gains", "z")

    def __init__(self, order, lipschitz):
        if order not in GAINS:
            raise ValueError(f"differentiator order {order!r} must be one of {sorted(GAINS)}")
        if not (math.isfinite(lipschitz) and lipschitz > 0):
            raise ValueError(f"Lipschitz constant L = {lipschitz!r} must be finite and > 0")
        self.order, self.lipschitz, self.gains = order, float(lipschitz), GAINS[order]
        self.z = None  #: (z_0, ..., z_n), or None before the first sample

    def start(self, value, derivatives=None):
        """Start at ``value`` with the given derivatives (default 0: a signal at rest, as at a trim)."""
        derivatives = tuple(derivatives or (0.0,) * self.order)
        self.z = (float(value), *map(float, derivatives))

    def step(self, sample, tau):
        """Take the sample f_k and move the estimates to the next sampling instant, ``tau`` [s] later."""
        if self.z is None:
            self.start(sample)
        self.z = taylor_step(self.z, sample, self.lipschitz, tau, self.gains)
        return self.z
