"""Field cases: named maneuvers, host steps, sensors and faults through the master, and their table.

``python -m hypersonic_cosim.closed_loop.field [SYSTEM.ssp] [--markdown PATH]`` runs every case of
:func:`cases` through :func:`hypersonic_cosim.master.simulate_ssp` (the system: default
build/HypersonicLoopAllNative.ssp, the native FMUs), in worker processes, and prints the Markdown table
(``--markdown docs/field-cases.md`` writes it there, with its header). A case is data (:class:`Case`):
the system's parameter overrides, the step, the order, the stop time and the windows it is judged in;
:func:`run_case` is a function of them alone.

Each case's figures:

* the tracking errors over its windows: max |V - V_d| [ft/s] for t >= the velocity window's start and
  max |h - h_d| [ft] for t >= the altitude window's, both under 1 ft/s, 1 ft to meet the spec. The paper's
  maneuver keeps the paper's windows (20 s, 25 s); a sine has no end and is judged from the same 20 s,
  25 s; a prefiltered step is judged 10 s (V) and 15 s (h) after its command is within 1 % of the step
  (:func:`after_step`: the paper's windows stand so to its own step at 0 s, within 1 % at 11 s), or after
  the throttle last left a limit it reached from the step's start on, whichever is later
  (:func:`followed_windows`: a step the vehicle cannot follow at 0 or full thrust ends when it can); a
  fault 10 s after it;
* max |alpha| [deg], max |delta_e| [deg], the largest delta_e rate [deg/s], the shares of time [%] a
  command sat on a limit (:func:`~hypersonic_cosim.closed_loop.metrics.time_on_limits`: the elevator on its
  rate limit, over the run and after its first second, on its deflection limit, the throttle at 0 or 1),
  and the chatter: the largest |delta_e(k+1) - delta_e(k)| [deg] from the velocity window's start on (the
  paper's 20 s; a maneuver's own transient, a fault's, is not chatter); for a step, the largest errors
  between its start and its windows, what the held throttle left (bounded: no windup);
* for a maneuver, what it asks of the vehicle's model whatever the law does (:func:`asked_by`): the largest
  |alpha| [deg], the throttle's range [-] and the largest |delta_e| [deg] of the quasi-steady pull-up that
  flies its reference exactly (:mod:`~hypersonic_cosim.closed_loop.feasibility`);
* passed: the spec met, the chatter at most 0.05 deg and the elevator on its rate limit at most 1 % of the
  time after the first second; or the master's reason when the run failed (a CoSimulationError: the plant
  refusing a step beyond its alpha limit), or why it was skipped (a parameter the system's FMU does not
  have yet).

The elevator figures are of what the plant receives. The master records only the outputs its loop reads
(``simulate_ssp(outputs=...)`` selects among them), so the plant's input ``delta_e`` cannot be recorded
in the compiled loop; ``CoSimulation.get("plant.delta_e")`` reads it (fmi2GetReal on an input) but
returns to Python at every step. The figures use ``controller.delta_e`` instead: the connection
controller.delta_e -> plant.delta_e has no unit conversion or transformation (rad to rad), and the
master sets the plant's input at t_k from the very value it read and records at t_k, in either order
(under Jacobi the controller's output it reads at t_k is the one computed from the inputs of t_k-1). So
the two are the same numbers at every communication point;
``tests/test_field_cases.py`` reads the plant's input through fmi2GetReal at every step and checks it.
"""
import argparse
import math
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from hypersonic_cosim.fmu_plant.actuators import Actuators
from hypersonic_cosim.fmu_plant.configuration import PlantConfiguration
from hypersonic_cosim.fmu_plant.errors import PlantError
from hypersonic_cosim.fmu_plant.sensors import CHANNELS, NAVIGATION_GRADE
from hypersonic_cosim.fmu_reference.commands import PrefilteredStep, ReferenceParameters

