"""The pythonfmu FMUs say what they need: in the model description, and in a host's log when it lacks it."""
import io
import json
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from hypersonic_cosim.builder.package import PYTHON_REQUIRED, SCRIPT, requirement

ROOT = Path(__file__).resolve().parents[1]
PYTHONFMU = ("HypersonicPlant.fmu", "ReferenceGenerator.fmu", "CoupledMasses.fmu", "AdaptiveSlidingController.fmu",
             "MassesController.fmu")


def test_the_required_python_is_the_projects():
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["requires-python"]
    assert declared == ">=" + ".".join(map(str, PYTHON_REQUIRED))


@pytest.mark.parametrize("name", PYTHONFMU)
def test_the_model_description_states_the_requirement(built_fmus, name):
    with zipfile.ZipFile(built_fmus[name]) as archive:
        root = etree.fromstring(archive.read("modelDescription.xml"))
    assert root.get("description").endswith(requirement(Path(name).stem) + ".")
    (requires,) = root.findall("VendorAnnotations/Tool[@name='hypersonic-cosim']/Requires")
    assert requires.get("python") == "3.11+" and requires.get("packages") == "numpy"
    assert "host-env" in requires.get("nonPythonHost") and "libpython" in requires.get("nonPythonHost")


def test_an_older_python_is_refused_at_instantiation_with_the_reason_on_standard_error(monkeypatch):
    """The script's first lines, run as pythonfmu runs them at fmi2Instantiate, under a CPython 3.10."""
    script = SCRIPT.format(name="X", package="fmu_x", body="", required=PYTHON_REQUIRED, requirement=requirement("X"))
    monkeypatch.setattr(sys, "version_info", (3, 10, 12, "final", 0))
    monkeypatch.setattr(sys, "version", "3.10.12 (main) [GCC 11.4.0]")
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    with pytest.raises(RuntimeError, match=r"CPython 3\.11 or newer and numpy .*; this host runs CPython 3\.10\.12"):
        exec(compile(script, "X_fmu.py", "exec"), {})
    assert sys.stderr.getvalue().startswith("X.fmu is a pythonfmu FMU") and "3.10.12" in sys.stderr.getvalue()


INSTANTIATED = """
import json, sys
from fmpy import extract, instantiate_fmu, read_model_description
fmu = instantiate_fmu(extract(sys.argv[1]), read_model_description(sys.argv[1]))
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
print(json.dumps(sorted(m for m in sys.modules if m in ("tomllib", "tomli"))))
fmu.terminate()
fmu.freeInstance()
"""


def test_an_exported_controller_instantiates_without_a_toml_reader(built_fmus):
    with zipfile.ZipFile(built_fmus["AdaptiveSlidingController.fmu"]) as archive:
        assert b"tomllib" not in archive.read("resources/AdaptiveSlidingController_fmu.py")
    done = subprocess.run([sys.executable, "-c", INSTANTIATED, str(built_fmus["AdaptiveSlidingController.fmu"])],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout.strip().splitlines()[-1]) == []
