"""What the master applies from an SSD: inline and prefixed bindings, transformations, unit conversion."""

import pytest
from lxml import etree

from hypersonic_cosim.master import simulate_ssp
from hypersonic_cosim.master.errors import SystemDescriptionError
from hypersonic_cosim.master.ssd import NS, read_system
from ssp_support import connection_to, connector, edit_ssd

SSD, SSC, SSV = (f"{{{NS[k]}}}" for k in ("ssd", "ssc", "ssv"))








def _add_unit(root, name, **base):
    unit = etree.SubElement(root.find("ssd:Units", NS), f"{SSC}Unit", name=name)
    etree.SubElement(unit, f"{SSC}BaseUnit", {k: str(v) for k, v in base.items()})


def test_the_ssd_folder_runs_like_the_archive(system_folder, tmp_path):
    data = simulate_ssp(system_folder, stop_time=0.05)
    assert len(data["time"]) == 51 and data["plant.h"][0] == 110_000.0


def test_linear_transformation_is_applied(system_folder, tmp_path):
    """h_d reaches the controller as h_d + 10 ft: its altitude error at t = 0 is -10 ft."""
    def shift(root):
        transformation = etree.SubElement(connection_to(root, "controller", "h_d"), f"{SSC}LinearTransformation")
        transformation.set("factor", "1.0")
        transformation.set("offset", "10.0")
    edit_ssd(system_folder, shift)
    data = simulate_ssp(system_folder, stop_time=0.01)
    assert data["controller.e_h"][0] == -10.0
    assert data["reference.h_d"][0] == 110_000.0


def test_inline_parameter_values_with_prefix(system_folder, tmp_path):
    """An inline ParameterSet in a binding with prefix="d": SSP prepends it, so "h0" sets the plant's dh0."""
    def bind(root):
        bindings = root.find(".//ssd:Component[@name='plant']/ssd:ParameterBindings", NS)
        binding = etree.SubElement(bindings, f"{SSD}ParameterBinding", prefix="d")
        values = etree.SubElement(binding, f"{SSD}ParameterValues")
        parameter_set = etree.SubElement(values, f"{SSV}ParameterSet", version="1.0", name="PaperScenario")
        parameter = etree.SubElement(etree.SubElement(parameter_set, f"{SSV}Parameters"), f"{SSV}Parameter",
                                     name="h0")
        etree.SubElement(parameter, f"{SSV}Real", value="25.0", unit="ft")
    edit_ssd(system_folder, bind)
    data = simulate_ssp(system_folder, stop_time=0.01)
    assert data["plant.h"][0] == 110_025.0


def test_parameter_value_in_other_units_is_converted(system_folder, tmp_path):
    ssv = system_folder / "resources" / "plant.ssv"
    text = ssv.read_text().replace('<ssv:Real value="110000.0" unit="ft"/>', '<ssv:Real value="33528.0" unit="m"/>')
    text = text.replace("</ssv:Units>", '<ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit></ssv:Units>')
    ssv.write_text(text)
    data = simulate_ssp(system_folder, stop_time=0.01)
    assert data["plant.h"][0] == pytest.approx(110_000.0, rel=1e-15)  # 33,528 m / 0.3048 m/ft


def test_parameter_conversion_keeps_the_units_offset(system_folder):
    """A unit with an offset (SSP: value_SI = factor value + offset): dh0 = 2 in a unit of metres counted
    from 1 m is 3 m, i.e. 3 / 0.3048 ft above the trim."""
    def bind(root):
        bindings = root.find(".//ssd:Component[@name='plant']/ssd:ParameterBindings", NS)
        values = etree.SubElement(etree.SubElement(bindings, f"{SSD}ParameterBinding"), f"{SSD}ParameterValues")
        parameter_set = etree.SubElement(values, f"{SSV}ParameterSet", version="1.0", name="PaperScenario")
        parameter = etree.SubElement(etree.SubElement(parameter_set, f"{SSV}Parameters"), f"{SSV}Parameter",
                                     name="dh0")
        etree.SubElement(parameter, f"{SSV}Real", value="2.0", unit="m_from_1")
        _add_unit(root, "m_from_1", m=1, offset=1.0)
    edit_ssd(system_folder, bind)
    data = simulate_ssp(system_folder, stop_time=0.01)
    assert data["plant.h"][0] == pytest.approx(110_000.0 + 3.0 / 0.3048, rel=1e-15)


def test_unit_conversion_between_connectors_of_one_dimension(system_folder):
    """ft to m is a known conversion (SSP: tools convert), so the connection reads, with factor 0.3048."""
    def metres(root):
        _add_unit(root, "m", m=1)
        connector(root, "controller", "h")[0].set("unit", "m")
    edit_ssd(system_folder, metres)
    connection = next(c for c in read_system(system_folder).connections if c.end == ("controller", "h"))
    assert (connection.factor, connection.offset) == (0.3048, 0.0)
    # but the controller FMU declares h in ft: the run is refused before any FMU is loaded
    with pytest.raises(SystemDescriptionError, match=r"Connector controller.h: unit 'm', the FMU's variable has "
                                                     r"'ft'"):
        simulate_ssp(system_folder, stop_time=0.01)


def test_transformation_applies_after_the_unit_conversion(system_folder):
    """SSP 1.0: ft -> m first (0.3048), then the LinearTransformation (x 2 + 1): factor 0.6096, offset 1."""
    def metres_and_transformation(root):
        _add_unit(root, "m", m=1)
        connector(root, "controller", "h")[0].set("unit", "m")
        etree.SubElement(connection_to(root, "controller", "h"), f"{SSC}LinearTransformation", factor="2.0",
                         offset="1.0")
    edit_ssd(system_folder, metres_and_transformation)
    connection = next(c for c in read_system(system_folder).connections if c.end == ("controller", "h"))
    assert (connection.factor, connection.offset) == (2.0 * 0.3048, 1.0)


def test_connector_without_unit_takes_the_fmus(system_folder, tmp_path):
    """SSP 1.0: a connector with no unit has its FMU variable's unit; here ft on both sides."""
    def drop_units(root):
        for component, name in (("plant", "h_measured"), ("controller", "h")):
            del connector(root, component, name)[0].attrib["unit"]
    edit_ssd(system_folder, drop_units)
    assert next(c for c in read_system(system_folder).connections if c.end == ("controller", "h")).factor is None
    data = simulate_ssp(system_folder, stop_time=0.01)
    assert data["controller.e_h"][0] == 0.0


def test_suppressed_unit_conversion_is_refused(system_folder):
    def suppressed(root):
        _add_unit(root, "m", m=1)
        connector(root, "controller", "h")[0].set("unit", "m")
        connection_to(root, "controller", "h").set("suppressUnitConversion", "true")
    edit_ssd(system_folder, suppressed)
    with pytest.raises(SystemDescriptionError, match=r"plant.h_measured -> controller.h: unit mismatch: ft to m"):
        read_system(system_folder)
