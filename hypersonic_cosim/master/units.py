"""SSP unit handling: which connections need a conversion, and what it is.

SSP 1.0 defines units by their SI base-unit exponents, factor and offset
(value_SI = factor * value + offset). Between two units of the same dimension
the conversion is therefore known, and SSP asks tools to apply it unless the
connection sets suppressUnitConversion. Units of different dimensions can only
be connected through an explicit ssc:LinearTransformation.
"""
from typing import NamedTuple

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


class Unit(NamedTuple):
    name: str
    exponents: tuple    #: exponents of BASE_UNITS
    factor: float = 1.0
    offset: float = 0.0


def conversion(start, end):
    """(factor, offset) taking a value in unit ``start`` to unit ``end``, or None if their dimensions differ."""
    if start.exponents != end.exponents:
        return None
    # start -> SI -> end: v_SI = f_s v + o_s;  v_end = (v_SI - o_e) / f_e
    return start.factor / end.factor, (start.offset - end.offset) / end.factor
