"""The controller's core in C (fmu_controller_native/sources/controller_core.c) against the Python core.

The header is generated from each description (hypersonic_cosim.builder.controller_c) into tmp_path and the
core compiled with a small driver into a shared library (gcc -std=c99 with the project's warnings as errors,
-ffp-contract=off, libm only). Each case runs a closed loop with the Python core, recording, step by step,
the FMU inputs it saw and the FMU outputs it gave (u and every diagnostic); the C core is then fed the
recorded inputs (by value reference, as an FMI layer holds them) and every output is compared with the
Python's: within 1e-12 of each signal's largest magnitude (the issue's bound) and, on this platform, where
both use the same libm, bit for bit (measured so; a regrouped sum fails it). Cases: the paper scenario over
its 60 s, the paper's law (the default's options off) and the measurement mode over 10 s, the coupled masses,
three outputs (r = 1, 2, 2), one output of relative degree 4 measured alone and a command transform u = T w (the
ill-conditioned plant of tests/test_command_transform.py). The core's state, a flat array of doubles,
equals the Python core's state and is restored bit for bit; invalid parameters (a singular command transform
among them) and non-finite inputs are refused with the Python core's messages.
"""
import ctypes
import math
import re
import subprocess
import tomllib
from dataclasses import replace

import numpy as np
import pytest
from test_command_transform import IllConditioned
from test_command_transform import description as ill_conditioned
from test_export import THREE_OUTPUTS, _rates, _references

from hypersonic_cosim.builder.controller_c import write
from hypersonic_cosim.closed_loop.direct import controller_inputs
from hypersonic_cosim.closed_loop.report import NAVIGATION_MEASUREMENT, OUTPUT_FEEDBACK, PAPERS_LAW
from hypersonic_cosim.closed_loop.scenario import Scenario
from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
from hypersonic_cosim.fmu_controller.description import DESCRIPTIONS, load_description, parse_description, winged_cone
from hypersonic_cosim.fmu_controller.errors import InvalidInputError
from hypersonic_cosim.fmu_controller.fmi.table import core_defaults
from hypersonic_cosim.fmu_controller.variables import controller_table
from hypersonic_cosim.fmu_masses.model import MassesParameters, MassesSimulation
from hypersonic_cosim.registry import package

SOURCES = package("fmu_controller_native").folder() / "sources"
FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-ffp-contract=off")
#: the bound of the issue: every output within this fraction of its signal's largest magnitude
BOUND = 1e-12