from .envelope import ALTITUDES, MACHS, RECORDED, condition_overrides
from .metrics import (
    ALTITUDE_FROM,
    CHATTER_LIMIT,
    RATE_LIMITED_LIMIT,
    VELOCITY_FROM,
    meets_spec,
    of_cosimulation,
    throttle_holds,
    time_on_limits,
)
from .report import (
    NAVIGATION_MEASUREMENT,
    OUTPUT_FEEDBACK,
    altitude_noise,
    controller_overrides,
    navigation_measurement,
    sensor_overrides,
)
from .scenario import Scenario, at_flight_condition

SYSTEM = "build/HypersonicLoopAllNative.ssp"
STOP = 60.0                   #: the stop time of a case whose windows it leaves long enough [s]
JUDGED = 25.0                 #: the least time a case is judged over [s]
STEP_TIME = 5.0               #: a step maneuver's start, after the opening transient [s]
SETTLED = 0.01                #: a prefiltered step's maneuver ends when its command is within 1 % of the step [-]
#: a step's run leaves room for a throttle hold this long past its command's settling, 25 s still judged [s]
#: (the longest measured: the V step -100 ft/s at Mach 18, 120,000 ft, at 0 thrust to 29.7 s, 13.7 s past)
HOLD_ALLOWANCE = 20.0
VELOCITY_SETTLE, ALTITUDE_SETTLE = 10.0, 15.0  #: the windows' start after a maneuver's end [s]
PAPER_WINDOWS = (VELOCITY_FROM, ALTITUDE_FROM)  #: the paper's windows: |V - V_d| from 20 s, |h - h_d| from 25 s
#: (sample period [s], lag [s]) of every channel of the navigation-grade suite: a navigation solution at
#: 100 Hz, its filters' lag; the law tracks the h it is given, so h follows the sine late by about the lag
#: and half the sample period (31 ft/s of h' on the sine: 0.31 ft per 10 ms)
SENSOR_TIMING = ((0.01, 0.005), (0.01, 0.02))
FAULT_TIME, FAULT_FACTOR, FAULT_JUDGED_AFTER = 30.0, 0.3, 10.0  #: [s], [-], [s]
#: white noise on h alone [ft per 1 ms sample] for the V-and-h-only mode: far below a sensor's, what seeded its
#: instability with the boundary layer as designed (docs/derivation.md, section 12)
ALTITUDE_NOISE = (1e-8, 1e-5)


@dataclass(frozen=True)
class Case:
    group: str
    name: str
    parameters: tuple = ()         #: (("component.variable", value in its unit), ...) overrides
    windows: tuple = PAPER_WINDOWS  #: (velocity window's start, altitude window's start) [s]; both end at stop
    stop: float = STOP             #: [s]
    step: float = 1e-3             #: communication step [s]
    algorithm: str = "gauss-seidel"
    maneuver_start: float | None = None  #: a step's start [s]: a throttle hold from it on postpones the windows

    @property
    def asks(self):
        """Whether its figures say what the maneuver asks of the vehicle (:func:`asked_by`): the maneuvers'."""
        return self.group == "maneuver"


def _settling(bandwidth, order):
    """The time [s] after its step a prefiltered step's command is within 1 % of the step, to the next
    whole second, from the reference's own closed form."""
    command = PrefilteredStep(0.0, 1.0, 0.0, bandwidth, order, order=1)
    t = 1.0
    while 1.0 - command.derivatives(t)[0] > SETTLED:
        t += 1.0
    return t


def after_step(step_time, bandwidth, order):
    """(windows [s], stop [s]) of a prefiltered step at ``step_time`` [s] through omega^n / (s + omega)^n
    (``bandwidth`` [rad/s], n = ``order``): judged from 10 s (V), 15 s (h) after the command is within 1 %;
    run at least 25 s past the later window's start and a throttle hold of 20 s (to the next 10 s), 60 s at
    least."""
    end = step_time + _settling(bandwidth, order)
    windows = (end + VELOCITY_SETTLE, end + ALTITUDE_SETTLE)
    return windows, max(STOP, 10.0 * math.ceil((windows[1] + HOLD_ALLOWANCE + JUDGED) / 10.0))


