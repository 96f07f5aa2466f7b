"""The units of the FMUs' variables, as FMI 2.0 UnitDefinitions (and SSP Units) write them.

A unit name is read by the grammar of :mod:`hypersonic_cosim.fmu_runtime.units` (any product of SI and
imperial atoms, or an atom a controller description declares) into its BaseUnit: the exponents of the SI base
units and the factor and offset to SI (value_SI = factor * value + offset). The display units
(value_display = factor * value + offset) are the degrees of rad and rad/s.
"""
import math
from typing import NamedTuple

from hypersonic_cosim.fmu_runtime.units import parse

DEGREES_PER_RADIAN = 180.0 / math.pi
#: {unit name: its display units (name, factor, offset)}
DISPLAY = {"rad": (("deg", DEGREES_PER_RADIAN, 0.0),), "rad/s": (("deg/s", DEGREES_PER_RADIAN, 0.0),)}


class Unit(NamedTuple):
    exponents: dict             #: SI base unit -> exponent (kg, m, s, A, K, mol, cd, rad)
    factor: float = 1.0         #: to SI
    offset: float = 0.0         #: to SI
    display: tuple = ()         #: (name, factor, offset) display units


def lookup(name, declared=None):
    """The :class:`Unit` called ``name``, ``declared`` {atom: BaseUnit} a description's own units;
    :class:`~hypersonic_cosim.fmu_runtime.units.UnitError` (a ValueError) if the grammar cannot read it."""
    return Unit(*parse(name, declared), DISPLAY.get(name, ()))


def base_unit(unit):
    """The attributes of ``unit``'s BaseUnit element: its exponents, the factor and offset where not 1 and 0."""
    attributes = {base: str(k) for base, k in unit.exponents.items()}
    if unit.factor != 1.0:
        attributes["factor"] = repr(unit.factor)
    if unit.offset != 0.0:
        attributes["offset"] = repr(unit.offset)
    return attributes
