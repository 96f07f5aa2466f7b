"""Design constants of the controller and the theorem's admissibility checks.

Units follow the loop: S_i has the unit of y_i^(r_i - 1), f and v of y_i^(r_i),
B and mu of y_i^(r_i) per unit command (the law treats u as a vector of
numbers; with a command transform T, u = T w, the law's w_i is in units of y_i^(r_i)
and mu a number). For the winged-cone loop (y = V, h; r = 3, 4; u = beta_c, delta_e)
both surfaces are in ft/s^3 (V'' and h'''), so ||S|| and Phi are too, and f,
v and mu are in ft/s^4.
"""
import math
from dataclasses import dataclass, fields

from .differentiator import GAINS
from .errors import InvalidParameterError

MAX_DIFFERENTIATOR_ORDER = max(GAINS)

#: the largest cond(T) = ||T|| ||T^-1|| (infinity norm) of a command transform: 1/cond(T) is T's relative
#: distance to a singular matrix (Gastinel-Kahan), so beyond it T nearly loses a direction of the law's w
MAX_TRANSFORM_CONDITION = 1e8

# which fields must be > 0 and which may be 0 (a modification switched off)
_POSITIVE = ("k_pd", "b", "Delta", "Phi", "k_mu", "f_width", "mu_width")
_NON_NEGATIVE = ("sigma_v", "sigma_f", "sigma_mu", "delta_mu", "eps_mu", "protection_lead", "layer_gain",
                 "layer_filter")
#: the time constant of each differentiator's mean innovation |y - z_0| (layer_gain) [s]: far slower than the
#: differentiators' step-to-step chatter, faster than the seconds a divergence takes to build
INNOVATION_TIME = 1.0