DRIVER = r"""
#include <string.h>
#include "controller_description.h"

#define INPUTS (CTRL_FIRST_OUTPUT - VR_FIRST_INPUT)

int drv_variables(void) { return CTRL_VARIABLES; }
int drv_output_count(void) { return CTRL_OUTPUT_COUNT; }
const char *drv_name(int vr) { return CTRL_NAMES[vr]; }
const char *drv_unit(int vr) { return CTRL_UNITS[vr]; }
int drv_causality(int vr) { return (int)CTRL_CAUSALITY[vr]; }
int drv_integer(int vr) { return CTRL_INTEGER[vr]; }
double drv_start(int vr) { return CTRL_START[vr]; }
double drv_min(int vr) { return CTRL_MIN[vr]; }
double drv_max(int vr) { return CTRL_MAX[vr]; }
/* the grouped inputs' value references, one after the other: measured, references, network, positions */
int drv_layout(int *out) {
    int k, n = 0;
    for (k = 0; k < CTRL_MEASURED_SIZE; k++) out[n++] = CTRL_MEASURED_VR[k];
    for (k = 0; k < CTRL_REFERENCE_SIZE; k++) out[n++] = CTRL_REFERENCE_VR[k];
    for (k = 0; k < CTRL_NETWORK_INPUTS; k++) out[n++] = CTRL_NETWORK_VR[k];
    for (k = 0; k < CTRL_OUTPUTS; k++) out[n++] = CTRL_POSITION_VR[k];
    return n;
}
int drv_sizes(int *out) {
    int k;
    out[0] = CTRL_OUTPUTS; out[1] = CTRL_NETWORK_INPUTS; out[2] = CTRL_F_SIZE; out[3] = CTRL_MU_SIZE;
    for (k = 0; k < CTRL_OUTPUTS; k++) out[4 + k] = CTRL_RELATIVE_DEGREES[k];
    for (k = 0; k < CTRL_NETWORK_INPUTS; k++) out[4 + CTRL_OUTPUTS + k] = CTRL_F_NODES[k] * 1000 + CTRL_MU_NODES[k];
    return 4 + CTRL_OUTPUTS + CTRL_NETWORK_INPUTS;
}
const char *drv_identity(int which) {
    return which == 0 ? CTRL_MODEL_IDENTIFIER : which == 1 ? CTRL_GUID : CTRL_DESCRIPTION;
}

ctrl_core *drv_create(const double *values, char *message, size_t size) {
    ctrl_parameter_storage s;
    ctrl_parameters p;
    ctrl_parameters_from(values, &s, &p);
    return ctrl_new(&p, message, size);
}

static int evaluate(ctrl_core *c, const double *values) {
    double measured[CTRL_MEASURED_SIZE], references[CTRL_REFERENCE_SIZE], network[CTRL_NETWORK_INPUTS];
    int k;
    for (k = 0; k < CTRL_MEASURED_SIZE; k++) measured[k] = values[CTRL_MEASURED_VR[k]];
    for (k = 0; k < CTRL_REFERENCE_SIZE; k++) references[k] = values[CTRL_REFERENCE_VR[k]];
    for (k = 0; k < CTRL_NETWORK_INPUTS; k++) network[k] = values[CTRL_NETWORK_VR[k]];
    return ctrl_evaluate(c, measured, references, network);
}

/* the direct loop's start: networks centred on the first inputs, the positions where the FMU has them */
static int start(ctrl_core *c, const double *values) {
    double network[CTRL_NETWORK_INPUTS], positions[CTRL_OUTPUTS];
    int known[CTRL_OUTPUTS], k, any = 0;
    for (k = 0; k < CTRL_NETWORK_INPUTS; k++) network[k] = values[CTRL_NETWORK_VR[k]];
    for (k = 0; k < CTRL_OUTPUTS; k++) {
        known[k] = CTRL_POSITION_VR[k] >= 0;
        positions[k] = known[k] ? values[CTRL_POSITION_VR[k]] : 0.0;
        any |= known[k];
    }
    return ctrl_start_at(c, network, any ? positions : NULL, known);
}

/* steps rows of INPUTS inputs (table order) -> rows of CTRL_OUTPUT_COUNT outputs; first = 1: start first */
int drv_run(ctrl_core *c, double *values, const double *inputs, int steps, double dt, int first, double *outputs) {
    int k;
    for (k = 0; k < steps; k++) {
        memcpy(values + VR_FIRST_INPUT, inputs + (size_t)k * INPUTS, sizeof(double) * INPUTS);
        if (k == 0 && first && start(c, values)) return k + 1;
        if (evaluate(c, values)) return k + 1;
        ctrl_outputs(c, outputs + (size_t)k * CTRL_OUTPUT_COUNT);
        if (ctrl_advance(c, dt, 1)) return k + 1;
    }
    return 0;
}
"""


