"""The committed SSP files: schema-valid, consistent with the FMUs and with the scenario's numbers."""
import math
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from closed_loop.scenario import Scenario
from cosim.ssd import NS, SCHEMAS, read_system
from fmu_controller.parameters import ControllerParameters
from fmu_plant.atmosphere import speed_of_sound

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


def test_parameter_sets_are_the_scenario():
    """One truth: the .ssv files hold closed_loop.scenario's numbers (and the controller's defaults)."""
    scenario = Scenario()
    assert _values("plant") == {"trim_mach": scenario.trim_mach, "trim_altitude": scenario.trim_altitude,
                                "coefficient_set": 0}
    assert _values("reference") == {
        "V_0": scenario.trim_mach * speed_of_sound(scenario.trim_altitude), "velocity_step": scenario.velocity_step,
        "velocity_step_time": scenario.velocity_step_time, "prefilter_bandwidth": scenario.prefilter_bandwidth,
        "prefilter_order": scenario.prefilter_order, "h_0": scenario.trim_altitude,
        "altitude_amplitude": scenario.altitude_amplitude, "altitude_frequency": scenario.altitude_frequency}
    controller, defaults = _values("controller"), ControllerParameters()
    assert scenario.controller == defaults
    assert (controller["lambda_V"], controller["lambda_h"]) == defaults.bandwidths
    assert (controller["k_f_V"], controller["k_f_h"]) == defaults.k_f
    assert tuple(controller[f"f_nodes[{k}]"] for k in range(1, 8)) == defaults.f_nodes
    assert tuple(controller[f"net_scale[{k}]"] for k in range(1, 8)) == defaults.network_scale
    for name in ("k_pd", "sigma_v", "sigma_f", "sigma_mu", "delta_mu", "Delta", "b", "eps_mu", "Phi", "k_mu",
                 "mu_initial", "f_width", "mu_width"):
        assert controller[name] == getattr(defaults, name), name
    assert math.isclose(scenario.altitude_frequency, 0.1 * math.pi)


def test_system_reads_and_every_connector_carries_a_unit(built_fmus):
    system = read_system(next(iter(built_fmus.values())).with_name("HypersonicLoop.ssp"))
    assert list(system.components) == ["reference", "controller", "plant"]
    assert len(system.connections) == 23  # 9 references + 12 measurements into the controller, 2 commands out
    assert all(c.unit for comp in system.components.values() for c in comp.connectors.values())
    assert all((c.factor, c.offset) == (1.0, 0.0) for c in system.connections)  # units agree end to end
    assert (system.start_time, system.stop_time, system.step_size) == (0.0, 60.0, 1e-3)
