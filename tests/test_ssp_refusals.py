"""A malformed system is refused before any FMU is loaded, with a message naming the element at fault."""
import zipfile

import pytest
from lxml import etree

from hypersonic_cosim.master import simulate_ssp
from hypersonic_cosim.master.errors import SystemDescriptionError
from hypersonic_cosim.master.ssd import NS, read_system
from ssp_support import connection_to, connector, edit_ssd


def _refused(system_folder, pattern, stop_time=0.01):
    with pytest.raises(SystemDescriptionError, match=pattern) as error:
        simulate_ssp(system_folder, stop_time=stop_time, output_file=system_folder.parent / "results.csv")
    assert not (system_folder.parent / "results.csv").exists()
    return str(error.value)


def test_the_unchanged_system_reads(system_folder):
    assert len(read_system(system_folder).connections) == 24


def test_unknown_component(system_folder, no_fmu_loaded):
    edit_ssd(system_folder, lambda r: connection_to(r, "plant", "delta_e").set("startElement", "autopilot"))
    message = _refused(system_folder, r"unknown component 'autopilot'")
    assert "SystemStructure.ssd:" in message and "Connection autopilot.delta_e -> plant.delta_e" in message


def test_unknown_connector(system_folder, no_fmu_loaded):
    edit_ssd(system_folder, lambda r: connection_to(r, "plant", "delta_e").set("endConnector", "elevator"))
    _refused(system_folder, r"Connection controller.delta_e -> plant.elevator: unknown connector 'elevator' of "
                     r"component 'plant'")


def test_dangling_connection(system_folder, no_fmu_loaded):
    edit_ssd(system_folder, lambda r: connection_to(r, "plant", "beta_c").attrib.pop("startElement"))
    _refused(system_folder, r"Connection beta_c -> plant.beta_c: dangling")


def test_duplicate_connection(system_folder, no_fmu_loaded):
    def duplicate(root):
        connection = connection_to(root, "plant", "beta_c")
        connection.addnext(etree.fromstring(etree.tostring(connection)))
    edit_ssd(system_folder, duplicate)
    _refused(system_folder, r"Connection controller.beta_c -> plant.beta_c: duplicate connection \(also at line \d+\)")


def test_input_driven_twice(system_folder, no_fmu_loaded):
    def second_driver(root):
        connection = connection_to(root, "plant", "beta_c")
        twin = etree.fromstring(etree.tostring(connection))
        twin.set("startConnector", "delta_e")
        connection.addnext(twin)
    edit_ssd(system_folder, second_driver)
    _refused(system_folder, r"Connection controller.delta_e -> plant.beta_c: input plant.beta_c is driven twice")


def test_kind_mismatch(system_folder, no_fmu_loaded):
    def output_to_output(root):
        connection = connection_to(root, "plant", "beta_c")
        connection.set("endElement", "reference")
        connection.set("endConnector", "V_d")
    edit_ssd(system_folder, output_to_output)
    _refused(system_folder, r"Connection controller.beta_c -> reference.V_d: kind mismatch: connects output to output")


def test_type_mismatch(system_folder, no_fmu_loaded):
    def integer_connector(root):
        c = connector(root, "plant", "beta_c")
        c.remove(c[0])
        etree.SubElement(c, f"{{{NS['ssc']}}}Integer")
    edit_ssd(system_folder, integer_connector)
    _refused(system_folder, r"Connection controller.beta_c -> plant.beta_c: type mismatch: Real to Integer")


def test_unit_mismatch_without_conversion(system_folder, no_fmu_loaded):
    def ft_to_rad(root):
        connector(root, "controller", "h")[0].set("unit", "rad")
    edit_ssd(system_folder, ft_to_rad)
    _refused(system_folder, r"Connection plant.h_measured -> controller.h: unit mismatch: ft to rad, and no "
                            r"LinearTransformation or unit conversion covers it")


def test_missing_fmu_file(system_folder, no_fmu_loaded):
    (system_folder / "resources" / "HypersonicPlant.fmu").unlink()
    _refused(system_folder, r"Component 'plant': source 'resources/HypersonicPlant.fmu' does not exist")


@pytest.mark.parametrize("source", ["../HypersonicPlant.fmu", "/etc/passwd", "resources/../../x.fmu",
                                    "file:///tmp/x.fmu"])
