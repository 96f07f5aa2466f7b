"""The paper scenario's all-native closed loop on Windows binaries: the three native FMUs' win64 DLLs, run by our
C host (tests/native_host/loop_host.c, one source for dlopen and LoadLibrary) cross-compiled with mingw-w64,
under Debian's wine64, against the same host and FMUs' linux64 builds: every wired signal after 3 s of 1 ms
steps (the default parameters are the paper scenario's: the SSP parameter sets are written from them) the
same to rounding."""
import shutil
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from hypersonic_cosim.master import simulate_ssp
from native_loop import FMI_HEADERS, HOSTS, NATIVES, wiring

STEP, STEPS = 1e-3, 3000
WARNINGS = ["-O2", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]
#: per wired signal, in units of its largest magnitude over the run (issue 21's measure): the two builds compile
#: the same C with gcc and mingw-w64's gcc, against glibc's and msvcrt's libm
AGREEMENT = 1e-12
#: the components of ssp/HypersonicLoop the native FMUs are
COMPONENT = {"HypersonicPlantNative": "plant", "ReferenceGeneratorNative": "reference",
             "AdaptiveSlidingControllerNative": "controller"}


def _compile(compiler, out, *extra):
    if shutil.which(compiler) is None:
        pytest.skip(f"{compiler} is not installed: run make setup")
    subprocess.run([compiler, *WARNINGS, f"-I{FMI_HEADERS}", str(HOSTS / "loop_host.c"), *extra, "-o", str(out)],
                   check=True)
    return out


def _values(done):
    assert done.returncode == 0, done.stderr[-3000:]
    lines = done.stdout.splitlines()
    assert lines[0] == f"time {STEPS * STEP!r}" or float(lines[0].split()[1]) == STEPS * STEP, lines[0]
    return {key: float(value) for key, value in (line.split() for line in lines[1:-1])}


def test_the_all_native_loop_on_the_win64_dlls_under_wine_gives_the_linux_results(built_fmus, tmp_path):
    wine = shutil.which("wine64") or shutil.which("wine64", path="/usr/lib/wine")
    if wine is None:
        pytest.skip("wine64 is not installed (apt-get install wine64): the DLLs' tables are tested elsewhere")
    binaries = {"linux64": {}, "win64": {}}
    for model in NATIVES:
        with zipfile.ZipFile(built_fmus[f"{model}.fmu"]) as archive:
            archive.extractall(tmp_path / model)
        md = read_model_description(str(built_fmus[f"{model}.fmu"]))
        references = {v.name: v.valueReference for v in md.modelVariables}
        for platform, suffix in (("linux64", ".so"), ("win64", ".dll")):
            binaries[platform][model] = (tmp_path / model / "binaries" / platform / f"{model}{suffix}", md.guid,
                                         references)
    wires = wiring(binaries["linux64"])

    def command(host, platform):
        models = binaries[platform]
        return [str(host), repr(STEP), str(STEPS), "0", "0", str(len(models)),
                *[str(a) for path, guid, _ in models.values() for a in (path, guid)], *wires]

    linux = _values(subprocess.run(command(_compile("gcc", tmp_path / "loop", "-D_POSIX_C_SOURCE=200809L", "-ldl"),
                                           "linux64"), capture_output=True, text=True, timeout=300))
    environment = {"WINEPREFIX": str(tmp_path / "wine"), "WINEDEBUG": "-all", "PATH": "/usr/bin:/bin",
                   "HOME": str(tmp_path)}
    windows = _values(subprocess.run([wine, *command(_compile("x86_64-w64-mingw32-gcc", tmp_path / "loop.exe",
                                                              "-static-libgcc"), "win64")],
                                     capture_output=True, text=True, timeout=600, env=environment))
    assert set(linux) == set(windows) and len(linux) == len({w.split("<")[1] for w in wires})
    # each signal's scale: its largest magnitude over the same 3 s of our master's all-native run
    run = simulate_ssp(built_fmus["HypersonicPlant.fmu"].with_name("HypersonicLoopAllNative.ssp"), stop_time=3.0,
                       algorithm="jacobi")  # loop_host sets every input, then steps every FMU
    names = {f"{k}:{vr}": f"{COMPONENT[model]}.{name}" for k, model in enumerate(NATIVES)
             for name, vr in binaries["linux64"][model][2].items()}
    # the same scenario: loop_host's start differs from the master's initialization (it wires the outputs into
    # the inputs only before each step, the master also at initialization), 1e-4 of V and h after 3 s
    assert all(run[names[key]][-1] == pytest.approx(linux[key], rel=1e-3, abs=1e-3) for key in linux)
    deviation = {names[k]: abs(windows[k] - linux[k]) / np.max(np.abs(run[names[k]])) for k in linux}
    print(f"largest difference of a wired signal / its largest magnitude: {max(deviation.values()):.2e}")
    assert max(deviation.values()) <= AGREEMENT, deviation
