"""Trim of the winged-cone vehicle in level cruise.

Solves V' = gamma' = q' = 0 for (alpha, beta, delta_e) at gamma = q = beta_dot = 0
and given speed and altitude, with the engine at rest (beta_c = beta), by
Newton's method on the analytic Jacobian (three unknowns, quadratic
convergence from the often-quoted trim in 4 to 6 iterations).

Why not scipy.optimize.root: the plant FMU runs this at initialization, and in
a non-Python host the embedded interpreter is finalized by pythonfmu at exit;
scipy's ``_uarray`` extension (imported with scipy.optimize) then frees an
exception type that a module dictionary still references (valgrind:
``globals_free`` in ``_uarray``, read after free in ``Py_FinalizeEx``), which
crashed the ``ecos`` command line after it had written its results. The FMU
imports numpy only; the tests check this solver against scipy's ``root``.
"""
from typing import NamedTuple

import numpy as np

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
#: Newton's method stops below this residual (rounding level of V' at Mach 15) or after the iterations.
_CONVERGED, _MAX_ITERATIONS, _HALVINGS = 1e-14, 50, 30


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

    unknowns = np.array(_FIRST_GUESS)
    left = residual(unknowns)
    for _ in range(_MAX_ITERATIONS):
        size = np.max(np.abs(left))
        if not size > _CONVERGED:
            break
        try:
            step = np.linalg.solve(jacobian(unknowns), left)
        except np.linalg.LinAlgError:
            break  # a singular Jacobian: no trim near here (reported below)
        for _ in range(_HALVINGS):  # damped: the first step that reduces the residual
            candidate = unknowns - step
            candidate_left = residual(candidate)
            if np.max(np.abs(candidate_left)) < size:
                unknowns, left = candidate, candidate_left
                break
            step = 0.5 * step
        else:
            break  # no step reduces the residual any more: as close as rounding allows
    x, u = _condition(unknowns, speed, altitude)
    if not np.max(np.abs(left)) <= TRIM_TOLERANCE:
        raise InvalidParameterError(f"no trim at Mach {mach:g}, {altitude:,.0f} ft: Newton's method left the "
                                    f"residual V' = {left[0]:.3g} ft/s2, gamma' = {left[1]:.3g} rad/s, q' = "
                                    f"{left[2]:.3g} rad/s2 (each must be within +-{TRIM_TOLERANCE:g})")
    return TrimPoint(x, u, tuple(float(v) for v in left))
