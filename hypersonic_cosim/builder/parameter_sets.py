"""SSP parameter sets from the FMUs' variable tables (``python -m hypersonic_cosim.builder.parameter_sets``).

The committed ``ssp/HypersonicLoop/resources/*.ssv`` are generated here from
the start values and units of the variable tables (which come from the model
cores' parameter records and the controller's description), so the paper
scenario's numbers have one source; a test regenerates them and compares.
"""
import sys
from pathlib import Path

from lxml import etree

from .units import base_unit, lookup

SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"


def parameter_set(table, names, set_name):
    """The ssv:ParameterSet (bytes) of the table rows ``names`` at their start values."""
    rows = {v.name: v for v in table}
    root = etree.Element(f"{{{SSV}}}ParameterSet", nsmap={"ssv": SSV, "ssc": SSC}, version="1.0", name=set_name)
    parameters = etree.SubElement(root, f"{{{SSV}}}Parameters")
    units = set()
    for name in names:
        row = rows[name]
        node = etree.SubElement(etree.SubElement(parameters, f"{{{SSV}}}Parameter", name=name), f"{{{SSV}}}{row.type}")
        node.set("value", repr(float(row.start)) if row.type == "Real" else str(int(row.start)))
        if row.type == "Real":
            node.set("unit", row.unit)
            units.add(row.unit)
    definitions = etree.SubElement(root, f"{{{SSV}}}Units")
    for name in sorted(units):
        etree.SubElement(etree.SubElement(definitions, f"{{{SSC}}}Unit", name=name), f"{{{SSC}}}BaseUnit",
                         base_unit(lookup(name)))
    etree.indent(root)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def hypersonic_loop():
    """{file name: bytes} of the HypersonicLoop system's three parameter sets (named PaperScenario)."""
    from hypersonic_cosim.fmu_controller.description import winged_cone
    from hypersonic_cosim.fmu_controller.variables import controller_table
    from hypersonic_cosim.fmu_plant.variables import VARIABLES as PLANT
    from hypersonic_cosim.fmu_reference.variables import PARAMETERS as REFERENCE_PARAMETERS
    from hypersonic_cosim.fmu_reference.variables import VARIABLES as REFERENCE
    controller = controller_table(winged_cone()).table
    return {
        "plant.ssv": parameter_set(PLANT, ("trim_mach", "trim_altitude", "coefficient_set"), "PaperScenario"),
        "controller.ssv": parameter_set(controller, [v.name for v in controller if v.causality == "parameter"],
                                        "PaperScenario"),
        "reference.ssv": parameter_set(REFERENCE, [v.name for v in REFERENCE_PARAMETERS], "PaperScenario"),
    }


RESOURCES = Path(__file__).resolve().parents[2] / "ssp" / "HypersonicLoop" / "resources"

if __name__ == "__main__":
    for name, data in hypersonic_loop().items():
        (RESOURCES / name).write_bytes(data)
        sys.stdout.write(f"wrote {RESOURCES / name}\n")
