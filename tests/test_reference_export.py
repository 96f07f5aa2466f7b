"""Exporting a reference FMU from a reference description (hypersonic-cosim export-reference).

The shipped descriptions feed their controllers' reference inputs; the parser's refusals; the core's derivatives
against finite differences of the value and of each lower derivative (at the terms' starts too) and against
scipy's prefilter responses; a channel 0.3 cos(1.5 t) in rad (a sine of phase pi/2) and one in N.m; the exported
FMUs (native and pythonfmu) validated and stepped by fmpy, equal to the core and to each other, the native one
clean under the sanitizers; the winged-cone description equal to today's reference generator (its core and its
two FMUs) over the paper's 60 s.
"""
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu
from scipy import signal
from test_native_sanitizers import CYCLES, REPORTS, sanitized_host, sanitized_library
from test_native_sanitizers import _run as run_sanitized

from fmi_support import Slave
from hypersonic_cosim.builder.native_fmu import build_native_reference
from hypersonic_cosim.builder.reference_description import (
    ReferenceDescriptionError,
    load_reference,
    parse_reference,
    reference_table,
)
from hypersonic_cosim.builder.reference_export import export_reference
from hypersonic_cosim.builder.systems import build_package
from hypersonic_cosim.fmu_controller.description import DESCRIPTIONS, load_description
from hypersonic_cosim.fmu_controller.variables import controller_table
from hypersonic_cosim.fmu_reference.commands import ReferenceParameters, SinusoidCommand
from hypersonic_cosim.fmu_reference.signals import FilteredInput
from hypersonic_cosim.registry import package

COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))
WINGED_CONE = package("fmu_reference").folder() / "descriptions" / "winged_cone.toml"
#: description-made against today's reference, per output in units of its largest magnitude over the run (the
#: issue's bound; measured 0.0: the same operations in the same order)
AGREEMENT = 1e-12

#: a joint angle 0.3 cos(1.5 t) rad (r = 2), a torque ramp in N.m (r = 1), a position in ft of three terms (r = 3)
ARM = """
model_name = "ArmReference"

[[channels]]
name = "phi_d"
unit = "rad"
description = "Joint angle command"
derivatives = 2
[[channels.terms]]
kind = "sine"
amplitude = 0.3
angular_frequency = 1.5
phase = 1.5707963267948966

[[channels]]
name = "torque_d"
unit = "N.m"
derivatives = 1
offset = 2.0
[[channels.terms]]
kind = "ramp"
slope = 0.4
start = 1.0
end = 2.5
prefilter = { order = 2, time_constant = 0.25 }

[[channels]]
name = "x_d"
unit = "ft"
derivatives = 3
offset = 1.0
[[channels.terms]]
kind = "step"
amplitude = -5.0
time = 0.5
prefilter = { order = 5, bandwidth = 2.0 }
[[channels.terms]]
kind = "ramp"
slope = 0.8
start = 1.2
prefilter = { order = 3, bandwidth = 3.0 }
[[channels.terms]]
kind = "sine"
amplitude = 0.2
frequency = 0.3
phase = 0.7
"""
#: where the filtered terms start (the sines start at 0, where the channels jump): the finite differences are
#: checked there too
STARTS = (0.5, 1.0, 1.2, 2.5)
TIMES = (0.01, 0.3, *STARTS, *(s + 1e-3 for s in STARTS), 1.7, 3.1, 6.0)


def _parse(text=ARM):
    return parse_reference(tomllib.loads(text), "arm.toml")


def _outputs(description, t):
    return [value for channel in description.channels for value in channel.signal.values(t)]


def _worst(ours, theirs, names):
    """Per output the largest difference in units of the output's largest magnitude over the run."""
    return {n: float(np.max(np.abs(ours[n] - theirs[n])) / max(np.max(np.abs(theirs[n])), 1e-300)) for n in names}