def followed_windows(holds, windows, start):
    """(windows [s], the end of the hold that set them [s] or None): ``windows``, or 10 s (V) and 15 s (h)
    after the throttle last left a limit it sat on after ``start`` [s] (``holds``: [(begin, end)] [s]), a hold
    begun before the windows open, whichever is later. A thrust command the vehicle cannot follow (below 0,
    above full) holds the throttle, and the law cannot act on the velocity error until it leaves the limit:
    the maneuver ends there. A hold that begins once the windows are open is judged, not waited for."""
    held_until, nominal = start, windows
    while True:
        later = [end for begin, end in holds if begin < windows[0] and end > held_until]
        if not later:
            return windows, (None if windows == nominal else held_until)
        held_until = max(later)
        windows = (max(windows[0], held_until + VELOCITY_SETTLE), max(windows[1], held_until + ALTITUDE_SETTLE))


def maneuvers():
    """{name: (the reference's overrides, windows [s], stop [s], the step's start [s] or None)}: one line a
    maneuver."""
    r = ReferenceParameters()
    velocity = after_step(STEP_TIME, r.prefilter_bandwidth, r.prefilter_order)
    altitude = after_step(STEP_TIME, r.altitude_prefilter_bandwidth, r.altitude_prefilter_order)
    hold_h, hold_V = {"altitude_amplitude": 0.0}, {"velocity_step": 0.0}
    return {
        "V step +200 ft/s": ({**hold_h, "velocity_step": 200.0, "velocity_step_time": STEP_TIME}, *velocity,
                             STEP_TIME),
        "V step -100 ft/s": ({**hold_h, "velocity_step": -100.0, "velocity_step_time": STEP_TIME}, *velocity,
                             STEP_TIME),
        "h sine +-300 ft, 0.05 Hz": ({**hold_V, "altitude_amplitude": 300.0}, PAPER_WINDOWS, STOP, None),
        "h sine +-500 ft, 0.05 Hz": ({**hold_V, "altitude_amplitude": 500.0}, PAPER_WINDOWS, STOP, None),
        "the paper's (V +50 ft/s, h +-100 ft 0.05 Hz)": ({}, PAPER_WINDOWS, STOP, None),
        "climb +2,000 ft": ({**hold_h, **hold_V, "altitude_step": 2000.0, "altitude_step_time": STEP_TIME},
                            *altitude, STEP_TIME),
        "descent -2,000 ft": ({**hold_h, **hold_V, "altitude_step": -2000.0, "altitude_step_time": STEP_TIME},
                              *altitude, STEP_TIME),
    }


def _at(mach, altitude):
    """:func:`condition_overrides`, None where the vehicle does not trim."""
    try:
        return condition_overrides(mach, altitude)
    except PlantError:
        return None


def _items(overrides):
    return tuple(sorted(overrides.items()))


