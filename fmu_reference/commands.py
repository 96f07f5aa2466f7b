"""Reference commands as closed-form functions of time, with exact derivatives.

* :class:`SinusoidCommand`: offset + amplitude sin(omega t), e.g. the seed's
  altitude command h_0 + 100 sin(0.1 pi t) ft.
* :class:`PrefilteredStep`: a step of the given amplitude at ``step_time``
  passed through the linear prefilter omega^n / (s + omega)^n. Its response
  and the prefilter's derivatives are evaluated in closed form, so the
  derivatives are exact derivatives of each other at every t (no
  integration, no state), up to order n; order n must be at least the
  relative degree it feeds (the controller reads y_d^(r)). The velocity
  command is one; the altitude command's climb or descent is another.
* :class:`CommandSum`: commands of the same order added, e.g. the altitude
  command: the sinusoid plus the prefiltered altitude step.

``derivatives(t)`` returns (y_d, y_d', ..., y_d^(order)) as a tuple of floats.
"""
import math
from dataclasses import dataclass


def _horner(coefficients, x):
    """sum_k c_k x^(K-k) for ``coefficients`` c_0 (highest power) ... c_K."""
    value = 0.0
    for c in coefficients:
        value = value * x + c
    return value


@dataclass(frozen=True)
class SinusoidCommand:
    offset: float       #: value at t = 0 [unit of y]
    amplitude: float    #: [unit of y]
    frequency: float    #: omega [rad/s]
    order: int          #: highest derivative returned

    def __post_init__(self):
        # d^k/dt^k A sin(w t) = A w^k (sin, cos, -sin, -cos)[k mod 4] (w t)
        object.__setattr__(self, "_terms", tuple((self.amplitude * self.frequency**k * (1.0 if k % 4 < 2 else -1.0),
                                                 k % 2) for k in range(self.order + 1)))

    def derivatives(self, t):
        phase = self.frequency * t
        sin_cos = (math.sin(phase), math.cos(phase))
        values = [c * sin_cos[which] for c, which in self._terms]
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
        w, n, p = self.bandwidth, self.filter_order, self.filter_order - 1
        # the j-th derivative is the (j-1)-th derivative of the impulse response
        # A w^n tau^(n-1) e^{-w tau} / (n-1)!, by Leibniz's rule on tau^p e^{-w tau}:
        # e^{-w tau} sum_i c_ji tau^(p-i), c_ji = A w^n / p! C(m, i) P(p, i) (-w)^(m-i), m = j - 1;
        # the polynomials' coefficients are computed once, here
        gain = self.amplitude * w**n / math.factorial(p)
        polynomials = []
        for j in range(1, self.order + 1):  # coefficients of tau^p, tau^(p-1), ..., tau^0 (Horner's order)
            coefficients = [0.0] * (p + 1)
            for i in range(min(j - 1, p) + 1):
                coefficients[i] = gain * math.comb(j - 1, i) * math.perm(p, i) * (-w) ** (j - 1 - i)
            polynomials.append(tuple(coefficients))
        object.__setattr__(self, "_polynomials", tuple(polynomials))
        # the step response's sum_{k<n} (w tau)^k / k!, highest power first
        object.__setattr__(self, "_series", tuple(1.0 / math.factorial(k) for k in reversed(range(n))))

    def derivatives(self, t):
        tau = t - self.step_time
        if tau < 0.0:
            return (self.offset,) + (0.0,) * self.order
        decay = math.exp(-self.bandwidth * tau)
        # step response: 1 - e^{-w tau} sum_{k<n} (w tau)^k / k!
        values = [self.offset + self.amplitude * (1.0 - decay * _horner(self._series, self.bandwidth * tau))]
        for polynomial in self._polynomials:
            values.append(decay * _horner(polynomial, tau))
        return tuple(values)


@dataclass(frozen=True)
class CommandSum:
    terms: tuple        #: commands of the same order, added in this order (each brings its own offset)

    def derivatives(self, t):
        values = list(self.terms[0].derivatives(t))
        for term in self.terms[1:]:
            for k, value in enumerate(term.derivatives(t)):
                values[k] += value
        return tuple(values)


