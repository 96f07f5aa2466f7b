"""How pythonfmu 0.7.0 FMUs fail, pinned so that docs/interoperability.md stays true.

pythonfmu's fmi2Instantiate strips "file://" from the resource URI and decodes only "%20": any other
form or escape points it at a folder that does not exist, and the host process crashes
(segmentation fault) instead of getting NULL. Each case runs in its own subprocess.
"""
import os
import subprocess
import sys
from pathlib import Path

import pytest

CHILD = r"""
import ctypes, pathlib, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CoSimulation
fmu, folder, form = sys.argv[1:4]
md = read_model_description(fmu)
unzipped = extract(fmu, unzipdir=folder)
slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="plant")
resources = pathlib.Path(unzipped, "resources")
uri = {"rfc": resources.as_uri(), "single-slash": "file:" + str(resources),
       "localhost": "file://localhost" + str(resources)}[form]
component = slave.fmi2Instantiate(b"plant", fmi2CoSimulation, md.guid.encode(), uri.encode("utf-8"),
                                  ctypes.byref(defaultCallbacks), 0, 0)
print("instantiated" if component else "NULL", uri)
"""


def _instantiate(fmu, folder, form):
    return subprocess.run([sys.executable, "-c", CHILD, str(fmu), str(folder), form], capture_output=True,
                          text=True, timeout=120)


def test_path_with_spaces_works(plant_fmu, tmp_path):
    done = _instantiate(plant_fmu, tmp_path / "with space", "rfc")
    assert done.returncode == 0 and done.stdout.startswith("instantiated file://"), done.stderr
    assert "%20" in done.stdout


@pytest.mark.parametrize("folder, form", [("ünïcode", "rfc"), ("fifty%", "rfc"), ("plain", "single-slash"),
                                          ("plain", "localhost")])
def test_other_escapes_and_uri_forms_crash_the_host(plant_fmu, tmp_path, folder, form):
    done = _instantiate(plant_fmu, tmp_path / folder, form)
    assert done.returncode == -11  # SIGSEGV: pythonfmu 0.7.0 does not return NULL here


def test_our_master_refuses_such_a_folder_instead_of_crashing(tmp_path, built_fmus):
    system = next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")
    unsafe = tmp_path / "tëmp"
    unsafe.mkdir()
    command = Path(sys.executable).with_name("hypersonic-cosim")
    done = subprocess.run([str(command), "run", str(system), "--stop-time", "0.01", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=120, env={**os.environ, "TMPDIR": str(unsafe)})
    assert done.returncode == 2  # refused before any FMU is loaded: the folder is known from the start
    assert "a pythonfmu FMU cannot run from" in done.stderr and "only plain ASCII paths" in done.stderr
    assert "set TMPDIR to such a folder" in done.stderr and done.stderr.count("\n") == 1
