"""The lag's equation and stepping (plain Python, no FMI import)."""
import math
from dataclasses import dataclass


class ToyError(ValueError):
    """A parameter or an input the lag cannot take; the message names it."""


@dataclass(frozen=True)
class LagParameters:
    tau: float = 0.5  #: time constant [s]
    y0: float = 0.0   #: initial output [1]

    def check(self):
        if not (math.isfinite(self.tau) and self.tau > 0):
            raise ToyError(f"tau = {self.tau!r} s must be finite and > 0")
        return self


class Lag:
    def __init__(self, params):
        self.params = params.check()
        self.y = float(params.y0)

    def step(self, u, dt):
        """The exact solution over ``dt`` [s] with ``u`` held."""
        if not math.isfinite(u):
            raise ToyError(f"input u = {u!r} is not finite")
        self.y = u + (self.y - u) * math.exp(-dt / self.params.tau)
