"""``hypersonic-cosim info``: the components and every component.variable of a system, or an FMU's variables,
checked against the modelDescription.xml read here with the standard library."""
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build"
COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))


def _info(target):
    return subprocess.run([COMMAND, "info", str(target)], capture_output=True, text=True, timeout=60)


def _variables(fmu_bytes):
    """{name: (causality, variability, unit, start)} of an FMU's modelDescription.xml."""
    import io
    with zipfile.ZipFile(io.BytesIO(fmu_bytes)) as fmu:
        root = ElementTree.fromstring(fmu.read("modelDescription.xml"))
    found = {}
    for variable in root.iter("ScalarVariable"):
        typed = next(iter(variable))
        found[variable.get("name")] = (variable.get("causality", "local"), variable.get("variability", "continuous"),
                                       typed.get("unit", ""), typed.get("start"))
    return root.get("modelName"), found


def _rows(text):
    """{first column: the row's columns} of the variables table (after its header; empty cells collapse)."""
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("variable "))
    return {line.split()[0]: line.split() for line in lines[start + 1:] if line.strip()}


def test_a_systems_info_lists_every_component_and_variable():
    system = BUILD / "CoupledMasses.ssp"
    done = _info(system)
    assert done.returncode == 0, done.stderr
    rows = _rows(done.stdout)
    with zipfile.ZipFile(system) as archive:
        sources = {"reference1": "ReferenceGenerator.fmu", "reference2": "ReferenceGenerator.fmu",
                   "controller": "MassesController.fmu", "plant": "CoupledMasses.fmu"}
        expected = 0
        for component, fmu in sources.items():
            model, variables = _variables(archive.read(f"resources/{fmu}"))
            assert any(line.split()[:3] == [component, fmu, model] and "co-simulation" in line
                       for line in done.stdout.splitlines()), component
            for name, (causality, variability, unit, start) in variables.items():
                row = rows[f"{component}.{name}"]
                assert row[1:3] == [causality, variability], name
                if unit:
                    assert row[3] == unit, name
                if start is not None and unit:
                    assert float(row[4]) == float(start), name
                expected += 1
        # the bound column: the value of reference1's parameter set (resources/reference1.ssv)
        parameters = ElementTree.fromstring(archive.read("resources/reference1.ssv"))
        ns = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
        for parameter in parameters.iter(f"{ns}Parameter"):
            value = parameter.find(f"{ns}Real")
            row = rows[f"reference1.{parameter.get('name')}"]
            assert float(row[5]) == float(value.get("value")), row
    assert len(rows) == expected  # nothing else listed
    assert "plant.m1" in rows and rows["plant.m1"][3] == "kg" and "Mass matrix" in done.stdout


def test_an_fmus_info_lists_its_variables_by_bare_name():
    fmu = BUILD / "CoupledMasses.fmu"
    done = _info(fmu)
    assert done.returncode == 0, done.stderr
    model, variables = _variables(fmu.read_bytes())
    rows = _rows(done.stdout)
    assert set(rows) == set(variables) and model in done.stdout.splitlines()[1]
    assert rows["u1"][1:4] == ["input", "continuous", "N"]


@pytest.mark.parametrize("make, message", [
    (lambda d: (d / "SystemStructure.ssd").write_text("<nope"), "SystemStructure.ssd"),
    (lambda d: (d / "x.ssp").write_text("not a zip"), "not a zip archive"),
    (lambda d: (d / "x.fmu").write_text("not a zip"), "not a readable FMU"),
    (lambda d: None, "no such file"),
])
def test_a_malformed_system_or_fmu_is_refused_in_one_line(tmp_path, make, message):
    make(tmp_path)
    target = next(iter(tmp_path.iterdir()), tmp_path / "missing.fmu")
    target = tmp_path if target.name == "SystemStructure.ssd" else target
    done = _info(target)
    assert done.returncode == 2 and done.stdout == ""
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("hypersonic-cosim: refused: ") and message in lines[0], lines


def test_a_reader_that_closes_the_pipe_early_is_no_fault(built_fmus):
    """``info X | head -1``: the reader leaves before the listing is written; no traceback, no 'internal error',
    exit 141 (128 + SIGPIPE, as a command the signal ends). The pipe is closed before the command writes."""
    system = built_fmus["HypersonicPlant.fmu"].with_name("HypersonicLoop.ssp")
    child = subprocess.Popen([sys.executable, "-m", "hypersonic_cosim.cli", "info", str(system)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    child.stdout.close()
    stderr = child.stderr.read()
    assert child.wait(timeout=300) == 141 and stderr == "", stderr