@pytest.mark.parametrize("name", ["winged_cone.toml", "coupled_masses.toml"])
def test_a_shipped_description_gives_its_controllers_reference_inputs(name):
    """fmu_reference/descriptions/X.toml: every reference input of fmu_controller/descriptions/X.toml's controller,
    in its order and unit, and nothing else."""
    table = reference_table(load_reference(WINGED_CONE.with_name(name)))
    layout = controller_table(load_description(DESCRIPTIONS / name))
    inputs = {v.name: v.unit for v in layout.table if v.causality == "input"}
    assert [v.name for v in table] == [name for names in layout.references for name in names]
    assert all(v.unit == inputs[v.name] and v.causality == "output" and not v.depends_on for v in table)


def test_the_coupled_masses_description_is_their_systems_two_sinusoids():
    """ssp/CoupledMasses/resources/reference1.ssv and reference2.ssv: the reference generator's altitude sinusoid
    0.5 sin(t) and 0.4 sin(0.6 t) (in m there through the connections' conversions), to the bit."""
    channels = [c.signal for c in load_reference(WINGED_CONE.with_name("coupled_masses.toml")).channels]
    todays = [SinusoidCommand(0.0, 0.5, 1.0, order=2), SinusoidCommand(0.0, 0.4, 0.6, order=2)]
    for t in np.arange(6_001) * 1e-2:
        assert [c.values(t) for c in channels] == [list(command.derivatives(t)) for command in todays]


def test_the_winged_cone_description_is_todays_reference_over_60_s():
    """Every output at every millisecond of the paper's run against fmu_reference.commands with its defaults."""
    description = load_reference(WINGED_CONE)
    velocity, altitude = ReferenceParameters().commands()
    times = np.arange(60_001) * 1e-3
    ours = np.array([_outputs(description, t) for t in times])
    theirs = np.array([[*velocity.derivatives(t), *altitude.derivatives(t)] for t in times])
    worst = np.max(np.abs(ours - theirs), axis=0) / np.max(np.abs(theirs), axis=0)
    assert np.all(worst <= AGREEMENT), worst


def test_a_cosine_in_rad_is_a_sine_of_phase_half_pi():
    """phi_d = 0.3 cos(1.5 t) rad, phi_d' = -0.45 sin(1.5 t) rad/s, phi_d'' = -0.675 cos(1.5 t) rad/s2."""
    description = _parse()
    angle = description.channels[0]
    assert [v.unit for v in reference_table(description)][:3] == ["rad", "rad/s", "rad/s2"]
    for t in np.linspace(0.0, 10.0, 101):
        expected = (0.3 * math.cos(1.5 * t), -0.45 * math.sin(1.5 * t), -0.675 * math.cos(1.5 * t))
        assert angle.signal.values(t) == pytest.approx(expected, rel=1e-14, abs=1e-15)


def test_a_torque_ramp_in_newton_metres_ends_where_it_should():
    """2 N.m + 0.4 N.m/s from 1 s to 2.5 s through 1/(0.25 s + 1)^2: before 1 s, 2 N.m; mid-ramp the ramp's response
    of this filter by hand, a t - 2 tau + (2 tau + t) e^(-t/tau); long after, 2.6 N.m and no more slope; the units
    N.m and N.m/s."""
    description = _parse()
    torque = description.channels[1]
    assert [v.unit for v in reference_table(description)][3:5] == ["N.m", "N.m/s"]
    assert torque.signal.values(0.99) == [2.0, 0.0]
    t, tau = 0.9, 0.25  # since the start
    assert torque.signal.values(1.0 + t) == pytest.approx([2.0 + 0.4 * (t - 2 * tau + (2 * tau + t) * math.exp(
        -t / tau)), 0.4 * (1.0 - (1.0 + t / tau) * math.exp(-t / tau))], rel=1e-14)
    assert torque.signal.values(20.0) == pytest.approx([2.6, 0.0], abs=1e-12)


