"""Output derivatives, input-output form and linearisation of the plant.

Thin, typed wrappers over :mod:`fmu_plant._derivatives_generated` (derived by
sympy from :func:`fmu_plant.dynamics.rates`, see :mod:`hypersonic_cosim.builder.derive`).
"""
import numpy as np

from ._derivatives_generated import FUNCTIONS


def outputs(x, p):
    """(V', V'', h', h'', h''', Mach, qbar, lift, drag, thrust) at state ``x``, in
    (ft/s^2, ft/s^3, ft/s, ft/s^2, ft/s^3, -, lbf/ft^2, lbf, lbf, lbf), in one evaluation.

    The first five are Lie derivatives of the outputs along the flow and do not
    depend on the inputs (V has relative degree 3, h relative degree 4); nor do the
    forces (the elevator enters only the pitching moment, which is not reported).
    """
    return FUNCTIONS[p.coefficient_set, "outputs"](x, p)


def output_derivatives(x, p):
    """(V', V'', h', h'', h''') [ft/s^2, ft/s^3, ft/s, ft/s^2, ft/s^3] at state ``x`` (see :func:`outputs`)."""
    return outputs(x, p)[:5]


def input_output_form(x, p):
    """``f`` (2,) and ``B`` (2, 2) of [V''', h''''] = f(x) + B(x) [beta_c, delta_e].

    Units: f in (ft/s^4, ft/s^4); B rows (ft/s^4 per unit beta_c, ft/s^4 per rad).
    """
    f_V, f_h, b11, b12, b21, b22 = FUNCTIONS[p.coefficient_set, "io_form"](x, p)
    return np.array([f_V, f_h]), np.array([[b11, b12], [b21, b22]])


def jacobians(x, u, p):
    """dF/dx (7, 7) and dF/du (7, 2) of the equations of motion at (x, u)."""
    values = FUNCTIONS[p.coefficient_set, "jacobians"](x, u, p)
    return np.reshape(values[:49], (7, 7)), np.reshape(values[49:], (7, 2))
