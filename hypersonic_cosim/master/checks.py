"""Checks of a system against its FMUs' model descriptions, before any FMU is instantiated.

Connectors must exist in the FMU with the declared causality, type and unit;
connections get their unit conversion from the FMU's unit where the
connector declares none; parameter values (bindings and overrides) must name
a parameter or input of the right type, take a finite value that fits the
type, and convert to the variable's unit.
"""
import math

from .errors import SystemDescriptionError
from .ssd import with_units
from .units import BASE_UNITS, Unit, conversion

SETTERS = {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean", "String": "setString"}
#: fmi2Integer is a C int
INTEGER_RANGE = (-2**31, 2**31 - 1)


def check_connectors(system, instances):
    """Check every connector against its FMU; return the connections with every unit known."""
    for component in system.components.values():
        instance = instances[component.name]
        for c in component.connectors.values():
            v = instance.variables.get(c.name)
            if v is None:
                raise SystemDescriptionError(f"{c.where}: the FMU {component.source} has no variable {c.name!r}")
            if v.causality != c.kind or v.type != c.type:
                raise SystemDescriptionError(f"{c.where}: declared {c.kind} {c.type}, the FMU has "
                                             f"{v.causality} {v.type}")
            if c.unit is not None and v.unit is not None and c.unit != v.unit:
                raise SystemDescriptionError(f"{c.where}: unit {c.unit!r}, the FMU's variable has {v.unit!r}")
    connections = []
    for connection in system.connections:
        if system.components[connection.start[0]].connectors[connection.start[1]].type != "Real":
            raise SystemDescriptionError(f"{connection.where}: only Real connections are supported")
        if connection.factor is None:  # SSP: a connector without a unit has its FMU variable's unit
            connection = with_units(connection, *(_unit(system, instances, *end) for end in (connection.start,
                                                                                           connection.end)))
        connections.append(connection)
    return connections


def _unit(system, instances, component, connector):
    name = system.components[component].connectors[connector].unit or instances[component].variables[connector].unit
    if name is None:
        return Unit("", (0,) * len(BASE_UNITS))  # no unit on either side of the FMU: dimensionless
    return system.units[name] if name in system.units else instances[component].unit(name)


def typed_value(value, kind, where):
    """``value`` as an FMI value of type ``kind``, or a refusal naming ``where``."""
    if kind == "String":
        return str(value)
    if kind == "Boolean":
        if isinstance(value, bool) or value in (0, 1):
            return bool(value)
        raise SystemDescriptionError(f"{where}: {value!r} is not a Boolean")
    if isinstance(value, bool):  # Python counts True as 1: a Boolean for a number is a mistake, not a 1
        raise SystemDescriptionError(f"{where}: {value!r} is a Boolean, not a value of the {kind} variable")
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError):
        raise SystemDescriptionError(f"{where}: {value!r} is not a number") from None
    if not math.isfinite(number):
        raise SystemDescriptionError(f"{where}: {value!r} is not finite")
    if kind == "Integer":
        if not number.is_integer() or not INTEGER_RANGE[0] <= int(value) <= INTEGER_RANGE[1]:
            raise SystemDescriptionError(f"{where}: {value!r} is not a 32-bit Integer")
        return int(value)
    return number


def checked_value(instance, name, kind, value, unit, where):
    """(setter, value reference, value) for a parameter value; refuses what the FMU cannot take.

    ``kind`` is the SSP type of a binding, or None for an override (typed by the variable);
    ``unit`` a :class:`~hypersonic_cosim.master.units.Unit` or None.
    """
    v = instance.variables.get(name)
    if v is None or v.causality not in ("parameter", "input") or v.variability == "constant":
        raise SystemDescriptionError(f"{where}: the FMU of {instance.name!r} has no parameter or input {name!r}")
    if kind is not None and v.type != kind:
        raise SystemDescriptionError(f"{where}: a {kind} value for the {v.type} variable {name!r}")
    value = typed_value(value, v.type, where)
    if unit is not None and v.unit is not None and unit.name != v.unit:
        convert = conversion(unit, instance.unit(v.unit))
        if convert is None:
            raise SystemDescriptionError(f"{where}: unit {unit.name!r} cannot convert to the variable's {v.unit!r}")
        value = typed_value(convert[0] * value + convert[1], v.type, where)
    _check_range(v, value, where)
    return SETTERS[v.type], v.valueReference, value


def _check_range(variable, value, where):
    """FMI 2.0: a value outside the variable's [min, max] is an error; refused before any FMU is loaded."""
    if variable.type not in ("Real", "Integer"):
        return
    unit = f" {variable.unit}" if variable.unit else ""
    for bound, outside in ((variable.min, lambda b: value < b), (variable.max, lambda b: value > b)):
        if bound is not None and outside(float(bound)):
            side = "min" if bound is variable.min else "max"
            raise SystemDescriptionError(f"{where}: {value!r}{unit} is outside the range of {variable.name!r} "
                                         f"({side} = {bound}{unit})")


def parameter_values(system, instances, overrides):
    """[(instance, setter, vr, value)]: bindings in SSD order, then ``overrides`` {"component.name": value}."""
    values = []
    for component in system.components.values():
        instance = instances[component.name]
        for p in component.parameters:
            values.append((instance, *checked_value(instance, p.name, p.type, p.value, p.unit, p.where)))
    driven = driven_inputs(system.connections)
    for key, value in (overrides or {}).items():
        where = f"parameter override {key!r}"
        component, name = split_name(key, instances, where)
        if (component, name) in driven:
            raise SystemDescriptionError(f"{where}: the input is driven by {driven[component, name].where}: a value "
                                         f"set here would be overwritten at once")
        values.append((instances[component], *checked_value(instances[component], name, None, value, None, where)))
    return values


def driven_inputs(connections):
    """{(component, input): the connection that drives it}: inputs no value set from outside can hold."""
    return {c.end: c for c in connections}


def split_name(key, components, where):
    """(component, variable) of ``key`` = "component.variable"; a component's name may hold dots ("../x")."""
    owners = [c for c in components if key.startswith(c + ".")]
    if not owners:
        raise SystemDescriptionError(f"{where}: no component {key.partition('.')[0]!r} (names are "
                                     f"component.variable; the components: {', '.join(map(repr, components))})")
    component = max(owners, key=len)
    return component, key[len(component) + 1:]
