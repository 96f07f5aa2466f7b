"""Design constants of the controller, their defaults and the theorem's admissibility checks.

Units follow the loop: S_i has the unit of y_i^(r_i - 1), f and v of y_i^(r_i),
B and mu of y_i^(r_i) per unit input. For the winged-cone loop (y = V, h;
r = 3, 4; u = beta_c, delta_e) that is S = (ft/s^2, ft/s^3) and mu in ft/s^4
per unit input; ||S|| and Phi mix the two, as the method does.
"""
import math
from dataclasses import dataclass, fields

from .errors import InvalidParameterError

# which fields must be > 0 and which may be 0 (a modification switched off)
_POSITIVE = ("k_pd", "b", "Delta", "Phi", "k_mu", "f_width", "mu_width")
_NON_NEGATIVE = ("sigma_v", "sigma_f", "sigma_mu", "delta_mu", "eps_mu")


@dataclass(frozen=True)
class ControllerParameters:
    """All design constants (defaults: the winged-cone loop of the seed's section 5).

    Network inputs are normalised as z = (x - network_centre) / network_scale;
    for the winged-cone loop x = (V ft/s, gamma rad, h ft, alpha rad, q rad/s,
    beta -, beta_dot 1/s), normalised by the seed's workspace.
    """

    relative_degrees: tuple = (3, 4)          #: r_i
    bandwidths: tuple = (1.5, 1.3)            #: lambda_i [1/s]
    k_pd: float = 1.0                         #: PD gain k_PD [1/s]
    sigma_v: float = 0.2                      #: time-varying sliding gain on ||v|| [-]
    sigma_f: float = 0.2                      #: time-varying sliding gain on ||f^a|| [-]
    sigma_mu: float = 0.5                     #: special sigma-modification gain [-]
    delta_mu: float = 50.0                    #: hysteresis width of the switching law [units of mu]
    Delta: float = 50.0                       #: width of rho's linear ramp [units of mu]
    b: float = 500.0                          #: lower bound of mu (Assumption 1) [units of mu]
    eps_mu: float = 50.0                      #: designer's bound on mu's approximation error [units of mu]
    Phi: float = 2.0                          #: boundary layer and dead zone of ||S|| [units of S]
    k_f: tuple = (5.0, 5.0)                   #: adaptation gains of f^a_i [units of f per unit S per s]
    k_mu: float = 1.0                         #: adaptation gain of mu^a
    mu_initial: float = 1000.0                #: fixed offset of mu^a: the initial estimate [units of mu]
    f_nodes: tuple = (1, 1, 1, 1, 1, 3, 1)    #: f networks' grid points per network input
    f_width: float = 0.5                      #: sigma of the f basis [-]
    mu_nodes: tuple = (1, 1, 1, 1, 1, 1, 1)   #: mu network's grid points per network input
    mu_width: float = 0.5                     #: sigma of the mu basis [-]
    network_centre: tuple = (15060.0, 0.0, 110_000.0, 0.0, 0.0, 0.5, 0.0)
    network_scale: tuple = (100.0, math.radians(30), 300.0, math.radians(10), 0.1, 0.5, 1.0)
    hysteresis_initial: int = 1               #: sgn_h before the first evaluation (+1 or -1)

    @property
    def outputs(self):
        return len(self.relative_degrees)

    @property
    def saer(self):
        """Switching and approximation error ratio (delta_mu + eps_mu) / b."""
        return (self.delta_mu + self.eps_mu) / self.b

    def check(self):
        """Raise :class:`InvalidParameterError` naming the first inadmissible constant."""
        for f in fields(self):
            value = getattr(self, f.name)
            for item in (value if isinstance(value, tuple) else (value,)):
                if not math.isfinite(item):
                    raise InvalidParameterError(f"{f.name} = {value!r} is not finite")
        for name in _POSITIVE:
            if not getattr(self, name) > 0:
                raise InvalidParameterError(f"{name} = {getattr(self, name)!r} must be > 0")
        for name in _NON_NEGATIVE:
            if not getattr(self, name) >= 0:
                raise InvalidParameterError(f"{name} = {getattr(self, name)!r} must be >= 0")
        m = self.outputs
        if m < 1 or any(int(r) != r or r < 1 for r in self.relative_degrees):
            raise InvalidParameterError(f"relative_degrees = {self.relative_degrees!r} must be integers >= 1")
        for name in ("bandwidths", "k_f"):
            values = getattr(self, name)
            if len(values) != m or not all(v > 0 for v in values):
                raise InvalidParameterError(f"{name} = {values!r} must hold {m} values > 0")
        dimension = len(self.network_centre)
        for name in ("f_nodes", "mu_nodes", "network_scale"):
            values = getattr(self, name)
            if len(values) != dimension:
                raise InvalidParameterError(f"{name} has {len(values)} entries, network_centre {dimension}")
        for name in ("f_nodes", "mu_nodes"):
            if not all(int(n) == n and n >= 1 for n in getattr(self, name)):
                raise InvalidParameterError(f"{name} = {getattr(self, name)!r} must be integers >= 1")
        if not all(s > 0 for s in self.network_scale):
            raise InvalidParameterError(f"network_scale = {self.network_scale!r} must be > 0")
        if self.hysteresis_initial not in (1, -1):
            raise InvalidParameterError(f"hysteresis_initial = {self.hysteresis_initial!r} must be +1 or -1")
        # the theorem's conditions: b > 2 delta_mu + Delta (so that rho's ramp lies
        # where mu^a > delta_mu), and SAER < 1/2 (with eps_mu this also bounds eps_mu)
        bound = 2 * self.delta_mu + self.Delta
        if not self.b > bound:
            raise InvalidParameterError(f"b = {self.b!r} must exceed 2 delta_mu + Delta = {bound:.6g}")
        if not self.saer < 0.5:
            raise InvalidParameterError(f"SAER = (delta_mu + eps_mu) / b = {self.saer:.6g} must be < 1/2")
        return self
