"""Trim of the winged-cone vehicle in level cruise.

Solves V' = gamma' = q' = 0 for (alpha, beta, delta_e) at gamma = q = beta_dot = 0
and given speed and altitude, with the engine at rest (beta_c = beta).
"""
from typing import NamedTuple

import numpy as np
from scipy.optimize import root

from .atmosphere import speed_of_sound
from .derivatives import jacobians
from .dynamics import rates
from .errors import InvalidParameterError

#: Rows of the state derivative the trim zeroes (V', gamma', q') and the
#: unknowns it solves for: state alpha, state beta, input delta_e.
_RESIDUAL_ROWS = (0, 1, 4)

#: First guess (alpha [rad], beta [-], delta_e [rad]): the often-quoted trim.
_FIRST_GUESS = (0.0315, 0.183, -0.0066)

#: Largest accepted |V'| [ft/s^2], |gamma'| [rad/s], |q'| [rad/s^2] at a trim.
TRIM_TOLERANCE = 1e-9


class TrimPoint(NamedTuple):
    """A trimmed flight condition: state, inputs and the residual of (V', gamma', q')."""

    state: tuple      #: (V, gamma, h, alpha, q, beta, beta_dot)
    inputs: tuple     #: (beta_c, delta_e)
    residual: tuple   #: (V' [ft/s^2], gamma' [rad/s], q' [rad/s^2]) at the trim


def _condition(unknowns, speed, altitude):
    alpha, beta, delta_e = (float(v) for v in unknowns)
    return (speed, 0.0, altitude, alpha, 0.0, beta, 0.0), (beta, delta_e)


def trim(p, mach=15.0, altitude=110_000.0):
    """Trim at ``mach`` [-] and ``altitude`` [ft] for vehicle ``p``; raises if it fails."""
    if not (np.isfinite(mach) and mach > 0):
        raise InvalidParameterError(f"trim Mach = {mach!r} must be finite and > 0")
    if not (np.isfinite(altitude) and altitude >= 0):
        raise InvalidParameterError(f"trim altitude = {altitude!r} ft must be finite and >= 0")
    speed = mach * speed_of_sound(altitude)

    def residual(unknowns):
        x, u = _condition(unknowns, speed, altitude)
        return np.take(rates(x, u, p), _RESIDUAL_ROWS)

    def jacobian(unknowns):
        x, u = _condition(unknowns, speed, altitude)
        d_dx, d_du = jacobians(x, u, p)
        # beta_c = beta at trim, so d/dbeta collects the state and the input column
        d_dbeta = d_dx[:, 5] + d_du[:, 0]
        columns = np.column_stack((d_dx[:, 3], d_dbeta, d_du[:, 1]))
        return columns[list(_RESIDUAL_ROWS)]

    # judged by the residual itself: hybr reports "xtol too small" once it sits on
    # the root to rounding, which is success here
    solution = root(residual, _FIRST_GUESS, jac=jacobian, method="hybr", options={"xtol": 1e-14})
    x, u = _condition(solution.x, speed, altitude)
    left = residual(solution.x)
    if np.max(np.abs(left)) > TRIM_TOLERANCE:
        raise InvalidParameterError(
            f"no trim at Mach {mach}, {altitude} ft: {solution.message}; residual {left}")
    return TrimPoint(x, u, tuple(float(v) for v in left))