def test_source_escaping_the_system_folder(system_folder, no_fmu_loaded, source):
    def escape(root):
        root.find(".//ssd:Component[@name='plant']", NS).set("source", source)
    edit_ssd(system_folder, escape)
    _refused(system_folder, rf"Component 'plant': source '{source}' escapes the system's folder or archive")


def test_zip_entry_escaping_the_archive(tmp_path, system_folder, no_fmu_loaded):
    archive = tmp_path / "evil.ssp"
    with zipfile.ZipFile(archive, "w") as z:
        z.write(system_folder / "SystemStructure.ssd", "SystemStructure.ssd")
        z.writestr("../../outside.txt", "payload")
    with pytest.raises(SystemDescriptionError, match=r"archive entry '../../outside.txt' escapes the archive"):
        read_system(archive)


def test_schema_violation_names_the_line(system_folder, no_fmu_loaded):
    edit_ssd(system_folder, lambda r: connection_to(r, "plant", "beta_c").attrib.pop("endConnector"))
    _refused(system_folder, r"SystemStructure.ssd:\d+: fails the SSP schema: .*endConnector")


def test_connector_the_fmu_does_not_have(system_folder, no_fmu_loaded):
    """Checked against the model description, still before any FMU is loaded."""
    def add_connector(root):
        connectors = root.find(".//ssd:Component[@name='plant']/ssd:Connectors", NS)
        connector = etree.SubElement(connectors, f"{{{NS['ssd']}}}Connector", name="Mach_number", kind="output")
        etree.SubElement(connector, f"{{{NS['ssc']}}}Real", unit="1")
    edit_ssd(system_folder, add_connector)
    _refused(system_folder, r"Connector plant.Mach_number: the FMU resources/HypersonicPlant.fmu has no variable "
                     r"'Mach_number'")


def test_unknown_parameter(system_folder, no_fmu_loaded):
    ssv = system_folder / "resources" / "plant.ssv"
    ssv.write_text(ssv.read_text().replace('name="trim_mach"', 'name="trim_mack"'))
    _refused(system_folder, r"plant.ssv:\d+: Parameter 'trim_mack': the FMU of 'plant' has no parameter or input "
                            r"'trim_mack'")


def test_connection_from_a_calculated_parameter(system_folder, no_fmu_loaded):
    def from_parameter(root):
        connectors = root.find(".//ssd:Component[@name='plant']/ssd:Connectors", NS)
        connector = etree.SubElement(connectors, f"{{{NS['ssd']}}}Connector", name="V_trim",
                                     kind="calculatedParameter")
        etree.SubElement(connector, f"{{{NS['ssc']}}}Real", unit="ft/s")
        connection_to(root, "controller", "V_d").set("startElement", "plant")
        connection_to(root, "controller", "V_d").set("startConnector", "V_trim")
    edit_ssd(system_folder, from_parameter)
    _refused(system_folder, r"Connection plant.V_trim -> controller.V_d: kind mismatch: connects calculatedParameter "
                            r"to input \(an output drives an input; parameter connections are not supported\)")


@pytest.mark.parametrize("override, reason", [
    ({"plant.coefficient_set": 1.5}, r"parameter override 'plant.coefficient_set': 1.5 is not a 32-bit Integer"),
    ({"plant.V": 1.0}, r"parameter override 'plant.V': the FMU of 'plant' has no parameter or input 'V'"),
    ({"autopilot.k": 1.0}, r"parameter override 'autopilot.k': no component 'autopilot'"),
])
def test_bad_overrides(system_folder, no_fmu_loaded, override, reason):
    with pytest.raises(SystemDescriptionError, match=reason):
        simulate_ssp(system_folder, stop_time=0.01, parameters=override)


def test_stop_time_not_on_the_step_grid(system_folder, no_fmu_loaded):
    _refused(system_folder, r"stop time - start time \(0.0015 - 0.0\) = 0.0015 s is not a whole number \(>= 1\) "
                            r"of 0.001 s steps", 0.0015)


def test_algebraic_loop(system_folder, no_fmu_loaded):
    """Feeding the controller's command back into its own input through direct feedthrough."""
    def loop(root):
        connection = connection_to(root, "controller", "beta")
        connection.set("startElement", "controller")
        connection.set("startConnector", "beta_c")
        connector(root, "controller", "beta")[0].set("unit", "1")
    edit_ssd(system_folder, loop)
    _refused(system_folder, r"algebraic loop through direct feedthrough: controller\.beta_c -> controller\.beta => "
                            r"controller\.beta_c \(.*: the FMUs declare these dependencies; break the loop in the "
                            r"system's connections$")
