"""Mutation check: change the code in ways a test must notice, run the tests, restore.

    .venv/bin/python tools/mutation_check.py            # every mutant against its tests
    .venv/bin/python tools/mutation_check.py --list     # what each mutant changes
    .venv/bin/python tools/mutation_check.py 3 7        # only these

Each mutant replaces one snippet of one file (its text must occur exactly once:
a mutant whose snippet has gone stale fails the check, and ``--list``, before
anything runs, naming it), may run a
command that regenerates derived files, then runs the test files that should
kill it (stopping at the first failure). The tree is restored whatever happens.
The score (killed / mutants) goes in CONTRIBUTING.md before a release.
"""
import argparse
import subprocess
import sys
import time
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
DERIVE = (PYTHON, "-m", "hypersonic_cosim.builder.derive")
LOOP = ("make", "--silent", "loop")  # the master's compiled loop rebuilt (hypersonic_cosim/master/stepping.pyx)
#: the SSP parameter sets written again from the variable tables: a default's change reaches the systems' runs
PARAMETER_SETS = (PYTHON, "-m", "hypersonic_cosim.builder.parameter_sets")


class Mutant(NamedTuple):
    what: str
    path: str
    old: str
    new: str
    tests: tuple
    regenerate: tuple = ()       #: command run after the change (and again after the restore)


