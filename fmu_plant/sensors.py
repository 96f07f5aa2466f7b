"""The plant's sensor suite: what a navigation solution (INS/GPS) gives a hypersonic vehicle.

Five channels (:data:`CHANNELS`): V [ft/s], h [ft] and h_dot [ft/s] from the navigation solution, the
accelerations V_dot and h_ddot [ft/s2] from the accelerometers. Each channel reads its true signal through
a first-order lag, samples it at its own rate, and adds a constant bias and white Gaussian noise:

- lag ``tau``: tau x_l' = x - x_l, integrated exactly over a communication step for x linear between the
  two points (the plant knows x at the points only): x_l1 = x1 + a (x_l0 - x0) - (x1 - x0) tau (1 - a) / dt,
  a = exp(-dt / tau); at the start the sensor has settled (x_l = x). tau = 0: no lag.
- sample period ``T``: the channel samples at the first communication point at or after each of
  t0 + n T (t0 the start time, n = 0, 1, ...) and holds the sample in between; T = 0: a sample at every
  communication point. A host step longer than T samples at every point (no sample is made twice).
- a sample is x_l + bias + noise z, z one standard normal of the channel's own stream, so that one
  channel's noise does not change when another channel's settings do.

The generator is splitmix64 (Steele, Lea & Flood, OOPSLA 2014; the seeding generator of xoshiro) with the
Box-Muller transform: a few lines, written alike here and in the native plant (plant_sensors.c), so both
plants make the same noise bit for bit (numpy's generators have no C counterpart to link). Its state is
part of the simulation's, so a saved and restored FMU state repeats the same noise. A channel with noise,
bias, lag and sample period all 0 (every channel, by default) reads its true signal exactly.
"""
import math
from dataclasses import dataclass

from .errors import InvalidParameterError

#: the channels, in the order of every tuple below and of the outputs ``<channel>_measured``
CHANNELS = ("V", "h", "h_dot", "V_dot", "h_ddot")
#: each channel's unit (of its noise and bias too)
CHANNEL_UNITS = ("ft/s", "ft", "ft/s", "ft/s2", "ft/s2")
#: each channel's parameters, fields of :class:`Sensors` (the FMU parameters ``<channel>_<field>``)
FIELDS = ("noise", "bias", "lag", "sample_period")
_IDEAL = (0.0,) * len(CHANNELS)

_MASK = (1 << 64) - 1
_GAMMA = 0x9E3779B97F4A7C15  # splitmix64's increment: 2^64 over the golden ratio, odd
_TWO_PI = 2.0 * math.pi
_UNIT = 2.0 ** -53
#: a sample instant within this share of the period before a communication point is that point's (the
#: running sum of steps rounds: 100 steps of 0.01 s end 1.4e-16 s before 1 s)
_INSTANT_SLACK = 1e-6


def _mix(z):
    """splitmix64's output function of a 64-bit counter value."""
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


def stream_start(seed, channel):
    """The counter a channel's stream starts from: distinct for every (seed, channel), scattered by the mix."""
    return _mix((seed << 3) | channel)


def standard_normal(counter):
    """(one standard normal draw, the stream's next counter): Box-Muller of two 53-bit uniforms."""
    first = (counter + _GAMMA) & _MASK
    second = (first + _GAMMA) & _MASK
    u1 = ((_mix(first) >> 11) + 1.0) * _UNIT  # (0, 1]: the logarithm is finite
    u2 = (_mix(second) >> 11) * _UNIT         # [0, 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2), second


@dataclass(frozen=True)
class Sensors:
    """The suite's parameters: one entry per channel of :data:`CHANNELS`, in its unit."""
    noise: tuple = _IDEAL          #: standard deviation of the white noise, per sample [channel unit]
    bias: tuple = _IDEAL           #: constant bias [channel unit]
    lag: tuple = _IDEAL            #: first-order lag's time constant [s] (0: none)
    sample_period: tuple = _IDEAL  #: time between samples [s] (0: every communication point)
    seed: int = 0                  #: the noise generator's seed

    def check(self):
        for field, condition in (("noise", ">= 0"), ("bias", None), ("lag", ">= 0"), ("sample_period", ">= 0")):
            values = getattr(self, field)
            if len(values) != len(CHANNELS):
                raise InvalidParameterError(f"sensors' {field} has {len(values)} entries, expected "
                                            f"{len(CHANNELS)} ({', '.join(CHANNELS)})")
            for channel, value in zip(CHANNELS, values):
                if not (math.isfinite(value) and (condition is None or value >= 0)):
                    rule = "finite" if condition is None else f"finite and {condition}"
                    raise InvalidParameterError(f"{channel}_{field} = {value!r} must be {rule}")
        if not (int(self.seed) == self.seed and 0 <= self.seed < 2**31):
            raise InvalidParameterError(f"noise seed = {self.seed!r} must be an integer in [0, 2^31)")
        return self

    def active(self):
        """The indices of the channels that do not read their true signal exactly."""
        return tuple(k for k in range(len(CHANNELS)) if any(getattr(self, field)[k] != 0.0 for field in FIELDS))


