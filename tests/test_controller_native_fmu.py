"""The native controller FMU (fmu_controller_native/sources/controller_fmi2.c on the generic FMI 2.0 layer) against
the pythonfmu controller FMU, both through fmpy.

Each case records, along a closed loop of the Python core (tests/test_controller_native_core.py's recordings), the
inputs the controller sees at every step; both FMUs are fed that input sequence (set the inputs, read every output,
step) and every output of the native FMU is compared with the pythonfmu FMU's: within 1e-12 of each signal's largest
magnitude (the issue's bound) and, on this platform, bit for bit. Cases: the paper scenario over its 60 s, the
paper's law (the default's options off) and the measurement mode over 10 s (set as FMU parameters), the coupled
masses, the three-output description of tests/test_export.py and the command transform of
tests/test_command_transform.py (both exported here both ways by ``hypersonic-cosim export-controller``). Also: the
archives (sources, buildDescription.xml, both binaries, the DLL's exports and imports), the interface equal to the
pythonfmu FMU's, FMU state save/restore/serialize bit for bit, and the refusals (invalid parameters at
initialization with the Python FMU's message, a non-finite input at set).
"""
import math
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from test_command_transform import ILL_CONDITIONED
from test_controller_native_core import BOUND, CASES, Recording
from test_export import COMMAND, THREE_OUTPUTS
from test_native_layer import check_win64_dll

from fmi_support import Slave, initialize_isolated
from hypersonic_cosim.closed_loop.report import OUTPUT_FEEDBACK, PAPERS_LAW, controller_overrides
from hypersonic_cosim.fmu_controller.adapter import _beyond_max_step
from hypersonic_cosim.fmu_controller.description import winged_cone

#: the FMU parameters of the winged-cone cases (the record's fields as the FMU's parameter names)
SETTINGS = {"paper": {}, "papers_law": PAPERS_LAW, "measurement": OUTPUT_FEEDBACK}
#: case: (pythonfmu FMU, native FMU) of the build, or of the export below
FMUS = {"paper": ("AdaptiveSlidingController", "AdaptiveSlidingControllerNative"),
        "papers_law": ("AdaptiveSlidingController", "AdaptiveSlidingControllerNative"),
        "measurement": ("AdaptiveSlidingController", "AdaptiveSlidingControllerNative"),
        "coupled_masses": ("MassesController", "MassesControllerNative"),
        "three_outputs": ("ThreeAxis", "ThreeAxis"), "transform": ("IllConditioned", "IllConditioned")}
#: the cases whose FMUs are exported here both ways: their description
EXPORTED = {"three_outputs": THREE_OUTPUTS, "transform": ILL_CONDITIONED}


def _parameters(name):
    return {key.split(".", 1)[1]: value for key, value in controller_overrides(SETTINGS.get(name, {}), "c").items()}


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """case -> its FMU exported natively (the default) and with --pythonfmu, {"native": path, "pythonfmu": path};
    made once per case."""
    made = {}

    def export(name):
        if name not in made:
            folder = tmp_path_factory.mktemp(name)
            description = folder / f"{name}.toml"
            description.write_text(EXPORTED[name])
            fmu = f"{FMUS[name][0]}.fmu"
            made[name] = {}
            for kind, options in (("native", []), ("pythonfmu", ["--pythonfmu"])):
                out = folder / kind
                done = subprocess.run([COMMAND, "export-controller", str(description), "--out", str(out), *options],
                                      capture_output=True, text=True, timeout=300)
                assert done.returncode == 0, done.stderr
                assert done.stdout.strip() == f"{out / fmu} (fmpy validate: no problems)"
                made[name][kind] = out / fmu
        return made[name]
    return export


@pytest.fixture(scope="module")
def fmus(built_fmus, exported):
    """case -> (pythonfmu FMU, native FMU)."""
    def pair(name):
        if name in EXPORTED:
            return exported(name)["pythonfmu"], exported(name)["native"]
        python, native = FMUS[name]
        return built_fmus[f"{python}.fmu"], built_fmus[f"{native}.fmu"]
    return pair


