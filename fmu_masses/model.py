"""The coupled masses' equations, parameters and stepping (plain Python floats, no FMI import)."""
import math
from dataclasses import dataclass

STATE_NAMES = ("q1", "q1_dot", "q2", "q2_dot")


class InvalidMassesParameter(ValueError):
    """A parameter of the coupled masses is outside what the model takes; the message names it."""


class StepRefused(ValueError):
    """A step the model cannot take (a non-finite input or state); the message says why."""


@dataclass(frozen=True)
class MassesParameters:
    """M q'' = u - K q - k3 (q1 - q2)^3 [1, -1] - C q' - g sin(q), with M = [[m1, m12], [m12, m2]]."""

    m1: float = 2.0            #: [kg]
    m2: float = 1.0            #: [kg]
    m12: float = 0.4           #: coupling term of the mass matrix [kg]
    k1: float = 1.5            #: [N/m]
    k2: float = 1.0            #: [N/m]
    k3: float = 3.0            #: cubic coupling spring [N/m3]
    c1: float = 0.3            #: damping [N.s/m]
    c2: float = 0.2            #: [N.s/m]
    g1: float = 2.0            #: amplitude of the restoring force g1 sin(q1) [N]
    g2: float = 1.0            #: [N]
    initial_state: tuple = (0.3, 0.0, -0.2, 0.0)   #: (q1 [m], q1' [m/s], q2 [m], q2' [m/s]) at the start
    max_substep: float = 1e-3  #: largest internal RK4 step [s]

    def check(self):
        for name in ("m1", "m2", "k1", "k2", "k3", "c1", "c2", "g1", "g2", "m12", "max_substep"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise InvalidMassesParameter(f"{name} = {value!r} must be finite")
        for name in ("m1", "m2", "max_substep"):
            if not getattr(self, name) > 0:
                raise InvalidMassesParameter(f"{name} = {getattr(self, name)!r} must be > 0")
        if not self.m1 * self.m2 - self.m12 ** 2 > 0:
            raise InvalidMassesParameter(f"the mass matrix [[{self.m1}, {self.m12}], [{self.m12}, {self.m2}]] must "
                                         f"be positive definite (m1 m2 > m12^2)")
        if not all(math.isfinite(x) for x in self.initial_state):
            raise InvalidMassesParameter(f"initial state {self.initial_state!r} must be finite")
        return self

    def inverse_mass(self):
        """B = M^-1 [1/kg]."""
        det = self.m1 * self.m2 - self.m12 ** 2
        return ((self.m2 / det, -self.m12 / det), (-self.m12 / det, self.m1 / det))


def forces(x, p):
    """The forces besides u: -K q - k3 (q1 - q2)^3 [1, -1] - C q' - g sin(q) [N]."""
    q1, v1, q2, v2 = x
    coupling = p.k3 * (q1 - q2) ** 3
    return (-(p.k1 * q1 + coupling + p.c1 * v1 + p.g1 * math.sin(q1)),
            -(p.k2 * q2 - coupling + p.c2 * v2 + p.g2 * math.sin(q2)))


def input_output_form(x, p):
    """(f, B) of y'' = f(x) + B u: f = M^-1 forces [m/s2], B = M^-1 [1/kg]."""
    B = p.inverse_mass()
    F = forces(x, p)
    return tuple(row[0] * F[0] + row[1] * F[1] for row in B), B


def rates(x, u, p):
    f, B = input_output_form(x, p)
    a1 = f[0] + B[0][0] * u[0] + B[0][1] * u[1]
    a2 = f[1] + B[1][0] * u[0] + B[1][1] * u[1]
    return (x[1], a1, x[3], a2)


def rk4_step(x, u, p, h):
    k1 = rates(x, u, p)
    k2 = rates(tuple(a + 0.5 * h * b for a, b in zip(x, k1)), u, p)
    k3 = rates(tuple(a + 0.5 * h * b for a, b in zip(x, k2)), u, p)
    k4 = rates(tuple(a + h * b for a, b in zip(x, k3)), u, p)
    return tuple(a + h / 6.0 * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))


class MassesSimulation:
    """The coupled masses from their initial state, stepped with the forces u held over each step."""

    def __init__(self, params):
        self.params = params.check()
        self.state = tuple(float(v) for v in params.initial_state)

    def step(self, u, dt):
        """Advance by ``dt`` [s] with u = (u1, u2) [N] held; refuses (the state kept) what it cannot take."""
        for name, value in zip(("u1", "u2"), u):
            if not math.isfinite(value):
                raise StepRefused(f"input {name} = {value!r} is not finite")
        if not (math.isfinite(dt) and dt > 0):
            raise StepRefused(f"step size = {dt!r} s must be finite and > 0")
        substeps = math.ceil(dt / self.params.max_substep - 1e-9)
        x, u = self.state, (float(u[0]), float(u[1]))
        for _ in range(substeps):
            x = rk4_step(x, u, self.params, dt / substeps)
        if not all(math.isfinite(v) for v in x):
            raise StepRefused(f"the state became non-finite: {x!r}")
        self.state = x


def nominal_form(x):
    """(f, B) at x with the default parameters: what ``hypersonic-cosim design`` samples for the masses'
    controller (fmu_controller/descriptions/coupled_masses.toml, its [plant] table)."""
    return input_output_form(x, MassesParameters())