def cases():
    """Every field case, in the table's order."""
    paper = _items({})
    table = []
    navigation = sensor_overrides(NAVIGATION_GRADE)

    def estimated(mode):
        return (f"V'' and h''' estimated (measurement = {mode['measurement']}, Phi {mode['Phi']:g} ft/s3, k_I "
                f"{mode['k_I'][0]:g} 1/s, layer_gain {mode['layer_gain']:,.0f} ft/s4, k_layer "
                f"{mode['k_layer'][0]:g} and {mode['k_layer'][1]:.3g})")

    trimmed, across = Scenario().plant, []  # across: the sensor cases at the other trimmed conditions
    for mach in MACHS:
        for altitude in ALTITUDES:
            at = _at(mach, altitude)
            if at is None:  # Mach 10 at 120,000 ft: no equilibrium
                continue
            where = f"Mach {mach:g}, {altitude:,.0f} ft"
            for suffix, sensors in (("", {}), (", navigation grade", navigation)):  # noise-free, then the sensors'
                for name, (reference, windows, stop, start) in maneuvers().items():
                    if sensors and not reference:  # the paper's maneuver with the sensors: the sensor cases below
                        continue
                    overrides = {**at, **sensors, **{f"reference.{k}": v for k, v in reference.items()}}
                    table.append(Case("maneuver", f"{where}: {name}{suffix}", _items(overrides), windows, stop,
                                      maneuver_start=start))
            if (mach, altitude) != (trimmed.trim_mach, trimmed.trim_altitude):  # the paper's: the sensor cases below
                across.append(Case("sensors", f"{where}: the paper's, navigation grade", _items({**at, **navigation})))
                mode = navigation_measurement(mach, altitude)  # its in-layer gain set at the condition
                across.append(Case("sensors", f"{where}: the paper's, navigation grade, {estimated(mode)}",
                                   _items({**at, **navigation, **controller_overrides(mode)})))
    for step in (2.5e-4, 5e-4, 1e-3, 2e-3, 5e-3, 8e-3, 1e-2):
        for algorithm in ("gauss-seidel", "jacobi"):
            table.append(Case("host step", f"the paper's, {step * 1e3:g} ms, {algorithm}", paper,
                              step=step, algorithm=algorithm))
    table.append(Case("sensors", "the paper's, no noise", paper))
    table.append(Case("sensors", "the paper's, V noise 0.5 ft/s, h noise 2 ft",
                      _items({"plant.V_noise": 0.5, "plant.h_noise": 2.0})))
    table.append(Case("sensors", "the paper's, navigation grade (V, h, h_dot, V_dot, h_ddot measured)",
                      _items(navigation)))
    estimating = controller_overrides(NAVIGATION_MEASUREMENT)
    table.append(Case("sensors", f"the paper's, no noise, {estimated(NAVIGATION_MEASUREMENT)}", _items(estimating)))
    table.append(Case("sensors", f"the paper's, navigation grade, {estimated(NAVIGATION_MEASUREMENT)}",
                      _items({**navigation, **estimating})))
    table += across
    for period, lag in SENSOR_TIMING:
        timed = replace(NAVIGATION_GRADE, sample_period=(period,) * len(CHANNELS), lag=(lag,) * len(CHANNELS))
        name = f"the paper's, navigation grade sampled every {period * 1e3:g} ms, lag {lag * 1e3:g} ms"
        table.append(Case("sensors", name, _items(sensor_overrides(timed))))
        lead = lag + period / 2  # the lag and the hold's mean age, taken back (docs/derivation.md, section 12)
        table.append(Case("sensors", f"{name}, led {lead * 1e3:g} ms",
                          _items({**sensor_overrides(timed), "controller.sensor_lead_V": lead,
                                  "controller.sensor_lead_h": lead})))
    feedback = controller_overrides(OUTPUT_FEEDBACK)
    only = f"V and h measured only (measurement = {OUTPUT_FEEDBACK['measurement']})"
    widened = f"{only}, layer_gain {OUTPUT_FEEDBACK['layer_gain']:,.0f} ft/s4"
    table.append(Case("sensors", f"the paper's, no noise, {widened}", _items(feedback)))
    for sigma in ALTITUDE_NOISE:
        noise = sensor_overrides(altitude_noise(sigma))
        table.append(Case("sensors", f"the paper's, h noise {sigma:g} ft, {widened}", _items({**noise, **feedback})))
    table.append(Case("sensors", f"the paper's, h noise {ALTITUDE_NOISE[0]:g} ft, {only}, the layer as designed "
                                 "(layer_gain 0)",
                      _items({**sensor_overrides(altitude_noise(ALTITUDE_NOISE[0])),
                              **feedback, "controller.layer_gain": 0.0})))
    table.append(Case("fault", f"the paper's, elevator effectiveness x {FAULT_FACTOR:g} from {FAULT_TIME:g} s",
                      _items({"plant.elevator_fault_time": FAULT_TIME, "plant.elevator_fault_factor": FAULT_FACTOR}),
                      (FAULT_TIME + FAULT_JUDGED_AFTER,) * 2))
    return table


