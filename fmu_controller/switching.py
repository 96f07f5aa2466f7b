"""The switching constituents: hysteresis sign (4.2), sliding unit vector (4.3), rho switch (4.8)."""
import numpy as np

from .reductions import norm


class HysteresisSign:
    """sgn_h(x) of eq. (4.2): +1 above delta/2, -1 below -delta/2, its previous value in between.

    The memory is the controller's state (saved and restored with it). At
    x = +-delta/2 exactly the value is kept (the band is closed).
    """

    __slots__ = ("delta", "value")

    def __init__(self, delta, value=1):
        if value not in (1, -1):
            raise ValueError(f"hysteresis state {value!r} must be +1 or -1")
        self.delta = delta
        self.value = value

    def peek(self, x):
        """What ``update(x)`` would return, without changing the memory."""
        if x > self.delta / 2:
            return 1
        if x < -self.delta / 2:
            return -1
        return self.value

    def update(self, x):
        self.value = self.peek(x)
        return self.value


def sliding_unit_vector(S, Phi):
    """S_1 = S/||S|| outside the boundary layer ||S|| > Phi, S/Phi inside (continuous at Phi)."""
    size = norm(S)
    return S / size if size > Phi else S / Phi


def sliding_direction(S):
    """S_e = S/||S||, and the zero vector at S = 0 (where the control it multiplies vanishes)."""
    size = norm(S)
    return S / size if size > 0.0 else np.zeros_like(S)


def rho_switch(mu_a, b, delta_mu, Delta):
    """rho of eq. (4.8): 1 for |mu^a| <= b - delta_mu - Delta, 0 for |mu^a| >= b - delta_mu,
    linear (so continuous) in between."""
    upper = b - delta_mu
    return float(np.clip((upper - abs(mu_a)) / Delta, 0.0, 1.0))
