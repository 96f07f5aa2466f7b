"""The committed SSP files: schema-valid, consistent with the FMUs and with the scenario's numbers."""
import dataclasses
import math
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from hypersonic_cosim.builder import parameter_sets
from hypersonic_cosim.closed_loop.scenario import Scenario
from hypersonic_cosim.fmu_plant.atmosphere import speed_of_sound
from hypersonic_cosim.fmu_reference.commands import ReferenceParameters
from hypersonic_cosim.master.ssd import NS, SCHEMAS, read_system

SYSTEM = Path(__file__).resolve().parents[1] / "ssp" / "HypersonicLoop"
FILES = [("SystemStructure.ssd", "SystemStructureDescription.xsd")] + [
    (f"resources/{name}.ssv", "SystemStructureParameterValues.xsd") for name in ("plant", "controller", "reference")]


@pytest.mark.parametrize("name, schema", FILES)
def test_committed_files_validate_against_fmpy_schemas(name, schema):
    checker = etree.XMLSchema(file=str(SCHEMAS / schema))
    assert checker.validate(etree.parse(str(SYSTEM / name))), checker.error_log


def test_packed_archive_validates_and_holds_everything(built_fmus):
    archive = next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp")
    with zipfile.ZipFile(archive) as z:
        names = set(z.namelist())
        for name, schema in FILES:
            assert etree.XMLSchema(file=str(SCHEMAS / schema)).validate(etree.fromstring(z.read(name)))
    assert {"SystemStructure.ssd", "resources/HypersonicPlant.fmu", "resources/AdaptiveSlidingController.fmu",
            "resources/ReferenceGenerator.fmu"} <= names


def test_one_parameter_set_name_across_files():
    names = {etree.parse(str(SYSTEM / f)).getroot().get("name") for f, _ in FILES[1:]}
    assert names == {"PaperScenario"}


def test_default_experiment_and_step_annotation():
    root = etree.parse(str(SYSTEM / "SystemStructure.ssd")).getroot()
    experiment = root.find("ssd:DefaultExperiment", NS)
    assert (float(experiment.get("startTime")), float(experiment.get("stopTime"))) == (0.0, 60.0)
    algorithm = experiment.find("ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert float(algorithm.get("baseStepSize")) == 1e-3


def _values(name):
    root = etree.parse(str(SYSTEM / "resources" / f"{name}.ssv")).getroot()
    result = {}
    for p in root.iterfind("ssv:Parameters/ssv:Parameter", NS):
        typed = p[0]
        result[p.get("name")] = (float if etree.QName(typed).localname == "Real" else int)(typed.get("value"))
    return result


@pytest.mark.parametrize("name", ["plant.ssv", "controller.ssv", "reference.ssv"])
def test_parameter_sets_are_generated_from_the_variable_tables(name):
    """One truth: the committed .ssv files are what hypersonic_cosim.builder.parameter_sets writes from the tables."""
    assert (SYSTEM / "resources" / name).read_bytes() == parameter_sets.hypersonic_loop()[name], \
        "run: python -m hypersonic_cosim.builder.parameter_sets"


def test_parameter_sets_hold_the_scenario():
    """The scenario's records, the generated sets and the SSD's experiment say the same numbers."""
    scenario = Scenario()
    assert _values("plant") == {"trim_mach": 15.0, "trim_altitude": 110_000.0, "coefficient_set": 0}
    assert (scenario.plant.trim_mach, scenario.plant.trim_altitude) == (15.0, 110_000.0)
    reference = _values("reference")
    assert reference == {f.name: getattr(scenario.reference, f.name) for f in dataclasses.fields(ReferenceParameters)}
    # V_0 is the plant's trim speed to the printed digits: Mach 15 times a(110,000 ft)
    assert reference["V_0"] == pytest.approx(15.0 * speed_of_sound(110_000.0), abs=1e-9)
    assert math.isclose(reference["altitude_frequency"], 0.1 * math.pi)
    controller = _values("controller")
    assert (controller["lambda_V"], controller["lambda_h"]) == scenario.controller.bandwidths
    assert tuple(controller[f"net_scale[{k}]"] for k in range(1, 8)) == scenario.controller.network_scale
    root = etree.parse(str(SYSTEM / "SystemStructure.ssd")).getroot()
    experiment = root.find("ssd:DefaultExperiment", NS)
    assert float(experiment.get("stopTime")) == scenario.duration


def test_system_reads_and_every_connector_carries_a_unit(built_fmus):
    system = read_system(next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp"))
    assert list(system.components) == ["reference", "controller", "plant"]
    assert len(system.connections) == 24  # 9 references + 12 measurements and the elevator's deflection in, 2 out
    assert all(c.unit for comp in system.components.values() for c in comp.connectors.values())
    assert all((c.factor, c.offset) == (1.0, 0.0) for c in system.connections)  # units agree end to end
    assert (system.start_time, system.stop_time, system.step_size) == (0.0, 60.0, 1e-3)