def missing_parameters(system, names):
    """The "component.variable" of ``names`` the system's FMUs do not have, read from their model
    descriptions (no FMU unpacked past that, none loaded)."""
    from fmpy import read_model_description

    from hypersonic_cosim.master.ssd import read_system
    description = read_system(system)
    wanted = {}
    for name in names:
        component, variable = name.split(".", 1)
        wanted.setdefault(component, []).append(variable)
    missing = []
    with tempfile.TemporaryDirectory() as folder:
        for component, variables in wanted.items():
            archive = description.files.copy_to(description.components[component].source, Path(folder) / "a.fmu")
            have = {v.name for v in read_model_description(str(archive), validate=False).modelVariables}
            missing += [f"{component}.{v}" for v in variables if v not in have]
    return missing


def errors_before(results, start, windows):
    """(max |V - V_d| [ft/s], max |h - h_d| [ft]) from a maneuver's ``start`` [s] to its windows [s]: what the
    maneuver left before it was judged (bounded where a held throttle kept the law from acting; windup
    would grow it)."""
    t = results["time"]
    return tuple(float(np.abs(results[f"plant.{y}"] - results[f"reference.{y}_d"])[(t >= start) & (t < opens)].max())
                 for y, opens in zip("Vh", windows))


def asked_by(parameters, stop):
    """(max |alpha| [deg], the throttle's least and largest [-], max |delta_e| [deg]) the quasi-steady pull-up
    asks along the reference of the ``parameters`` overrides from 0 to ``stop`` [s]
    (:func:`~hypersonic_cosim.closed_loop.feasibility.asked`), the plant trimmed at their plant.trim_mach and
    plant.trim_altitude: what the vehicle's model says a maneuver needs, whatever the law does."""
    from .feasibility import asked
    given, nominal = dict(parameters), Scenario()
    scenario = at_flight_condition(nominal, given.get("plant.trim_mach", nominal.plant.trim_mach),
                                   given.get("plant.trim_altitude", nominal.plant.trim_altitude))
    reference = {name.split(".", 1)[1]: value for name, value in given.items() if name.startswith("reference.")}
    _, alpha, beta, delta_e = asked(replace(scenario, reference=replace(scenario.reference, **reference)), stop)
    return (math.degrees(np.abs(alpha).max()), float(beta.min()), float(beta.max()),
            math.degrees(np.abs(delta_e).max()))


def run_case(system, parameters, step, algorithm, stop, windows, maneuver_start=None, asks=False):
    """The figures of ``system`` through the master with the ``parameters`` overrides (("component.variable",
    value), ...) at ``step`` [s] in ``algorithm``'s order to ``stop`` [s], the tracking judged over
    ``windows`` (velocity's, altitude's start [s]), for a step starting at ``maneuver_start`` [s] over the
    windows a throttle hold postpones them to (:func:`followed_windows`); {"skipped": why} where the system's
    FMUs lack a parameter, {"failure": the master's reason} where the run failed."""
    from hypersonic_cosim.master import CoSimulationError, simulate_ssp
    missing = missing_parameters(system, [name for name, _ in parameters])
    if missing:
        by_component = {}
        for name in missing:
            component, variable = name.split(".", 1)
            by_component.setdefault(component, []).append(variable)
        return {"skipped": "needs " + "; ".join(f"the {c}'s {', '.join(v)}" for c, v in by_component.items())}
    asked = {"asked": asked_by(parameters, stop)} if asks else {}
    try:
        results = simulate_ssp(system, stop_time=stop, step_size=step, algorithm=algorithm,
                               parameters=dict(parameters), outputs=RECORDED)
    except CoSimulationError as error:
        return {**asked, "failure": str(error).splitlines()[0]}
    t, held_until = results["time"], None
    if maneuver_start is not None:
        windows, held_until = followed_windows(throttle_holds(t, results["controller.beta_c"]), windows,
                                               maneuver_start)
    figures = {**of_cosimulation(results, *windows, chatter_from=windows[0]),
               **time_on_limits(t, results["controller.beta_c"], results["controller.delta_e"]),
               "windows": windows, "held_until": held_until}
    if maneuver_start is not None:
        figures["before_windows"] = errors_before(results, maneuver_start, windows)
    return {**asked, **figures, "passed": passed(figures)}