def _compile(description, folder):
    """The shared library of the core and the driver for ``description``, with its ctypes signatures."""
    write(description, folder)
    layout = controller_table(description)
    first_input = next(k for k, v in enumerate(layout.table) if v.causality == "input")
    (folder / "driver.c").write_text(f"#define VR_FIRST_INPUT {first_input}\n" + DRIVER)
    library = folder / "libcontroller.so"
    subprocess.run(["gcc", *FLAGS, "-fPIC", "-shared", "-I", str(SOURCES), "-I", str(folder),
                    str(SOURCES / "controller_core.c"), str(folder / "driver.c"), "-lm", "-o", str(library)],
                   check=True, capture_output=True, text=True)
    lib = ctypes.CDLL(str(library))
    pointer, doubles, integers = ctypes.c_void_p, np.ctypeslib.ndpointer(np.float64), np.ctypeslib.ndpointer(np.intc)
    signatures = {"drv_create": (pointer, [doubles, ctypes.c_char_p, ctypes.c_size_t]),
                  "drv_run": (ctypes.c_int, [pointer, doubles, doubles, ctypes.c_int, ctypes.c_double, ctypes.c_int,
                                             doubles]),
                  "drv_name": (ctypes.c_char_p, [ctypes.c_int]), "drv_unit": (ctypes.c_char_p, [ctypes.c_int]),
                  "drv_identity": (ctypes.c_char_p, [ctypes.c_int]),
                  "drv_start": (ctypes.c_double, [ctypes.c_int]), "drv_min": (ctypes.c_double, [ctypes.c_int]),
                  "drv_max": (ctypes.c_double, [ctypes.c_int]), "drv_layout": (ctypes.c_int, [integers]),
                  "drv_sizes": (ctypes.c_int, [integers]),
                  "ctrl_free": (None, [pointer]), "ctrl_message": (ctypes.c_char_p, [pointer]),
                  "ctrl_state_size": (ctypes.c_size_t, [pointer]), "ctrl_get_state": (None, [pointer, doubles]),
                  "ctrl_set_state": (ctypes.c_int, [pointer, doubles]),
                  "ctrl_fsum": (ctypes.c_double, [doubles, ctypes.c_size_t])}
    for name, (result, arguments) in signatures.items():
        getattr(lib, name).restype, getattr(lib, name).argtypes = result, arguments
    return lib


class Native:
    """One C core over the library ``lib``, with the FMU's variables as one array (index = value reference)."""

    def __init__(self, lib, table, record):
        self.lib, self.table = lib, table
        self.values = np.array([lib.drv_start(k) for k in range(len(table))])
        defaults = core_defaults(record)
        for k, v in enumerate(table):
            if v.core is not None:
                self.values[k] = defaults[v.core]
        message = ctypes.create_string_buffer(512)
        self.core = lib.drv_create(self.values, message, len(message))
        if not self.core:
            raise ValueError(message.value.decode())

    def run(self, inputs, dt, first=True):
        outputs = np.empty((len(inputs), self.lib.drv_output_count()))
        failed = self.lib.drv_run(self.core, self.values, np.ascontiguousarray(inputs), len(inputs), dt, int(first),
                                  outputs)
        assert failed == 0, f"step {failed - 1}: {self.lib.ctrl_message(self.core).decode()}"
        return outputs

    def state(self):
        state = np.empty(self.lib.ctrl_state_size(self.core))
        self.lib.ctrl_get_state(self.core, state)
        return state

    def close(self):
        self.lib.ctrl_free(self.core)


def _outputs(signals):
    """The FMU's outputs of one evaluation, in its order (the pythonfmu adapter's refresh)."""
    s = signals
    return (*s.u, *[e[0] for e in s.errors], *s.S, s.S_norm, *s.v, *s.f_a, s.mu_a, s.mu_c, float(s.sign), s.rho,
            s.u_bar, float(s.limited))


def _flat_state(core):
    """The Python core's get_state in the C core's layout."""
    state = core.get_state()
    previous = state["previous_command"]
    flat = [w for row in state["theta_f"] for w in row] + state["theta_mu"] + [state["hysteresis"]]
    flat += state["centre"] + [float(previous is not None)]
    for j in range(len(state["integral"])):
        known = previous is not None and previous[j] is not None
        flat += [float(known), previous[j] if known else 0.0]
    flat += [state["last_step"], *state["integral"]]
    for d, z, e in zip(core.differentiators, state["differentiators"], state["innovation"]):
        if d is not None:
            flat += [float(z is not None), *(z if z is not None else [0.0] * (d.order + 1)), e]
    if core._filtering:
        filtered = state["filtered"]
        degrees = core.params.relative_degrees  # the C core's y^ at each output's measurements, 0 above n
        flat += [float(filtered is not None), *([y for y_hat, r in zip(filtered, degrees)
                                                 for y in (*y_hat, *[0.0] * (r - len(y_hat)))]
                                                if filtered is not None else [0.0] * sum(degrees))]
    if core._blending:
        blend = state["blend"]
        coefficients = ([c for row in blend for c in row] if blend is not None
                        else [0.0] * sum(core.params.relative_degrees))
        flat += [state["elapsed"], float(blend is not None), *coefficients]
    if core.params.protection_gain:
        excess = state["previous_excess"]
        flat += [float(excess is not None), excess if excess is not None else 0.0, state["previous_protected"]]
    if core._in_layer:
        filtered = state["layer_filtered"]
        flat += [float(filtered is not None), *(filtered if filtered is not None else [0.0] * core.params.outputs)]
    return np.array(flat, dtype=float)


