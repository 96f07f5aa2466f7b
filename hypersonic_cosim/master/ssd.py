"""Read an SSP 1.0 system description and check it, before any FMU is loaded.

Validation against the SSP XSDs that fmpy ships comes first. fmpy's own
reader (fmpy.ssp.ssd) is not used past that: it drops connector types and
units, the default experiment and its annotations, and reads
ssc:LinearTransformation under the wrong namespace. Here every element keeps
its source line, so each refusal names the element at fault.

Supported: one System of FMI 2.0 co-simulation Components; Connectors with
ssc:Real/Integer/Boolean/String types and units; Connections between
components, with ssc:LinearTransformation and SSP unit conversion;
ParameterBindings with a ``source`` .ssv or inline ssd:ParameterValues (and
``prefix``, prepended to the names); ssd:Units; a DefaultExperiment with the step in an
osp:FixedStepAlgorithm ``baseStepSize`` annotation; this master's own Component
annotation declaring an FMU's outputs independent of its inputs within a step
(read strictly; other tools' annotations are skipped). Anything else that
changes the meaning (nested systems, signal dictionaries, parameter
mappings, connections to the system's own connectors) is refused, not ignored.
"""
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import fmpy.ssp.ssd
from lxml import etree

from .documents import parse
from .errors import SystemDescriptionError, one_line
from .resources import SystemSource
from .schedule import ANNOTATION, ANNOTATION_NAMESPACE
from .units import BASE_UNITS, Unit, conversion

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
      "hc": ANNOTATION_NAMESPACE}
SCHEMAS = Path(fmpy.ssp.ssd.__file__).parent / "schema"
TYPES = ("Real", "Integer", "Boolean", "String")
_PARSE = {"Real": float, "Integer": int, "Boolean": lambda v: v in ("true", "1"), "String": str}


class Connector(NamedTuple):
    name: str
    kind: str
    type: str
    unit: str | None
    where: str


class ParameterValue(NamedTuple):
    name: str
    type: str
    value: object
    unit: str | None
    where: str


class Connection(NamedTuple):
    start: tuple             #: (component, connector)
    end: tuple               #: (component, connector)
    factor: float | None  #: end = factor * start + offset: unit conversion, then transformation;
    offset: float | None  #: None until both units are known (a connector without one takes the FMU's)
    where: str
    transformation: tuple | None = None  #: (factor, offset) of an ssc:LinearTransformation
    suppressed: bool = False                #: suppressUnitConversion


@dataclass
class Component:
    name: str
    source: str              #: resolved path inside the system's folder or archive
    connectors: dict
    parameters: list
    where: str
    #: the system declares (this master's annotation) that the FMU's outputs depend on no input within a step
    outputs_independent: bool = False


@dataclass
class SystemDescription:
    name: str
    components: dict
    connections: list
    start_time: float
    stop_time: float | None
    step_size: float | None
    files: SystemSource = field(repr=False)
    units: dict = field(default_factory=dict, repr=False)  #: the ssd:Units, by name


def _schema(name):
    return etree.XMLSchema(file=str(SCHEMAS / name))


def _parse_validated(data, schema, label):
    root = parse(data, label)
    checker = _schema(schema)
    if not checker.validate(root):
        first = checker.error_log[0]
        raise SystemDescriptionError(f"{label}:{first.line}: fails the SSP schema: {one_line(first.message)}")
    return root


def _where(label, element, what):
    return f"{label}:{element.sourceline}: {what}"


def _number(element, attribute, label, what, default=None):
    """The finite float of ``element``'s ``attribute`` (``default`` if absent), or a refusal naming it.

    The XSDs type these attributes xs:double, which admits INF and NaN: those are refused here.
    """
    text = element.get(attribute)
    if text is None:
        if default is None:
            raise SystemDescriptionError(_where(label, element, f"{what}: attribute {attribute} is missing"))
        return default
    try:
        value = float(text)
    except ValueError:
        raise SystemDescriptionError(_where(label, element, f"{what}: {attribute}={text!r} is not a number")) from None
    if not math.isfinite(value):
        raise SystemDescriptionError(_where(label, element, f"{what}: {attribute}={text!r} is not finite"))
    return value