def passed(figures):
    """Spec met, chatter at most 0.05 deg, the elevator on its rate limit at most 1 % of the time after 1 s."""
    return (meets_spec(figures) and figures["chatter_deg"] <= CHATTER_LIMIT
            and figures["elevator_rate_limited_late_pct"] <= RATE_LIMITED_LIMIT)


def run_all(system, table=None, workers=None):
    """[(case, figures)] of ``table`` (default: :func:`cases`) on ``system``, in worker processes."""
    table = cases() if table is None else table
    # the most steps first, so that no long run is left alone at the end
    order = sorted(range(len(table)), key=lambda i: -table[i].stop / table[i].step)
    columns = zip(*[(system, c.parameters, c.step, c.algorithm, c.stop, c.windows, c.maneuver_start, c.asks)
                    for c in (table[i] for i in order)])
    # spawned workers: each loads its FMUs fresh, whatever the parent process has loaded
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
        figures = dict(zip(order, pool.map(run_case, *columns)))
    return [(case, figures[i]) for i, case in enumerate(table)]


HEADER = ["group", "case", "system", "step, order", "asked: max abs(alpha), throttle, max abs(delta_e)",
          "throttle held until", "windows: V, h from", "stop",
          "max abs(V - V_d)", "max abs(h - h_d)", "before the windows: max abs(V - V_d), abs(h - h_d)",
          "max abs(alpha)", "max abs(delta_e)", "max delta_e rate", "delta_e on rate limit: all, after 1 s",
          "delta_e on deflection limit", "throttle at 0 or 1", "chatter in the V window", "passed"]


def _figure(value, unit):
    """Three significant digits, so that every printed figure is within 0.5 % of the measured one."""
    return f"{value:.3g} {unit}"


def row(case, figures, system_name):
    held, windows, asked = figures.get("held_until"), figures.get("windows", case.windows), figures.get("asked")
    cells = [case.group, case.name, system_name, f"{case.step * 1e3:g} ms, {case.algorithm}",
             "-" if asked is None else f"{_figure(asked[0], 'deg')}, {asked[1]:.3g} to {asked[2]:.3g}, "
                                       f"{_figure(asked[3], 'deg')}",
             "-" if held is None else f"{held:g} s", f"{windows[0]:g} s, {windows[1]:g} s", f"{case.stop:g} s"]
    if "skipped" in figures or "failure" in figures:
        reason = figures.get("skipped") or figures["failure"]
        return cells + ["-"] * (len(HEADER) - len(cells) - 1) + [
            f"skipped: {reason}" if "skipped" in figures else f"no: {reason.replace('|', '/')}"]
    f = figures
    before = f.get("before_windows")
    return cells + [
        _figure(f["velocity_error"], "ft/s"), _figure(f["altitude_error"], "ft"),
        "-" if before is None else f"{_figure(before[0], 'ft/s')}, {_figure(before[1], 'ft')}",
        _figure(f["max_alpha_deg"], "deg"),
        _figure(f["max_elevator_deg"], "deg"), _figure(f["max_elevator_rate_deg_s"], "deg/s"),
        f"{f['elevator_rate_limited_pct']:.3g} %, {f['elevator_rate_limited_late_pct']:.3g} %",
        _figure(f["elevator_deflection_limited_pct"], "%"), _figure(f["throttle_limited_pct"], "%"),
        _figure(f["chatter_deg"], "deg"), "yes" if f["passed"] else "no"]


def table(results, system_name):
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(row(case, figures, system_name)) + " |" for case, figures in results]
    return "\n".join(lines)


def summary(results):
    """How many pass, failed to run, were skipped; and how many of the maneuvers that do not pass ask alpha past
    the protection's limit (no law within it follows them)."""
    ran, limit = [f for _, f in results if "skipped" not in f], _protection_limit_deg()
    failing = [f["asked"] for f in ran if "asked" in f and not f.get("passed", False)]
    return (f"{sum(f.get('passed', False) for f in ran)} of {len(ran)} cases run pass; "
            f"{sum('failure' in f for f in ran)} failed to run; {len(results) - len(ran)} skipped; "
            f"{sum(asked[0] > limit for asked in failing)} of the {len(failing)} maneuvers that do not pass ask "
            f"alpha past the protection's {limit:g} deg")


