"""The paths the paper's scenario never takes, each against an independent reference (each is a mutant of
tools/mutation_check.py: a change of its code fails here):

* a connection whose connectors carry no unit takes each FMU variable's unit (SSP 1.0), so a value in ft
  reaches an input in m times 0.3048 (the international foot, exact), not as the same number;
* an output without a ``dependencies`` attribute depends on every input (FMI 2.0 ModelStructure), so the
  Gauss-Seidel order reads it after its inputs are set: no step of delay;
* a derived unit X/sN has the s exponent of X minus N (the N-th time derivative divides by s^N);
* in the measurement mode an FMU state holds the differentiators' estimates: restoring it repeats the
  commands bit for bit.
"""
import json
import math
import tomllib
from types import SimpleNamespace

from hypersonic_cosim.builder.units import lookup
from hypersonic_cosim.fmu_controller.controller import AdaptiveSlidingController
from hypersonic_cosim.fmu_controller.description import DESCRIPTIONS, parse_description
from hypersonic_cosim.fmu_runtime.units import FOOT
from hypersonic_cosim.master.checks import check_connectors
from hypersonic_cosim.master.schedule import plan
from hypersonic_cosim.master.ssd import Connection
from hypersonic_cosim.master.units import BASE_UNITS, Unit


def _exponents(**powers):
    return tuple(powers.get(base, 0) for base in BASE_UNITS)


def test_connectors_without_units_convert_between_their_fmus_units():
    units = {"ft": Unit("ft", _exponents(m=1), 0.3048), "m": Unit("m", _exponents(m=1))}

    def component(name, connector, kind, unit):
        declared = SimpleNamespace(name=connector, kind=kind, type="Real", unit=None, where=f"{name}.{connector}")
        variable = SimpleNamespace(causality=kind, type="Real", unit=unit)
        return (SimpleNamespace(name=name, source=f"{name}.fmu", connectors={connector: declared}),
                SimpleNamespace(variables={connector: variable}, unit=units.__getitem__))
    source, source_fmu = component("plant", "h", "output", "ft")
    sink, sink_fmu = component("sensor", "h_m", "input", "m")
    system = SimpleNamespace(components={"plant": source, "sensor": sink}, units={},
                             connections=[Connection(("plant", "h"), ("sensor", "h_m"), None, None, "c")])
    (connection,) = check_connectors(system, {"plant": source_fmu, "sensor": sink_fmu})
    assert (connection.factor, connection.offset) == (FOOT, 0.0)  # 1 ft = 0.3048 m exactly (NIST)


def _model(inputs, outputs):
    """A model description with ``inputs`` and ``outputs`` {name: its dependencies, None: no attribute}."""
    variables = [SimpleNamespace(name=n, causality="input") for n in inputs]
    variables += [SimpleNamespace(name=n, causality="output") for n in outputs]
    unknowns = [SimpleNamespace(variable=SimpleNamespace(name=n),
                                dependencies=None if d is None else [SimpleNamespace(name=i) for i in d])
                for n, d in outputs.items()]
    return SimpleNamespace(modelVariables=variables, outputs=unknowns)


def test_an_output_without_dependencies_is_read_after_its_inputs_are_set():
    models = {"source": _model([], {"s": []}), "feed": _model(["u"], {"y": None}), "sink": _model(["w"], {})}
    connections = [Connection(("source", "s"), ("feed", "u"), 1.0, 0.0, "a"),
                   Connection(("feed", "y"), ("sink", "w"), 1.0, 0.0, "b")]
    order = [(b.kind, b.component, v) for b in plan(["sink", "feed", "source"], models, connections) for v in
             b.variables]
    # feedthrough through feed: y is read only once u holds s(t_k), so w gets y(t_k), not y(t_k-1)
    assert order.index(("set", "feed", "u")) < order.index(("get", "feed", "y")) < order.index(("set", "sink", "w"))
    jacobi = [(b.kind, b.component, v) for b in plan(["sink", "feed", "source"], models, connections, "jacobi")
              for v in b.variables]
    assert jacobi.index(("get", "feed", "y")) < jacobi.index(("set", "feed", "u"))  # Jacobi: the step of delay


def test_a_derived_units_time_exponent_is_the_bases_minus_n():
    assert lookup("m/s5").exponents == {"m": 1, "s": -5}
    assert lookup("rad/s2").exponents == {"rad": 1, "s": -2}
    assert lookup("ft/s6") == ({"m": 1, "s": -6}, FOOT, 0.0, ())
    assert lookup("N/s2").exponents == {"kg": 1, "m": 1, "s": -4}   # N = kg m s^-2
    assert lookup("1/s5").exponents == {"s": -5}
    assert lookup("s/s2").exponents == {"s": -1}


def _measuring_core():
    text = (DESCRIPTIONS / "coupled_masses.toml").read_text()
    text = text.replace("[design]\n", "[design]\nmeasurement = 1\nL = [20.0, 20.0]\n")
    return AdaptiveSlidingController(parse_description(tomllib.loads(text)).parameters())


def _steps(core, start, count, dt=1e-3):
    commands = []
    for k in range(start, start + count):
        t = k * dt
        y = ((0.1 * math.sin(3 * t), 0.0), (0.05 * math.cos(2 * t), 0.0))  # derivatives ignored: measured
        references = ((0.2, 0.0, 0.0), (-0.1, 0.0, 0.0))
        network = (y[0][0], 0.0, y[1][0], 0.0)
        signals = core.law(core.input_terms(y, references, network))
        core.advance(signals, dt)
        commands.append(tuple(signals.u))
    return commands


def test_an_fmu_state_in_the_measurement_mode_holds_the_differentiators():
    core = _measuring_core()
    core.start_at((0.0, 0.0, 0.0, 0.0))
    _steps(core, 0, 50)
    state = json.loads(json.dumps(core.get_state()))  # as serialized: plain data
    assert all(z is not None and len(z) == 2 for z in state["differentiators"])  # order r - 1 = 1: (y, y')
    ahead = _steps(core, 50, 30)
    core.set_state(state)
    assert _steps(core, 50, 30) == ahead
    fresh = _measuring_core()  # a state restored into a fresh core: the same commands too
    fresh.set_state(state)
    assert _steps(fresh, 50, 30) == ahead