@pytest.fixture(scope="module")
def recordings():
    made = {}

    def recording(name):
        if name not in made:
            made[name] = Recording(*CASES[name]())
        return made[name]
    return recording


def _drive(fmu_path, recording, parameters, steps=None):
    """The outputs (one row per step: after setting the step's inputs, before the step) of ``fmu_path`` fed the
    recorded inputs, with the FMU parameters ``parameters``."""
    inputs = [v.name for v in recording.table if v.causality == "input"]
    rows = recording.inputs[:steps]
    outputs = np.empty((len(rows), len(recording.output_names)))
    with Slave(fmu_path, parameters=parameters) as fmu:
        input_vr, output_vr = [fmu.vr[n] for n in inputs], [fmu.vr[n] for n in recording.output_names]
        for k, row in enumerate(rows):
            fmu.fmu.setReal(input_vr, row.tolist())
            if k == 0:
                fmu.initialize()
            outputs[k] = fmu.fmu.getReal(output_vr)
            fmu.fmu.doStep(k * recording.dt, recording.dt)
    return outputs


def _deviation(native, python):
    """Per signal, max |native - python| / max |python| (the difference itself where python is 0 throughout)."""
    scale = np.abs(python).max(axis=0)
    difference = np.abs(native - python).max(axis=0)
    return np.where(scale > 0, difference / np.where(scale > 0, scale, 1.0), difference)


# -- the archives ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["paper", "coupled_masses", "three_outputs", "transform"])
def test_a_valid_source_fmu_with_both_binaries_and_the_pythonfmu_fmus_interface(fmus, name, tmp_path):
    python, native = fmus(name)
    assert validate_fmu(str(native)) == []
    md = read_model_description(str(native))
    identifier = md.coSimulation.modelIdentifier
    assert md.modelExchange is None and md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    with zipfile.ZipFile(native) as archive:
        names = set(archive.namelist())
        archive.extractall(tmp_path)
    assert {f"binaries/linux64/{identifier}.so", f"binaries/win64/{identifier}.dll", "sources/buildDescription.xml",
            "sources/controller_fmi2.c", "sources/controller_core.c", "sources/fmi2_functions.c",
            "sources/controller_description.h", "sources/controller_fmi2_tables.h"} <= names
    check_win64_dll(tmp_path / "binaries" / "win64" / f"{identifier}.dll")
    theirs = read_model_description(str(python))

    def interface(description):
        return [(v.name, v.valueReference, v.causality, v.variability, v.type, v.unit, v.start, v.min, v.max)
                for v in description.modelVariables]
    assert interface(md) == interface(theirs)
    dependencies = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert dependencies == {u.variable.name: [d.name for d in u.dependencies] for u in theirs.outputs}


# -- the same outputs as the pythonfmu FMU ------------------------------------------------------------------------

@pytest.mark.parametrize("name", list(FMUS))
def test_every_output_equals_the_pythonfmu_fmus(fmus, recordings, name):
    r = recordings(name)
    python_fmu, native_fmu = fmus(name)
    parameters = _parameters(name)
    python, native = _drive(python_fmu, r, parameters), _drive(native_fmu, r, parameters)
    deviation = _deviation(native, python)
    worst = int(np.argmax(deviation))
    print(f"{name}: {len(r.inputs)} steps, largest relative deviation {deviation.max():.3g} "
          f"({r.output_names[worst]}); bit for bit: {np.array_equal(native, python)}")
    assert not np.isnan(native).any()
    assert dict(zip(r.output_names, deviation)) == pytest.approx(dict.fromkeys(r.output_names, 0.0), abs=BOUND)
    # stricter, on this platform: the C core rounds as the Python core (tests/test_controller_native_core.py)
    assert np.array_equal(native, python), f"{name}: within the bound but not bit for bit"
    # the run exercised what the case is for: adaptation outside the dead zone (and not only)
    S_norm = python[:, r.output_names.index("S_norm")]
    assert (S_norm > r.record.Phi).any() and (S_norm <= r.record.Phi).any()
    assert np.any(python[:, r.output_names.index(f"f_a_{r.description.outputs[0].name}")] != 0.0)