class Recording:
    """A closed loop with the Python core: per step the FMU inputs (table order) and outputs, and states."""

    def __init__(self, description, record, dt, steps, plant, save_at=()):
        layout = controller_table(description)
        self.description, self.record, self.table, self.dt = description, record, layout.table, dt
        names = [v.name for v in layout.table if v.causality == "input"]
        core = AdaptiveSlidingController(record)
        inputs, outputs, self.states = [], [], {}
        for k in range(steps):
            grouped, positions, values = plant.inputs(k * dt), plant.positions(), {}
            for group, group_names in ((grouped[0], layout.measured), (grouped[1], layout.references)):
                for channel, channel_names in zip(group, group_names):
                    values.update(zip(channel_names, channel))
            values.update(zip(layout.network, grouped[2]))
            values.update((name, p) for name, p in zip(layout.positions, positions) if name)
            if k == 0:
                core.start_at(grouped[2], positions if any(layout.positions) else None)
            if k in save_at:
                self.states[k] = _flat_state(core)
            inputs.append([values[n] for n in names])
            signals = core.evaluate(*grouped)
            outputs.append(_outputs(signals))
            plant.step(signals.u, dt)
            core.advance(signals, dt)
        self.inputs, self.outputs = np.array(inputs), np.array(outputs)
        self.output_names = [v.name for v in layout.table if v.causality == "output"]


class WingedCone:
    """The paper scenario's plant and reference generator (the direct loop's, hypersonic_cosim.closed_loop)."""

    def __init__(self, scenario):
        _, self.plant = scenario.plant.start()
        self.velocity, self.altitude = scenario.reference.commands()

    def inputs(self, t):
        return controller_inputs(self.plant, t, self.velocity, self.altitude)

    def positions(self):
        return self.plant.throttle, self.plant.elevator

    def step(self, u, dt):
        self.plant.step(tuple(u), dt)


class Integrators:
    """A plant of chains of integrators, its state per output (y, ..., y^(r-1)), RK4 with the command held."""

    def __init__(self, state, commands):
        self.state, self.commands = np.array(state, dtype=float), commands

    def positions(self):
        return (None,) * self.commands

    def step(self, u, dt):
        u, s = np.array(u), self.state
        k1 = self.rates(s, u)
        k2 = self.rates(s + 0.5 * dt * k1, u)
        k3 = self.rates(s + 0.5 * dt * k2, u)
        k4 = self.rates(s + dt * k3, u)
        self.state = s + dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)


class Masses:
    """The coupled masses (fmu_masses' core) tracking two sinusoids."""

    def __init__(self):
        self.plant = MassesSimulation(MassesParameters())

    def inputs(self, t):
        q1, v1, q2, v2 = self.plant.state
        refs = ((0.5 * math.sin(0.5 * t), 0.25 * math.cos(0.5 * t), -0.125 * math.sin(0.5 * t)),
                (0.3 * math.cos(0.3 * t), -0.09 * math.sin(0.3 * t), -0.027 * math.cos(0.3 * t)))
        return ((q1, v1), (q2, v2)), refs, (q1, v1, q2, v2)

    def positions(self):
        return None, None

    def step(self, u, dt):
        self.plant.step(tuple(u), dt)


class ThreeAxis(Integrators):
    """tests/test_export.py's plant of three outputs (r = 1, 2, 2)."""

    def __init__(self):
        super().__init__([0.2, -0.1, 0.0, 0.3, 0.0], 3)

    def inputs(self, t):
        x, y, y_dot, phi, phi_dot = (float(v) for v in self.state)
        r = _references(t)
        refs = ((r["x_d"], r["x_d_dot"]), (r["y_d"], r["y_d_dot"], r["y_d_ddot"]),
                (r["phi_d"], r["phi_d_dot"], r["phi_d_ddot"]))
        return ((x,), (y, y_dot), (phi, phi_dot)), refs, (x, y, y_dot, phi, phi_dot)

    @staticmethod
    def rates(s, u):
        return _rates(s, u)


