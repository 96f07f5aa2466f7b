"""Complete pythonfmu 0.7.0's model description from an FMU package's variable table.

pythonfmu writes names, causality, variability, descriptions and start values,
and a ModelStructure whose Outputs carry no dependencies and which lacks
InitialUnknowns. From the table this adds, in schema order: UnitDefinitions
(only the units used), unit / displayUnit / min / max on each variable, and a
ModelStructure with each output's input dependencies (an empty list where an
output does not depend on any input within a step: masters use it to order the
loop) and the InitialUnknowns (outputs and calculated parameters, depending on
the parameters and the inputs their output dependencies name).

A variable table is a sequence of :class:`hypersonic_cosim.fmu_runtime.table.Variable` rows
(each FMU package carries that module as ``<package>.fmi.table``): name,
causality, unit (a name in the grammar of :mod:`hypersonic_cosim.fmu_runtime.units`, "1" for
dimensionless), description, start, min, max, type, variability, depends_on.
Start values are written from the table with every digit (pythonfmu writes 16
significant digits, which loses the last bit of some doubles), and the
table's causality and variability must be what pythonfmu registered.
"""
from lxml import etree

from hypersonic_cosim.fmu_runtime.units import UnitError

from .units import base_unit, lookup

# FMI 2.0 fmiModelDescription children, in the order the schema requires
_CHILD_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
                "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure")


def _number(value):
    """Every digit of a float (repr is the shortest string that reads back to the same double)."""
    return repr(float(value)) if isinstance(value, float) else str(int(value))


def _unit_definitions(units, declared):
    node = etree.Element("UnitDefinitions")
    for name in sorted(units):
        unit = lookup(name, declared)
        unit_node = etree.SubElement(node, "Unit", name=name)
        etree.SubElement(unit_node, "BaseUnit", base_unit(unit))
        for display, factor, offset in unit.display:
            etree.SubElement(unit_node, "DisplayUnit", name=display, factor=repr(factor), offset=repr(offset))
    return node


def insert_in_order(root, node):
    position = _CHILD_ORDER.index(node.tag)
    for index, child in enumerate(root):
        if _CHILD_ORDER.index(child.tag) > position:
            root.insert(index, node)
            return
    root.append(node)


def complete(xml_bytes, variables, derivatives=None, units=None):
    """The completed model description (bytes) for pythonfmu's ``xml_bytes`` and the table ``variables``;
    ``units`` {atom: BaseUnit}: the units a controller description declares, which its table's names use.

    ``derivatives`` {variable: state}, for a Model Exchange FMU (the native plant): each such variable is
    declared the derivative of its state and listed in ModelStructure's Derivatives (depending on every
    state and on the inputs its row's ``depends_on`` names) and in the InitialUnknowns.
    """
    derivatives = derivatives or {}
    root = etree.fromstring(xml_bytes)
    table = {v.name: v for v in variables}
    scalars = root.find("ModelVariables").findall("ScalarVariable")
    names = [s.get("name") for s in scalars]
    if sorted(names) != sorted(table):
        raise ValueError(f"FMU variables {sorted(set(names) ^ set(table))} are not both registered and in the table")
    index = {name: i + 1 for i, name in enumerate(names)}  # FMI indices are 1-based, in document order

    for scalar in scalars:
        row = table[scalar.get("name")]
        try:
            unit = lookup(row.unit, units)
        except UnitError as error:
            raise ValueError(f"variable {row.name}: {error}") from None
        if (scalar.get("causality"), scalar.get("variability")) != (row.causality, row.fmi_variability):
            raise ValueError(f"variable {row.name}: registered as {scalar.get('causality')} "
                             f"{scalar.get('variability')}, the table says {row.causality} {row.fmi_variability}")
        scalar.set("description", row.description)
        typed = scalar[0]
        if row.start is not None:
            typed.set("start", _number(row.start))
        elif "start" in typed.attrib:
            raise ValueError(f"variable {row.name}: pythonfmu wrote a start value the table does not have")
        if row.name in derivatives:
            typed.set("derivative", str(index[derivatives[row.name]]))
        if typed.tag == "Real":
            typed.set("unit", row.unit)
            if unit.display:
                typed.set("displayUnit", unit.display[0][0])
        for bound in ("min", "max"):
            if getattr(row, bound) is not None:
                typed.set(bound, _number(getattr(row, bound)))
    insert_in_order(root, _unit_definitions({v.unit for v in variables if v.type == "Real"}, units))

    old = root.find("ModelStructure")
    root.remove(old)
    structure = etree.SubElement(root, "ModelStructure")
    parameters = [index[v.name] for v in variables if v.causality == "parameter"]
    outputs = [v for v in variables if v.causality == "output"]
    if outputs:
        node = etree.SubElement(structure, "Outputs")
        for v in sorted(outputs, key=lambda v: index[v.name]):
            etree.SubElement(node, "Unknown", index=str(index[v.name]),
                             dependencies=" ".join(map(str, sorted(index[d] for d in v.depends_on))))
    if derivatives:
        node = etree.SubElement(structure, "Derivatives")
        states = sorted(index[s] for s in derivatives.values())
        for v in sorted((table[d] for d in derivatives), key=lambda v: index[v.name]):
            etree.SubElement(node, "Unknown", index=str(index[v.name]),
                             dependencies=" ".join(map(str, sorted(states + [index[d] for d in v.depends_on]))))
    initial = [v for v in variables if v.causality in ("output", "calculatedParameter") or v.name in derivatives]
    if initial:
        node = etree.SubElement(structure, "InitialUnknowns")
        for v in sorted(initial, key=lambda v: index[v.name]):
            knowns = sorted(parameters + [index[d] for d in v.depends_on])
            etree.SubElement(node, "Unknown", index=str(index[v.name]), dependencies=" ".join(map(str, knowns)))
    etree.indent(root)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
