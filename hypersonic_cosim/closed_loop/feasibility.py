"""What a maneuver asks of the vehicle: the angle of attack, throttle and elevator that fly its reference.

At each time the reference's V_d, V_d', h_d, h_d', h_d'' fix the flight path the vehicle must fly,

    gamma_d = asin(h_d' / V_d),   gamma_d' = (h_d'' - V_d' sin gamma_d) / (V_d cos gamma_d),

and the plant's equations of motion (``fmu_plant.dynamics.rates``) give the quasi-steady pull-up that flies it:
(alpha, beta, delta_e) with V' = V_d', gamma' = gamma_d' and q' = 0 at q = gamma_d' (alpha held, the engine at
rest: beta_c = beta, beta_dot = 0). Quasi-steady: alpha's own rate is left out, what a maneuver slow beside the
short period (0.05 Hz against its ~1 Hz) allows. The thrust law's branch below full thrust is carried on past it
(its kink at beta = 1 is the fuelling's limit, not a law the vehicle can fly beyond), so that a maneuver asking
more thrust than the engine has solves, with beta > 1. This is the plant's model, which the controller never
sees: it says whether a command can be followed at all (an alpha past the model's 10 deg or the protection's
limit, a throttle below 0 or above 1, an elevator past its 20 deg), beside what the law did with it
(docs/field-cases.md).
"""
import math
from types import SimpleNamespace

import numpy as np

from hypersonic_cosim.fmu_plant import scalar_ops
from hypersonic_cosim.fmu_plant.dynamics import rates

#: the rows of dx/dt the pull-up sets: V', gamma', q'
_ROWS = (0, 1, 4)
#: the plant's float ops with the thrust law's lower branch everywhere (its only ``where`` is the kink)
_UNSATURATED = SimpleNamespace(**{**{name: f for name, f in vars(scalar_ops).items() if not name.startswith("_")},
                                   "where": lambda condition, if_true, if_false: if_true})
#: the spacing of the reference's samples [s]: 200 to the 0.05 Hz sines' half period, 20 to the velocity
#: step's prefilter time constant (1 s), so that the largest asked is found to well within the table's 3 digits
SPACING = 0.05
#: the largest residual of (V' [ft/s2], gamma' [rad/s], q' [rad/s2]) accepted
TOLERANCE = 1e-9


class InfeasibleError(ValueError):
    """No pull-up flies the reference at a time: scipy's root found no solution near the last one."""


def flight_path(velocity, altitude):
    """(V [ft/s], gamma [rad], V' [ft/s2], gamma' [rad/s]) of (V_d, V_d', ...) and (h_d, h_d', h_d'', ...)."""
    V, V_dot = velocity[0], velocity[1]
    h_dot, h_ddot = altitude[1], altitude[2]
    gamma = math.asin(h_dot / V)
    return V, gamma, V_dot, (h_ddot - V_dot * math.sin(gamma)) / (V * math.cos(gamma))


def pull_up(vehicle, speed, altitude, gamma, V_dot, gamma_dot, guess):
    """(alpha [rad], beta [-], delta_e [rad]) with V' = ``V_dot``, gamma' = ``gamma_dot`` and q' = 0 at
    q = ``gamma_dot``, from ``guess``: scipy's hybrid Powell method (its own finite differences: the plant's
    analytic Jacobian has the kink the thrust law here does not)."""
    from scipy.optimize import root  # at use: the field table's import stays light

    def state(unknowns):
        alpha, beta, delta_e = unknowns
        return (speed, gamma, altitude, alpha, gamma_dot, beta, 0.0), (beta, delta_e)

    target = np.array([V_dot, gamma_dot, 0.0])

    def residual(unknowns):
        return np.take(rates(*state(unknowns), vehicle, _UNSATURATED), _ROWS) - target

    found = root(residual, guess, method="hybr", options={"xtol": 1e-13})
    left = residual(found.x)
    if not np.max(np.abs(left)) <= TOLERANCE:
        raise InfeasibleError(f"no pull-up at V = {speed:.6g} ft/s, h = {altitude:.6g} ft, gamma' = {gamma_dot:.3g} "
                              f"rad/s: the residual V' {left[0]:.3g} ft/s2, gamma' {left[1]:.3g} rad/s, q' "
                              f"{left[2]:.3g} rad/s2")
    return tuple(float(v) for v in found.x)


def asked(scenario, stop, spacing=SPACING):
    """(times [s], alpha [rad], beta [-], delta_e [rad]) the pull-up asks along ``scenario``'s reference from 0 to
    ``stop`` [s], each solve starting from the last (the first from the trim)."""
    from hypersonic_cosim.fmu_plant.trim import trim
    start = trim(scenario.vehicle, scenario.plant.trim_mach, scenario.plant.trim_altitude)
    guess = (start.state[3], start.state[5], start.inputs[1])
    velocity, altitude = scenario.reference.commands()
    times = np.arange(0.0, stop + 0.5 * spacing, spacing)
    solved = []
    for t in times:
        h = altitude.derivatives(t)
        V, gamma, V_dot, gamma_dot = flight_path(velocity.derivatives(t), h)
        guess = pull_up(scenario.vehicle, V, h[0], gamma, V_dot, gamma_dot, guess)
        solved.append(guess)
    alpha, beta, delta_e = np.array(solved).T
    return times, alpha, beta, delta_e
