"""The native reference generator (ReferenceGeneratorNative.fmu, fmu_reference_native/): its generated interface
current, its model description the pythonfmu generator's, every output equal to the pythonfmu generator's through
fmpy over the paper's 60 s at 1 ms (on and off a fixed grid), FMU states bit for bit, the win64 DLL, refusals."""
import json
import math
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.model_description import read_build_description
from fmpy.validation import validate_fmu
from test_native_layer import _host, _run, check_win64_dll

from fmi_support import Slave
from hypersonic_cosim.builder import native_interface
from hypersonic_cosim.fmu_reference.variables import OUTPUTS

OUTPUT_NAMES = [v.name for v in OUTPUTS]
#: native against pythonfmu, per output, in units of the output's largest magnitude over the run: the C core
#: repeats the Python core's operations in the same order with the same libm, so the outputs are equal to the bit
#: (measured: 0.0 for every output, both parameter sets); the bound is the issue's
AGREEMENT = 1e-12
#: a second parameter set: a later, falling velocity step through a prefilter of order 7, another sinusoid, a
#: 1,500 ft descent at 2.45 s through an altitude prefilter of 0.6 rad/s and order 4 (h_d'''' jumps there)
OTHER = {"V_0": 12_000.0, "velocity_step": -80.0, "velocity_step_time": 2.5, "prefilter_bandwidth": 1.7,
         "prefilter_order": 7, "h_0": 90_000.0, "altitude_amplitude": 250.0, "altitude_frequency": 0.37,
         "altitude_step": -1_500.0, "altitude_step_time": 2.45, "altitude_prefilter_bandwidth": 0.6,
         "altitude_prefilter_order": 4}
#: the climb docs/fmus/reference.md describes: 2,000 ft at 5 s through the default altitude prefilter, no sinusoid
CLIMB = {"altitude_step": 2_000.0, "altitude_step_time": 5.0, "altitude_amplitude": 0.0}


@pytest.fixture(scope="module")
def native_fmu(built_fmus):
    return built_fmus["ReferenceGeneratorNative.fmu"]


@pytest.fixture(scope="module")
def python_fmu(built_fmus):
    return built_fmus["ReferenceGenerator.fmu"]


def test_the_generated_interface_is_current():
    assert native_interface.REFERENCE_GENERATED.read_text() == native_interface.generate_reference(), \
        "run: python -m hypersonic_cosim.builder.native_interface"


def test_validates_and_has_the_pythonfmu_generators_variables(native_fmu, python_fmu):
    assert validate_fmu(str(native_fmu)) == []
    md, theirs = read_model_description(str(native_fmu)), read_model_description(str(python_fmu))
    assert md.coSimulation and md.modelExchange is None  # no continuous state, as the pythonfmu generator
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    attributes = ("name", "valueReference", "causality", "variability", "type", "unit", "description", "min",
                  "max", "start", "initial")
    assert ([[getattr(v, a) for a in attributes] for v in md.modelVariables]
            == [[getattr(v, a) for a in attributes] for v in theirs.modelVariables])
    (configuration,) = read_build_description(str(native_fmu))
    assert [name for files in configuration.sourceFileSets for name in files.sourceFiles] == [
        "reference_core.c", "reference_fmi2.c"]
    with zipfile.ZipFile(native_fmu) as archive:
        assert {"binaries/linux64/ReferenceGeneratorNative.so", "binaries/win64/ReferenceGeneratorNative.dll",
                "sources/reference_interface_generated.h", "sources/fmi2_functions.c"} <= set(archive.namelist())


def _worst(native, python):
    """The largest difference of each output, in units of the output's largest magnitude over the run."""
    return {name: float(np.max(np.abs(native[name] - python[name])) / max(np.max(np.abs(python[name])), 1e-300))
            for name in OUTPUT_NAMES}