def _units(root, path, label):
    """{name: Unit} of the ssc:Unit elements at ``path`` (ssd:Units or ssv:Units)."""
    units = {}
    for node in root.iterfind(path, NS):
        name = node.get("name")
        what = f"Unit {name!r}"
        if name in units:
            raise SystemDescriptionError(_where(label, node, f"{what}: duplicate unit name"))
        base = node.find("ssc:BaseUnit", NS)
        exponents = tuple(int(base.get(b, 0)) for b in BASE_UNITS)
        factor = _number(base, "factor", label, what, 1.0)
        if factor == 0.0:  # value_SI = factor * value + offset: a zero factor maps every value to one
            raise SystemDescriptionError(_where(label, base, f"{what}: factor 0 defines no unit"))
        units[name] = Unit(name, exponents, factor, _number(base, "offset", label, what, 0.0))
    return units


def _typed(node, label, what):
    """(type, unit, element) of the ssc:/ssv: type child of ``node``."""
    for child in node:
        name = etree.QName(child).localname
        if name in TYPES:
            return name, child.get("unit"), child
        if name in ("Enumeration", "Binary"):
            raise SystemDescriptionError(_where(label, child, f"{what}: type {name} is not supported"))
    raise SystemDescriptionError(_where(label, node, f"{what}: no type given"))


def _parameter_set(root, label, prefix, ssd_units):
    """Parameter values of one ssv:ParameterSet element, ``prefix`` prepended to their names."""
    units = {**ssd_units, **_units(root, "ssv:Units/ssc:Unit", label)}
    values = []
    lines = {}
    for node in root.iterfind("ssv:Parameters/ssv:Parameter", NS):
        name = node.get("name")
        where = _where(label, node, f"Parameter {name!r}")
        if name in lines:
            raise SystemDescriptionError(f"{where}: duplicate parameter name in one parameter set "
                                         f"(also at line {lines[name]})")
        lines[name] = node.sourceline
        kind, unit, typed = _typed(node, label, f"Parameter {name!r}")
        name = prefix + name  # SSP 1.0: the prefix is prepended to every name of the parameter source
        try:
            value = _PARSE[kind](typed.get("value"))
        except (TypeError, ValueError):
            raise SystemDescriptionError(f"{where}: value {typed.get('value')!r} is not a {kind}") from None
        if unit is not None and unit not in units:
            raise SystemDescriptionError(f"{where}: unit {unit!r} is not defined")
        values.append(ParameterValue(name, kind, value, units.get(unit), where))
    return values


def _bindings(node, files, label, units, what):
    values = []
    for binding in node.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        where = _where(label, binding, f"{what}: ParameterBinding")
        if binding.find("ssd:ParameterMapping", NS) is not None:
            raise SystemDescriptionError(f"{where}: ParameterMapping is not supported")
        prefix = binding.get("prefix", "")
        source = binding.get("source")
        if source is not None:
            path = files.resolve(source, where)
            ssv_label = f"{label} -> {path}"
            root = _parse_validated(files.read(path), "SystemStructureParameterValues.xsd", ssv_label)
            values += _parameter_set(root, ssv_label, prefix, units)
        for inline in binding.iterfind("ssd:ParameterValues/ssv:ParameterSet", NS):
            values += _parameter_set(inline, label, prefix, units)
    return values


def _step_size(root, label):
    for algorithm in root.iterfind("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/*", NS):
        if etree.QName(algorithm).localname != "FixedStepAlgorithm":
            raise SystemDescriptionError(_where(label, algorithm, "only osp:FixedStepAlgorithm is supported"))
        step = _number(algorithm, "baseStepSize", label, "osp:FixedStepAlgorithm")
        if not step > 0:
            raise SystemDescriptionError(_where(label, algorithm, f"osp:FixedStepAlgorithm: baseStepSize={step!r} "
                                                                  f"must be > 0"))
        return step
    return None


