"""Reference commands as closed-form functions of time, with exact derivatives.

* :class:`SinusoidCommand`: offset + amplitude sin(omega t), e.g. the seed's
  altitude command h_0 + 100 sin(0.1 pi t) ft.
* :class:`PrefilteredStep`: a step of the given amplitude at ``step_time``
  passed through the linear prefilter omega^n / (s + omega)^n. Its response
  and the prefilter's derivatives are evaluated in closed form, so the
  derivatives are exact derivatives of each other at every t (no
  integration, no state), up to order n; order n must be at least the
  relative degree it feeds (the controller reads y_d^(r)).

``derivatives(t)`` returns (y_d, y_d', ..., y_d^(order)) as a tuple of floats.
"""
import math
from dataclasses import dataclass


@dataclass(frozen=True)
class SinusoidCommand:
    offset: float       #: value at t = 0 [unit of y]
    amplitude: float    #: [unit of y]
    frequency: float    #: omega [rad/s]
    order: int          #: highest derivative returned

    def derivatives(self, t):
        w = self.frequency
        values = [self.amplitude * w**k * math.sin(w * t + k * math.pi / 2) for k in range(self.order + 1)]
        values[0] += self.offset
        return tuple(values)


@dataclass(frozen=True)
class PrefilteredStep:
    offset: float       #: value before the step [unit of y]
    amplitude: float    #: size of the step [unit of y]
    step_time: float    #: [s]
    bandwidth: float    #: omega of the prefilter omega^n / (s + omega)^n [rad/s]
    filter_order: int   #: n
    order: int          #: highest derivative returned (<= n: y^(n) jumps at the step, higher ones do not exist)

    def __post_init__(self):
        if not 1 <= self.order <= self.filter_order:
            raise ValueError(f"order = {self.order} must be between 1 and the filter order {self.filter_order}")

    def derivatives(self, t):
        tau = t - self.step_time
        if tau < 0.0:
            return (self.offset,) + (0.0,) * self.order
        w, n = self.bandwidth, self.filter_order
        decay = math.exp(-w * tau)
        # step response: 1 - e^{-w tau} sum_{k<n} (w tau)^k / k!
        response = 1.0 - decay * sum((w * tau) ** k / math.factorial(k) for k in range(n))
        values = [self.offset + self.amplitude * response]
        # the j-th derivative is the (j-1)-th derivative of the impulse response
        # w^n tau^(n-1) e^{-w tau} / (n-1)!, by Leibniz's rule on tau^p e^{-w tau}
        p = n - 1
        for j in range(1, self.order + 1):
            m = j - 1
            total = sum(math.comb(m, i) * math.perm(p, i) * tau ** (p - i) * (-w) ** (m - i)
                        for i in range(min(m, p) + 1))
            values.append(self.amplitude * w**n / math.factorial(p) * total * decay)
        return tuple(values)