@pytest.mark.parametrize("parameters", [{}, OTHER, CLIMB], ids=["paper", "other", "climb"])
def test_every_output_matches_the_pythonfmu_generator_over_60_s(native_fmu, python_fmu, parameters):
    runs = [simulate_fmu(str(fmu), start_values=parameters, stop_time=60.0, step_size=1e-3, output_interval=1e-3,
                         output=OUTPUT_NAMES) for fmu in (native_fmu, python_fmu)]
    native, python = runs
    assert len(native) == 60_001 and np.array_equal(native["time"], python["time"])
    worst = _worst(native, python)
    assert max(worst.values()) <= AGREEMENT, worst
    # not a constant: the step and the sinusoid (or the climb) both happen within the run
    assert np.ptp(native["V_d"]) > 40.0 and np.ptp(native["h_d"]) > 190.0
    if parameters is CLIMB:  # equal to the bit, the climb flown: 1,995.7 ft of 2,000 at 60 s, 55 s after its start
        assert all(np.array_equal(native[name], python[name]) for name in OUTPUT_NAMES)
        assert native["h_d"][-1] - 110_000.0 == pytest.approx(1_995.7, abs=0.05)


def _step_both(fmus, times):
    """Step both instances from each time to the next; the outputs of both after each step."""
    rows = []
    for t, t_next in zip(times[:-1], times[1:]):
        for fmu in fmus:
            fmu.fmu.doStep(t, t_next - t)
        rows.append([fmu.get(OUTPUT_NAMES) for fmu in fmus])
    return np.array(rows)  # [step, fmu, output]


def test_off_the_fixed_grid_and_from_a_start_time_the_times_are_the_pythonfmu_generators(native_fmu, python_fmu):
    """A start time of 0.25 s, 100 steps of 1 ms (on the grid: t0 + n h), then steps of other sizes (the
    master's own times): both FMUs keep the same time, so the outputs stay equal."""
    fmus = [Slave(fmu, parameters={"velocity_step_time": 0.3}) for fmu in (native_fmu, python_fmu)]
    try:
        for fmu in fmus:
            fmu.fmu.setupExperiment(startTime=0.25)
            fmu.initialize()
        assert fmus[0].get(OUTPUT_NAMES) == fmus[1].get(OUTPUT_NAMES)
        grid = 0.25 + np.arange(101) * 1e-3
        irregular = grid[-1] + np.cumsum([0.0, 2.5e-3, 1e-3, 1e-3, 0.7e-3, 3e-3, 1e-3])
        rows = _step_both(fmus, [*grid, *irregular[1:]])
        assert np.array_equal(rows[:, 0], rows[:, 1])
        assert rows[-1, 0, OUTPUT_NAMES.index("V_d_dot")] != 0.0  # after the step at 0.3 s
    finally:
        for fmu in fmus:
            fmu.close()


def test_a_state_round_trip_through_bytes_steps_on_bit_for_bit(native_fmu):
    with Slave(native_fmu, parameters=OTHER) as fmu:
        fmu.initialize()
        for k in range(2_400):  # to 2.4 s, before the descent at 2.45 s and the velocity step at 2.5 s
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        saved = fmu.fmu.getFMUstate()
        serialized = bytes(fmu.fmu.serializeFMUstate(saved))
        fmu.fmu.freeFMUstate(saved)
        first = []
        for k in range(2_400, 2_600):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
            first.append(fmu.get(OUTPUT_NAMES))
        fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(serialized))
        again = []
        for k in range(2_400, 2_600):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
            again.append(fmu.get(OUTPUT_NAMES))
        assert again == first and first[-1] != first[0]


def test_the_dll_exports_every_fmi2_function_and_imports_only_system_libraries(native_fmu, tmp_path):
    with zipfile.ZipFile(native_fmu) as archive:
        archive.extract("binaries/win64/ReferenceGeneratorNative.dll", tmp_path)
    check_win64_dll(tmp_path / "binaries" / "win64" / "ReferenceGeneratorNative.dll")


