"""A controller description: the loop a controller FMU is exported for, and its design constants.

A description is a TOML file (read with the standard library's ``tomllib``):
the outputs y_i (name, unit, relative degree r_i), the commands u_j (as many
as outputs: the method needs B square), the signals the networks take (name,
unit, normalisation centre and half-width, grid points of each network) and
the design constants; and optionally, in a ``[units]`` table, units the
unit grammar (:mod:`fmu_controller.fmi.units`) cannot read, each with its
BaseUnit. ``fmu_controller/descriptions/winged_cone.toml`` is the
seed paper's loop and a commented example of every key. Reading checks every
key and refuses what the method does not cover, naming the key
(:class:`DescriptionError`); the theorem's conditions on the constants are
checked by :meth:`ControllerParameters.check`.
"""
import math
from dataclasses import dataclass, field
from pathlib import Path

from .errors import ControllerError
from .fmi.toml_file import read_toml
from .fmi.units import BASES, BaseUnit, UnitError, check_declarable, parse
from .parameters import ControllerParameters

DESCRIPTIONS = Path(__file__).resolve().parent / "descriptions"
#: [design] keys that take one value per output
PER_OUTPUT = {"lambda": "bandwidths", "k_f": "k_f", "k_I": "k_I", "k_lin": "k_lin", "k_layer": "k_layer",
              "L": "lipschitz", "filter_crossover": "output_filter", "sensor_lead": "output_lead",
              "blend_rate": "blend_rate"}
#: [design] keys that may be left out, and their defaults (per output for the per-output keys); L = 0: not set
OPTIONAL_DESIGN = {"k_I": 0.0, "k_lin": 0.0, "k_layer": 0.0, "L": 0.0, "filter_crossover": 0.0, "sensor_lead": 0.0,
                   "blend_rate": 0.0, "first_step": 1e-3, "max_step": 1e-3, "measurement": 0,
                   "differentiator_extra_order": 0, "layer_gain": 0.0, "layer_filter": 0.0}
#: [design] keys that take one number
SCALARS = ("k_pd", "sigma_v", "sigma_f", "sigma_mu", "delta_mu", "Delta", "b", "eps_mu", "Phi", "k_mu",
           "mu_initial", "f_width", "mu_width", "hysteresis_initial", "first_step", "max_step", "measurement",
           "differentiator_extra_order", "layer_gain", "layer_filter")
#: the highest relative degree an output may have: its reference's derivatives up to r are inputs, each
#: described by an ordinal (fmu_controller.variables), and the surface is a polynomial of degree r - 1
#: (100000 built tables of millions of variables: out of memory)
MAX_RELATIVE_DEGREE = 8
_NAME_CHARACTERS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")


class DescriptionError(ControllerError, ValueError):
    """A controller description is malformed or outside the method's class; the message names the key."""


@dataclass(frozen=True)
class Output:
    name: str
    unit: str
    relative_degree: int
    description: str


@dataclass(frozen=True)
class Command:
    name: str
    unit: str
    description: str
    minimum: float          #: the actuator's range [unit]
    maximum: float
    rate_limit: float       #: largest |du/dt| [unit/s]; 0: none
    position: str           #: the input carrying the actuator's present position ("" for none)


@dataclass(frozen=True)
class NetworkInput:
    name: str
    unit: str
    description: str
    centre: float           #: nominal centre of the normalisation [unit]
    half_width: float       #: [unit]
    f_nodes: int
    mu_nodes: int
    centre_at_start: bool   #: centre instead on the input's value at initialization (the operating point)
    centre_on_reference: bool = False  #: centre on the reference of the output of the same name, at every evaluation


@dataclass(frozen=True)
class Protection:
    """Envelope protection (docs/derivation.md, section 16): keep network input ``input`` within +-``limit``
    by the term ``gain`` dz(x + ``lead`` x') in output ``output``'s surface."""

    input: str              #: a network input's name
    output: str             #: an output's name
    limit: float            #: [units of the input]
    gain: float             #: [units of the output's surface per unit of the input]
    lead: float = 0.0       #: [s]: dz of the input led by its rate, x + lead x'; 0: dz(x)