MUTANTS = (
    Mutant("weights by explicit Euler instead of RK4", "fmu_controller/controller.py",
           "k2 = rate(half, half * k1)\n        k3 = rate(half, half * k2)\n        k4 = rate(dt, dt * k3)",
           "k2 = k3 = k4 = k1", ("tests/test_controller_laws.py",)),
    Mutant("hysteresis memory never committed", "fmu_controller/controller.py",
           "self.hysteresis.value = signals.sign", "pass", ("tests/test_controller_laws.py",)),
    Mutant("pitch inertia 7.0e6 -> 7.5e6", "fmu_plant/vehicle.py", "pitch_inertia: float = 7.0e6",
           "pitch_inertia: float = 7.5e6", ("tests/test_plant_constants.py", "tests/test_cross_check.py")),
    Mutant("engine damping 0.7 -> 0.8", "fmu_plant/vehicle.py", "engine_damping: float = 0.7",
           "engine_damping: float = 0.8", ("tests/test_plant_constants.py", "tests/test_cross_check.py")),
    Mutant("mean chord 80 -> 85", "fmu_plant/vehicle.py", "mean_chord: float = 80.0", "mean_chord: float = 85.0",
           ("tests/test_plant_constants.py", "tests/test_cross_check.py")),
    Mutant("pitch damping 0.303 -> 0.31, derivatives regenerated", "fmu_plant/aerodynamics.py",
           "+ 0.303 * alpha - 0.23)", "+ 0.31 * alpha - 0.23)",
           ("tests/test_plant_constants.py", "tests/test_cross_check.py"), DERIVE),
    Mutant("alpha limit checked for positive alpha only", "fmu_plant/simulation.py",
           "if abs(alpha) > self.alpha_limit:", "if alpha > self.alpha_limit:", ("tests/test_plant_simulation.py",)),
    Mutant("unit conversion offset not divided by the factor", "hypersonic_cosim/master/units.py",
           "(start.offset - end.offset) / end.factor", "(start.offset - end.offset)",
           ("tests/test_schedule_and_units.py",)),
    Mutant("LinearTransformation offset not scaled", "hypersonic_cosim/master/ssd.py",
           "scale * offset + shift", "offset + shift",
           ("tests/test_schedule_and_units.py",)),
    Mutant("parameter conversion drops the offset", "hypersonic_cosim/master/checks.py",
           "convert[0] * value + convert[1]", "convert[0] * value", ("tests/test_ssp_semantics.py",)),
    Mutant("schedule level without its max", "hypersonic_cosim/master/schedule.py",
           "level[s] = max(level[s], level[n] + 1)", "level[s] = level[n] + 1", ("tests/test_schedule_and_units.py",)),
    Mutant("paper's b condition back to 2 delta_mu + Delta", "fmu_controller/parameters.py",
           "bound = 2 * (self.delta_mu + self.eps_mu) + self.Delta", "bound = 2 * self.delta_mu + self.Delta",
           ("tests/test_controller_laws.py",)),
    Mutant("hysteresis band at delta_mu instead of delta_mu / 2", "fmu_controller/switching.py",
           "if x > self.delta / 2:", "if x > self.delta:", ("tests/test_controller_laws.py",)),
    Mutant("density scale height 24,000 -> 25,000 ft", "fmu_plant/atmosphere.py",
           "DENSITY_SCALE_HEIGHT = 24000.0", "DENSITY_SCALE_HEIGHT = 25000.0",
           ("tests/test_plant_constants.py", "tests/test_cross_check.py"), DERIVE),
    Mutant("sliding surface of order r instead of r - 1", "fmu_controller/variables.py",
           'surface_units = [per_second(o.unit, o.relative_degree - 1) for o in outputs]',
           'surface_units = [per_second(o.unit, o.relative_degree - 2) for o in outputs]', ("tests/test_units.py",)),
    Mutant("master's time as a running sum", "hypersonic_cosim/master/stepping.pyx", "            t = t0 + k * h\n",
           "            t = t + h\n", ("tests/test_master_loop.py", "tests/test_master.py"), LOOP),
    Mutant("elevator rate limit 100 -> 110 deg/s", "fmu_plant/actuators.py", "math.radians(100.0)",
           "math.radians(110.0)", ("tests/test_plant_actuators.py",)),
    Mutant("adaptation runs on while the command is held", "fmu_controller/controller.py",
           "if signals.S_norm <= Phi or signals.limited or not adapt:",
           "if signals.S_norm <= Phi or not adapt:", ("tests/test_controller_limits.py",)),
    Mutant("outputs re-evaluated after a step (no hold)", "fmu_controller/adapter.py",
           "self._held = True     # ...", "self._held = False    # ...",
           ("tests/test_controller_native_fmu.py", "tests/test_master_speed_properties.py")),
    Mutant("boundary layer not widened beyond max_step", "fmu_controller/controller.py",
           "self.Phi = p.Phi * max(1.0, self.last_step / p.max_step)", "self.Phi = p.Phi",
           ("tests/test_controller_laws.py",)),
    Mutant("networks centred on the start only", "fmu_controller/controller.py",
           "self._following = tuple((k, int(i) - 1) for k, i in enumerate(p.centre_reference) if i)",
           "self._following = ()", ("tests/test_controller_laws.py",)),
    Mutant("complementary filter without the supplied derivatives", "fmu_controller/controller.py",
           "y_hat[i] + fsum([powers[j] * y[i + j] for j in range(1, len(y) - i)])", "y_hat[i]",
           ("tests/test_controller_laws.py",)),
    Mutant("complementary filters on the output alone", "fmu_controller/parameters.py",
           "    return max(1, r - 1)", "    return 1", ("tests/test_controller_laws.py",)),
    Mutant("protection without its lead", "fmu_controller/controller.py",
           "dead_zone(x + p.protection_lead * slope, p.protection_limit)", "dead_zone(x, p.protection_limit)",
           ("tests/test_controller_laws.py",)),
    Mutant("C protection without its lead", "fmu_controller_native/sources/controller_core.c",
           "double led = x + c->protection_lead * slope,", "double led = x + 0.0 * slope,",
           ("tests/test_controller_native_core.py",)),
    Mutant("layer widened by the bandwidth of an order lower", "fmu_controller/controller.py",
           "(e / d.lipschitz) ** (1.0 / (d.order + 1))", "(e / d.lipschitz) ** (1.0 / d.order)",
           ("tests/test_controller_laws.py",)),
    Mutant("C mean innovation over half the time", "fmu_controller_native/sources/controller_core.c",
           "double decay = exp(-dt / CTRL_INNOVATION_TIME);", "double decay = exp(-2.0 * dt / CTRL_INNOVATION_TIME);",
           ("tests/test_controller_native_core.py",)),
    Mutant("sensor lead led by the differentiators' estimates too", "fmu_controller/controller.py",
           "if k + 1 < n else float(y[k])", "if k + 1 < len(y) else float(y[k])",
           ("tests/test_controller_laws.py",)),
    Mutant("C sensor lead on every order below the highest", "fmu_controller_native/sources/controller_core.c",
           "c->lead[i] > 0.0 && k + 1 < c->n_measured[i]; k++)", "c->lead[i] > 0.0 && k + 1 < c->r[i]; k++)",
           ("tests/test_controller_native_core.py",)),
    Mutant("measurement 2 differentiates y instead of its highest measured order", "fmu_controller/controller.py",
           "                d.step(y[n - 1], dt)", "                d.step(y[0], dt)",
           ("tests/test_output_feedback.py",)),
    Mutant("integral winds up while the command is held", "fmu_controller/controller.py",
           "if self._integrating and not signals.limited:", "if self._integrating:",
           ("tests/test_controller_limits.py",)),
    Mutant("networks keep the nominal centre (centre_at_start ignored)", "fmu_controller/controller.py",
           "flags = self.params.centre_at_start or (0,) * len(self.network_centre)",
           "flags = (0,) * len(self.network_centre)", ("tests/test_controller_limits.py",)),
    Mutant("linear feedback on S of the wrong sign", "fmu_controller/control_law.py",
           "return tuple(w - k * s / b for w, k, s in zip(u, k_lin, S))",
           "return tuple(w + k * s / b for w, k, s in zip(u, k_lin, S))", ("tests/test_controller_laws.py",)),
    Mutant("C linear feedback over mu_initial instead of b", "fmu_controller_native/sources/controller_core.c",
           "c->k_lin[k] * c->lS[k] / c->b;", "c->k_lin[k] * c->lS[k] / c->mu_initial;",
           ("tests/test_controller_native_core.py",)),
    Mutant("in-layer feedback growing towards the layer's edge", "fmu_controller/control_law.py",
           "weight = k_pd * (1.0 - S_norm / Phi) / mu_c", "weight = k_pd * (S_norm / Phi) / mu_c",
           ("tests/test_controller_laws.py",)),
    Mutant("C in-layer low-pass over T instead of T + h", "fmu_controller_native/sources/controller_core.c",
           "double a = c->last_step / (c->layer_filter + c->last_step);", "double a = c->last_step / c->layer_filter;",
           ("tests/test_controller_native_core.py",)),
    Mutant("navigation mode's in-layer velocity gain 4 -> 4.4", "hypersonic_cosim/closed_loop/report.py",
           "NAVIGATION_LAYER_GAINS = (4.0, 4.0)", "NAVIGATION_LAYER_GAINS = (4.4, 4.0)",
           ("tests/test_output_feedback.py",)),
    Mutant("navigation mode's altitude gain by qbar^-1.1 instead of qbar^-1", "hypersonic_cosim/closed_loop/report.py",
           "NAVIGATION_LAYER_EXPONENT = 1.0", "NAVIGATION_LAYER_EXPONENT = 1.1", ("tests/test_output_feedback.py",)),
    Mutant("navigation mode's filter crossover on h 0.3 -> 0.33 1/s", "hypersonic_cosim/closed_loop/report.py",
           '"output_filter": (0.3, 0.3)', '"output_filter": (0.3, 0.33)', ("tests/test_output_feedback.py",)),
    Mutant("h's filter crossover 0.2 -> 0.22 1/s", "fmu_controller/descriptions/winged_cone.toml",
           "filter_crossover = [0.3, 0.2] ", "filter_crossover = [0.3, 0.22] ", ("tests/test_output_feedback.py",)),
    Mutant("altitude's linear feedback 0.6 -> 0.66 1/s", "fmu_controller/descriptions/winged_cone.toml",
           "k_lin = [0.0, 0.6] ", "k_lin = [0.0, 0.66] ", ("tests/test_field_cases.py",), PARAMETER_SETS),
    Mutant("boundary layer Phi 14 -> 15", "fmu_controller/descriptions/winged_cone.toml", "Phi = 14.0 ",
           "Phi = 15.0 ", ("tests/test_paper_scenario_direct.py",)),
    Mutant("protection gain 2e4 -> 2.2e4", "fmu_controller/descriptions/winged_cone.toml", "gain = 2.0e4 ",
           "gain = 2.2e4 ", ("tests/test_controller_laws.py",)),
    Mutant("protection limit 9.6 -> 9.3 deg", "fmu_controller/descriptions/winged_cone.toml",
           "limit = 0.16755160819145562 ", "limit = 0.16231562043547265 ", ("tests/test_feasibility.py",)),
    Mutant("differentiator's Taylor terms cut to explicit Euler", "fmu_controller/differentiator.py",
           "for j in range(1, n - i + 1))", "for j in range(1, min(2, n - i + 1)))",
           ("tests/test_differentiator.py",)),
    Mutant("differentiator's gains in the wrong order", "fmu_controller/differentiator.py",
           "correction = tau * gains[n - i] *", "correction = tau * gains[i] *", ("tests/test_differentiator.py",)),
    Mutant("differentiators never fed their samples", "fmu_controller/controller.py",
           "                d.step(y[n - 1], dt)", "                pass", ("tests/test_output_feedback.py",)),
    Mutant("sensor noise ignores its seed", "fmu_plant/sensors.py",
           "self.streams = [stream_start(int(sensors.seed), k)", "self.streams = [stream_start(0, k)",
           ("tests/test_plant_sensors.py",)),
    Mutant("sensor lag integrated with the end value held", "fmu_plant/sensors.py",
           " - (x1 - x0) * (tau * (1.0 - a) / dt)", "", ("tests/test_plant_sensors.py",)),
    Mutant("gcc's builtin pow in the compiled step loops", "hypersonic_cosim/builder/compiled.py",
           '("-ffp-contract=off", "-fno-builtin-pow", "-g0")', '("-ffp-contract=off", "-g0")',
           ("tests/test_compiled_cores.py",)),
    Mutant("the Gaussians left out of the compiled step loop", "hypersonic_cosim/registry.py",
           '"controller", "network", "surfaces"', '"controller", "surfaces"', ("tests/test_compiled_cores.py",)),
    Mutant("the master's loop stops at a warning", "hypersonic_cosim/master/stepping.pyx",
           "return status > WARNING or PyErr_Occurred()", "return status >= WARNING or PyErr_Occurred()",
           ("tests/test_master_loop.py",), LOOP),
    Mutant("the master's loop records no last row off the output interval", "hypersonic_cosim/master/stepping.pyx",
           "if j % every == 0 or j == count:", "if j % every == 0:", ("tests/test_master_loop.py",), LOOP),
    Mutant("the master's loop drops the unit conversion", "hypersonic_cosim/master/stepping.pyx",
           "call.factor[j] * values[call.sources[j]] + call.offset[j]", "values[call.sources[j]]",
           ("tests/test_master_loop.py",), LOOP),
    Mutant("the master's loop counts a failed doStep as made", "hypersonic_cosim/master/stepping.pyx",
           "return j - 1 - done, recorded, _failure(STEP", "return j - done, recorded, _failure(STEP",
           ("tests/test_master_loop.py",), LOOP),
    Mutant("the master's loop ignores a Python exception an FMU left pending", "hypersonic_cosim/master/stepping.pyx",
           "return status > WARNING or PyErr_Occurred() != NULL", "return status > WARNING",
           ("tests/test_fault_handling.py::test_an_fmu_that_leaves_a_python_exception_pending_stops_the_run_naming_it",),
           LOOP),
    Mutant("a connector without a unit ignores its FMU variable's (feet passed as metres)",
           "hypersonic_cosim/master/checks.py",
           "name = system.components[component].connectors[connector].unit or instances[component].variables"
           "[connector].unit", "name = system.components[component].connectors[connector].unit",
           ("tests/test_off_nominal_paths.py",)),
    Mutant("an output without dependencies taken as depending on no input (a step of delay)",
           "hypersonic_cosim/master/schedule.py", "(inputs, False) if deps is None",
           "((), False) if deps is None", ("tests/test_off_nominal_paths.py", "tests/test_feedthrough_annotation.py")),
    Mutant("a unit's denominator read above the line (a derived unit's time exponent with the wrong sign)",
           "hypersonic_cosim/fmu_runtime/units.py", "parts.append((denominator, -1))",
           "parts.append((denominator, 1))",
           ("tests/test_off_nominal_paths.py", "tests/test_units.py", "tests/test_unit_names.py")),
    Mutant("an FMU state in the measurement mode without the differentiators' estimates",
           "fmu_controller/controller.py",
           '"differentiators": [None if d is None or d.z is None else list(d.z) for d in self.differentiators]',
           '"differentiators": [None for d in self.differentiators]', ("tests/test_off_nominal_paths.py",)),
    Mutant("a restored FMU state leaves the differentiators where they were", "fmu_controller/controller.py",
           "d.z = None if z is None else tuple(float(x) for x in z)", "pass", ("tests/test_off_nominal_paths.py",)),
    Mutant("a CSV write cut short left with its half row", "hypersonic_cosim/master/results.py",
           "os.ftruncate(self._fd, self._size)", "pass", ("tests/test_results_cut.py",)),
    Mutant("a campaign reads a part it did not write", "hypersonic_cosim/campaign/store.py",
           "if (table.schema.metadata or {}).get(CAMPAIGN_KEY) != self._mark:", "if False:",
           ("tests/test_campaign_store.py",)),
    Mutant("the native plant's Model Exchange ignores the elevator's deflection limit",
           "fmu_plant_native/sources/plant_fmi2.c", "plant_clipped_elevator(a, m->values[VR_delta_e])",
           "m->values[VR_delta_e]", ("tests/test_plant_native.py",)),
)


