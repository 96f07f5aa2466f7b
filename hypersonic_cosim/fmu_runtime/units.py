"""Unit names, read into FMI 2.0 BaseUnits: exponents of the SI base units, a factor and an offset
(value_SI = factor * value + offset).

The grammar: a name is "1" (a number) or atoms joined by '.', with at most one '/', every atom after which is
below the line: 'N.m.s/rad' is N m s / rad, 'ft/s3.rad' is ft / (s3 rad) (the denominator may also be written in
parentheses, 'ft/(s3.rad)'), '1/s2' has no atom above it. An atom is a unit of :data:`ATOMS` or one a controller
description declares, with an optional non-zero integer exponent: 'm2', 's-1'. Pure Python, no FMI: the FMU
packages derive their variables' units with it (as ``<package>.fmi.units``) and the build writes the
UnitDefinitions from it.
"""
import math
import re
from typing import NamedTuple

FOOT = 0.3048                   # m
SLUG = 14.593902937206364       # kg
POUND_FORCE = 4.4482216152605   # N
#: the base units of FMI 2.0's BaseUnit, in its order
BASES = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


class BaseUnit(NamedTuple):
    exponents: dict             #: base unit of BASES -> exponent, the non-zero ones in BASES order
    factor: float = 1.0         #: to SI
    offset: float = 0.0         #: to SI


class UnitError(ValueError):
    """A unit name the grammar cannot read; ``atom`` is the unknown atom when that is the reason ("" else)."""

    def __init__(self, message, atom=""):
        super().__init__(message)
        self.atom = atom


ATOMS = {
    **{base: BaseUnit({base: 1}) for base in BASES},
    # the SI derived units with special names (sr, lm, lx left out: FMI 2.0 has no steradian)
    "Hz": BaseUnit({"s": -1}), "N": BaseUnit({"kg": 1, "m": 1, "s": -2}), "Pa": BaseUnit({"kg": 1, "m": -1, "s": -2}),
    "J": BaseUnit({"kg": 1, "m": 2, "s": -2}), "W": BaseUnit({"kg": 1, "m": 2, "s": -3}),
    "C": BaseUnit({"s": 1, "A": 1}), "V": BaseUnit({"kg": 1, "m": 2, "s": -3, "A": -1}),
    "F": BaseUnit({"kg": -1, "m": -2, "s": 4, "A": 2}), "Ohm": BaseUnit({"kg": 1, "m": 2, "s": -3, "A": -2}),
    "S": BaseUnit({"kg": -1, "m": -2, "s": 3, "A": 2}), "Wb": BaseUnit({"kg": 1, "m": 2, "s": -2, "A": -1}),
    "T": BaseUnit({"kg": 1, "s": -2, "A": -1}), "H": BaseUnit({"kg": 1, "m": 2, "s": -2, "A": -2}),
    "Bq": BaseUnit({"s": -1}), "Gy": BaseUnit({"m": 2, "s": -2}), "Sv": BaseUnit({"m": 2, "s": -2}),
    "kat": BaseUnit({"mol": 1, "s": -1}),
    # the imperial units of the winged cone's model
    "ft": BaseUnit({"m": 1}, FOOT), "slug": BaseUnit({"kg": 1}, SLUG),
    "lbf": BaseUnit({"kg": 1, "m": 1, "s": -2}, POUND_FORCE),
}
_ATOM = r"[^./()\s]*[^./()\s\d-]"   # not ending in a digit or '-': those begin the exponent
_TERM = re.compile(f"({_ATOM})(-?[1-9][0-9]*)?")
GRAMMAR = ("atoms with an optional integer exponent joined by '.', at most one '/' with every atom after it below "
           "the line: 'N.m.s/rad', 'kg.m2', '1/s2'")


def terms(name):
    """The (atom, exponent) terms of ``name`` in writing order: the grammar alone, no atom looked up."""
    numerator, slash, denominator = name.partition("/")
    if denominator.startswith("(") and denominator.endswith(")"):
        denominator = denominator[1:-1]
    parts = [] if numerator == "1" else [(numerator, 1)]
    if slash:
        parts.append((denominator, -1))
    found = []
    for part, sign in parts:
        for token in part.split("."):
            match = _TERM.fullmatch(token)
            if match is None:
                raise UnitError(f"{name!r} is not a unit name: {token!r} is not an atom ({GRAMMAR})")
            found.append((match[1], sign * int(match[2] or 1)))
    return found


def parse(name, declared=None):
    """The :class:`BaseUnit` of ``name``; ``declared`` {atom: BaseUnit}: a description's own units.
    :class:`UnitError` for a name out of the grammar or an atom neither known nor declared."""
    declared = declared or {}
    if name in declared:  # alone, a declared unit keeps its offset
        return declared[name]
    exponents, above, below = dict.fromkeys(BASES, 0), 1.0, 1.0
    for atom, power in terms(name):
        unit = ATOMS.get(atom) or declared.get(atom)
        if unit is None:
            where = "" if atom == name else f"{name!r}: "
            raise UnitError(f"{where}{atom!r} is not a unit the build knows (its atoms: {', '.join(ATOMS)})", atom)
        for base, k in unit.exponents.items():
            exponents[base] += k * power
        # in a product an atom counts by its factor alone (a rate or a ratio of an offset unit has no offset);
        # the factors above and below the line apart: 'lbf/ft2' is POUND_FORCE / FOOT**2 to the last bit
        if power > 0:
            above *= unit.factor ** power
        else:
            below *= unit.factor ** -power
    return BaseUnit({base: k for base, k in exponents.items() if k}, above / below)


def product(*powers):
    """The name of the product of the (name, power) pairs, each atom's terms merged, in writing order:
    ``product(("ft/s", 1), ("s", -3))`` is 'ft/s4', ``product(("rad/s2", 1), ("N.m", -1))`` 'rad/s2.N.m'."""
    merged = {}
    for name, power in powers:
        for atom, k in terms(name):
            merged[atom] = merged.get(atom, 0) + k * power

    def side(sign):
        return ".".join(atom + ("" if abs(k) == 1 else str(abs(k))) for atom, k in merged.items() if k * sign > 0)

    above, below = side(1) or "1", side(-1)
    return f"{above}/{below}" if below else above


def same(a, b, declared=None):
    """Whether the names ``a`` and ``b`` are one unit (exponents, factor, offset), however spelt: 'N.m', 'J'."""
    x, y = parse(a, declared), parse(b, declared)
    # one unit's factor built in another order ('lbf.ft.slug', 'slug.ft.lbf') may differ in its last bit
    return x.exponents == y.exponents and math.isclose(x.factor, y.factor, rel_tol=1e-12) and x.offset == y.offset


def check_declarable(name):
    """Refuse a name a description cannot declare: it must be one atom, and not one the build knows."""
    if name in ATOMS:
        raise UnitError(f"{name!r} is a unit the build knows already: leave it out")
    if not re.fullmatch(_ATOM, name):
        raise UnitError(f"{name!r} cannot be declared: a declared unit is one atom (no '.', '/', parentheses or "
                        f"spaces, not ending in a digit or '-') that names built from it ('{name}/s') read back")
