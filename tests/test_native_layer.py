"""The generic FMI 2.0 layer of the native FMUs (fmu_native/): checked FMU states, the win64 binary (its exports and
imports, read from the PE tables), and the same plant run by a C host of ours on Linux and under wine."""
import math
import re
import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from fmi_support import Slave
from hypersonic_cosim.fmu_plant.variables import OUTPUTS
from hypersonic_cosim.registry import package

HOST = Path(__file__).resolve().parent / "native_host" / "host.c"
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
WARNINGS = ["-O2", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]
#: the serialized state's layout (fmu_native/fmi2_functions.c): header, payload, checksum
HEADER_BYTES, CHECKSUM_BYTES = 8 + 4 + 4 + 48 + 8, 8
MASS = 9375.0  # the vehicle's default mass [slug]: in the parameters and in the core's configuration


@pytest.fixture(scope="module")
def native_fmu(built_fmus):
    return built_fmus["HypersonicPlantNative.fmu"]


def _fnv1a(data):
    """FNV-1a, 64 bits: the checksum the layer writes over the payload (an independent implementation)."""
    value = 14695981039346656037
    for byte in data:
        value = ((value ^ byte) * 1099511628211) % 2**64
    return value


def _serialized(fmu, steps):
    fmu.initialize()
    fmu.set({"beta_c": 0.2})
    for k in range(steps):
        fmu.fmu.doStep(k * 1e-3, 1e-3)
    saved = fmu.fmu.getFMUstate()
    serialized = bytes(fmu.fmu.serializeFMUstate(saved))
    fmu.fmu.freeFMUstate(saved)
    return serialized


def test_the_layer_is_registered_and_its_files_are_in_the_fmu(native_fmu):
    layer = {p.name for p in package("fmu_native").folder().glob("*.[ch]")}
    assert layer == {"fmi2_functions.c", "fmi2_model.h", "model_repr.h", "model_clock.h"}
    with zipfile.ZipFile(native_fmu) as archive:
        assert {f"sources/{name}" for name in layer} <= set(archive.namelist())


def test_a_state_round_trip_through_bytes_steps_on_bit_for_bit(native_fmu):
    names = [v.name for v in OUTPUTS]
    with Slave(native_fmu) as fmu:
        serialized = _serialized(fmu, 100)
        for k in range(100, 200):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        first = fmu.get(names)
        fmu.fmu.setFMUstate(fmu.fmu.deSerializeFMUstate(serialized))
        for k in range(100, 200):
            fmu.fmu.doStep(k * 1e-3, 1e-3)
        assert fmu.get(names) == first


def test_a_damaged_payload_is_refused_by_its_checksum(native_fmu):
    """Issue 24: the header intact, the mass negated in the payload: fmi2Error with the reason, state kept."""
    with Slave(native_fmu) as fmu:
        serialized = _serialized(fmu, 10)
        before = fmu.get(["V", "mass"])
        damaged = serialized.replace(struct.pack("<d", MASS), struct.pack("<d", -MASS))
        assert damaged != serialized and damaged[:HEADER_BYTES] == serialized[:HEADER_BYTES]
        with pytest.raises(FMICallException, match="status 3"):
            fmu.fmu.deSerializeFMUstate(damaged)
        assert "fmi2DeSerializeFMUstate: the state is damaged: its payload's checksum is" in fmu.log_text()
        fmu.fmu.doStep(10e-3, 1e-3)  # the instance goes on from its own state
        assert fmu.get(["mass"]) == before[1:]


def test_a_consistent_checksum_over_invalid_values_is_refused_by_the_models_checks(native_fmu):
    """A payload whose checksum is right but whose mass is negative: initialization's check refuses it."""
    with Slave(native_fmu) as fmu:
        serialized = _serialized(fmu, 10)
        payload = serialized[HEADER_BYTES:-CHECKSUM_BYTES]
        assert struct.unpack("<Q", serialized[-CHECKSUM_BYTES:])[0] == _fnv1a(payload)
        payload = payload.replace(struct.pack("<d", MASS), struct.pack("<d", -MASS))
        forged = serialized[:HEADER_BYTES] + payload + struct.pack("<Q", _fnv1a(payload))
        with pytest.raises(FMICallException, match="status 3"):
            fmu.fmu.deSerializeFMUstate(forged)
        assert ("fmi2DeSerializeFMUstate: the state's values are not valid: invalid parameters: mass = -9375.0 "
                "must be finite and > 0") in fmu.log_text()
        other = bytearray(serialized)
        other[16:16 + 38] = b"{00000000-0000-0000-0000-000000000000}"
        with pytest.raises(FMICallException, match="status 3"):
            fmu.fmu.deSerializeFMUstate(bytes(other))
        assert "the state is another FMU's (GUID {00000000-0000-0000-0000-000000000000}" in fmu.log_text()


