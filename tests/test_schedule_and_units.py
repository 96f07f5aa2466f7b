"""The master's building blocks against analytic answers: SSP unit conversion and the propagation order."""
from types import SimpleNamespace

import pytest

from hypersonic_cosim.master.schedule import plan
from hypersonic_cosim.master.ssd import Connection, with_units
from hypersonic_cosim.master.units import Unit, conversion

KELVIN = Unit("K", (0, 0, 0, 0, 1, 0, 0, 0))
CELSIUS = Unit("degC", KELVIN.exponents, 1.0, 273.15)
FAHRENHEIT = Unit("degF", KELVIN.exponents, 5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0)
METRE, FOOT = Unit("m", (0, 1, 0, 0, 0, 0, 0, 0)), Unit("ft", (0, 1, 0, 0, 0, 0, 0, 0), 0.3048)


def _apply(factor_offset, value):
    factor, offset = factor_offset
    return factor * value + offset


@pytest.mark.parametrize("start, end, value, expected", [
    (CELSIUS, FAHRENHEIT, 100.0, 212.0), (CELSIUS, FAHRENHEIT, -40.0, -40.0), (FAHRENHEIT, CELSIUS, 32.0, 0.0),
    (FAHRENHEIT, KELVIN, 212.0, 373.15), (KELVIN, CELSIUS, 0.0, -273.15), (FOOT, METRE, 1.0, 0.3048),
])
def test_unit_conversions_are_the_textbook_ones(start, end, value, expected):
    assert _apply(conversion(start, end), value) == pytest.approx(expected, abs=1e-12)


def test_units_of_different_dimensions_do_not_convert():
    assert conversion(METRE, KELVIN) is None


def test_transformation_applies_to_the_converted_value_offset_included():
    """SSP 1.0: convert degC -> K first, then the LinearTransformation 2 x + 1 on the converted value."""
    connection = Connection(("a", "T"), ("b", "T"), None, None, "test", transformation=(2.0, 1.0))
    converted = with_units(connection, CELSIUS, KELVIN)
    assert _apply((converted.factor, converted.offset), 10.0) == pytest.approx(2.0 * (10.0 + 273.15) + 1.0)


def _model(inputs, outputs):
    """A model description with ``outputs`` {name: inputs it depends on within a step}."""
    variables = [SimpleNamespace(name=n, causality="input") for n in inputs]
    unknowns = [SimpleNamespace(variable=SimpleNamespace(name=o), dependencies=[SimpleNamespace(name=d)
                                                                                for d in deps])
                for o, deps in outputs.items()]
    return SimpleNamespace(modelVariables=variables + [SimpleNamespace(name=o, causality="output") for o in outputs],
                           outputs=unknowns)


def _link(start, end):
    return Connection(start, end, 1.0, 0.0, f"{start} -> {end}")


def test_every_value_travels_after_what_it_depends_on():
    """A diamond of feedthrough: c.z needs c.x (through a and b, three levels deep) and c.y (one level);
    whichever order the sort meets them in, c.z is read only after both inputs are set."""
    models = {"a": _model(["u"], {"p": ["u"]}), "b": _model(["v"], {"q": ["v"]}),
              "c": _model(["x", "y"], {"z": ["x", "y"]}), "s": _model([], {"o": []})}
    connections = [_link(("s", "o"), ("a", "u")), _link(("a", "p"), ("b", "v")), _link(("b", "q"), ("c", "x")),
                   _link(("s", "o"), ("c", "y"))]
    orders = [(components, links) for components in (["s", "a", "b", "c"], ["c", "b", "a", "s"])
              for links in (connections, connections[::-1])]  # the sort meets the two paths in either order
    for components, links in orders:
        batches = plan(components, models, links)
        position = {}
        for k, batch in enumerate(batches):
            for name in batch.variables:
                position[(batch.kind, batch.component, name)] = k
        for c in connections:  # an output is read before the input it drives is set
            assert position[("get", *c.start)] < position[("set", *c.end)], (components, c)
        for component, model in models.items():  # an input is set before the outputs that depend on it are read
            for unknown in model.outputs:
                for d in unknown.dependencies:
                    assert position[("set", component, d.name)] < position[("get", component, unknown.variable.name)]