# -- FMU state --------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["paper", "measurement", "three_outputs"])
def test_fmu_state_save_restore_and_serialize_bit_for_bit(fmus, recordings, name):
    r = recordings(name)
    _, native_fmu = fmus(name)
    inputs = [v.name for v in r.table if v.causality == "input"]
    saved_at, until = 1000, 1500
    with Slave(native_fmu, parameters=_parameters(name)) as fmu:
        input_vr, output_vr = [fmu.vr[n] for n in inputs], [fmu.vr[n] for n in r.output_names]

        def run(start, stop):
            rows = []
            for k in range(start, stop):
                fmu.fmu.setReal(input_vr, r.inputs[k].tolist())
                if k == 0:
                    fmu.initialize()
                rows.append(fmu.fmu.getReal(output_vr))
                fmu.fmu.doStep(k * r.dt, r.dt)
            return rows

        run(0, saved_at)
        state = fmu.fmu.getFMUstate()
        serialized = bytes(fmu.fmu.serializeFMUstate(state))
        at_save = fmu.fmu.getReal(input_vr + output_vr)
        first = run(saved_at, until)
        fmu.fmu.setFMUstate(state)
        assert fmu.fmu.getReal(input_vr + output_vr) == at_save
        second = run(saved_at, until)
        restored = fmu.fmu.deSerializeFMUstate(serialized)
        fmu.fmu.setFMUstate(restored)
        again = fmu.fmu.getFMUstate()
        assert bytes(fmu.fmu.serializeFMUstate(again)) == serialized  # the record itself, byte for byte
        third = run(saved_at, until)
        for s in (state, restored, again):
            fmu.fmu.freeFMUstate(s)
    assert first == second == third
    assert first[-1] != at_save[len(inputs):]  # the run after the save moved on


def test_a_damaged_state_is_refused_and_the_instance_goes_on(fmus, recordings):
    """The checksum catches a flipped byte; a consistent record whose parameters fail initialization's checks is
    refused by the model's restore check with the reason."""
    r = recordings("paper")
    _, native_fmu = fmus("paper")
    with Slave(native_fmu) as fmu:
        fmu.initialize()
        fmu.fmu.doStep(0.0, r.dt)
        state = fmu.fmu.getFMUstate()
        serialized = bytearray(fmu.fmu.serializeFMUstate(state))
        fmu.fmu.freeFMUstate(state)
        serialized[200] ^= 1
        with pytest.raises(FMICallException, match="status 3"):
            fmu.fmu.deSerializeFMUstate(bytes(serialized))
        assert "fmi2DeSerializeFMUstate: the state is damaged" in fmu.log_text()
        fmu.fmu.doStep(r.dt, r.dt)


# -- refusals ---------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name, value", [("b", 100.0), ("k_pd", -1.0), ("Phi", math.nan), ("f_nodes[1]", 0)])
def test_invalid_parameters_fail_initialization_with_the_python_fmus_message(built_fmus, name, value):
    python = initialize_isolated(built_fmus["AdaptiveSlidingController.fmu"], name, value)
    assert python.returncode == 0, python.stderr
    message = next(line for line in python.stdout.splitlines() if line.startswith("[ERROR] invalid parameters: "))
    message = message.removeprefix("[ERROR] ")
    with Slave(built_fmus["AdaptiveSlidingControllerNative.fmu"], parameters={name: value}) as fmu:
        with pytest.raises(FMICallException, match=r"status 3 \(error\)"):
            fmu.fmu.enterInitializationMode()
        assert f"[ERROR] fmi2EnterInitializationMode: {message}" in fmu.log_text().splitlines(), fmu.log_text()
        with pytest.raises(FMICallException, match="status 3"):  # the instance is in the error state
            fmu.fmu.doStep(0.0, 1e-3)