#: the highest derivative each command has: the relative degrees of V (3) and h (4), what the controller reads
VELOCITY_ORDER = 3
ALTITUDE_ORDER = 4


@dataclass(frozen=True)
class ReferenceParameters:
    """The two commands of the reference generator; defaults: the seed's section 5 at Mach 15, 110,000 ft.

    ``V_0`` and ``h_0`` are the plant's trim (Mach 15 is 15 a(110,000 ft) = 15,060.285 ft/s).
    """

    V_0: float = 15_060.285                     #: velocity before the step [ft/s]
    velocity_step: float = 50.0                 #: [ft/s]
    velocity_step_time: float = 0.0             #: [s]
    prefilter_bandwidth: float = 1.0            #: omega of the velocity step's omega^n / (s + omega)^n [rad/s]
    prefilter_order: int = 4                    #: n; V has relative degree 3, so V_d''' must exist: n >= 3
    h_0: float = 110_000.0                      #: altitude the sinusoid is centred on [ft]
    altitude_amplitude: float = 100.0           #: [ft]
    altitude_frequency: float = 0.1 * math.pi   #: [rad/s]
    altitude_step: float = 0.0                  #: a climb (> 0) or a descent (< 0); 0: none [ft]
    altitude_step_time: float = 0.0             #: [s]
    # The altitude step has a prefilter of its own: the velocity step's (1 rad/s, order 4) would ask 8.1 g of a
    # 2,000 ft climb, and h_d'''' would jump. 0.25 rad/s asks of a 2,000 ft climb at most 97.7 ft/s (0.37 deg of
    # flight path at Mach 15) and 11.3 ft/s2 (0.35 g), about what the paper's sinusoid asks (31.4 ft/s, 9.9 ft/s2);
    # 99 % of the climb is flown 46.4 s after the step.
    altitude_prefilter_bandwidth: float = 0.25  #: omega of the altitude step's omega^n / (s + omega)^n [rad/s]
    altitude_prefilter_order: int = 5           #: n; h has relative degree 4: n >= 4, n >= 5 keeps h_d'''' continuous

    def commands(self):
        """(velocity command up to V_d''', altitude command up to h_d''''); raises ValueError if invalid."""
        for name in ("V_0", "velocity_step", "velocity_step_time", "prefilter_bandwidth", "h_0",
                     "altitude_amplitude", "altitude_frequency", "altitude_step", "altitude_step_time",
                     "altitude_prefilter_bandwidth"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} = {getattr(self, name)!r} is not finite")
        for bandwidth, order, needed in (("prefilter_bandwidth", "prefilter_order", VELOCITY_ORDER),
                                         ("altitude_prefilter_bandwidth", "altitude_prefilter_order", ALTITUDE_ORDER)):
            if not getattr(self, bandwidth) > 0:
                raise ValueError(f"{bandwidth} = {getattr(self, bandwidth)!r} must be > 0")
            if not int(getattr(self, order)) >= needed:  # a step's derivatives beyond its filter's order do not exist
                raise ValueError(f"{order} = {int(getattr(self, order))} must be >= {needed} (the command's "
                                 f"derivatives up to order {needed})")
        velocity = PrefilteredStep(self.V_0, self.velocity_step, self.velocity_step_time, self.prefilter_bandwidth,
                                   int(self.prefilter_order), order=VELOCITY_ORDER)
        # the step adds to the sinusoid's h_0 + A sin(omega t): an offset of 0
        altitude = CommandSum((SinusoidCommand(self.h_0, self.altitude_amplitude, self.altitude_frequency,
                                               order=ALTITUDE_ORDER),
                               PrefilteredStep(0.0, self.altitude_step, self.altitude_step_time,
                                               self.altitude_prefilter_bandwidth, int(self.altitude_prefilter_order),
                                               order=ALTITUDE_ORDER)))
        return velocity, altitude
