"""The native FMUs under AddressSanitizer, UndefinedBehaviorSanitizer and LeakSanitizer: each native FMU's own
sources (from the built source FMU, as its buildDescription.xml lists them) compiled with the sanitizers into a
shared library and run by a C host of ours (tests/native_host/loop_host.c, compiled with them too): the all-native
closed loop of ssp/HypersonicLoop for 10 s of 1 ms steps (the plant and the reference alone while the native
controller is not built), FMU states saved, serialized and restored on the way, then 100 cycles of instantiate,
initialize, step, state round trip, terminate, reset and free of each FMU. Any sanitizer report fails the test
(halt_on_error, detect_leaks, a non-zero exit); a host that leaks one FMU state on purpose proves leaks are seen."""
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.model_description import read_build_description

from native_loop import FMI_HEADERS, HOSTS, NATIVES, wiring

HOST = HOSTS / "loop_host.c"
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g", "-O1"]
WARNINGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]
ENVIRONMENT = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=1",
               "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1"}
#: what the sanitizers print when they find something
REPORTS = ("ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "runtime error:", "SUMMARY: UndefinedBehaviorSanitizer")
STEP, STEPS, CYCLES = 1e-3, 10_000, 100


def _compile(command):
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]


def sanitized_library(fmu, folder):
    """(the sanitized shared library, its GUID, {variable: value reference}) of the native source FMU ``fmu``: its
    sources as its buildDescription.xml lists them, compiled with the sanitizers in ``folder``."""
    model = Path(fmu).stem
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder / model)
    (configuration,) = read_build_description(str(fmu))
    sources = folder / model / "sources"
    files = [str(sources / name) for s in configuration.sourceFileSets for name in s.sourceFiles]
    options = [o for s in configuration.sourceFileSets for o in (s.compilerOptions or "").split()]
    library = folder / f"{model}.so"
    _compile(["gcc", "-shared", "-fPIC", *SANITIZE, *WARNINGS, *options, f"-I{sources}", *files, "-lm",
              "-o", str(library)])
    md = read_model_description(str(fmu))
    return library, md.guid, {v.name: v.valueReference for v in md.modelVariables}


def sanitized_host(folder):
    """The loop host compiled with the sanitizers in ``folder`` (gcc missing: the test is skipped)."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed")
    host = folder / "loop_host"
    _compile(["gcc", *SANITIZE, *WARNINGS, "-D_POSIX_C_SOURCE=200809L", f"-I{FMI_HEADERS}", str(HOST), "-ldl",
              "-o", str(host)])
    return host


@pytest.fixture(scope="module")
def sanitized(built_fmus, tmp_path_factory):
    """{model name: (the sanitized shared library, its GUID, {variable: value reference})} of the native FMUs
    built, and the host."""
    folder = tmp_path_factory.mktemp("sanitized")
    host = sanitized_host(folder)
    # the native controller is left out while it is not built
    libraries = {model: sanitized_library(built_fmus[f"{model}.fmu"], folder) for model in NATIVES
                 if f"{model}.fmu" in built_fmus}
    return libraries, host


def _run(host, libraries, leak=False):
    arguments = [str(a) for library, guid, _ in libraries.values() for a in (library, guid)]
    command = [str(host), repr(STEP), str(STEPS), str(CYCLES), "1" if leak else "0", str(len(libraries)),
               *arguments, *wiring(libraries)]
    return subprocess.run(command, capture_output=True, text=True, timeout=900, env={**os.environ, **ENVIRONMENT})


def test_the_native_loop_and_100_instantiate_free_cycles_are_clean(sanitized):
    libraries, host = sanitized
    assert {"HypersonicPlantNative", "ReferenceGeneratorNative"} <= set(libraries)
    done = _run(host, libraries)
    reports = [line for line in done.stderr.splitlines() if any(r in line for r in REPORTS)]
    assert done.returncode == 0 and not reports, done.stderr[-4000:]
    lines = done.stdout.splitlines()
    assert float(lines[0].split()[1]) == STEPS * STEP and lines[-1] == f"cycles {CYCLES}"
    if "AdaptiveSlidingControllerNative" in libraries:  # the loop is closed: the plant tracks the commands
        wired = {key: float(value) for key, value in (line.split() for line in lines[1:-1])}

        def value(model, name):
            return wired[f"{list(libraries).index(model)}:{libraries[model][2][name]}"]
        # at 10 s: V 0.439 ft/s and h -8.870 ft off their commands, as our master's Jacobi run of the same loop
        # (the blend's p_h, which decays as t^3 e^(-0.7 t): the spec judges h from 25 s on)
        V_off = value("HypersonicPlantNative", "V_measured") - value("ReferenceGeneratorNative", "V_d")
        h_off = value("HypersonicPlantNative", "h_measured") - value("ReferenceGeneratorNative", "h_d")
        assert (V_off, h_off) == pytest.approx((0.4389, -8.8698), rel=1e-3)


def test_a_leaked_fmu_state_is_reported(sanitized):
    """The proof that the test above can fail: the host leaves one FMU state unfreed, LeakSanitizer says so."""
    libraries, host = sanitized
    done = _run(host, {"ReferenceGeneratorNative": libraries["ReferenceGeneratorNative"]}, leak=True)
    assert done.returncode != 0 and "ERROR: LeakSanitizer: detected memory leaks" in done.stderr
    assert "fmi2GetFMUstate" in done.stderr or "fmi2DeSerializeFMUstate" in done.stderr