def test_the_dll_under_wine_gives_the_linux_builds_results(native_fmu, tmp_path):
    """3 s of 1 ms steps (the velocity step at 2.5 s inside) by our C host (tests/native_host/host.c) on Linux (the
    .so) and under wine64 (the .dll, with the Windows C library's libm): equal to rounding, per output in units of
    its largest magnitude."""
    wine = shutil.which("wine64") or shutil.which("wine64", path="/usr/lib/wine")
    if wine is None:
        pytest.skip("wine64 is not installed (apt-get install wine64): the DLL's exports and imports are tested above")
    with zipfile.ZipFile(native_fmu) as archive:
        archive.extractall(tmp_path / "fmu")
    md = read_model_description(str(native_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    inputs = tmp_path / "inputs.csv"
    inputs.write_text("\n")  # no inputs
    arguments = [md.guid, "0.001", "3000", str(inputs), ",".join(str(vr[name]) for name in OUTPUT_NAMES)]
    binaries = tmp_path / "fmu" / "binaries"
    linux = _run([str(_host("gcc", tmp_path / "host", "-ldl")), str(binaries / "linux64" / f"{md.modelName}.so"),
                  *arguments])
    exe = _host("x86_64-w64-mingw32-gcc", tmp_path / "host.exe", "-static-libgcc")
    environment = {"WINEPREFIX": str(tmp_path / "wine"), "WINEDEBUG": "-all", "PATH": "/usr/bin:/bin",
                   "HOME": str(tmp_path)}
    windows = _run([wine, str(exe), str(binaries / "win64" / f"{md.modelName}.dll"), *arguments], env=environment)
    assert linux.shape == windows.shape == (3001, 1 + len(OUTPUT_NAMES))
    difference = np.max(np.abs(windows - linux), axis=0) / np.max(np.abs(linux), axis=0).clip(1e-300)
    print(f"largest difference per output / its largest magnitude: {difference.max():.2e}")
    assert np.all(difference <= AGREEMENT), difference


#: parameters initialization refuses
INVALID = [{"prefilter_bandwidth": 0.0}, {"prefilter_order": 2}, {"V_0": math.nan}, {"altitude_frequency": -math.inf},
           {"altitude_step": math.nan}, {"altitude_step_time": math.inf}, {"altitude_prefilter_bandwidth": -0.25},
           {"altitude_prefilter_order": 3}]
#: the ERROR lines an FMU logs when initialization refuses each parameter set of a JSON list, as JSON on stdout; one
#: process per parameter set for the pythonfmu FMU: a refused pythonfmu initialization (pythonfmu's "Fatal py
#: exception" path) leaves the interpreter's heap damaged, and a later refusal or garbage collection in the same
#: process may crash on it (measured: 8 refusals in one process, a segmentation fault at the end)
_ERROR_LINES = """
import json, math, sys
sys.path.insert(0, sys.argv[2])
from fmpy.fmi1 import FMICallException
from fmi_support import Slave
lines = []
for parameters in json.loads(sys.argv[3]):
    with Slave(sys.argv[1], parameters={k: float(v) for k, v in parameters.items()}) as fmu:
        try:
            fmu.fmu.enterInitializationMode()
        except FMICallException:
            pass
        lines.append([text for status, text in fmu.messages if status == "ERROR"])
print(json.dumps(lines))
"""


def _error_lines(fmu_path):
    lines = []
    for parameters in INVALID:
        done = subprocess.run([sys.executable, "-c", _ERROR_LINES, str(fmu_path), str(Path(__file__).parent),
                               json.dumps([parameters])], capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]
        lines += json.loads(done.stdout)
    return lines


def test_invalid_parameters_are_refused_with_the_python_generators_message(native_fmu, python_fmu):
    python = _error_lines(python_fmu)
    assert [len(lines) for lines in python] == [1] * len(INVALID)
    assert all(line.startswith("invalid parameters: ") for (line,) in python)
    assert [line for (line,) in python[4:]] == [
        "invalid parameters: altitude_step = nan is not finite",
        "invalid parameters: altitude_step_time = inf is not finite",
        "invalid parameters: altitude_prefilter_bandwidth = -0.25 must be > 0",
        "invalid parameters: altitude_prefilter_order = 3 must be >= 4 (the command's derivatives up to order 4)"]
    assert _error_lines(native_fmu) == [[f"fmi2EnterInitializationMode: {line}"] for (line,) in python]


def test_a_bad_communication_step_is_discarded_with_the_reason(native_fmu):
    with Slave(native_fmu) as fmu:
        fmu.initialize()
        with pytest.raises(FMICallException, match="status 2"):
            fmu.fmu.doStep(0.0, 0.0)
        assert "step at t = 0.0 s refused: the communication step 0.0 s must be finite and > 0" in fmu.log_text()
