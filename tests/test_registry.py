"""The registry of FMU packages: complete, what the build and the packaging derive from, enough for a new plant."""
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from hypersonic_cosim.builder.systems import build_package
from hypersonic_cosim.registry import PACKAGES, PRODUCT, FmuPackage, PythonFmu, package

ROOT = Path(__file__).resolve().parents[1]
TOY = Path(__file__).resolve().parent / "toy_plant"


def test_every_fmu_package_of_the_project_is_registered():
    folders = {p.name for p in ROOT.glob("fmu_*") if p.is_dir()}
    assert folders == {record.name for record in PACKAGES}
    for record in PACKAGES:
        assert record.folder() == ROOT / record.name
        assert record.import_name == f"{PRODUCT}.{record.name}"


def test_an_unregistered_package_is_refused_naming_the_registered():
    with pytest.raises(LookupError, match=r"'fmu_arm' is not an FMU package .*registered: fmu_plant, fmu_controller"):
        package("fmu_arm")


def test_a_toy_plant_package_builds_from_its_registry_record_alone(tmp_path, monkeypatch):
    """docs/adding-a-plant.md's recipe: a package folder and one record; nothing else of the build is edited."""
    monkeypatch.syspath_prepend(str(TOY))
    toy = FmuPackage("fmu_toy", "a first-order lag", step_loop=("adapter", "fmi.slave", "model"),
                     fmus=(PythonFmu("ToyLag", "variables:VARIABLES", "model:LagParameters"),), root=TOY)
    built = build_package(toy, tmp_path, log=None)
    assert list(built) == ["ToyLag.fmu"]
    with zipfile.ZipFile(built["ToyLag.fmu"]) as archive:
        names = set(archive.namelist())
    assert {"resources/fmu_toy/model.py", "resources/fmu_toy/fmi/slave.py", "resources/fmu_toy/fmi/table.py"} <= names
    assert any(n.startswith("resources/fmu_toy/model.cpython") for n in names)  # its step loop compiled
    result = simulate_fmu(str(built["ToyLag.fmu"]), start_values={"tau": 0.25}, input=np.array(
        [(0.0, 1.0), (2.0, 1.0)], dtype=[("time", np.float64), ("u", np.float64)]), stop_time=1.0, step_size=0.01)
    assert result["y"][-1] == pytest.approx(1.0 - np.exp(-1.0 / 0.25), rel=1e-12)  # the exact lag at t = 1 s


def test_the_wheel_installs_one_top_level_name(tmp_path):
    """pip install . puts hypersonic_cosim alone into site-packages: the FMU packages are its subpackages."""
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                           "-w", str(tmp_path), str(ROOT)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    (wheel,) = tmp_path.glob("*.whl")
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
    top = {name.split("/")[0] for name in names}
    assert {t for t in top if not t.endswith(".dist-info")} == {PRODUCT}
    for record in PACKAGES:
        assert f"{PRODUCT}/{record.name}/__init__.py" in names, record.name
        for pattern in record.package_data:
            assert any(Path(n).match(f"{PRODUCT}/{record.name}/{pattern}") for n in names), pattern
    assert f"{PRODUCT}/interop/hosts.py" in names and f"{PRODUCT}/cli.py" in names
    assert not any("/fmi/" in n for n in names)  # the runtime once, not a copy per FMU package