class FourthOrder(Integrators):
    """y'''' = -y - 2 y' - 2 y'' - y''' + sin(y) + u tracking a sinusoid; only y is measured (the derivative
    inputs are NaN: measurement = 1 ignores them)."""

    def __init__(self):
        super().__init__([0.1, 0.0, 0.0, 0.0], 1)

    def inputs(self, t):
        y = float(self.state[0])
        refs = tuple(0.5 * w for w in (math.sin(t), math.cos(t), -math.sin(t), -math.cos(t), math.sin(t)))
        return ((y, math.nan, math.nan, math.nan),), (refs,), (y,)

    @staticmethod
    def rates(s, u):
        return np.array([s[1], s[2], s[3], -s[0] - 2 * s[1] - 2 * s[2] - s[3] + math.sin(s[0]) + u[0]])


#: one output of relative degree 4, measured alone: its differentiator of order 4 (r - 1 + 1), the largest
ONE_OUTPUT = """
model_name = "FourthOrder"

[[outputs]]
name = "y"
unit = "m"
relative_degree = 4

[[commands]]
name = "u"
unit = "N"
min = -20.0
max = 20.0
rate_limit = 200.0

[[network_inputs]]
name = "y"
unit = "m"
centre = 0.0
half_width = 1.0
f_nodes = 5
mu_nodes = 2

[design]
lambda = [2.0]
k_f = [10.0]
k_I = [0.2]
k_pd = 1.0
sigma_v = 0.2
sigma_f = 0.2
sigma_mu = 1.0
delta_mu = 0.05
Delta = 0.05
b = 0.5
eps_mu = 0.05
Phi = 0.05
k_mu = 0.5
mu_initial = 1.0
f_width = 0.5
mu_width = 0.5
hysteresis_initial = -1
measurement = 1
differentiator_extra_order = 1
L = [50.0]
"""


def _paper(settings=None):
    scenario = Scenario()
    if settings:
        scenario = replace(scenario, controller=replace(scenario.controller, **settings))
    return scenario


def _winged_cone_case(settings, seconds):
    scenario = _paper(settings)
    return winged_cone(), scenario.controller, scenario.step, round(seconds / scenario.step), WingedCone(scenario)


def _case(description, plant, steps=10_000):
    return description, description.parameters(), 1e-3, steps, plant


#: name: (description, parameters, step [s], steps, plant); the paper's law over the whole 60 s scenario
CASES = {
    "paper": lambda: _winged_cone_case(None, 60.0),
    "papers_law": lambda: _winged_cone_case(PAPERS_LAW, 10.0),
    "measurement": lambda: _winged_cone_case(OUTPUT_FEEDBACK, 10.0),
    # the boundary layer widened by the differentiators' innovations (layer_gain): G raised to act noise-free
    "widened": lambda: _winged_cone_case({**OUTPUT_FEEDBACK, "layer_gain": 2e5}, 10.0),
    # V'' and h''' estimated from V' and h'' (measurement = 2), the complementary filters on the orders below
    "navigation": lambda: _winged_cone_case(NAVIGATION_MEASUREMENT, 10.0),
    # a sensor's lag taken back: the measured orders led, with the filters and with the highest estimated
    "led": lambda: _winged_cone_case({"output_lead": (0.01, 0.025)}, 10.0),
    "led_navigation": lambda: _winged_cone_case({**NAVIGATION_MEASUREMENT, "output_lead": (0.01, 0.025)}, 10.0),
    # the host's 1 ms twice max_step: the boundary layer widened to 2 Phi from the first command on
    "beyond_max_step": lambda: _winged_cone_case({"max_step": 5e-4}, 10.0),
    # the protection with its lead at work: the paper's maneuver passes 2 deg of alpha from 0.3 s on
    "protected": lambda: _winged_cone_case({"protection_limit": math.radians(2.0)}, 10.0),
    "coupled_masses": lambda: _case(load_description(DESCRIPTIONS / "coupled_masses.toml"), Masses()),
    "three_outputs": lambda: _case(parse_description(tomllib.loads(THREE_OUTPUTS), "three_axis.toml"), ThreeAxis()),
    "one_output_measured": lambda: _case(parse_description(tomllib.loads(ONE_OUTPUT), "fourth_order.toml"),
                                         FourthOrder()),
    # a command transform (u = T w, tests/test_command_transform.py), from far enough to meet the limits
    "transform": lambda: _case(ill_conditioned(), IllConditioned((1.0, 0.0, -0.5, 0.0))),
}
#: the steps at which the state is saved and compared (and restored from)
SAVE_AT = 2500