@pytest.mark.parametrize("degree, order, omega", [(0, 3, 1.3), (0, 7, 0.6), (1, 2, 4.0), (1, 5, 1.1)])
def test_a_prefiltered_step_and_ramp_are_scipys_responses(degree, order, omega):
    """The value and each derivative against scipy.signal's response to a step of s^j w^n / (s (s + w)^n)^degree
    (a ramp is the step response of the filter over s)."""
    derivatives, scale, start = order - (degree == 0), 2.5, 0.4
    term = FilteredInput(degree, scale, start, omega, order, derivatives)
    tau = np.linspace(0.0, 15.0 / omega, 401)
    ours = np.array([term.values(start + t) for t in tau])
    denominator = np.polymul(np.poly([-omega] * order), [1.0, 0.0] if degree else [1.0])
    for j in range(derivatives + 1):
        numerator = np.zeros(j + 1)
        numerator[0] = omega**order
        _, response = signal.step((numerator, denominator), T=tau)
        np.testing.assert_allclose(ours[:, j], scale * response, rtol=1e-9, atol=1e-9 * scale * omega ** (j - degree))
    assert term.values(start - 1e-9) == ()


def _central(f, t, h, m):
    """The m-th central difference (m = 1, 2) of f at t."""
    return (f(t + h) - f(t - h)) / (2 * h) if m == 1 else (f(t + h) - 2 * f(t) + f(t - h)) / h**2


@pytest.mark.parametrize("t", TIMES)
def test_each_derivative_is_the_finite_difference_of_the_value_and_of_each_lower_one(t):
    """Derivative k against the first central difference of derivative k - 1 (h = 1e-8 s) and, but at a start,
    the second of derivative k - 2 (h = 1e-4 s), in every channel. At a start every derivative given is continuous
    (the prefilters' orders are high enough), the next one may jump: a central difference across it is off by
    h jump / 4, and a second difference by h jump / 6, too much with the h its rounding needs. Tolerance: 1e-6 of
    the derivative's largest magnitude over 0..10 s (measured: at most 8.4e-8)."""
    description = _parse()
    scales = np.max(np.abs([_outputs(description, s) for s in np.linspace(0.0, 10.0, 2001)]), axis=0)
    exact = _outputs(description, t)
    position = 0
    for channel in description.channels:
        for k in range(1, channel.signal.derivatives + 1):
            for m, h in ((1, 1e-8), (2, 1e-4)):
                if k - m < 0 or (m == 2 and t in STARTS):
                    continue
                estimate = _central(lambda s, j=k - m, c=channel.signal: c.values(s)[j], t, h, m)
                assert abs(estimate - exact[position + k]) <= 1e-6 * scales[position + k], (channel, k, m)
        position += channel.signal.derivatives + 1


@pytest.mark.parametrize("start", STARTS)
def test_every_derivative_given_is_continuous_at_a_start(start):
    description = _parse()
    before, after = _outputs(description, start - 1e-12), _outputs(description, start + 1e-12)
    assert before == pytest.approx(after, abs=1e-9)


def test_a_sine_is_zero_before_its_start_then_starts_at_its_phase():
    text = ARM.replace("phase = 0.7\n", "phase = 0.7\nstart = 2.0\n")
    position = _parse(text).channels[2].signal
    without = _parse().channels[2].signal
    sine = position.terms[2]
    assert position.values(1.999)[0] == pytest.approx(without.values(1.999)[0] - 0.2 * math.sin(
        2 * math.pi * 0.3 * 1.999 + 0.7), abs=1e-15)
    assert sine.values(1.999) == () and sine.values(2.0)[0] == 0.2 * math.sin(0.7)


