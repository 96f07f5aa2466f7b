"""The unit catalogue: every unit name an FMU variable may carry, in SI base units.

FMI 2.0 UnitDefinitions give each unit its exponents of the SI base units and
the factor to SI (value_SI = factor * value + offset), and optional display
units (value_display = factor * value + offset).
"""
import math
from typing import NamedTuple

FOOT = 0.3048                   # m
SLUG = 14.593902937206364       # kg
POUND_FORCE = 4.4482216152605   # N
DEGREES_PER_RADIAN = 180.0 / math.pi


class Unit(NamedTuple):
    exponents: dict             #: SI base unit -> exponent (kg, m, s, rad)
    factor: float = 1.0         #: to SI
    display: tuple = ()         #: (name, factor, offset) display units


CATALOGUE = {
    "1": Unit({}),
    "s": Unit({"s": 1}),
    "1/s": Unit({"s": -1}),
    "1/s2": Unit({"s": -2}),
    "1/s3": Unit({"s": -3}),
    "ft": Unit({"m": 1}, FOOT),
    "ft2": Unit({"m": 2}, FOOT**2),
    "ft/s": Unit({"m": 1, "s": -1}, FOOT),
    "ft/s2": Unit({"m": 1, "s": -2}, FOOT),
    "ft/s3": Unit({"m": 1, "s": -3}, FOOT),
    "ft/s4": Unit({"m": 1, "s": -4}, FOOT),
    "ft/s5": Unit({"m": 1, "s": -5}, FOOT),
    "rad": Unit({"rad": 1}, 1.0, (("deg", DEGREES_PER_RADIAN, 0.0),)),
    "rad/s": Unit({"rad": 1, "s": -1}, 1.0, (("deg/s", DEGREES_PER_RADIAN, 0.0),)),
    "1/rad": Unit({"rad": -1}),
    "slug": Unit({"kg": 1}, SLUG),
    "slug.ft2": Unit({"kg": 1, "m": 2}, SLUG * FOOT**2),
    "lbf": Unit({"kg": 1, "m": 1, "s": -2}, POUND_FORCE),
    "lbf/ft2": Unit({"kg": 1, "m": -1, "s": -2}, POUND_FORCE / FOOT**2),
    # SI, for the coupled masses and their controller
    "kg": Unit({"kg": 1}),
    "m": Unit({"m": 1}),
    "m/s": Unit({"m": 1, "s": -1}),
    "m/s2": Unit({"m": 1, "s": -2}),
    "m/s3": Unit({"m": 1, "s": -3}),
    "m/s4": Unit({"m": 1, "s": -4}),
    "N": Unit({"kg": 1, "m": 1, "s": -2}),
    "N/s": Unit({"kg": 1, "m": 1, "s": -3}),
    "N/m": Unit({"kg": 1, "s": -2}),
    "N/m3": Unit({"kg": 1, "m": -2, "s": -2}),
    "N.s/m": Unit({"kg": 1, "s": -1}),
}


def lookup(name):
    """The :class:`Unit` called ``name``: from the catalogue, or a time derivative of one of its units
    ("rad/s2", "m/s5": the catalogue's unit with s^-N), as a controller for any plant needs. KeyError if neither."""
    if name in CATALOGUE:
        return CATALOGUE[name]
    head, slash, tail = name.rpartition("/s")
    power = int(tail) if tail.isdigit() else (1 if tail == "" else None)
    if not slash or power is None:
        raise KeyError(name)
    base = CATALOGUE["1" if head == "1" else head] if head in CATALOGUE else lookup(head)
    exponents = dict(base.exponents)
    exponents["s"] = exponents.get("s", 0) - power
    return Unit({k: v for k, v in exponents.items() if v}, base.factor)