@dataclass(frozen=True)
class ControllerDescription:
    model_name: str
    description: str
    outputs: tuple
    commands: tuple
    network_inputs: tuple
    design: dict
    source: str = "<description>"
    units: dict = field(default_factory=dict)  #: the declared units {atom: BaseUnit}
    protection: Protection = None  #: the envelope protection of the [protection] table, or None

    def centre_references(self):
        """Per network input, the number (from 1) of the output whose reference its centre follows, or 0."""
        number = {o.name: i + 1 for i, o in enumerate(self.outputs)}
        return tuple(number[n.name] if n.centre_on_reference else 0 for n in self.network_inputs)

    def parameters(self):
        """The core's :class:`ControllerParameters` (unchecked: ``check()`` applies the theorem's conditions)."""
        d = self.design
        values = {field: tuple(float(x) for x in d[key]) for key, field in PER_OUTPUT.items()}
        values.update({key: d[key] for key in SCALARS})
        values["command_transform"] = tuple(float(x) for row in d.get("command_transform", ()) for x in row)
        values.update(command_min=tuple(c.minimum for c in self.commands),
                      command_max=tuple(c.maximum for c in self.commands),
                      command_rate=tuple(c.rate_limit for c in self.commands),
                      relative_degrees=tuple(o.relative_degree for o in self.outputs),
                      f_nodes=tuple(n.f_nodes for n in self.network_inputs),
                      mu_nodes=tuple(n.mu_nodes for n in self.network_inputs),
                      network_centre=tuple(n.centre for n in self.network_inputs),
                      network_scale=tuple(n.half_width for n in self.network_inputs),
                      centre_at_start=tuple(int(n.centre_at_start) for n in self.network_inputs),
                      centre_reference=self.centre_references())
        if self.protection is not None:
            guard = self.protection
            values.update(protected_input=1 + [n.name for n in self.network_inputs].index(guard.input),
                          protected_output=1 + [o.name for o in self.outputs].index(guard.output),
                          protection_limit=guard.limit, protection_gain=guard.gain, protection_lead=guard.lead)
        return ControllerParameters(**values)


class _Reader:
    """Typed access to a parsed TOML table; every refusal names ``source`` and the key path."""

    def __init__(self, source):
        self.source = source

    def fail(self, key, problem):
        raise DescriptionError(f"{self.source}: {key}: {problem}")

    def table(self, data, key, allowed, required):
        if not isinstance(data, dict):
            self.fail(key, "must be a table")
        unknown = sorted(set(data) - set(allowed))
        if unknown:
            self.fail(f"{key}.{unknown[0]}" if key else unknown[0], f"unknown key (allowed: {', '.join(allowed)})")
        for name in required:
            if name not in data:
                self.fail(f"{key}.{name}" if key else name, "missing")
        return data

    def text(self, data, key, where, identifier=False):
        value = data[key]
        if not isinstance(value, str) or not value.strip():
            self.fail(f"{where}.{key}", f"{value!r} must be a non-empty string")
        if identifier and not (set(value) <= _NAME_CHARACTERS and not value[0].isdigit()):
            self.fail(f"{where}.{key}", f"{value!r} must be a name of letters, digits and _ (not starting "
                                        f"with a digit)")
        return value

    def number(self, value, where):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(where, f"{value!r} must be a finite number")
        return float(value)

    def integer(self, value, where, minimum, maximum=None):
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            self.fail(where, f"{value!r} must be an integer >= {minimum}")
        if maximum is not None and value > maximum:
            self.fail(where, f"{value!r} is above the limit {maximum}")
        return value

    def entries(self, data, key):
        value = data[key]
        if not isinstance(value, list) or not value:
            self.fail(key, f"must be a non-empty array of tables ([[{key}]])")
        return [(f"{key}[{k + 1}]", entry) for k, entry in enumerate(value)]


def _unique(reader, items, what):
    seen = set()
    for where, name in items:
        if name in seen:
            reader.fail(where, f"{name!r} is not unique among the {what}")
        seen.add(name)


