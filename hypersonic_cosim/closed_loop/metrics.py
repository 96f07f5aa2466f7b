"""The figures a run is judged by: tracking errors beside what the commands did.

Tracking inside the spec can hide a chattering elevator, so every report puts
the commands' size, rate and step-to-step change next to the errors. One
function per kind of figure, over plain arrays: the direct loop's columns and
the co-simulation's results feed the same code.
"""
import math
from functools import cache

import numpy as np

from hypersonic_cosim.fmu_controller.description import DESCRIPTIONS, load_description
from hypersonic_cosim.fmu_plant.actuators import Actuators
from hypersonic_cosim.fmu_plant.derivatives import input_output_form
from hypersonic_cosim.fmu_plant.variables import configuration_from

#: The seed's spec: |V - V_d| < 1 ft/s from 20 s on, |h - h_d| < 1 ft from 25 s on.
VELOCITY_FROM, ALTITUDE_FROM, TOLERANCE = 20.0, 25.0, 1.0
#: Chatter is judged once the transient is over, from the velocity spec's start [s]
CHATTER_FROM = VELOCITY_FROM
#: Issue 9's limit on the elevator's step-to-step change after 20 s [deg]
CHATTER_LIMIT = 0.05
#: The target on the elevator's time on its rate limit: at most 1 % of the run after its first second
RATE_LIMITED_FROM, RATE_LIMITED_LIMIT = 1.0, 1.0           #: [s], [%]
#: A command within this relative margin of a limit is on it [-]: the controller's limiter lands on the
#: limit up to the rounding of its arithmetic
ON_LIMIT = 1e-9
#: The plant's actuator limits (the controller's by default too), what the commands are held to
PLANT_ACTUATORS = Actuators()
#: The paper's controller description, the project's own file
PAPER_DESCRIPTION = DESCRIPTIONS / "winged_cone.toml"


@cache
def _paper_b():
    """The paper's b [ft/s4], read once per process."""
    return load_description(PAPER_DESCRIPTION).design["b"]


def _largest(values):
    """max of ``values``; NaN for a run too short to reach the window (it cannot meet the spec)."""
    return float(values.max()) if values.size else math.nan


def tracking(t, V, V_d, h, h_d, alpha, gamma, velocity_from=VELOCITY_FROM, altitude_from=ALTITUDE_FROM):
    """Max |V - V_d| [ft/s] for t >= ``velocity_from`` (20 s), max |h - h_d| [ft] for t >= ``altitude_from``
    (25 s), and the largest workspace excursions from the start (V [ft/s], h [ft], alpha and gamma [deg])."""
    return {"velocity_error": _largest(np.abs(V - V_d)[t >= velocity_from]),
            "altitude_error": _largest(np.abs(h - h_d)[t >= altitude_from]),
            "max_dV": float(np.abs(V - V[0]).max()), "max_dh": float(np.abs(h - h[0]).max()),
            "max_alpha_deg": math.degrees(float(np.abs(alpha).max())),
            "max_gamma_deg": math.degrees(float(np.abs(gamma).max()))}


def commands(t, beta_c, delta_e, limited, chatter_from=CHATTER_FROM):
    """What the commands did, sampled at the communication points ``t`` [s].

    largest |delta_e| [deg] and its largest rate |delta_e(k+1) - delta_e(k)| / h [deg/s]
    over the run; the throttle command's range [-]; the time the controller's command
    was held by an actuator limit [s]; and the chatter: the largest step-to-step
    change of delta_e [deg] from ``chatter_from`` (20 s) on.
    """
    elevator = np.degrees(delta_e)
    steps = np.diff(t)
    change = np.abs(np.diff(elevator))
    late = t[1:] >= chatter_from
    return {"max_elevator_deg": float(np.abs(elevator).max()),
            "max_elevator_rate_deg_s": float((change / steps).max()),
            "throttle_min": float(beta_c.min()), "throttle_max": float(beta_c.max()),
            "time_limited_s": float(steps[np.asarray(limited[:-1]) != 0].sum()),
            "chatter_deg": float(change[late].max()) if late.any() else math.nan}