def true_signals(state, outputs):
    """The channels' true values (V, h, h_dot, V_dot, h_ddot) of the state and its outputs
    (:func:`fmu_plant.derivatives.outputs`: V', V'', h', h'', h''', ...)."""
    return state[0], state[2], outputs[2], outputs[0], outputs[3]


class SensorSuite:
    """The suite's state over one run: :meth:`advance` at every communication point, :meth:`read` between.

    ``time`` [s] is the start, ``truth`` the channels' true values there (the first sample is taken at it).
    """

    def __init__(self, sensors, time, truth):
        self.sensors = sensors.check()
        self.channels = sensors.active()
        self.start = float(time)
        self.previous = list(truth)    #: the true values at the last communication point
        self.lagged = list(truth)      #: the lags' outputs there
        self.held = list(truth)        #: the samples held
        self.next_sample = [0] * len(CHANNELS)  #: n of each channel's next sample instant t0 + n T
        self.streams = [stream_start(int(sensors.seed), k) for k in range(len(CHANNELS))]
        for k in self.channels:
            self._sample(k, self.start)

    def _sample(self, k, time):
        sensors = self.sensors
        value = self.lagged[k] + sensors.bias[k]
        if sensors.noise[k] != 0.0:
            z, self.streams[k] = standard_normal(self.streams[k])
            value += sensors.noise[k] * z
        self.held[k] = value
        period = sensors.sample_period[k]
        # the next instant after this point's: a step longer than the period skips the instants within it
        self.next_sample[k] = (math.floor((time - self.start) / period + _INSTANT_SLACK) + 1) if period else 0

    def advance(self, time, dt, truth):
        """The communication point ``time`` [s], ``dt`` [s] after the last, with the true values ``truth``."""
        sensors = self.sensors
        for k in self.channels:
            x0, x1, tau = self.previous[k], truth[k], sensors.lag[k]
            if tau > 0.0:
                a = math.exp(-dt / tau)
                self.lagged[k] = x1 + a * (self.lagged[k] - x0) - (x1 - x0) * (tau * (1.0 - a) / dt)
            else:
                self.lagged[k] = x1
            period = sensors.sample_period[k]
            if period == 0.0 or time - self.start >= (self.next_sample[k] - _INSTANT_SLACK) * period:
                self._sample(k, time)
        self.previous = list(truth)

    def read(self, truth):
        """The channels as the sensors read them at the current point (``truth``: the true values there)."""
        held = self.held
        return tuple(held[k] if k in self.channels else truth[k] for k in range(len(CHANNELS)))

    def get_state(self):
        return {"previous": list(self.previous), "lagged": list(self.lagged), "held": list(self.held),
                "next_sample": list(self.next_sample), "streams": list(self.streams)}

    def set_state(self, state):
        for name in ("previous", "lagged", "held", "next_sample", "streams"):
            setattr(self, name, list(state[name]))


#: g [ft/s2] (standard gravity, 9.80665 m/s2), the unit accelerometers are specified in
STANDARD_GRAVITY = 9.80665 / 0.3048
#: Navigation-grade levels for a hypersonic vehicle's INS/GPS solution, per 1 ms sample: 0.5 ft/s on V, 2 ft
#: on h, 0.2 ft/s on h_dot (a GPS-aided navigation-grade INS's velocity and position), 1e-3 g of noise and
#: 1e-4 g of bias on the accelerations (a navigation-grade accelerometer's; its bias is the larger of its
#: 25 to 100 micro-g turn-on bias). No lag and a sample at every point: the navigation solution at the
#: controller's rate. The plant's defaults are ideal sensors (the paper's exact measurements); these levels
#: are the field's (docs/field-cases.md, ssp/HypersonicLoop/dispersions.toml).
NAVIGATION_GRADE = Sensors(noise=(0.5, 2.0, 0.2, 1e-3 * STANDARD_GRAVITY, 1e-3 * STANDARD_GRAVITY),
                           bias=(0.0, 0.0, 0.0, 1e-4 * STANDARD_GRAVITY, 1e-4 * STANDARD_GRAVITY), seed=1)