def _protection_limit_deg():
    """The default controller's alpha protection limit [deg] (its description's)."""
    from hypersonic_cosim.fmu_controller.description import winged_cone
    return math.degrees(winged_cone().protection.limit)


def page(results, system, command):
    """docs/field-cases.md: the table with a header saying how it was made."""
    return "\n".join([
        "# Field cases", "",
        f"Generated by `{command}` (`hypersonic_cosim/closed_loop/field.py` defines each case, its windows",
        "and its figures); `tests/test_field_cases.py` reruns every case and checks each figure here within",
        "2 %: regenerate the page with the same command after a change of the controller or of a case.", "",
        f"Every case runs through the master on `{Path(system).name}` (the native FMUs). The maneuvers",
        "fly from every flight condition of the envelope grid that trims (Mach 10 at 120,000 ft does not), the",
        "plant's trim and the reference's V_0, h_0 moved there, the controller unchanged; each again with the",
        "navigation-grade sensors (\"navigation grade\"; the paper's maneuver with them: the sensor cases). A",
        "step maneuver",
        f"starts at {STEP_TIME:g} s and is judged from 10 s (V) and 15 s (h) after its command is within 1 % of",
        "the step, or after the throttle last left a limit (0 or full thrust) it sat on from the step on",
        "(\"throttle held until\"), whichever is later: a thrust the vehicle cannot give holds the throttle, the",
        "law cannot act on the velocity error until it leaves the limit, and the maneuver ends there; the",
        "errors it left before the windows are shown beside (bounded, the windup a growth would show). The",
        "sines and the paper's maneuver are judged from 20 s (V) and 25 s (h), the paper's windows; the",
        f"fault from {FAULT_JUDGED_AFTER:g} s after it. The chatter is the largest step-to-step change of the",
        "elevator in the velocity window (from 20 s but for the steps and the fault, whose own transient is",
        "not chatter). The elevator figures are of `controller.delta_e` as the",
        "master records it, the very value it sets on the plant's input `delta_e`. \"Asked\" is what a",
        "maneuver asks of the vehicle's model whatever the law does: the largest abs(alpha), the throttle's range",
        "and the largest abs(delta_e) of the quasi-steady pull-up that flies its reference exactly",
        "(`hypersonic_cosim/closed_loop/feasibility.py`; a throttle above 1 is that multiple of full thrust, one",
        "below 0 a thrust the engine cannot give): no law follows a command that asks alpha past the model's",
        f"{math.degrees(PlantConfiguration().alpha_limit):g} deg, a throttle outside 0 to 1 or the elevator past "
        f"its {math.degrees(Actuators().elevator_limit):g} deg, and this",
        f"one holds alpha near its protection's {_protection_limit_deg():g} deg. Passed: both errors under",
        f"1 ft/s and 1 ft in their windows, the chatter at most {CHATTER_LIMIT:g} deg and the elevator on its",
        "rate limit (a change of at least 100 deg/s times the step) at most "
        f"{RATE_LIMITED_LIMIT:g} % of the time after the first second (the whole run's, transients included).",
        "", summary(results) + ".", "", table(results, Path(system).name), ""])


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m hypersonic_cosim.closed_loop.field",
                                     description="Run the field cases and print their Markdown table.")
    parser.add_argument("system", nargs="?", default=SYSTEM, help=f"the SSP system (default {SYSTEM})")
    parser.add_argument("--markdown", metavar="PATH", help="also write the table's page there "
                                                            "(docs/field-cases.md)")
    args = parser.parse_args(argv)
    results = run_all(args.system)
    print(table(results, Path(args.system).name))
    print("\n" + summary(results))
    if args.markdown:
        # the command names the system only where it is not a copy of the default one (a build elsewhere)
        named = [] if Path(args.system).name == Path(SYSTEM).name else [args.system]
        command = " ".join(["python -m hypersonic_cosim.closed_loop.field", *named, "--markdown", args.markdown])
        Path(args.markdown).write_text(page(results, args.system, command), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
