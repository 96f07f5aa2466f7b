"""Longitudinal equations of motion of the winged-cone vehicle with engine dynamics.

State ``x = (V, gamma, h, alpha, q, beta, beta_dot)`` in
(ft/s, rad, ft, rad, rad/s, -, 1/s); input ``u = (beta_c, delta_e)`` in (-, rad).
Written once over an ``ops`` namespace (:mod:`fmu_plant.scalar_ops` for floats,
sympy in :mod:`hypersonic_cosim.builder.derive`), see there for why.
"""
from . import scalar_ops
from .aerodynamics import COEFFICIENT_SETS
from .atmosphere import density, speed_of_sound

#: Earth radius R_E [ft].
EARTH_RADIUS = 20_903_500.0
#: Earth gravitational parameter mu_E [ft^3/s^2].
EARTH_MU = 1.39e16

STATE_NAMES = ("V", "gamma", "h", "alpha", "q", "beta", "beta_dot")
INPUT_NAMES = ("beta_c", "delta_e")


def dynamic_pressure(V, h, density_factor=1.0, ops=scalar_ops):
    """qbar = rho(h) V^2 / 2 [lbf/ft^2] at speed ``V`` [ft/s] and altitude ``h`` [ft], the density scaled by
    ``density_factor``."""
    return 0.5 * (density_factor * density(h, ops)) * V**2


def forces(x, u, p, ops=scalar_ops):
    """Lift, drag, thrust [lbf], pitching moment [lbf ft], Mach [-], dynamic pressure [lbf/ft^2]."""
    V, gamma, h, alpha, q, beta, beta_dot = x
    beta_c, delta_e = u
    mach = V / speed_of_sound(h)
    qbar = dynamic_pressure(V, h, p.density_factor, ops)
    c_l, c_d, c_t, c_m_alpha, c_m_q_rate, c_m_delta = COEFFICIENT_SETS[p.coefficient_set](
        alpha, mach, beta, delta_e, p.elevator_effectiveness, ops)
    qs = qbar * p.reference_area
    c_m_q = c_m_q_rate * p.mean_chord / (2.0 * V) * q
    moment = qs * p.mean_chord * (p.moment_factor * (c_m_alpha + c_m_q) + c_m_delta)
    return qs * (p.lift_factor * c_l), qs * (p.drag_factor * c_d), qs * (p.thrust_factor * c_t), moment, mach, qbar


def rates(x, u, p, ops=scalar_ops):
    """Time derivative of the state, dx/dt, for state ``x``, input ``u``, vehicle ``p``."""
    V, gamma, h, alpha, q, beta, beta_dot = x
    beta_c = u[0]
    lift, drag, thrust, moment, _, _ = forces(x, u, p, ops)
    r = h + EARTH_RADIUS
    sin_gamma, cos_gamma = ops.sin(gamma), ops.cos(gamma)
    V_dot = (thrust * ops.cos(alpha) - drag) / p.mass - EARTH_MU * sin_gamma / r**2
    gamma_dot = ((lift + thrust * ops.sin(alpha)) / (p.mass * V)
                 - (EARTH_MU - V**2 * r) * cos_gamma / (V * r**2))
    h_dot = V * sin_gamma
    alpha_dot = q - gamma_dot
    q_dot = moment / p.pitch_inertia
    wn = p.engine_frequency
    beta_ddot = -2.0 * p.engine_damping * wn * beta_dot - wn**2 * beta + wn**2 * beta_c
    return V_dot, gamma_dot, h_dot, alpha_dot, q_dot, beta_dot, beta_ddot
