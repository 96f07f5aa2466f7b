"""The paper's tracking figures and what the commands did: the co-simulation beside the direct-loop baselines.

``python -m hypersonic_cosim.closed_loop.report results/results.arrows`` prints, and writes beside
the results as summary.md, the tables the README quotes: the adaptive
controller through the FMUs (from the results file) and, in the direct loop,
the paper's law (the default's options off), the known-model baseline, the
same law without adaptation, output feedback and sensor noise.
"""
import sys
from dataclasses import replace
from pathlib import Path

from hypersonic_cosim.fmu_controller.description import PER_OUTPUT, winged_cone
from hypersonic_cosim.fmu_plant.atmosphere import speed_of_sound
from hypersonic_cosim.fmu_plant.configuration import NOMINAL_ALTITUDE, NOMINAL_MACH
from hypersonic_cosim.fmu_plant.dynamics import dynamic_pressure
from hypersonic_cosim.fmu_plant.sensors import CHANNELS, FIELDS, NAVIGATION_GRADE, Sensors
from hypersonic_cosim.master.results import read_results

from .direct import run
from .metrics import CHATTER_LIMIT, is_clean, meets_spec, of_cosimulation, of_direct
from .scenario import Scenario

#: The paper's law: the default's options off (the integral term, the linear feedback, the complementary filters,
#: the blend, the protection, the centres on the references; docs/fmus/controller.md, "What the default law changes")
PAPERS_LAW = {"k_I": (0.0, 0.0), "k_lin": (0.0, 0.0), "Phi": 10.0, "output_filter": (0.0, 0.0),
              "blend_rate": (0.0, 0.0), "protection_gain": 0.0,
              "centre_reference": (0,) * len(winged_cone().network_inputs)}
#: Output feedback (section 12): only V and h measured, with a stronger integral term and the boundary layer kept
#: below the differentiators' bandwidth (layer_gain: what removes the mode's instability); no linear feedback on
#: S (section 17: it passes the estimates' noise to the elevator at every size of S)
OUTPUT_FEEDBACK = {"measurement": 1, "k_I": (2.0, 2.0), "k_lin": (0.0, 0.0), "Phi": 30.0, "layer_gain": 25000.0}
#: The in-layer feedback's gains (multiples of k_PD) of the navigation measurement mode where they were measured,
#: at Mach 10 / 110,000 ft (section 18)
NAVIGATION_LAYER_GAINS = (4.0, 4.0)
NAVIGATION_LAYER_CONDITION = (10.0, 110000.0)  #: (Mach, ft)
#: the altitude's gain goes as (qbar_ref / qbar)^this: measured (section 18; B_22 itself goes as qbar^2, and 2
#: flies the paper's maneuver as well but fewer of the field's other maneuvers)
NAVIGATION_LAYER_EXPONENT = 1.0


def dynamic_pressure_ratio(mach, altitude, reference):
    """qbar(mach, altitude) / qbar(reference), reference = (Mach, ft), in the plant model's atmosphere: what
    section 18's schedule is set by, per flight condition."""
    def qbar(mach, altitude):  # [lbf/ft^2]
        return dynamic_pressure(mach * speed_of_sound(altitude), altitude)
    return qbar(mach, altitude) / qbar(*reference)


def navigation_measurement(mach=NOMINAL_MACH, altitude=NOMINAL_ALTITUDE):
    """The navigation measurement mode's settings at (``mach``, ``altitude`` [ft]) (section 12): V, V', h, h', h''
    measured, V'' and h''' estimated by Levant differentiators of V' and h''; the boundary layer kept below their
    bandwidth (layer_gain: as wide as the estimates' noise asks, narrow without it) and the stronger integral
    term that takes up the layer's offset; no linear feedback on S (as OUTPUT_FEEDBACK) but the in-layer feedback
    of section 18, the altitude's gain scheduled on the dynamic pressure (NAVIGATION_LAYER_EXPONENT)."""
    ratio = dynamic_pressure_ratio(mach, altitude, NAVIGATION_LAYER_CONDITION)
    k_V, k_h = NAVIGATION_LAYER_GAINS
    # h's filter keeps the crossover of 0.3 1/s: the default's 0.2 trades altitude error for the elevator's step,
    # and here it left 0.233 to 0.325 ft for 0.186 to 0.303 with no smaller step (section 12)
    return {"measurement": 2, "Phi": 30.0, "k_I": (2.0, 2.0), "k_lin": (0.0, 0.0), "layer_gain": 12000.0,
            "k_layer": (k_V, k_h / ratio ** NAVIGATION_LAYER_EXPONENT), "output_filter": (0.3, 0.3)}


#: The navigation measurement mode at the paper's flight condition
NAVIGATION_MEASUREMENT = navigation_measurement()
#: Sensor noise the README reports: standard deviations per 1 ms sample (section 12)
SENSOR_NOISE = Sensors(noise=(0.05, 0.1, 0.0, 0.0, 0.0), seed=1)


def altitude_noise(sigma):
    """White noise of ``sigma`` [ft] per 1 ms sample on h alone (seed 1): far below any sensor's, what seeds the
    V-and-h-only mode's instability with the boundary layer as designed (docs/derivation.md, section 12)."""
    return Sensors(noise=tuple(sigma if channel == "h" else 0.0 for channel in CHANNELS), seed=1)