# -- the win64 binary ------------------------------------------------------------------------------------------

def _fmi2_functions():
    """Every function FMI 2.0 defines, read from the standard's header (as fmpy ships it)."""
    text = (FMI_HEADERS / "fmi2Functions.h").read_text()
    return set(re.findall(r"FMI2_Export\s+fmi2\w+TYPE\s+(fmi2\w+);", text))


@pytest.fixture(scope="module")
def unpacked(native_fmu, tmp_path_factory):
    folder = tmp_path_factory.mktemp("native")
    with zipfile.ZipFile(native_fmu) as archive:
        archive.extractall(folder)
    return folder


def test_the_dll_exports_every_fmi2_function_and_imports_only_system_libraries(unpacked):
    check_win64_dll(unpacked / "binaries" / "win64" / "HypersonicPlantNative.dll")


def check_win64_dll(dll):
    """The DLL exports every FMI 2.0 function and imports only system libraries (read from its PE tables); the
    other native FMUs' tests use it too."""
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if objdump is None:
        pytest.skip("x86_64-w64-mingw32-objdump (binutils-mingw-w64) is not installed: run make setup")
    table = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
    exports = table.split("[Ordinal/Name Pointer] Table", 1)[1]
    exported = set(re.findall(r"\]\s+(fmi2\w+)", exports))
    functions = _fmi2_functions()
    assert len(functions) == 44 and functions <= exported, sorted(functions - exported)
    imported = {name.lower() for name in re.findall(r"DLL Name:\s+(\S+)", table)}
    system = {"kernel32.dll", "msvcrt.dll"}
    assert imported and all(n in system or n.startswith("api-ms-win-crt-") for n in imported), imported


def _host(compiler, out, *extra):
    if shutil.which(compiler) is None:
        pytest.skip(f"{compiler} is not installed: run make setup")
    subprocess.run([compiler, *WARNINGS, f"-I{FMI_HEADERS}", str(HOST), *extra, "-o", str(out)], check=True)
    return out


def _run(command, **options):
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, **options)
    assert done.returncode == 0, done.stderr[-2000:]
    return np.loadtxt(done.stdout.splitlines()[1:], delimiter=",")


def test_the_dll_under_wine_gives_the_linux_builds_results(unpacked, tmp_path):
    """2 s of 1 ms steps under a held throttle and a sinusoidal elevator, run by our C host on Linux (the .so)
    and under wine64 (the .dll): the same to rounding, per output in units of its largest magnitude."""
    wine = shutil.which("wine64") or shutil.which("wine64", path="/usr/lib/wine")
    if wine is None:
        pytest.skip("wine64 is not installed (apt-get install wine64): the DLL's exports and imports are tested above")
    md = read_model_description(str(unpacked))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "input"}
    lines = [f"{vr['beta_c']},{vr['delta_e']}"]
    lines += [f"{start['beta_c'] + 0.02!r},{start['delta_e'] + 1e-4 * math.sin(2 * math.pi * k * 1e-3)!r}"
              for k in range(2000)]
    inputs = tmp_path / "inputs.csv"
    inputs.write_text("\n".join(lines) + "\n")
    outputs = ",".join(str(vr[v.name]) for v in OUTPUTS)
    arguments = [md.guid, "0.001", "2000", str(inputs), outputs]
    linux = _run([str(_host("gcc", tmp_path / "host", "-ldl")),
                  str(unpacked / "binaries" / "linux64" / "HypersonicPlantNative.so"), *arguments])
    exe = _host("x86_64-w64-mingw32-gcc", tmp_path / "host.exe", "-static-libgcc")
    environment = {"WINEPREFIX": str(tmp_path / "wine"), "WINEDEBUG": "-all", "PATH": "/usr/bin:/bin",
                   "HOME": str(tmp_path)}
    windows = _run([wine, str(exe), str(unpacked / "binaries" / "win64" / "HypersonicPlantNative.dll"),
                    *arguments], env=environment)
    assert linux.shape == windows.shape == (2001, 1 + len(OUTPUTS))
    assert abs(linux[-1, 1] - linux[0, 1]) > 0.1  # the inputs moved the vehicle
    difference = np.max(np.abs(windows - linux), axis=0) / np.max(np.abs(linux), axis=0).clip(1e-300)
    print(f"largest difference per output / its largest magnitude: {difference.max():.2e}")
    assert np.all(difference <= 1e-12), difference
