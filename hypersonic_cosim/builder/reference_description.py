"""A reference description: the signals a reference FMU outputs, per channel with its exact derivatives.

A description is a TOML file: ``model_name``, an optional ``description``, and ``[[channels]]``, each with its
``name`` (the FMU's output; its derivatives are ``<name>_dot``, ``<name>_ddot``, ..., the controller's names for
the reference inputs ``<output>_d``, ``<output>_d_dot``, ... when ``name`` is ``<output>_d``), ``unit`` (any the
build's unit grammar reads), ``derivatives`` (how many: the output's relative degree r, the controller reads
y_d ... y_d^(r)), ``offset`` (the value before any term) and ``[[channels.terms]]``, added up: ``step``
(``amplitude``, ``time``), ``ramp`` (``slope`` per second, ``start``, an optional ``end``), each through a
binomial prefilter omega^n / (s + omega)^n (``prefilter = { order = n, bandwidth = omega }`` in rad/s, or
``time_constant`` = 1 / omega in s), and ``sine`` (``amplitude``, ``angular_frequency`` in rad/s or ``frequency``
in Hz, ``phase`` in rad, ``start``). ``fmu_reference/descriptions/winged_cone.toml`` is the winged-cone example's
reference, a commented example of most keys.

Reading checks every key and refuses, naming it (:class:`ReferenceDescriptionError`), what the FMU cannot give:
an unknown key, kind or unit, a prefilter too low for the derivatives asked (a step's derivatives are continuous
up to n - 1, a ramp's up to n), a number out of its range or whose coefficients leave the double range. The
signals are :mod:`hypersonic_cosim.fmu_reference.signals`' records, evaluated by the pythonfmu FMU and, their
coefficients written into C, by the native one (:mod:`hypersonic_cosim.builder.reference_export`). Pure Python,
no FMI import.
"""
import math
from dataclasses import dataclass

from hypersonic_cosim.fmu_controller.description import MAX_RELATIVE_DEGREE, _Reader
from hypersonic_cosim.fmu_controller.variables import derivative_name, per_second
from hypersonic_cosim.fmu_reference.signals import Channel, FilteredInput, Sine
from hypersonic_cosim.fmu_runtime.table import Variable
from hypersonic_cosim.fmu_runtime.toml_file import read_toml
from hypersonic_cosim.fmu_runtime.units import UnitError

from .units import lookup

#: the highest derivative a channel gives: the controller reads up to y_d^(r), r <= its MAX_RELATIVE_DEGREE
MAX_DERIVATIVES = MAX_RELATIVE_DEGREE
#: the highest prefilter order: a step needs MAX_DERIVATIVES + 1 at most; higher orders only delay the reference
#: (by n / omega) and grow the coefficients (omega^n / (n - 1)!, omega^m)
MAX_PREFILTER_ORDER = 20
#: per kind of term: (its keys, the required ones)
TERMS = {"step": (("kind", "amplitude", "time", "prefilter"), ("kind", "amplitude", "prefilter")),
         "ramp": (("kind", "slope", "start", "end", "prefilter"), ("kind", "slope", "prefilter")),
         "sine": (("kind", "amplitude", "angular_frequency", "frequency", "phase", "start"), ("kind", "amplitude"))}


class ReferenceDescriptionError(ValueError):
    """A reference description is malformed or asks what the FMU cannot give; the message names the key."""


class _Keys(_Reader):
    """The controller description's typed access to TOML tables, its refusals this module's."""

    def fail(self, key, problem):
        raise ReferenceDescriptionError(f"{self.source}: {key}: {problem}")


@dataclass(frozen=True)
class ReferenceChannel:
    name: str               #: the FMU's output (its derivatives: derivative_name(name, k))
    unit: str
    formula: str            #: what the output is, in the description's numbers (its variable's description)
    signal: Channel         #: the values


@dataclass(frozen=True)
class ReferenceDescription:
    model_name: str
    description: str
    channels: tuple         #: ReferenceChannel, in the FMU's order
    source: str = "<description>"