def _declared_units(r, data):
    """The units of the optional [units] table, {atom: BaseUnit}: [units."psi"] kg = 1, m = -1, s = -2,
    factor = 6894.757 (and offset; every key optional)."""
    table = data.get("units", {})
    if not isinstance(table, dict):
        r.fail("units", 'must be a table of units ([units."psi"] kg = 1, m = -1, s = -2, factor = 6894.757)')
    declared = {}
    for name, entry in table.items():
        where = f'units."{name}"'
        try:
            check_declarable(name)
        except UnitError as error:
            r.fail(where, str(error))
        r.table(entry, where, (*BASES, "factor", "offset"), ())
        for base in BASES:
            value = entry.get(base, 0)
            if isinstance(value, bool) or not isinstance(value, int):
                r.fail(f"{where}.{base}", f"{value!r} must be an integer exponent")
        factor = r.number(entry.get("factor", 1.0), f"{where}.factor")
        if factor == 0.0:
            r.fail(f"{where}.factor", "0.0 must be non-zero (value_SI = factor * value + offset)")
        declared[name] = BaseUnit({base: entry[base] for base in BASES if entry.get(base, 0)}, factor,
                                  r.number(entry.get("offset", 0.0), f"{where}.offset"))
    return declared


def _unit(r, entry, where, declared):
    """The unit of ``entry``: a name the grammar reads, with the declared units."""
    unit = r.text(entry, "unit", where)
    try:
        parse(unit, declared)
    except UnitError as error:
        how = (f"; declare it: [units.\"{error.atom}\"] with its exponents of {', '.join(BASES)} (integers) and "
               f"factor to SI" if error.atom else "")
        r.fail(f"{where}.unit", f"{error}{how}")
    return unit