@pytest.fixture(scope="module")
def libraries(tmp_path_factory):
    """{model_name: library}, compiled once per description."""
    made = {}

    def library(description):
        if description.model_name not in made:
            made[description.model_name] = _compile(description, tmp_path_factory.mktemp(description.model_name))
        return made[description.model_name]
    return library


@pytest.fixture(scope="module")
def recordings():
    made = {}

    def recording(name):
        if name not in made:
            description, record, dt, steps, plant = CASES[name]()
            made[name] = Recording(description, record, dt, steps, plant, save_at=(SAVE_AT,))
        return made[name]
    return recording


def _deviation(native, python):
    """Per signal, max |native - python| / max |python| (0 where both are 0 throughout)."""
    scale = np.abs(python).max(axis=0)
    difference = np.abs(native - python).max(axis=0)
    return np.where(scale > 0, difference / np.where(scale > 0, scale, 1.0), difference)


@pytest.mark.parametrize("name", list(CASES))
def test_every_output_equals_the_python_cores(libraries, recordings, name):
    r = recordings(name)
    native = Native(libraries(r.description), r.table, r.record)
    try:
        outputs = native.run(r.inputs, r.dt)
    finally:
        native.close()
    deviation = _deviation(outputs, r.outputs)
    worst = int(np.argmax(deviation))
    print(f"{name}: {len(r.inputs)} steps, largest relative deviation {deviation.max():.3g} "
          f"({r.output_names[worst]}); bit for bit: {np.array_equal(outputs, r.outputs)}")
    assert outputs.shape == r.outputs.shape
    assert not np.isnan(outputs).any()
    assert dict(zip(r.output_names, deviation)) == pytest.approx(dict.fromkeys(r.output_names, 0.0), abs=BOUND)
    # stricter, on this platform: the same libm as CPython's math (exp, pow), so the same bits
    assert np.array_equal(outputs, r.outputs), f"{name}: within the bound but not bit for bit"
    for discrete in ("sgn_h", "limited"):
        column = r.output_names.index(discrete)
        assert np.array_equal(outputs[:, column], r.outputs[:, column])
    # the loop exercised what the case is for: adaptation outside the dead zone, and the limits
    S_norm, limited = r.outputs[:, r.output_names.index("S_norm")], r.outputs[:, r.output_names.index("limited")]
    assert (S_norm > r.record.Phi).any() and (S_norm <= r.record.Phi).any()
    if name in ("paper", "papers_law", "measurement", "transform"):
        assert limited.any()


@pytest.mark.parametrize("name", ["paper", "papers_law", "measurement", "three_outputs", "one_output_measured",
                                  "transform", "protected", "navigation"])
def test_the_state_is_the_python_cores_and_restores_bit_for_bit(libraries, recordings, name):
    r = recordings(name)
    lib = libraries(r.description)
    first, again = Native(lib, r.table, r.record), Native(lib, r.table, r.record)
    try:
        before = first.run(r.inputs[:SAVE_AT], r.dt)
        saved = first.state()
        assert np.array_equal(saved, r.states[SAVE_AT])  # the same state as the Python core's, bit for bit
        after = first.run(r.inputs[SAVE_AT:], r.dt, first=False)
        assert lib.ctrl_set_state(again.core, saved) == 0
        assert np.array_equal(again.state(), saved)
        restored = again.run(r.inputs[SAVE_AT:], r.dt, first=False)
        assert np.array_equal(restored, after)
        assert np.array_equal(np.vstack([before, after]), _run_whole(lib, r))
        broken = saved.copy()
        broken[_hysteresis_at(r)] = 0.5  # the hysteresis memory, neither +1 nor -1
        kept = again.state()
        assert lib.ctrl_set_state(again.core, broken) == 1
        assert "must be +1 or -1" in lib.ctrl_message(again.core).decode()
        assert np.array_equal(again.state(), kept)  # a refused state changes nothing
    finally:
        first.close()
        again.close()