@pytest.mark.parametrize("change, message", [
    (('model_name = "ArmReference"', 'model_name = "2arm"'), "model_name: '2arm' must be a name of letters"),
    (('model_name = "ArmReference"', 'model_name = "ArmReference"\nstop = 1'), "stop: unknown key"),
    (('derivatives = 2', 'derivatives = 9'), "channels[1].derivatives: 9 is above the limit 8"),
    (('derivatives = 2', 'derivatives = -1'), "channels[1].derivatives: -1 must be an integer >= 0"),
    (('unit = "rad"', 'unit = "furlong"'), "channels[1].unit: 'furlong' is not a unit the build knows"),
    (('unit = "N.m"', 'unit = "N.m/"'), "channels[2].unit: 'N.m/' is not a unit name"),
    (('kind = "sine"', 'kind = "chirp"'), "channels[1].terms[1].kind: 'chirp' is not a kind of term"),
    (('angular_frequency = 1.5', 'angular_frequency = 1.5\nfrequency = 0.2'),
     "channels[1].terms[1]: give one of angular_frequency and frequency, not both"),
    (('angular_frequency = 1.5', 'angular_frequency = 0.0'), "terms[1].angular_frequency: 0.0 must be > 0"),
    (('slope = 0.4', 'amplitude = 0.4'), "channels[2].terms[1].amplitude: unknown key"),
    (('end = 2.5', 'end = 0.5'), "channels[2].terms[1].end: 0.5 must be after start = 1.0"),
    (('order = 2, time_constant = 0.25', 'order = 2'),
     "channels[2].terms[1].prefilter: give one of bandwidth and time_constant"),
    (('order = 2, time_constant = 0.25', 'order = 2, time_constant = -0.25'),
     "prefilter.time_constant: -0.25 must be > 0"),
    (('order = 5, bandwidth = 2.0', 'order = 3, bandwidth = 2.0'),
     "channels[3].terms[1].prefilter.order: 3 is too low for derivatives = 3: through order 3 a step's "
     "derivatives are continuous up to derivative 2 only: give at least 4"),
    (('order = 3, bandwidth = 3.0', 'order = 2, bandwidth = 3.0'),
     "channels[3].terms[2].prefilter.order: 2 is too low for derivatives = 3: through order 2 a ramp's "
     "derivatives are continuous up to derivative 2 only: give at least 3"),
    (('order = 3, bandwidth = 3.0', 'order = 21, bandwidth = 3.0'), "prefilter.order: 21 is above the limit 20"),
    (('order = 5, bandwidth = 2.0', 'order = 5, bandwidth = 1e300'),
     "channels[3].terms[1]: its coefficients (the prefilter's omega^n and n / omega, a sine's omega^k) leave the "
     "double range"),
    (('prefilter = { order = 5, bandwidth = 2.0 }\n', ''), "channels[3].terms[1].prefilter: missing"),
    (('amplitude = -5.0', 'amplitude = nan'), "channels[3].terms[1].amplitude: nan must be a finite number"),
    (('name = "torque_d"', 'name = "phi_d_dot"'),
     "channels[2].name: 'phi_d_dot' makes the output 'phi_d_dot', which channels[1] makes already"),
])
def test_what_the_fmu_cannot_give_is_refused_naming_the_key(change, message):
    old, new = change
    assert ARM.count(old) >= 1
    with pytest.raises(ReferenceDescriptionError) as refused:
        _parse(ARM.replace(old, new, 1))
    assert str(refused.value).startswith("arm.toml: ") and message in str(refused.value), str(refused.value)


def test_a_channel_without_terms_is_refused():
    with pytest.raises(ReferenceDescriptionError, match=r"channels\[1\]\.terms: must be a non-empty array"):
        parse_reference({"model_name": "R", "channels": [{"name": "y", "unit": "m", "derivatives": 1,
                                                          "terms": []}]})


def test_a_model_name_the_pythonfmu_script_binds_is_refused_before_any_build(tmp_path):
    path = tmp_path / "sine.toml"
    path.write_text(ARM.replace('model_name = "ArmReference"', 'model_name = "Sine"'))
    with pytest.raises(ReferenceDescriptionError, match="model_name: 'Sine' is a keyword or a name the FMU's"):
        export_reference(path, tmp_path, native=False)
    assert not list(tmp_path.glob("*.fmu"))