def _components(system, files, label, units):
    components = {}
    for node in system.iterfind("ssd:Elements/*", NS):
        kind = etree.QName(node).localname
        name = node.get("name")
        if kind != "Component":
            raise SystemDescriptionError(_where(label, node, f"{kind} {name!r}: only Components are supported"))
        where = _where(label, node, f"Component {name!r}")
        if name in components:
            raise SystemDescriptionError(f"{where}: duplicate component name")
        if node.get("type", "application/x-fmu-sharedlibrary") != "application/x-fmu-sharedlibrary":
            raise SystemDescriptionError(f"{where}: type {node.get('type')!r} is not an FMU")
        if node.get("implementation", "any") not in ("any", "CoSimulation"):
            raise SystemDescriptionError(f"{where}: implementation {node.get('implementation')!r}: this master "
                                         f"runs FMUs as co-simulation only")
        connectors = {}
        for c in node.iterfind("ssd:Connectors/ssd:Connector", NS):
            c_name = c.get("name")
            c_where = _where(label, c, f"Connector {name}.{c_name}")
            if c_name in connectors:
                raise SystemDescriptionError(f"{c_where}: duplicate connector name")
            c_type, unit, _ = _typed(c, label, f"Connector {name}.{c_name}")
            if unit is not None and unit not in units:
                raise SystemDescriptionError(f"{c_where}: unit {unit!r} is not defined in ssd:Units")
            connectors[c_name] = Connector(c_name, c.get("kind"), c_type, unit, c_where)
        components[name] = Component(name, files.resolve(node.get("source"), where), connectors,
                                     _bindings(node, files, label, units, f"Component {name!r}"), where,
                                     _outputs_independent(node, label, f"Component {name!r}"))
    return components


def _outputs_independent(node, label, what):
    """Whether the Component's annotation of this master declares its outputs independent of its inputs
    within a step (``<hc:Dependencies outputsDependOnInputs="false"/>``; see hypersonic_cosim.master.schedule).

    Other tools' annotations are skipped, as SSP asks of a tool that does not know them; this master's own
    are read strictly: an element or attribute it does not know is refused, not ignored.
    """
    independent = False
    for annotation in node.iterfind("ssd:Annotations/ssc:Annotation", NS):
        if annotation.get("type") != ANNOTATION:
            continue
        for child in annotation.iterchildren(etree.Element):
            where = _where(label, child, f"{what}: annotation {ANNOTATION}")
            if child.tag != f"{{{ANNOTATION_NAMESPACE}}}Dependencies":
                raise SystemDescriptionError(f"{where}: element {etree.QName(child).localname!r} (namespace "
                                             f"{etree.QName(child).namespace!r}) is not one of this master's; "
                                             f"it knows hc:Dependencies in namespace {ANNOTATION_NAMESPACE!r}")
            unknown = sorted(set(child.attrib) - {"outputsDependOnInputs"})
            value = child.get("outputsDependOnInputs")
            if unknown or value not in ("true", "false"):
                raise SystemDescriptionError(f"{where}: hc:Dependencies takes one attribute, "
                                             f"outputsDependOnInputs=\"true\" or \"false\" (found: "
                                             f"{' '.join(f'{k}={v!r}' for k, v in child.attrib.items()) or 'none'})")
            independent = value == "false"
    return independent