def _run_whole(lib, r):
    native = Native(lib, r.table, r.record)
    try:
        return native.run(r.inputs, r.dt)
    finally:
        native.close()


def _hysteresis_at(r):
    """Where the hysteresis memory sits in the state: after theta_f (m N_f) and theta_mu (N_mu)."""
    core = AdaptiveSlidingController(r.record)
    return r.record.outputs * core.f_basis.size + core.mu_basis.size


def test_the_header_carries_the_pythonfmu_controllers_interface(libraries):
    """Names, units, start values, ranges and value references are the table's; the sizes the description's."""
    for description in (winged_cone(), load_description(DESCRIPTIONS / "coupled_masses.toml"),
                        parse_description(tomllib.loads(THREE_OUTPUTS), "three_axis.toml")):
        lib = libraries(description)
        layout = controller_table(description)
        table = layout.table
        assert lib.drv_variables() == len(table)
        for k, v in enumerate(table):
            assert lib.drv_name(k).decode() == v.name and lib.drv_unit(k).decode() == v.unit
            assert lib.drv_causality(k) == ("parameter", "input", "output").index(v.causality)
            assert lib.drv_integer(k) == (v.type == "Integer")
            for value, expected in ((lib.drv_start(k), v.start), (lib.drv_min(k), v.min), (lib.drv_max(k), v.max)):
                assert math.isnan(value) if expected is None else value == float(expected)
        vr = {v.name: k for k, v in enumerate(table)}
        grouped = np.zeros(200, dtype=np.intc)
        n = lib.drv_layout(grouped)
        expected = ([vr[x] for names in layout.measured for x in names]
                    + [vr[x] for names in layout.references for x in names] + [vr[x] for x in layout.network]
                    + [vr[x] if x else -1 for x in layout.positions])
        assert grouped[:n].tolist() == expected
        record = description.parameters()
        sizes = np.zeros(64, dtype=np.intc)
        n = lib.drv_sizes(sizes)
        assert sizes[:n].tolist() == [record.outputs, len(record.network_centre), math.prod(record.f_nodes),
                                      math.prod(record.mu_nodes), *record.relative_degrees,
                                      *(f * 1000 + u for f, u in zip(record.f_nodes, record.mu_nodes))]
        assert lib.drv_identity(0).decode() == description.model_name
        assert re.fullmatch(r"\{[0-9a-f]{8}(-[0-9a-f]{4}){3}-[0-9a-f]{12}\}", lib.drv_identity(1).decode())
        assert lib.drv_identity(2).decode() == description.description


@pytest.mark.parametrize("settings", [
    dict(Phi=0.0), dict(k_pd=-1.0), dict(sigma_mu=-0.5), dict(k_f=(5.0, 0.0)), dict(k_I=(0.5, -0.1)),
    dict(k_lin=(0.5, -0.1)), dict(k_lin=(0.5, math.nan)), dict(k_layer=(4.0, -0.1)), dict(layer_filter=-0.02),
    dict(layer_filter=math.nan), dict(bandwidths=(2.5, math.nan)), dict(b=120.0),
    dict(f_nodes=(1, 1, 1, 1, 1, 0, 1)), dict(first_step=-1e-3),
    dict(hysteresis_initial=0), dict(measurement=3), dict(centre_at_start=(1, 0, 1, 0, 0, 0, 2)),
    dict(centre_reference=(1, 0, 3, 0, 0, 0, 0)), dict(output_filter=(0.3, -0.1)), dict(output_filter=(0.3, math.inf)),
    dict(output_lead=(0.01, -0.01)), dict(layer_gain=-1.0), dict(layer_gain=math.inf),
    dict(blend_rate=(0.7, -0.7)), dict(protection_limit=0.0), dict(protection_gain=-1.0), dict(protection_lead=-0.1),
    dict(command_min=(0.0, 0.5)), dict(command_rate=(0.0, -1.0)), dict(measurement=1, lipschitz=(2000.0, 0.0)),
    dict(network_scale=(100.0, 0.5, 300.0, 0.17, 0.1, 0.5, -1.0)), dict(delta_mu=1e-05, b=5e-05)])