def _stale(mutant):
    """Why the mutant's snippet does not occur exactly once in its file (the code was rewritten), or ""."""
    path = ROOT / mutant.path
    if not path.is_file():
        return f"stale: {mutant.path} does not exist"
    count = path.read_text().count(mutant.old)
    return "" if count == 1 else f"stale: its snippet occurs {count} times in {mutant.path}, not once"


def _run(mutant):
    path = ROOT / mutant.path
    original = path.read_text()
    try:
        path.write_text(original.replace(mutant.old, mutant.new))
        if mutant.regenerate:
            subprocess.run(mutant.regenerate, cwd=ROOT, check=True, capture_output=True)
        done = subprocess.run([PYTHON, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *mutant.tests],
                              cwd=ROOT, capture_output=True, text=True)
        # pytest: 1 = tests failed; 0 = all passed; 2 to 5 = interrupted, internal or usage error, nothing collected
        return {0: "SURVIVED", 1: "killed"}.get(done.returncode, f"error (pytest exit {done.returncode})")
    finally:
        path.write_text(original)
        if mutant.regenerate:
            subprocess.run(mutant.regenerate, cwd=ROOT, check=True, capture_output=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("numbers", nargs="*", type=int, help="mutants to run (default: all)")
    parser.add_argument("--list", action="store_true")
    args = parser.parse_args(argv)
    chosen = [(k, m) for k, m in enumerate(MUTANTS, 1) if not args.numbers or k in args.numbers]
    stale = [(k, m, _stale(m)) for k, m in chosen if _stale(m)]
    if args.list:
        for k, m in chosen:
            print(f"{k:2d}. {m.what} ({m.path}) -> {', '.join(m.tests)}{'  [' + _stale(m) + ']' if _stale(m) else ''}")
    if stale:  # a stale mutant tests nothing: the check fails before any run, naming each
        for k, m, why in stale:
            print(f"{k:2d}. {why}: {m.what}; update the mutant to the code as it is now", file=sys.stderr)
        print(f"mutation check failed: {len(stale)} stale mutant(s)", file=sys.stderr)
        return 1
    if args.list:
        return 0
    killed = 0
    for k, m in chosen:
        start = time.perf_counter()
        outcome = _run(m)
        killed += outcome == "killed"
        print(f"{k:2d}. {outcome:8s} {m.what}  ({time.perf_counter() - start:.0f} s)", flush=True)
    print(f"score: {killed} / {len(chosen)} killed")
    return 0 if killed == len(chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