def parse_description(data, source="<description>"):
    """The :class:`ControllerDescription` of parsed TOML ``data``; ``source`` names it in messages."""
    r = _Reader(source)
    # [plant]: what is known of the plant, read by ``hypersonic-cosim design`` (hypersonic_cosim.design); the
    # controller itself does not depend on it
    r.table(data, "", ("model_name", "description", "outputs", "commands", "network_inputs", "design", "units",
                       "protection",
                      "plant"),
            ("model_name", "outputs", "commands", "network_inputs", "design"))
    model_name = r.text(data, "model_name", "", identifier=True)
    declared = _declared_units(r, data)
    outputs = []
    for where, entry in r.entries(data, "outputs"):
        r.table(entry, where, ("name", "unit", "relative_degree", "description"), ("name", "unit", "relative_degree"))
        outputs.append(Output(r.text(entry, "name", where, True), _unit(r, entry, where, declared),
                              r.integer(entry["relative_degree"], f"{where}.relative_degree", 1,
                                        MAX_RELATIVE_DEGREE),
                              entry.get("description", entry["name"])))
    commands = []
    for where, entry in r.entries(data, "commands"):
        r.table(entry, where, ("name", "unit", "description", "min", "max", "rate_limit", "position"),
                ("name", "unit", "min", "max"))
        low, high = r.number(entry["min"], f"{where}.min"), r.number(entry["max"], f"{where}.max")
        if not low < high:
            r.fail(f"{where}.max", f"{high!r} must exceed min = {low!r}")
        rate = r.number(entry.get("rate_limit", 0.0), f"{where}.rate_limit")
        if rate < 0:
            r.fail(f"{where}.rate_limit", f"{rate!r} must be >= 0 (0: no rate limit)")
        position = r.text(entry, "position", where, True) if "position" in entry else ""
        commands.append(Command(r.text(entry, "name", where, True), _unit(r, entry, where, declared),
                                entry.get("description", entry["name"]), low, high, rate, position))
    if len(commands) != len(outputs):
        r.fail("commands", f"{len(commands)} commands for {len(outputs)} outputs: the method needs as many "
                           f"commands as outputs (B square, (B + B^T)/2 positive definite)")
    network = []
    for where, entry in r.entries(data, "network_inputs"):
        r.table(entry, where, ("name", "unit", "description", "centre", "half_width", "f_nodes", "mu_nodes",
                               "centre_at_start", "centre_on_reference"), ("name", "unit", "centre", "half_width"))
        at_start, on_reference = entry.get("centre_at_start", False), entry.get("centre_on_reference", False)
        for key, flag in (("centre_at_start", at_start), ("centre_on_reference", on_reference)):
            if not isinstance(flag, bool):
                r.fail(f"{where}.{key}", f"{flag!r} must be true or false")
        if on_reference and entry["name"] not in {o.name for o in outputs}:
            r.fail(f"{where}.centre_on_reference", f"{entry['name']!r} is no output: only an output's network "
                                                   f"input has a reference to follow")
        half_width = r.number(entry["half_width"], f"{where}.half_width")
        if not half_width > 0:
            r.fail(f"{where}.half_width", f"{half_width!r} must be > 0")
        network.append(NetworkInput(r.text(entry, "name", where, True), _unit(r, entry, where, declared),
                                    entry.get("description", entry["name"]),
                                    r.number(entry["centre"], f"{where}.centre"), half_width,
                                    r.integer(entry.get("f_nodes", 1), f"{where}.f_nodes", 1),
                                    r.integer(entry.get("mu_nodes", 1), f"{where}.mu_nodes", 1), at_start,
                                    on_reference))
    _unique(r, [(f"outputs[{k + 1}].name", o.name) for k, o in enumerate(outputs)]
            + [(f"commands[{k + 1}].name", c.name) for k, c in enumerate(commands)], "outputs and commands")
    _unique(r, [(f"network_inputs[{k + 1}].name", n.name) for k, n in enumerate(network)], "network inputs")
    optional = set(OPTIONAL_DESIGN)
    design = r.table(data["design"], "design", (*PER_OUTPUT, *SCALARS, "command_transform"),
                     tuple(k for k in (*PER_OUTPUT, *SCALARS) if k not in optional))
    design = {**{k: [v] * len(outputs) if k in PER_OUTPUT else v for k, v in OPTIONAL_DESIGN.items()}, **design}
    for key in PER_OUTPUT:
        values = design[key]
        if not isinstance(values, list) or len(values) != len(outputs):
            r.fail(f"design.{key}", f"{values!r} must hold one number per output ({len(outputs)})")
        for k, value in enumerate(values):
            r.number(value, f"design.{key}[{k + 1}]")
    for key in SCALARS:
        if key == "hysteresis_initial":
            if design[key] not in (1, -1) or isinstance(design[key], bool):
                r.fail("design.hysteresis_initial", f"{design[key]!r} must be 1 or -1")
        elif key in ("measurement", "differentiator_extra_order"):
            allowed = (0, 1, 2) if key == "measurement" else (0, 1)
            if design[key] not in allowed or isinstance(design[key], bool):
                r.fail(f"design.{key}", f"{design[key]!r} must be {' or '.join(map(str, allowed))}")
        else:
            r.number(design[key], f"design.{key}")
    transform, m = design.get("command_transform", []), len(outputs)
    if "command_transform" in design and not (isinstance(transform, list) and len(transform) == m and all(
            isinstance(row, list) and len(row) == m for row in transform)):
        r.fail("design.command_transform", f"{transform!r} must be {m} rows of {m} numbers (row j: command j's "
                                           f"weights of the law's channels w_1 .. w_{m}, u = T w)")
    for j, row in enumerate(transform):
        for i, value in enumerate(row):
            r.number(value, f"design.command_transform[{j + 1}][{i + 1}]")
    protection = None
    if "protection" in data:
        entry = r.table(data["protection"], "protection", ("input", "output", "limit", "gain", "lead"),
                        ("input", "output", "limit", "gain"))
        if entry["input"] not in {n.name for n in network}:
            r.fail("protection.input", f"{entry['input']!r} is no network input")
        if entry["output"] not in {o.name for o in outputs}:
            r.fail("protection.output", f"{entry['output']!r} is no output")
        limit, gain = r.number(entry["limit"], "protection.limit"), r.number(entry["gain"], "protection.gain")
        if not (limit > 0 and gain > 0):
            r.fail("protection", f"limit = {limit!r} and gain = {gain!r} must be > 0")
        lead = r.number(entry.get("lead", 0.0), "protection.lead")
        if not lead >= 0:
            r.fail("protection.lead", f"{lead!r} s must be >= 0")
        protection = Protection(entry["input"], entry["output"], limit, gain, lead)
    text = data.get("description", f"Robust adaptive sliding controller (Xu & Mirmirani 2001) for "
                                   f"{', '.join(o.name for o in outputs)}")
    return ControllerDescription(model_name, text, tuple(outputs), tuple(commands), tuple(network), dict(design),
                                 source, declared, protection)


def load_description(path):
    """Read and check the description file ``path``."""
    return parse_description(read_toml(path, DescriptionError), str(path))


def winged_cone():
    """The seed paper's loop, as shipped in ``fmu_controller/descriptions/winged_cone.toml``."""
    return load_description(DESCRIPTIONS / "winged_cone.toml")