@dataclass(frozen=True)
class ControllerParameters:
    """All design constants of one controller (a description file gives them: :mod:`fmu_controller.description`).

    Network inputs are normalised as z = (x - network_centre) / network_scale.
    """

    relative_degrees: tuple     #: r_i
    bandwidths: tuple           #: lambda_i [1/s]
    k_pd: float                 #: PD gain k_PD [1/s]
    sigma_v: float              #: time-varying sliding gain on ||v|| [-]
    sigma_f: float              #: time-varying sliding gain on ||f^a|| [-]
    sigma_mu: float             #: special sigma-modification gain [-]
    delta_mu: float             #: hysteresis width of the switching law [units of mu]
    Delta: float                #: width of rho's linear ramp [units of mu]
    b: float                    #: lower bound of mu (Assumption 1) [units of mu]
    eps_mu: float               #: designer's bound on mu's approximation error [units of mu]
    Phi: float                  #: boundary layer and dead zone of ||S|| [units of S]
    k_f: tuple                  #: adaptation gains of f^a_i [1/s^2]
    k_mu: float                 #: adaptation gain of mu^a [1/s^2 per unit command squared]
    mu_initial: float           #: fixed offset of mu^a: the initial estimate [units of mu]
    f_nodes: tuple              #: f networks' grid points per network input
    f_width: float              #: sigma of the f basis [-]
    mu_nodes: tuple             #: mu network's grid points per network input
    mu_width: float             #: sigma of the mu basis [-]
    network_centre: tuple       #: [units of the network inputs]
    network_scale: tuple        #: half-widths [units of the network inputs]
    hysteresis_initial: int = 1  #: sgn_h before the first evaluation (+1 or -1)
    #: per network input, 1: centre its normalisation on its value at the start (the operating point)
    centre_at_start: tuple = ()
    #: per network input, i >= 1: centre its normalisation on output i's reference y_d,i at every evaluation
    #: (the networks follow the flight; before centre_at_start); 0: as centre_at_start says. () for all 0
    centre_reference: tuple = ()
    command_min: tuple = ()     #: per command, the actuator's range [units of the command]; () for none
    command_max: tuple = ()
    command_rate: tuple = ()    #: per command, largest |du/dt| [units of the command per s]; 0 for none
    #: the command transform T, m x m row by row: u_j = sum_i T[j m + i] w_i, w = u_bar S_1 the law's
    #: command (w_i paired with output i, in units of y_i^(r_i)); () for none (u = w)
    #: [units of u_j per unit of y_i^(r_i)]
    command_transform: tuple = ()
    first_step: float = 1e-3    #: the step the rate limits assume before the first step [s]
    max_step: float = 1e-3      #: the largest communication step Phi holds for; beyond it Phi h / max_step [s]
    k_I: tuple = ()             #: per output, gain of the optional integral term [1/s]; 0 (or ()): the paper's law
    #: per output, gain of the optional linear surface feedback u_i - k_lin,i S_i / b, inside the boundary
    #: layer as outside it [1/s]; 0 (or ()): the paper's law (docs/derivation.md, section 17)
    k_lin: tuple = ()
    #: per output, gain of the optional in-layer feedback, as a multiple of k_PD: inside the boundary layer
    #: u_i - k_layer,i k_PD (1 - ||S|| / Phi) S~_i / mu^c, S~ the surfaces through a first-order low-pass of time
    #: constant layer_filter; 0 at the layer's edge and outside it [1]; 0 (or ()): the paper's law (section 18)
    k_layer: tuple = ()
    layer_filter: float = 0.0   #: the in-layer feedback's low-pass time constant [s]; 0: S~ = S
    #: 0: the derivatives y_i', ..., y_i^(r_i - 1) are supplied; 1: estimated from y_i by Levant differentiators
    measurement: int = 0
    #: per output, the differentiator's L >= sup |y_i^(r_i + e)| [units of y_i per s^(r_i + e)], e the extra order
    lipschitz: tuple = ()
    #: the differentiators' order: r_i - 1 + this (0: Levant's minimal order; 1: one higher, filtering the top
    #: estimate's chatter; docs/derivation.md section 12). Fixed when the FMU is exported (it sets L's unit).
    differentiator_extra_order: int = 0
    #: measurement >= 1: the boundary layer's gain-bandwidth G [units of Phi per s]: Phi is kept at least
    #: G / omega_i, omega_i = (L_i / e_i)^(1/(n_i + 1)) the bandwidth of output i's differentiator (of order n_i)
    #: at its mean innovation e_i = mean |y - z_0| (time constant INNOVATION_TIME), so that the inner loop's gain,
    #: about G / Phi, stays below the estimates' bandwidth (docs/derivation.md section 12); 0: Phi as designed
    layer_gain: float = 0.0
    #: per output, used with measurement = 0: the crossover kappa_i of a complementary filter on the measured y_i
    #: with its supplied derivatives [1/s]: y^(k+1) = y^(k) + sum_j h^j/j! y^(j)(k) + kappa_i h (y(k) - y^(k)), the law
    #: taking y^ for y_i (docs/derivation.md section 12); 0 (or ()): y_i as measured, the paper's law
    output_filter: tuple = ()
    #: per output, the lead tau_i the measured orders are taken with [s]: y_i^(k) + tau_i y_i^(k+1) where
    #: y_i^(k+1) is measured too (k + 1 < the measured orders), before the filters, to take back a sensor's
    #: first-order lag (its lag plus half its sample period; docs/derivation.md section 12); 0 (or ()): as
    #: measured, the paper's law
    output_lead: tuple = ()
    #: per output, the rate a_i of the blend p_i, (d/dt + a_i)^(r_i) p_i = 0 through the first step's errors: the
    #: surfaces start at zero (docs/derivation.md section 15) [1/s]; 0 (or ()): the paper's surfaces
    blend_rate: tuple = ()
    #: envelope protection (section 16): network input protected_input (from 1; 0: none) kept within
    #: +-protection_limit by the term protection_gain dz(x) in output protected_output's surface (from 1)
    protected_input: int = 0
    protected_output: int = 0
    protection_limit: float = 0.0   #: where the dead zone dz starts [units of the input]
    protection_gain: float = 0.0    #: [units of S_i per unit of the input]; 0: no protection
    #: the protection's lead tau: dz(x + tau x'), x' the input's backward difference over the last step, so that
    #: it acts before x reaches the limit at the rate it approaches it [s]; 0: dz(x)
    protection_lead: float = 0.0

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
        for name in ("k_I", "k_lin", "k_layer"):
            values = getattr(self, name)
            if values and (len(values) != m or not all(k >= 0 for k in values)):
                raise InvalidParameterError(f"{name} = {values!r} must hold {m} values >= 0")
        dimension = len(self.network_centre)
        for name in ("f_nodes", "mu_nodes", "network_scale"):
            values = getattr(self, name)
            if len(values) != dimension:
                raise InvalidParameterError(f"{name} has {len(values)} entries, network_centre {dimension}")
        for name in ("f_nodes", "mu_nodes"):
            if not all(int(n) == n and n >= 1 for n in getattr(self, name)):
                raise InvalidParameterError(f"{name} = {getattr(self, name)!r} must be integers >= 1")
        for name in ("command_min", "command_max", "command_rate"):
            values = getattr(self, name)
            if values and len(values) != m:
                raise InvalidParameterError(f"{name} = {values!r} must hold {m} values")
        if bool(self.command_min) != bool(self.command_max):
            raise InvalidParameterError("command_min and command_max must be given together (or neither: no range)")
        if self.command_min and not all(low < high for low, high in zip(self.command_min, self.command_max)):
            raise InvalidParameterError(f"command_min = {self.command_min!r} must be below command_max = "
                                        f"{self.command_max!r}")
        if not all(rate >= 0 for rate in self.command_rate):
            raise InvalidParameterError(f"command_rate = {self.command_rate!r} must be >= 0 (0: no rate limit)")
        if self.command_transform:
            if len(self.command_transform) != m * m:
                raise InvalidParameterError(f"command_transform has {len(self.command_transform)} entries, must "
                                            f"hold {m} x {m} = {m * m} (row by row)")
            cond = transform_condition(self.command_transform, m)
            if not cond <= MAX_TRANSFORM_CONDITION:
                raise InvalidParameterError(f"command_transform = {self.command_transform!r} is singular or badly "
                                            f"conditioned: cond = {cond:.3g} (infinity norm) must be at most "
                                            f"{MAX_TRANSFORM_CONDITION:.0e}")
        for name in ("first_step", "max_step"):
            if not getattr(self, name) > 0:
                raise InvalidParameterError(f"{name} = {getattr(self, name)!r} s must be > 0")
        if self.centre_at_start and (len(self.centre_at_start) != dimension
                                     or not all(flag in (0, 1) for flag in self.centre_at_start)):
            raise InvalidParameterError(f"centre_at_start = {self.centre_at_start!r} must hold {dimension} values "
                                        f"0 or 1")
        if self.centre_reference and (len(self.centre_reference) != dimension
                                      or not all(i in range(m + 1) for i in self.centre_reference)):
            raise InvalidParameterError(f"centre_reference = {self.centre_reference!r} must hold {dimension} "
                                        f"output numbers in 0..{m} (0: no reference followed)")
        if self.differentiator_extra_order not in (0, 1):
            raise InvalidParameterError(f"differentiator_extra_order = {self.differentiator_extra_order!r} must be "
                                        f"0 or 1")
        if self.measurement not in (0, 1, 2):
            raise InvalidParameterError(f"measurement = {self.measurement!r} must be 0 (derivatives supplied), 1 "
                                        f"(outputs only) or 2 (all but the highest derivative)")
        if self.measurement:
            if len(self.lipschitz) != m or not all(L > 0 for L in self.lipschitz):
                raise InvalidParameterError(f"lipschitz = {self.lipschitz!r} must hold {m} values > 0 with "
                                            f"measurement = {self.measurement}")
            top = max(r - measured_orders(r, self.measurement) for r in self.relative_degrees) \
                + self.differentiator_extra_order
            if top > MAX_DIFFERENTIATOR_ORDER:
                raise InvalidParameterError(f"relative_degrees = {self.relative_degrees!r}: measurement = "
                                            f"{self.measurement} needs a differentiator of order {top}, at most "
                                            f"{MAX_DIFFERENTIATOR_ORDER}")
        for name, unit in (("output_filter", "1/s"), ("output_lead", "s"), ("blend_rate", "1/s")):  # 0: off
            values = getattr(self, name)
            if values and (len(values) != m or not all(v >= 0 for v in values)):
                raise InvalidParameterError(f"{name} = {values!r} must hold {m} values >= 0 [{unit}]")
        if self.protection_gain and not (self.protection_gain > 0 and self.protection_limit > 0 and
                                         1 <= self.protected_output <= m and 1 <= self.protected_input <= dimension):
            raise InvalidParameterError(f"protection_gain = {self.protection_gain!r} needs protection_gain > 0, "
                                        f"protection_limit > 0 (is {self.protection_limit!r}), protected_output in "
                                        f"1..{m} (is {self.protected_output!r}) and protected_input in 1..{dimension} "
                                        f"(is {self.protected_input!r})")
        if not all(s > 0 for s in self.network_scale):
            raise InvalidParameterError(f"network_scale = {self.network_scale!r} must be > 0")
        if self.hysteresis_initial not in (1, -1):
            raise InvalidParameterError(f"hysteresis_initial = {self.hysteresis_initial!r} must be +1 or -1")
        # the theorem's condition b > 2 (delta_mu + eps_mu) + Delta; it also makes SAER = (delta_mu + eps_mu)/b < 1/2
        bound = 2 * (self.delta_mu + self.eps_mu) + self.Delta
        if not self.b > bound:
            raise InvalidParameterError(f"b = {self.b!r} must exceed 2 (delta_mu + eps_mu) + Delta = {bound:.6g}")
        return self