def controller_overrides(settings, component="controller"):
    """The controller record's ``settings`` ({field: value}) as the winged-cone FMU's parameter overrides."""
    per_output = {field: key for key, field in PER_OUTPUT.items()}
    names = [o.name for o in winged_cone().outputs]
    overrides = {}
    for field, value in settings.items():
        if field in per_output:
            overrides.update({f"{component}.{per_output[field]}_{n}": v for n, v in zip(names, value)})
        elif field == "centre_reference":  # per network input
            overrides.update({f"{component}.net_centre_reference[{k + 1}]": v for k, v in enumerate(value)})
        else:
            overrides[f"{component}.{field}"] = value
    return overrides


def sensor_overrides(sensors=SENSOR_NOISE, component="plant"):
    """``sensors`` as the plant FMU's parameter overrides: the seed and every entry that is not 0."""
    return {**{f"{component}.{channel}_{field}": value for field in FIELDS
               for channel, value in zip(CHANNELS, getattr(sensors, field)) if value != 0.0},
            f"{component}.noise_seed": sensors.seed}


def with_controller(settings, scenario=None):
    """``scenario`` (default: the paper's) with the controller's ``settings`` changed."""
    scenario = scenario or Scenario()
    return replace(scenario, controller=replace(scenario.controller, **settings))


def with_papers_law(scenario=None):
    return with_controller(PAPERS_LAW, scenario)


def with_noise(scenario=None, sensors=SENSOR_NOISE):
    scenario = scenario or Scenario()
    return replace(scenario, plant=replace(scenario.plant, sensors=sensors))


def figures(result):
    """The figures of a direct-loop result, or the reason it stopped."""
    return f"{result['failure']}" if "failure" in result else of_direct(result)


def tracking_table(rows):
    lines = ["| controller | max abs(V - V_d), t >= 20 s | max abs(h - h_d), t >= 25 s | max abs(V - V_0) | "
             "max abs(h - h_0) | max abs(alpha) | meets the spec |", "|---|---|---|---|---|---|---|"]
    for name, f in rows:
        if isinstance(f, str):
            lines.append(f"| {name} | - | - | - | - | - | no: {f} |")
            continue
        lines.append(f"| {name} | {f['velocity_error']:.3f} ft/s | {f['altitude_error']:.3f} ft | "
                     f"{f['max_dV']:.1f} ft/s | {f['max_dh']:.1f} ft | {f['max_alpha_deg']:.2f} deg | "
                     f"{'yes' if meets_spec(f) else 'no'} |")
    return "\n".join(lines)


def commands_table(rows):
    lines = ["| controller | max abs(delta_e) | max delta_e rate | beta_c range | time limited | "
             f"chatter: max abs(delta_e(k+1) - delta_e(k)), t >= 20 s | clean (< {CHATTER_LIMIT} deg, spec met) |",
             "|---|---|---|---|---|---|---|"]
    for name, f in rows:
        if isinstance(f, str):
            lines.append(f"| {name} | - | - | - | - | - | - |")
            continue
        lines.append(f"| {name} | {f['max_elevator_deg']:.2f} deg | {f['max_elevator_rate_deg_s']:.1f} deg/s | "
                     f"[{f['throttle_min']:.3f}, {f['throttle_max']:.3f}] | {f['time_limited_s']:.3f} s | "
                     f"{f['chatter_deg']:.4f} deg | {'yes' if is_clean(f) else 'no'} |")
    return "\n".join(lines)


#: the direct-loop baselines the report runs beside the co-simulation: (label, the run)
BASELINES = (
    ("the paper's law (the default's options off), direct loop", lambda: run(with_papers_law())),
    ("known model, direct loop (exact f and mu, estimators off)", lambda: run(Scenario(), "known")),
    ("no adaptation, direct loop (weights frozen at 0)", lambda: run(Scenario(), "frozen")),
    ("output feedback (V, h measured only), direct loop", lambda: run(with_controller(OUTPUT_FEEDBACK))),
    ("derivatives supplied, sensor noise on V and h, direct loop", lambda: run(with_noise())),
    ("output feedback, sensor noise on V and h, direct loop",
     lambda: run(with_noise(with_controller(OUTPUT_FEEDBACK)))),
    ("the navigation-grade sensors (noise, bias; V, h, h_dot, V_dot, h_ddot), direct loop",
     lambda: run(with_noise(sensors=NAVIGATION_GRADE))),
    ("the navigation-grade sensors, V'' and h''' estimated (measurement = 2), direct loop",
     lambda: run(with_noise(with_controller(NAVIGATION_MEASUREMENT), NAVIGATION_GRADE))),
)


def main(argv=None):
    from hypersonic_cosim.progress import Progress, percent_eta
    results = Path((argv or sys.argv[1:])[0])
    rows = [("adaptive, through the FMUs (SSP master)", of_cosimulation(read_results(results)))]
    # each baseline is a 60 s direct-loop run of several seconds: a log hears of every one (every=0)
    progress = Progress(len(BASELINES), lambda done, eta: f"report: {done} of {len(BASELINES)} direct-loop "
                        f"baselines run, {percent_eta(done, len(BASELINES), eta)}", every=0.0, unit="baseline",
                        desc="report")
    for k, (label, baseline) in enumerate(BASELINES, 1):
        rows.append((label, figures(baseline())))
        progress.update(k)
    progress.close()
    text = f"{tracking_table(rows)}\n\n{commands_table(rows)}"
    results.with_name("summary.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