@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_a_non_finite_input_is_refused_at_set_and_the_outputs_kept(built_fmus, value):
    with Slave(built_fmus["AdaptiveSlidingControllerNative.fmu"]) as fmu:
        fmu.initialize()
        names = ["beta_c", "delta_e", "S_norm"]
        before = fmu.get(names)
        with pytest.raises(FMICallException, match="status 3"):
            fmu.set({"h_dddot": value})
        assert f"fmi2SetReal: input h_dddot = {value!r} refused: it is not finite" in fmu.log_text()
        assert fmu.get(names) == before
        fmu.fmu.doStep(0.0, 1e-3)  # the instance goes on


def test_a_step_that_is_not_positive_is_discarded_with_the_python_fmus_reason(built_fmus):
    with Slave(built_fmus["AdaptiveSlidingControllerNative.fmu"]) as fmu:
        fmu.initialize()
        with pytest.raises(FMICallException, match=r"status 2 \(discard\)"):
            fmu.fmu.doStep(0.0, 0.0)
        assert "step at t = 0.0 s refused: the communication step 0.0 s must be finite and > 0" in fmu.log_text()


def test_a_first_step_beyond_max_step_is_warned_in_the_python_fmus_words(built_fmus):
    """The pythonfmu FMU's warning (adapter._beyond_max_step) at the first step only; the step itself goes on."""
    expected = _beyond_max_step("the host's communication step", 0.01, winged_cone().parameters())
    with Slave(built_fmus["AdaptiveSlidingControllerNative.fmu"]) as fmu:
        fmu.initialize()
        fmu.fmu.doStep(0.0, 0.01)
        fmu.fmu.doStep(0.01, 0.01)
        assert fmu.log_text().count(expected) == 1, fmu.log_text()
    with Slave(built_fmus["AdaptiveSlidingControllerNative.fmu"]) as fmu:
        fmu.initialize()
        fmu.fmu.doStep(0.0, 0.005)  # max_step itself: no warning
        assert "exceeds max_step" not in fmu.log_text()



def test_the_outputs_hold_the_committed_command_until_an_input_is_set(built_fmus):
    """After doStep the outputs are the command the step committed (a Jacobi host reads them before it sets the
    next inputs, so the plant receives the sequence the rate limit counts from), re-evaluated with the new weights
    once an input is set, even to the value it held; the pythonfmu and the native FMU alike, to the bit."""
    names = ["beta_c", "delta_e", "S_norm", "mu_a"]
    evaluations = []
    for fmu_name in ("AdaptiveSlidingController.fmu", "AdaptiveSlidingControllerNative.fmu"):
        # without the blend (its surfaces start at zero whatever the error) and the integral (it moves them)
        with Slave(built_fmus[fmu_name], parameters={"blend_rate_V": 0.0, "blend_rate_h": 0.0, "k_I_V": 0.0,
                                                     "k_I_h": 0.0}) as fmu:
            fmu.initialize()
            V = fmu.get(["V"])[0] - 5.0  # ||S|| = lambda_V^2 5 ft/s = 31 ft/s3 > Phi, unlimited: the weights adapt
            fmu.set({"V": V})
            committed = fmu.get(names)
            fmu.fmu.doStep(0.0, 1e-3)
            assert fmu.get(names) == committed, fmu_name
            fmu.set({"V": V})
            again = fmu.get(names)
            assert again[2] == committed[2] and again[3] != committed[3], fmu_name  # the new weights' mu^a
            fmu.fmu.doStep(1e-3, 1e-3)
            assert fmu.get(names) == again, fmu_name
            evaluations.append((committed, again))
    assert evaluations[0] == evaluations[1]