def _connection(node, components, units, label, driven, seen):
    ends = []
    for side in ("start", "end"):
        element, connector = node.get(f"{side}Element"), node.get(f"{side}Connector")
        ends.append((element, connector))
    text = " -> ".join(f"{e}.{c}" if e else c for e, c in ends)
    where = _where(label, node, f"Connection {text}")
    for element, connector in ends:
        if element is None:
            raise SystemDescriptionError(f"{where}: dangling: no element (connections to the system's own "
                                         f"connectors are not supported)")
        if element not in components:
            raise SystemDescriptionError(f"{where}: unknown component {element!r}")
        if connector not in components[element].connectors:
            raise SystemDescriptionError(f"{where}: unknown connector {connector!r} of component {element!r}")
    start = components[ends[0][0]].connectors[ends[0][1]]
    end = components[ends[1][0]].connectors[ends[1][1]]
    if start.kind != "output" or end.kind != "input":
        raise SystemDescriptionError(f"{where}: kind mismatch: connects {start.kind} to {end.kind} "
                                     f"(an output drives an input; parameter connections are not supported)")
    if start.type != end.type:
        raise SystemDescriptionError(f"{where}: type mismatch: {start.type} to {end.type}")
    if tuple(ends) in seen:
        raise SystemDescriptionError(f"{where}: duplicate connection (also at line {seen[tuple(ends)]})")
    seen[tuple(ends)] = node.sourceline
    if ends[1] in driven:
        raise SystemDescriptionError(f"{where}: input {text.split(' -> ')[1]} is driven twice "
                                     f"(also at line {driven[ends[1]]})")
    driven[ends[1]] = node.sourceline
    transformation = node.find("ssc:LinearTransformation", NS)
    if transformation is not None:
        if start.type != "Real":
            raise SystemDescriptionError(f"{where}: a LinearTransformation needs Real connectors")
        what = f"Connection {text}: LinearTransformation"
        transformation = (_number(transformation, "factor", label, what, 1.0),
                          _number(transformation, "offset", label, what, 0.0))
    connection = Connection(ends[0], ends[1], None, None, where, transformation,
                            node.get("suppressUnitConversion") in ("true", "1"))
    if start.unit is None or end.unit is None:
        return connection  # completed from the FMUs' units before any FMU is loaded (hypersonic_cosim.master.master)
    return with_units(connection, units[start.unit], units[end.unit])


def with_units(connection, start, end):
    """``connection`` with its factor and offset for connector units ``start`` and ``end`` (Units).

    SSP 1.0: the unit conversion between units of one dimension applies first (unless
    suppressUnitConversion), the ssc:LinearTransformation after it; units of different dimensions
    connect only through a transformation.
    """
    factor, offset = 1.0, 0.0
    if start.name != end.name:
        convert = None if connection.suppressed else conversion(start, end)
        if convert is None and connection.transformation is None:
            ends = (".".join(connection.start), ".".join(connection.end))
            unitless = [name for name, unit in zip(ends, (start, end)) if not unit.name]
            hint = (f": {unitless[0]} has no unit (neither its connector nor its FMU's variable declares one; "
                    f"pythonfmu FMUs declare none): declare it on the connector, <ssc:Real unit=\"...\"/> with the "
                    f"unit in ssd:Units" if len(unitless) == 1 else "")
            raise SystemDescriptionError(f"{connection.where}: unit mismatch: {start.name or 'no unit'} to "
                                         f"{end.name or 'no unit'}, and no LinearTransformation or unit conversion "
                                         f"covers it{hint}")
        if convert is not None:
            factor, offset = convert
    if connection.transformation is not None:
        scale, shift = connection.transformation
        factor, offset = scale * factor, scale * offset + shift
    return connection._replace(factor=factor, offset=offset)


def read_system(path):
    """The checked :class:`SystemDescription` of a .ssp archive or an .ssd (or its folder)."""
    files = SystemSource(path)
    label = files.label
    root = _parse_validated(files.read_ssd(), "SystemStructureDescription.xsd", label)
    units = _units(root, "ssd:Units/ssc:Unit", label)
    system = root.find("ssd:System", NS)
    components = _components(system, files, label, units)
    if not components:
        raise SystemDescriptionError(_where(label, system, f"System {system.get('name')!r} has no components: "
                                                           f"nothing to run"))
    if system.find("ssd:SignalDictionaries", NS) is not None:
        raise SystemDescriptionError(_where(label, system, "SignalDictionaries are not supported"))
    if system.find("ssd:ParameterBindings", NS) is not None:
        raise SystemDescriptionError(_where(label, system, "ParameterBindings on the System are not supported "
                                                           "(bind them to components)"))
    driven, seen = {}, {}
    connections = [_connection(node, components, units, label, driven, seen)
                   for node in system.iterfind("ssd:Connections/ssd:Connection", NS)]
    experiment = root.find("ssd:DefaultExperiment", NS)
    start, stop = 0.0, None
    if experiment is not None:
        start = _number(experiment, "startTime", label, "DefaultExperiment", 0.0)
        if experiment.get("stopTime") is not None:
            stop = _number(experiment, "stopTime", label, "DefaultExperiment")
    return SystemDescription(root.get("name"), components, connections, start, stop, _step_size(root, label),
                             files, units)