def _positive(r, entry, where, keys):
    """(key, value) of the one of ``keys`` that ``entry`` gives, a number > 0."""
    given = [key for key in keys if key in entry]
    if len(given) != 1:
        r.fail(where, f"give one of {' and '.join(keys)}" + (f", not both ({', '.join(given)})" if given else ""))
    value = r.number(entry[given[0]], f"{where}.{given[0]}")
    if not value > 0:
        r.fail(f"{where}.{given[0]}", f"{value!r} must be > 0")
    return given[0], value


def _prefilter(r, entry, where, kind, derivatives):
    """(omega [rad/s], order, its text) of a step's or ramp's prefilter, of an order whose derivatives up to
    ``derivatives`` are continuous: a step's are up to order - 1, a ramp's (one integral more) up to order."""
    r.table(entry, where, ("order", "bandwidth", "time_constant"), ("order",))
    order = r.integer(entry["order"], f"{where}.order", 1, MAX_PREFILTER_ORDER)
    lowest = max(1, derivatives + (kind == "step"))
    if order < lowest:
        r.fail(f"{where}.order", f"{order} is too low for derivatives = {derivatives}: through order {order} a "
                                 f"{kind}'s derivatives are continuous up to derivative {order - (kind == 'step')} "
                                 f"only: give at least {lowest}")
    key, value = _positive(r, entry, where, ("bandwidth", "time_constant"))
    omega = value if key == "bandwidth" else 1.0 / value
    return omega, order, f"through omega^{order} / (s + omega)^{order}, omega = {omega!r} rad/s"


def _optional(r, entry, key, where):
    """The number at ``key``, 0.0 where absent (a time [s], a phase [rad])."""
    return r.number(entry.get(key, 0.0), f"{where}.{key}")


def _terms(r, entry, where, unit, derivatives):
    """The term's records (a ramp that ends: two) and its text."""
    if not isinstance(entry, dict):
        r.fail(where, "must be a table")
    kind = entry.get("kind")
    if kind not in TERMS:
        r.fail(f"{where}.kind", f"{kind!r} is not a kind of term (kinds: {', '.join(TERMS)})")
    r.table(entry, where, *TERMS[kind])
    if kind == "sine":
        amplitude, phase, start = (r.number(entry["amplitude"], f"{where}.amplitude"),
                                   _optional(r, entry, "phase", where), _optional(r, entry, "start", where))
        key, value = _positive(r, entry, where, ("angular_frequency", "frequency"))
        omega = value if key == "angular_frequency" else 2.0 * math.pi * value  # [rad/s] from [Hz]
        return ((Sine(amplitude, omega, phase, start, derivatives),),
                f"{amplitude!r} {unit} sin({omega!r} rad/s (t - {start!r} s) + {phase!r} rad) from {start!r} s")
    key = "amplitude" if kind == "step" else "slope"
    scale = r.number(entry[key], f"{where}.{key}")
    omega, order, filtered = _prefilter(r, entry["prefilter"], f"{where}.prefilter", kind, derivatives)
    if kind == "step":
        time = _optional(r, entry, "time", where)
        return (FilteredInput(0, scale, time, omega, order, derivatives),), \
            f"a step of {scale!r} {unit} at {time!r} s {filtered}"
    start = _optional(r, entry, "start", where)
    ramps = (FilteredInput(1, scale, start, omega, order, derivatives),)
    if "end" not in entry:
        return ramps, f"a ramp of {scale!r} {unit} per s from {start!r} s {filtered}"
    end = r.number(entry["end"], f"{where}.end")
    if not end > start:
        r.fail(f"{where}.end", f"{end!r} must be after start = {start!r}")
    # a ramp that ends is the ramp and, from its end, the opposite ramp
    return (*ramps, FilteredInput(1, -scale, end, omega, order, derivatives)), \
        f"a ramp of {scale!r} {unit} per s from {start!r} s to {end!r} s {filtered}"