def orders_below_highest(r):
    """How many of an output's r orders y, y', ..., y^(r-1) lie below the highest (y alone for r = 1): what the
    complementary filters take in, and what measurement = 2 measures."""
    return max(1, r - 1)


def measured_orders(r, measurement):
    """How many of an output's r orders are measured in ``measurement`` mode: all (0), y alone (1), all but the
    highest (2: what an inertial navigation solution gives); a differentiator of the highest measured order
    estimates the rest (docs/derivation.md, section 12)."""
    return (r, 1, orders_below_highest(r))[measurement]


def transform_condition(T, m):
    """cond(T) = ||T|| ||T^-1|| in the infinity norm of the m x m matrix T given row by row (flat); inf where T
    is singular or the elimination overflows. T^-1 by Gauss-Jordan elimination with partial pivoting, operation
    for operation as the C core's transform_condition (controller_core.c): both refuse the same T, in the same
    words."""
    a = [[float(x) for x in T[j * m:(j + 1) * m]] + [1.0 if k == j else 0.0 for k in range(m)] for j in range(m)]
    norm_T = _infinity_norm(row[:m] for row in a)
    for k in range(m):
        pivot = k
        for j in range(k + 1, m):
            if abs(a[j][k]) > abs(a[pivot][k]):
                pivot = j
        if a[pivot][k] == 0.0:
            return math.inf
        a[k], a[pivot] = a[pivot], a[k]
        p = a[k][k]
        a[k] = [x / p for x in a[k]]
        for j in range(m):
            if j != k:
                factor = a[j][k]
                a[j] = [x - factor * y for x, y in zip(a[j], a[k])]
    inverse = [row[m:] for row in a]
    if not all(math.isfinite(x) for row in inverse for x in row):
        return math.inf
    return norm_T * _infinity_norm(inverse)


def _infinity_norm(rows):
    """max_j sum_i |a_ji|, each sum from left to right as the C core takes it (no fsum: it raises on overflow)."""
    largest = 0.0
    for row in rows:
        total = 0.0
        for x in row:
            total += abs(x)
        largest = total if total > largest else largest
    return largest
