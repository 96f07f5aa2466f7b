"""Reference signals of a description: per channel an offset plus a sum of terms, with exact derivatives.

The terms (each returns its value and derivatives up to ``derivatives``, or ``()`` before it starts):

* :class:`FilteredInput`: a step (``degree`` 0, of ``scale`` = its amplitude) or a ramp (``degree`` 1, ``scale``
  = its slope) starting at ``time``, through the binomial prefilter omega^n / (s + omega)^n (critically damped,
  n poles at -omega). In closed form: with tau = t - time, x = omega tau and g the filter's impulse response
  omega^n tau^(n-1) e^(-x) / (n-1)!, the step's response is S = 1 - e^(-x) sum_{k<n} x^k / k!, its derivatives
  g, g', ...; the ramp's is R = tau - n/omega + e^(-x) / omega sum_{k<n} (n - k) x^k / k!, then S, g, g', ...
  (R' = S, S' = g). g^(m) is e^(-omega tau) times a polynomial in tau (Leibniz's rule on tau^(n-1) e^(-omega tau)),
  so every derivative is exact, no integration, no state. The step's derivatives up to n - 1, the ramp's up to n,
  are continuous (the next one jumps at ``time``).
* :class:`Sine`: amplitude sin(omega (t - start) + phase) from ``start`` on (0 before: where ``start`` is not the
  experiment's start, the value and the derivatives jump there), d^k/dt^k = A omega^k sin(... + k pi/2).

A ramp that ends is two :class:`FilteredInput` ramps, the second of the opposite slope. Every coefficient is
computed once, at construction, in :mod:`fmu_reference.commands`' operations and order (a channel of one step or
one sine gives its outputs to the bit); the native FMU's C core evaluates the same coefficients
(``fmu_reference_native/signals``). Plain Python, no FMI import.
"""
import math
from dataclasses import dataclass

from .commands import _horner


@dataclass(frozen=True)
class FilteredInput:
    degree: int         #: 0: a step, 1: a ramp
    scale: float        #: the step's amplitude [unit of y], the ramp's slope [unit of y / s]
    time: float         #: where it starts [s]
    omega: float        #: the prefilter's bandwidth [rad/s]
    order: int          #: n, the prefilter's order
    derivatives: int    #: the highest derivative returned

    def __post_init__(self):
        w, n, p, a = self.omega, self.order, self.order - 1, self.scale
        # S: sum_{k<n} x^k / k! and R: sum_{k<n} (n - k) x^k / k!, highest power first (Horner's order)
        object.__setattr__(self, "series", tuple(1.0 / math.factorial(k) for k in reversed(range(n))))
        object.__setattr__(self, "ramp_series", tuple((n - k) / math.factorial(k) for k in reversed(range(n)))
                           if self.degree else ())
        object.__setattr__(self, "lag", n / w)  # R's delay behind the ramp [s]
        # a g^(m) (m = 0, 1, ...: the derivatives beyond S), coefficients of tau^p ... tau^0:
        # a w^n / p! C(m, i) P(p, i) (-w)^(m - i) for tau^(p - i), as PrefilteredStep computes them
        gain = a * w**n / math.factorial(p)
        polynomials = []
        for m in range(self.derivatives - self.degree):
            coefficients = [0.0] * (p + 1)
            for i in range(min(m, p) + 1):
                coefficients[i] = gain * math.comb(m, i) * math.perm(p, i) * (-w) ** (m - i)
            polynomials.append(tuple(coefficients))
        object.__setattr__(self, "polynomials", tuple(polynomials))

    def values(self, t):
        tau = t - self.time
        if tau < 0.0:
            return ()
        decay = math.exp(-self.omega * tau)
        x = self.omega * tau
        found = [self.scale * (tau - self.lag + decay * _horner(self.ramp_series, x) / self.omega)] if self.degree \
            else []
        found.append(self.scale * (1.0 - decay * _horner(self.series, x)))
        found += [decay * _horner(polynomial, tau) for polynomial in self.polynomials]
        return found[:self.derivatives + 1]  # a ramp's S is beyond a channel of no derivative


@dataclass(frozen=True)
class Sine:
    amplitude: float    #: [unit of y]
    omega: float        #: angular frequency [rad/s]
    phase: float        #: at ``start`` [rad]
    start: float        #: [s]
    derivatives: int    #: the highest derivative returned

    def __post_init__(self):
        # d^k/dt^k A sin(u) = A w^k (sin, cos, -sin, -cos)[k mod 4] (u), as SinusoidCommand computes it
        object.__setattr__(self, "terms", tuple(self.amplitude * self.omega**k * (1.0 if k % 4 < 2 else -1.0)
                                                for k in range(self.derivatives + 1)))

    def values(self, t):
        if t < self.start:
            return ()
        u = self.omega * (t - self.start) + self.phase
        sin_cos = (math.sin(u), math.cos(u))
        return [c * sin_cos[k % 2] for k, c in enumerate(self.terms)]


@dataclass(frozen=True)
class Channel:
    offset: float       #: the value before any term starts [unit of y]
    derivatives: int    #: the highest derivative returned
    terms: tuple        #: FilteredInput and Sine terms, each with this channel's ``derivatives``

    def values(self, t):
        """(y, y', ..., y^(derivatives)) at time ``t`` [s]: the offset plus the terms, added in their order."""
        found = [self.offset] + [0.0] * self.derivatives
        for term in self.terms:
            for k, value in enumerate(term.values(t)):
                found[k] += value
        return found
