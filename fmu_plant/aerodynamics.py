"""Aerodynamic and propulsive coefficients of the winged-cone vehicle.

Two sets with one signature, both from Wang & Stengel 2000, App. A:

* ``mach_dependent`` (the seed paper's set): functions of alpha [rad] and Mach.
* ``mach15_fit``: the constants quoted for the Mach-15 point (the set above
  evaluated at M = 15 and rounded as published).

Each function returns ``(C_L, C_D, C_T, C_M_alpha, C_M_q_rate, C_M_delta)`` where the
pitch-damping coefficient is ``C_M(q) = C_M_q_rate * (c / (2 V)) * q`` (the
factor c q / (2 V) is applied by the equations of motion), and
``C_M_delta = c_e (delta_e - alpha)`` with ``c_e`` the elevator effectiveness [1/rad].
All coefficients are dimensionless; C_T is per unit throttle setting beta.
The thrust law has a kink at beta = 1 (extra thrust gain below 1): it is
continuous there, its slope is not.
"""


def _throttle_shape(beta, ops):
    """Shape of C_T in beta [-]: 1.15 beta below 1, 1 + 0.15 beta from 1 on."""
    return ops.where(beta < 1, 1.15 * beta, 1.0 + 0.15 * beta)


def mach_dependent(alpha, mach, beta, delta_e, elevator_effectiveness, ops):
    """Mach-dependent coefficient set (the seed paper's)."""
    c_l = alpha * (0.493 + 1.91 / mach)
    c_d = 0.0082 * (171.0 * alpha**2 + 1.15 * alpha + 1.0) * (0.0012 * mach**2 - 0.054 * mach + 1.0)
    c_t = 0.0105 * (1.0 + 17.0 / mach) * _throttle_shape(beta, ops)
    c_m_alpha = 1e-4 * (0.06 - ops.exp(-mach / 3.0)) * (-6565.0 * alpha**2 + 6875.0 * alpha + 1.0)
    c_m_q_rate = (-0.025 * mach + 1.37) * (-6.83 * alpha**2 + 0.303 * alpha - 0.23)
    c_m_delta = elevator_effectiveness * (delta_e - alpha)
    return c_l, c_d, c_t, c_m_alpha, c_m_q_rate, c_m_delta


def mach15_fit(alpha, mach, beta, delta_e, elevator_effectiveness, ops):
    """Constant Mach-15 fit (``mach`` is accepted for the common signature and unused)."""
    c_l = 0.6203 * alpha
    c_d = 0.6450 * alpha**2 + 0.0043378 * alpha + 0.003772
    c_t = ops.where(beta < 1, 0.02576 * beta, 0.0224 + 0.00336 * beta)
    c_m_alpha = -0.035 * alpha**2 + 0.036617 * alpha + 5.3261e-6
    c_m_q_rate = -6.796 * alpha**2 + 0.3015 * alpha - 0.2289
    c_m_delta = elevator_effectiveness * (delta_e - alpha)
    return c_l, c_d, c_t, c_m_alpha, c_m_q_rate, c_m_delta


#: The coefficient sets by name; the index is the FMU parameter ``coefficient_set``.
COEFFICIENT_SETS = {"mach_dependent": mach_dependent, "mach15_fit": mach15_fit}