def _coefficients(term):
    """Every number the term's values are computed from."""
    if isinstance(term, Sine):
        return term.terms
    return (*term.series, *term.ramp_series, term.lag, *(c for p in term.polynomials for c in p))


def _finite_terms(r, entry, where, unit, derivatives):
    """The term's records and text (:func:`_terms`), every coefficient a finite double: a bandwidth or a frequency
    too large (or too small: n / omega) leaves the double range."""
    try:
        terms, text = _terms(r, entry, where, unit, derivatives)
    except OverflowError:  # Python's float power overflows with this error, not to inf
        terms = None
    if terms is None or not all(math.isfinite(c) for term in terms for c in _coefficients(term)):
        r.fail(where, "its coefficients (the prefilter's omega^n and n / omega, a sine's omega^k) leave the double "
                      "range: another bandwidth or frequency, or fewer derivatives")
    return terms, text


def _unit(r, entry, where):
    unit = r.text(entry, "unit", where)
    try:
        lookup(unit)
    except UnitError as error:
        r.fail(f"{where}.unit", str(error))
    return unit


def parse_reference(data, source="<description>"):
    """The :class:`ReferenceDescription` of parsed TOML ``data``; ``source`` names it in messages."""
    r = _Keys(source)
    r.table(data, "", ("model_name", "description", "channels"), ("model_name", "channels"))
    model_name = r.text(data, "model_name", "", identifier=True)
    channels = []
    for where, entry in r.entries(data, "channels"):
        r.table(entry, where, ("name", "unit", "description", "derivatives", "offset", "terms"),
                ("name", "unit", "derivatives", "terms"))
        name, unit = r.text(entry, "name", where, identifier=True), _unit(r, entry, where)
        label = r.text(entry, "description", where) if "description" in entry else name
        derivatives = r.integer(entry["derivatives"], f"{where}.derivatives", 0, MAX_DERIVATIVES)
        offset = r.number(entry.get("offset", 0.0), f"{where}.offset")
        if not isinstance(entry["terms"], list) or not entry["terms"]:
            r.fail(f"{where}.terms", "must be a non-empty array of tables ([[channels.terms]])")
        terms, texts = [], []
        for k, term in enumerate(entry["terms"], 1):
            made, text = _finite_terms(r, term, f"{where}.terms[{k}]", unit, derivatives)
            terms += made
            texts.append(text)
        formula = f"{label}: {offset!r} {unit} + " + " + ".join(texts)
        channels.append(ReferenceChannel(name, unit, formula, Channel(offset, derivatives, tuple(terms))))
    seen = {}
    for k, channel in enumerate(channels, 1):
        for j in range(channel.signal.derivatives + 1):
            output = derivative_name(channel.name, j)
            if output in seen:
                r.fail(f"channels[{k}].name", f"{channel.name!r} makes the output {output!r}, which "
                                              f"channels[{seen[output]}] makes already: choose another name")
            seen[output] = k
    text = data.get("description", f"Reference signals {', '.join(c.name for c in channels)} with their exact "
                                   f"derivatives")
    if not isinstance(text, str):
        r.fail("description", f"{text!r} must be a string")
    return ReferenceDescription(model_name, text, tuple(channels), source)


def load_reference(path):
    """Read and check the reference description file ``path``."""
    return parse_reference(read_toml(path, ReferenceDescriptionError), str(path))


def reference_table(description):
    """The reference FMU's variable table: per channel its value and derivatives, outputs of time alone (no
    input, no parameter: every number is the description's), units derived as the controller's inputs'."""
    table = []
    for channel in description.channels:
        for k in range(channel.signal.derivatives + 1):
            text = channel.formula if k == 0 else f"Derivative {k} of {channel.name} (exact, in closed form)"
            table.append(Variable(derivative_name(channel.name, k), "output", per_second(channel.unit, k), text))
    return tuple(table)