def test_invalid_parameters_are_refused_with_the_python_message(libraries, settings):
    from hypersonic_cosim.fmu_controller.errors import InvalidParameterError
    record = replace(winged_cone().parameters(), **settings)
    with pytest.raises(InvalidParameterError) as python:
        record.check()
    with pytest.raises(ValueError) as native:
        Native(libraries(winged_cone()), controller_table(winged_cone()).table, record)
    assert str(native.value) == str(python.value)


@pytest.mark.parametrize("T", [(1.0, 2.0, 2.0, 4.0), (1.0, 2.0, 2.0, 4.0 + 1e-9), (12.0, 3.0, 3.0, math.nan),
                               (1e-300, 0.0, 0.0, 1e300)])
def test_a_singular_or_non_finite_transform_is_refused_with_the_python_message(libraries, T):
    from hypersonic_cosim.fmu_controller.errors import InvalidParameterError
    description = ill_conditioned()
    record = replace(description.parameters(), command_transform=T)
    with pytest.raises(InvalidParameterError) as python:
        record.check()
    with pytest.raises(ValueError) as native:
        Native(libraries(description), controller_table(description).table, record)
    assert str(native.value) == str(python.value)


def test_fsum_is_correctly_rounded(libraries):
    """ctrl_fsum against math.fsum on sums where the naive one loses every digit or the last one."""
    lib = libraries(winged_cone())
    rng = np.random.default_rng(7)
    cases = [[1e-16, 1.0, 1e16], [1e100, 1.0, -1e100, 1e-100], [0.1] * 10, [1.0, 1e-308, -1.0]]
    cases += [list(rng.standard_normal(30) * 10.0 ** rng.integers(-20, 20, 30)) for _ in range(200)]
    for terms in cases:
        values = np.array(terms, dtype=float)
        assert lib.ctrl_fsum(values, len(values)) == math.fsum(terms)


@pytest.mark.parametrize("name, variable, refused", [
    ("paper", "V_dot", True), ("paper", "h_d_ddddot", True), ("paper", "gamma", True), ("paper", "h", True),
    ("measurement", "V_dot", False),  # measurement = 1: the derivative inputs are ignored
    ("measurement", "V", True),
    ("navigation", "h_dddot", False), ("navigation", "h_ddot", True)])  # measurement = 2: only the highest ignored
def test_a_non_finite_input_is_refused_with_the_python_message(libraries, recordings, name, variable, refused):
    r = recordings(name)
    names = [v.name for v in r.table if v.causality == "input"]
    row = r.inputs[:1].copy()
    row[0, names.index(variable)] = math.nan
    layout = controller_table(r.description)
    values = dict(zip(names, row[0]))
    grouped = ([[values[n] for n in channel] for channel in layout.measured],
               [[values[n] for n in channel] for channel in layout.references], [values[n] for n in layout.network])
    python = AdaptiveSlidingController(r.record)
    native = Native(libraries(r.description), r.table, r.record)
    try:
        failed = native.lib.drv_run(native.core, native.values, row, 1, r.dt, 0, np.empty((1, len(r.output_names))))
        message = native.lib.ctrl_message(native.core).decode()
    finally:
        native.close()
    if not refused:
        assert failed == 0
        python.evaluate(*grouped)
        return
    assert failed == 1
    with pytest.raises(InvalidInputError) as expected:
        python.evaluate(*grouped)
    assert message == str(expected.value)


def test_the_generator_writes_the_header_and_refuses_a_bad_description(tmp_path):
    import sys
    command = [sys.executable, "-m", "hypersonic_cosim.builder.controller_c"]
    done = subprocess.run([*command, str(DESCRIPTIONS / "winged_cone.toml"), str(tmp_path)], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "#define CTRL_OUTPUTS 2" in (tmp_path / "controller_description.h").read_text()
    bad = tmp_path / "bad.toml"
    text = (DESCRIPTIONS / "winged_cone.toml").read_text()
    bad.write_text(text.replace("relative_degree = 3", "relative_degree = 0"))
    done = subprocess.run([*command, str(bad), str(tmp_path / "out")], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "relative_degree" in done.stderr and len(done.stderr.splitlines()) == 1