def _export(text, folder, *options):
    path = folder / "description.toml"
    path.write_text(text)
    return subprocess.run([COMMAND, "export-reference", str(path), "--out", str(folder), *options],
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def arm_fmus(tmp_path_factory):
    """{"native": the export of ARM (the default), "pythonfmu": its --pythonfmu export}."""
    fmus = {}
    for kind, options in (("native", ()), ("pythonfmu", ("--pythonfmu",))):
        folder = tmp_path_factory.mktemp(f"arm_{kind}")
        done = _export(ARM, folder, *options)
        fmus[kind] = folder / "ArmReference.fmu"
        assert done.returncode == 0 and done.stdout == f"{fmus[kind]} (fmpy validate: no problems)\n", done.stderr
    return fmus


def test_the_exports_validate_and_have_one_interface(arm_fmus):
    native, python = (read_model_description(str(arm_fmus[k])) for k in ("native", "pythonfmu"))
    assert validate_fmu(str(arm_fmus["native"])) == [] and validate_fmu(str(arm_fmus["pythonfmu"])) == []
    attributes = ("name", "valueReference", "causality", "variability", "type", "unit", "description", "min", "max",
                  "start")
    assert ([[getattr(v, a) for a in attributes] for v in native.modelVariables]
            == [[getattr(v, a) for a in attributes] for v in python.modelVariables])
    table = reference_table(_parse())
    assert [(v.name, v.unit, v.description) for v in native.modelVariables] == [
        (v.name, v.unit, v.description) for v in table]
    assert all(not u.dependencies for u in native.outputs)  # functions of time alone
    units = {u.name: u.baseUnit for u in native.unitDefinitions}
    assert (units["N.m"].kg, units["N.m"].m, units["N.m"].s) == (1, 2, -2)
    assert (units["rad/s2"].rad, units["rad/s2"].s) == (1, -2)
    assert (units["ft/s3"].m, units["ft/s3"].s, units["ft/s3"].factor) == (1, -3, 0.3048)


@pytest.mark.parametrize("kind", ["native", "pythonfmu"])
def test_an_export_stepped_by_fmpy_gives_the_cores_values_on_and_off_the_grid(arm_fmus, kind):
    """5 s of 1 ms steps (t0 + n h), then steps of other sizes (the master's times): after each step the outputs
    are the core's at the step's end, to 1e-12 of each output's scale (measured: equal to the bit)."""
    description = _parse()
    names = [v.name for v in reference_table(description)]
    scales = np.max(np.abs([_outputs(description, s) for s in np.linspace(0.0, 10.0, 2001)]), axis=0)
    times = [*(np.arange(5001) * 1e-3), *(5.0 + np.cumsum([2.5e-3, 0.7e-3, 0.31, 1e-3, 2.0]))]
    worst = 0.0
    with Slave(arm_fmus[kind]) as fmu:
        fmu.initialize()
        assert fmu.get(names) == _outputs(description, 0.0)
        for t, t_next in zip(times[:-1], times[1:]):
            fmu.fmu.doStep(t, t_next - t)
            expected = t_next if t_next <= 5.0 else t + (t_next - t)  # t0 + n h on the grid, else point + step
            worst = max(worst, np.max(np.abs(np.subtract(fmu.get(names), _outputs(description, expected))) / scales))
    assert worst <= AGREEMENT


#: in a fresh interpreter: the Python functions of the FMU's resources that 50 steps and reads call
_INTERPRETED_CALLS = """
import json, sys
sys.path.insert(0, sys.argv[2])
from fmi_support import Slave
with Slave(sys.argv[1]) as fmu:
    names = list(fmu.vr)
    fmu.initialize()
    called = set()
    def hook(frame, event, arg):
        if event == "call" and "/resources/" in frame.f_code.co_filename:
            called.add(frame.f_code.co_filename.split("/resources/")[1] + ":" + frame.f_code.co_name)
    sys.setprofile(hook)
    for k in range(50):
        fmu.fmu.doStep(k * 1e-3, 1e-3)
        fmu.get(names)
    sys.setprofile(None)
print(json.dumps(sorted(called)))
"""


def test_a_step_of_the_pythonfmu_export_runs_no_interpreted_function(arm_fmus):
    """Its channels' values are computed by fmu_reference's compiled step loop (the registry's step_loop)."""
    done = subprocess.run([sys.executable, "-c", _INTERPRETED_CALLS, str(arm_fmus["pythonfmu"]),
                           str(Path(__file__).parent)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.strip().splitlines()[-1] == "[]"


def test_a_state_round_trip_steps_on_bit_for_bit(arm_fmus):
    with Slave(arm_fmus["native"]) as fmu:
        names = list(fmu.vr)
        fmu.initialize()
        for k in range(900):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        state = fmu.fmu.getFMUstate()
        serialized = bytes(fmu.fmu.serializeFMUstate(state))
        fmu.fmu.freeFMUstate(state)
        runs = []
        for _ in range(2):
            runs.append([])
            for k in range(900, 1300):  # across the ramp's start at 1 s
                fmu.fmu.doStep(k * 1e-3, 1e-3)
                runs[-1].append(fmu.get(names))
            fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(serialized))
        assert runs[1] == runs[0] and runs[0][-1] != runs[0][0]


def test_the_native_export_is_clean_under_the_sanitizers(arm_fmus, tmp_path):
    """Its sources with AddressSanitizer, UndefinedBehaviorSanitizer and LeakSanitizer, run by the host of
    tests/test_native_sanitizers.py: 10 s of 1 ms steps with FMU states saved, serialized and restored on the way,
    then 100 cycles of instantiate, initialize, step, state round trip, terminate, reset and free."""
    host = sanitized_host(tmp_path)
    done = run_sanitized(host, {"ArmReference": sanitized_library(arm_fmus["native"], tmp_path)})
    reports = [line for line in done.stderr.splitlines() if any(r in line for r in REPORTS)]
    assert done.returncode == 0 and not reports, done.stderr[-4000:]
    assert done.stdout.splitlines()[-1] == f"cycles {CYCLES}"


@pytest.mark.parametrize("options", [(), ("--pythonfmu",)])
def test_the_command_refuses_in_one_line_with_exit_2(tmp_path, options):
    done = _export(ARM.replace('unit = "rad"', 'unit = "furlong"'), tmp_path, *options)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith("hypersonic-cosim: refused: ") and "channels[1].unit: 'furlong'" in lines[0]
    assert not list(tmp_path.glob("*.fmu"))


@pytest.fixture(scope="module")
def winged_cone_fmus(tmp_path_factory):
    """The winged-cone description's exports and today's reference generator FMUs, built here (their package's
    build alone): {"native", "pythonfmu", "ReferenceGenerator", "ReferenceGeneratorNative"}."""
    folder = tmp_path_factory.mktemp("winged_cone")
    todays = build_package(package("fmu_reference"), folder / "todays", log=None)["ReferenceGenerator.fmu"]
    return {"native": export_reference(WINGED_CONE, folder / "native"),
            "pythonfmu": export_reference(WINGED_CONE, folder / "pythonfmu", native=False),
            "ReferenceGenerator": todays, "ReferenceGeneratorNative": build_native_reference(folder / "todays")}


#: in a fresh interpreter: today's generator simulated (its package loaded from a folder fmpy then removes), then
#: the pythonfmu export, which ships the same package: it must find what it needs in the modules loaded first
_AFTER_TODAYS = """
import sys
from fmpy import simulate_fmu
simulate_fmu(sys.argv[1], stop_time=0.01)
print(simulate_fmu(sys.argv[2], stop_time=0.01, output=["V_d"])["V_d"][-1])
"""


def test_the_pythonfmu_export_runs_after_todays_generator_left_the_process(winged_cone_fmus):
    done = subprocess.run([sys.executable, "-c", _AFTER_TODAYS, str(winged_cone_fmus["ReferenceGenerator"]),
                           str(winged_cone_fmus["pythonfmu"])], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert float(done.stdout) == ReferenceParameters().commands()[0].derivatives(0.01)[0]


@pytest.mark.parametrize("kind", ["native", "pythonfmu"])
@pytest.mark.parametrize("todays", ["ReferenceGenerator", "ReferenceGeneratorNative"])
def test_the_winged_cone_export_is_todays_reference_fmu_over_60_s(winged_cone_fmus, kind, todays):
    names = [v.name for v in reference_table(load_reference(WINGED_CONE))]
    ours, theirs = (simulate_fmu(str(winged_cone_fmus[k]), stop_time=60.0, step_size=1e-3, output_interval=1e-3,
                                 output=names) for k in (kind, todays))
    assert len(ours) == 60_001 and np.array_equal(ours["time"], theirs["time"])
    worst = _worst(ours, theirs, names)
    assert max(worst.values()) <= AGREEMENT, worst
