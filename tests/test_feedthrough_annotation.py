"""An FMU that declares no dependencies (as pythonfmu writes it) in a loop: the refusal names the cycle and the
way out, and the system's annotation declaring its outputs independent of its inputs lets it run."""
import re

import pytest
from lxml import etree

from hypersonic_cosim.master import simulate_ssp
from hypersonic_cosim.master.errors import SystemDescriptionError
from hypersonic_cosim.master.schedule import ANNOTATION, ANNOTATION_NAMESPACE
from hypersonic_cosim.master.ssd import NS
from ssp_support import edit_ssd, rebuilt_fmu

PLANT_FMU = "resources/HypersonicPlant.fmu"


def _without_dependencies(entries):
    """The plant's model description as pythonfmu writes it: Outputs' Unknowns with no dependencies."""
    root = etree.fromstring(entries["modelDescription.xml"])
    for unknown in root.iterfind("ModelStructure/Outputs/Unknown"):
        unknown.attrib.pop("dependencies", None)
        unknown.attrib.pop("dependenciesKind", None)
    entries["modelDescription.xml"] = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    return entries


@pytest.fixture
def undeclared(system_folder):
    """The HypersonicLoop system with a plant FMU that declares no dependencies for its outputs."""
    plant = system_folder / PLANT_FMU
    plant.write_bytes(rebuilt_fmu(plant, _without_dependencies))
    return system_folder


def _annotate(component, content):
    """An ssd:Annotations of ``content`` (XML text, the hc prefix bound) on ``component``."""
    def change(root):
        node = root.find(f".//ssd:Component[@name='{component}']", NS)
        annotations = etree.SubElement(node, f"{{{NS['ssd']}}}Annotations")
        annotations.append(etree.fromstring(f'<ssc:Annotation xmlns:ssc="{NS["ssc"]}" xmlns:hc="{ANNOTATION_NAMESPACE}"'
                                            f' type="{ANNOTATION}">{content}</ssc:Annotation>'))
    return change


INDEPENDENT = '<hc:Dependencies outputsDependOnInputs="false"/>'


def _run(folder, **options):
    return simulate_ssp(folder, stop_time=0.02, **options)


def _connected(folder):
    """Every component.connector a connection of the system's SSD starts or ends at."""
    root = etree.parse(str(folder / "SystemStructure.ssd")).getroot()
    return {f"{c.get(side + 'Element')}.{c.get(side + 'Connector')}" for c in root.iterfind(".//ssd:Connection", NS)
            for side in ("start", "end")}


def test_the_refusal_names_the_cycle_and_the_way_out(undeclared):
    with pytest.raises(SystemDescriptionError) as error:
        _run(undeclared)
    message = str(error.value)
    cycle = re.search(r"feedthrough: (\S+(?: [-=]> \S+)*) \(", message).group(1)
    names = re.split(r" [-=]> ", cycle)
    steps = re.findall(r"[-=]>", cycle)
    assert names[0] == names[-1] and len(names) >= 5  # closed: plant -> controller -> plant at least
    assert steps == ["->", "=>"] * (len(steps) // 2)  # a connection, then an FMU's feedthrough, around
    assert set(names) <= _connected(undeclared)  # no unconnected output (plant.V, plant.h ...) in it
    assert "'plant' declares no dependencies for its outputs, which FMI 2.0 reads as depending on every input " \
           "(pythonfmu writes none)" in message
    assert f'<ssc:Annotation type="{ANNOTATION}"><hc:Dependencies xmlns:hc="{ANNOTATION_NAMESPACE}" ' \
           f'outputsDependOnInputs="false"/>' in message
    assert "--algorithm jacobi" in message


def test_the_annotated_loop_runs_as_with_declared_dependencies(system_folder):
    declared = _run(system_folder)
    plant = system_folder / PLANT_FMU
    plant.write_bytes(rebuilt_fmu(plant, _without_dependencies))
    edit_ssd(system_folder, _annotate("plant", INDEPENDENT))
    annotated = _run(system_folder)
    assert annotated.dtype.names == declared.dtype.names
    assert annotated.tobytes() == declared.tobytes()  # the same plan: bit for bit


def test_an_annotation_the_fmu_contradicts_is_refused(system_folder):
    edit_ssd(system_folder, _annotate("controller", INDEPENDENT))
    with pytest.raises(SystemDescriptionError, match=r"component 'controller': the system's annotation declares "
                                                     r"its outputs independent of its inputs within a step, but its "
                                                     r"model description declares that output \w+ depends on"):
        _run(system_folder)


@pytest.mark.parametrize("content, reason", [
    ('<hc:Dependencies outputsDependOnInputs="no"/>',
     r"hc:Dependencies takes one attribute, outputsDependOnInputs=\"true\" or \"false\" "
     r"\(found: outputsDependOnInputs='no'\)"),
    ('<hc:Dependencies outputsDependOnInputs="false" scope="step"/>',
     r"hc:Dependencies takes one attribute.*scope='step'"),
    ("<hc:Feedthrough/>", r"element 'Feedthrough' .* is not one of this master's"),
])
def test_a_malformed_annotation_is_refused_naming_its_line(system_folder, content, reason):
    edit_ssd(system_folder, _annotate("plant", content))
    with pytest.raises(SystemDescriptionError, match=r"SystemStructure\.ssd:\d+: Component 'plant': annotation "
                                                     + re.escape(ANNOTATION) + ": " + reason):
        _run(system_folder)


def test_another_tools_annotation_is_skipped(undeclared):
    def change(root):
        node = root.find(".//ssd:Component[@name='plant']", NS)
        annotations = etree.SubElement(node, f"{{{NS['ssd']}}}Annotations")
        annotations.append(etree.fromstring(f'<ssc:Annotation xmlns:ssc="{NS["ssc"]}" type="com.example.tool">'
                                            f'<Whatever/></ssc:Annotation>'))
    edit_ssd(undeclared, change)
    with pytest.raises(SystemDescriptionError, match="algebraic loop"):  # it changes nothing for this master
        _run(undeclared)


def _without_the_unit_of_h_measured(entries):
    """The plant's h_measured as a pythonfmu FMU declares it: no unit."""
    root = etree.fromstring(entries["modelDescription.xml"])
    root.find("ModelVariables/ScalarVariable[@name='h_measured']/Real").attrib.pop("unit")
    entries["modelDescription.xml"] = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    return entries


def test_a_unit_less_output_connected_to_a_unit_is_refused_saying_how_to_declare_it(system_folder):
    plant = system_folder / PLANT_FMU
    plant.write_bytes(rebuilt_fmu(plant, _without_the_unit_of_h_measured))

    def no_connector_unit(root):
        connector = root.find(".//ssd:Component[@name='plant']/ssd:Connectors/ssd:Connector[@name='h_measured']",
                              NS)
        connector[0].attrib.pop("unit")
    edit_ssd(system_folder, no_connector_unit)
    with pytest.raises(SystemDescriptionError, match=r"Connection plant\.h_measured -> controller\.h: unit mismatch: "
                                                     r"no unit to ft, .*: plant\.h_measured has no unit \(neither its "
                                                     r"connector nor its FMU's variable declares one; pythonfmu FMUs "
                                                     r"declare none\): declare it on the connector"):
        _run(system_folder)