def time_on_limits(t, beta_c, delta_e, actuators=PLANT_ACTUATORS, after=RATE_LIMITED_FROM):
    """The shares of the run [%] the commands, sampled at the communication points ``t`` [s] and held over
    each step, sat on a limit of ``actuators`` (the plant's by default).

    The elevator is on its rate limit over the step from t_k where
    |delta_e(k+1) - delta_e(k)| >= (1 - 1e-9) rate limit (t_k+1 - t_k), on its deflection limit where
    |delta_e(k)| >= (1 - 1e-9) deflection limit; the throttle where beta_c(k) is at its minimum or maximum.
    The rate-limit share is also given over the steps from ``after`` [s] on (the target's "after the first
    second"); NaN for a run that ends before it.
    """
    steps = np.diff(t)
    margin = 1.0 - ON_LIMIT
    elevator, throttle = np.asarray(delta_e), np.asarray(beta_c)[:-1]
    on_rate = np.abs(np.diff(elevator)) >= margin * actuators.elevator_rate_limit * steps
    on_deflection = np.abs(elevator[:-1]) >= margin * actuators.elevator_limit
    on_range = (throttle <= actuators.throttle_min) | (throttle >= actuators.throttle_max)
    late = t[:-1] >= after

    def share(held, where=slice(None)):
        total = steps[where].sum()
        return float(100.0 * steps[where][held[where]].sum() / total) if total > 0 else math.nan

    return {"elevator_rate_limited_pct": share(on_rate), "elevator_rate_limited_late_pct": share(on_rate, late),
            "elevator_deflection_limited_pct": share(on_deflection), "throttle_limited_pct": share(on_range)}


def throttle_holds(t, beta_c, actuators=PLANT_ACTUATORS):
    """[(begin, end)] [s] of each stretch the throttle command, sampled at ``t`` and held over each step, sat
    at its minimum or maximum: from the first point on the limit to the point the command left it (the run's
    end for a hold it never left)."""
    throttle = np.asarray(beta_c)
    on = (throttle <= actuators.throttle_min) | (throttle >= actuators.throttle_max)
    edges = np.flatnonzero(np.diff(np.concatenate(([0], on.astype(np.int8), [0]))))
    return [(float(t[b]), float(t[min(e, len(t) - 1)])) for b, e in zip(edges[::2], edges[1::2])]


def meets_spec(figures):
    return figures["velocity_error"] < TOLERANCE and figures["altitude_error"] < TOLERANCE


def is_clean(figures):
    """Spec met and the elevator's step-to-step change after 20 s under 0.05 deg."""
    return meets_spec(figures) and figures["chatter_deg"] < CHATTER_LIMIT


def of_direct(result):
    """Tracking and command figures of a :func:`hypersonic_cosim.closed_loop.direct.run` result."""
    r = result
    return {**tracking(r["time"], r["V"], r["V_d"], r["h"], r["h_d"], r["alpha"], r["gamma"]),
            **commands(r["time"], r["beta_c"], r["delta_e"], r["limited"])}


def of_cosimulation(column, velocity_from=VELOCITY_FROM, altitude_from=ALTITUDE_FROM, chatter_from=CHATTER_FROM):
    """Tracking and command figures of the HypersonicLoop system's results ({name: array}), the tracking
    errors over t >= ``velocity_from`` and t >= ``altitude_from`` [s], the chatter from ``chatter_from``."""
    c = column
    return {**tracking(c["time"], c["plant.V"], c["reference.V_d"], c["plant.h"], c["reference.h_d"],
                       c["plant.alpha"], c["plant.gamma"], velocity_from, altitude_from),
            **commands(c["time"], c["controller.beta_c"], c["controller.delta_e"], c["controller.limited"],
                       chatter_from)}


#: the plant states in the order the plant's equations take them
STATES = ("plant.V", "plant.gamma", "plant.h", "plant.alpha", "plant.q", "plant.beta", "plant.beta_dot")


def gain_bound(column, configuration, every=10):
    """The smallest eigenvalue of (B + B^T)/2 [ft/s4] along the run (every ``every``-th point) of the plant
    ``configuration`` (a PlantConfiguration): the vehicle's B, from the elevator fault's time on the faulty
    vehicle's. Assumption 1's mu >= b holds where it is at least the controller's b."""
    nominal, fault = configuration.vehicle, configuration.fault
    faulty = fault.faulty(nominal)
    fault_time = fault.time if fault.factor != 1.0 else math.inf  # the plant's own rule: no fault at factor 1
    states = np.column_stack([column[name][::every] for name in STATES])
    smallest = math.inf
    for t, x in zip(column["time"][::every], states):
        B = np.array(input_output_form(tuple(x), faulty if t >= fault_time else nominal)[1])
        smallest = min(smallest, float(np.linalg.eigvalsh((B + B.T) / 2)[0]))
    return smallest


def of_campaign_run(column, drawn):
    """A Monte Carlo run's figures: those of :func:`of_cosimulation`, the spec and chatter flags, and
    whether the controller's b stayed below the plant's gain along the run (the drawn vehicle's B, the faulty
    elevator's from the fault on)."""
    plant = {name.split(".", 1)[1]: value for name, value in drawn.items() if name.startswith("plant.")}
    b = drawn.get("controller.b", _paper_b())
    figures = of_cosimulation(column)
    bound = gain_bound(column, configuration_from(plant))
    return {**figures, "lambda_min": bound, "b_respected": bound >= b, "meets_spec": meets_spec(figures),
            "clean": is_clean(figures)}
