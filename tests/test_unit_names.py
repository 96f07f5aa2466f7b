"""Unit names: the grammar's BaseUnits against hand-computed ones, the units a controller description declares,
the controller's units by dimensional analysis on descriptions of mixed units, and the exported FMUs'
UnitDefinitions (pythonfmu and native: the same units, each defined with its BaseUnit, fmpy validate clean).
"""
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from hypersonic_cosim.builder.units import lookup
from hypersonic_cosim.fmu_controller.description import DescriptionError, parse_description
from hypersonic_cosim.fmu_controller.variables import controller_table, per_second
from hypersonic_cosim.fmu_runtime.units import BASES, UnitError, parse, product, same

FOOT, SLUG, POUND_FORCE = 0.3048, 14.593902937206364, 4.4482216152605   # m, kg, N (exact by definition)


@pytest.mark.parametrize("name, exponents, factor", [
    ("N.m", {"kg": 1, "m": 2, "s": -2}, 1.0),
    ("kg.m2", {"kg": 1, "m": 2}, 1.0),
    ("N.m.s/rad", {"kg": 1, "m": 2, "s": -1, "rad": -1}, 1.0),
    ("N.m/rad", {"kg": 1, "m": 2, "s": -2, "rad": -1}, 1.0),
    ("rad/s2", {"s": -2, "rad": 1}, 1.0),
    ("1/s", {"s": -1}, 1.0),
    ("s-1", {"s": -1}, 1.0),
    ("1/(kg.m2)", {"kg": -1, "m": -2}, 1.0),
    ("1/kg.m2", {"kg": -1, "m": -2}, 1.0),               # after '/', every atom is below the line
    ("ft/s3.rad", {"m": 1, "s": -3, "rad": -1}, FOOT),
    ("slug.ft2", {"kg": 1, "m": 2}, 1.3558179483314004),  # = lbf ft s2 (NIST SP 811: 1.355 818 kg m2)
    ("lbf/ft2", {"kg": 1, "m": -1, "s": -2}, 47.880258980335840),   # NIST SP 811: 47.880 26 Pa
    ("W", {"kg": 1, "m": 2, "s": -3}, 1.0),
    ("V.A", {"kg": 1, "m": 2, "s": -3}, 1.0),             # a watt
    ("Ohm", {"kg": 1, "m": 2, "s": -3, "A": -2}, 1.0),
    ("1", {}, 1.0),
])
def test_a_name_reads_into_its_hand_computed_base_unit(name, exponents, factor):
    unit = parse(name)
    assert unit.exponents == exponents and unit.offset == 0.0
    assert unit.factor == pytest.approx(factor, rel=1e-15)
    assert list(unit.exponents) == [b for b in BASES if b in exponents]  # FMI's order


#: the closed catalogue the build knew before the grammar, written out: every name must read to the same
CATALOGUE = {
    "1": ({}, 1.0), "s": ({"s": 1}, 1.0), "1/s": ({"s": -1}, 1.0), "1/s2": ({"s": -2}, 1.0),
    "1/s3": ({"s": -3}, 1.0), "ft": ({"m": 1}, FOOT), "ft2": ({"m": 2}, FOOT**2), "ft/s": ({"m": 1, "s": -1}, FOOT),
    "ft/s2": ({"m": 1, "s": -2}, FOOT), "ft/s3": ({"m": 1, "s": -3}, FOOT), "ft/s4": ({"m": 1, "s": -4}, FOOT),
    "ft/s5": ({"m": 1, "s": -5}, FOOT), "rad": ({"rad": 1}, 1.0), "rad/s": ({"rad": 1, "s": -1}, 1.0),
    "1/rad": ({"rad": -1}, 1.0), "slug": ({"kg": 1}, SLUG), "slug.ft2": ({"kg": 1, "m": 2}, SLUG * FOOT**2),
    "lbf": ({"kg": 1, "m": 1, "s": -2}, POUND_FORCE),
    "lbf/ft2": ({"kg": 1, "m": -1, "s": -2}, POUND_FORCE / FOOT**2),
    "kg": ({"kg": 1}, 1.0), "m": ({"m": 1}, 1.0), "m/s": ({"m": 1, "s": -1}, 1.0), "m/s2": ({"m": 1, "s": -2}, 1.0),
    "m/s3": ({"m": 1, "s": -3}, 1.0), "m/s4": ({"m": 1, "s": -4}, 1.0), "N": ({"kg": 1, "m": 1, "s": -2}, 1.0),
    "N/s": ({"kg": 1, "m": 1, "s": -3}, 1.0), "N/m": ({"kg": 1, "s": -2}, 1.0),
    "N/m3": ({"kg": 1, "m": -2, "s": -2}, 1.0), "N.s/m": ({"kg": 1, "s": -1}, 1.0),
}


@pytest.mark.parametrize("name", sorted(CATALOGUE))
def test_every_unit_of_the_old_catalogue_reads_to_its_exponents_and_factor(name):
    exponents, factor = CATALOGUE[name]
    assert parse(name) == (exponents, factor, 0.0)  # the factor to the last bit


def test_the_display_units_are_kept():
    degrees = 180.0 / math.pi
    assert lookup("rad").display == (("deg", degrees, 0.0),)
    assert lookup("rad/s").display == (("deg/s", degrees, 0.0),)
    assert lookup("rad/s2").display == () and lookup("N.m").display == ()


@pytest.mark.parametrize("name, message", [
    ("furlong", "'furlong' is not a unit the build knows (its atoms: kg, m, s,"),
    ("N.m/furlong2", "'N.m/furlong2': 'furlong' is not a unit the build knows"),
    ("m//s", "'m//s' is not a unit name: '/s' is not an atom"),
    ("m0", "'m0' is not a unit name: 'm0' is not an atom"),
    ("1.m", "'1.m' is not a unit name: '1' is not an atom"),
    ("m/", "'m/' is not a unit name: '' is not an atom"),
    ("m s", "'m s' is not a unit name"),
    ("", "'' is not a unit name"),
])
def test_a_name_out_of_the_grammar_is_refused_naming_the_part(name, message):
    with pytest.raises(UnitError) as error:
        parse(name)
    assert str(error.value).startswith(message)


def test_derived_names_are_canonical_and_read_back():
    assert [per_second(u, k) for u, k in (("ft/s", 3), ("1", 1), ("rad/s", 1), ("N", 1), ("N.s/m", 1), ("m", 0))] \
        == ["ft/s4", "1/s", "rad/s2", "N/s", "N/m", "m"]
    assert product(("rad/s2", 1), ("N.m", -1)) == "rad/s2.N.m"
    assert product(("ft/s4", 1), ("rad", -1)) == "ft/s4.rad"
    assert product(("m/s2.N", 1), ("m/s", -1), ("s", -1), ("N", -1)) == "1/s2.N2"
    for name, exponents in (("rad/s2.N.m", {"kg": -1, "m": -2, "rad": 1}), ("ft/s4.rad", {"m": 1, "s": -4, "rad": -1}),
                            ("1/s2.N2", {"kg": -2, "m": -2, "s": 2})):
        assert parse(name).exponents == exponents


def test_units_are_compared_by_dimension_and_factor_not_spelling():
    assert same("N.m", "J") and same("kg.m2/s2", "N.m") and same("rad/s2.N.m", "rad/(s2.J)")
    assert not same("N.m", "N.m/rad") and not same("ft", "m") and not same("Hz", "rad/s")


# -- a description's own units ---------------------------------------------------------------------------------

#: a two-link arm: joint angles of relative degree 2, joint torques (the second spelt in base units)
ARM = """
model_name = "TwoLinkArm"
{units}
[[outputs]]
name = "q1"
unit = "rad"
relative_degree = 2

[[outputs]]
name = "q2"
unit = "{q2_unit}"
relative_degree = 2

[[commands]]
name = "tau1"
unit = "N.m"
min = -20.0
max = 20.0
rate_limit = 100.0

[[commands]]
name = "tau2"
unit = "{tau2_unit}"
min = -20.0
max = 20.0

[[network_inputs]]
name = "q1"
unit = "rad"
centre = 0.0
half_width = 1.0

[[network_inputs]]
name = "q2"
unit = "{q2_unit}"
centre = 0.0
half_width = 1.0

[[network_inputs]]
name = "p_supply"
unit = "psi"
centre = 3000.0
half_width = 500.0

[[network_inputs]]
name = "T_oil"
unit = "degF"
centre = 120.0
half_width = 40.0

[design]
lambda = [2.0, 2.0]
k_f = [20.0, 20.0]
k_pd = 2.0
sigma_v = 0.2
sigma_f = 0.2
sigma_mu = 2.0
delta_mu = 0.05
Delta = 0.05
b = 0.4
eps_mu = 0.05
Phi = 0.05
k_mu = 0.5
mu_initial = 1.0
f_width = 0.5
mu_width = 0.5
hysteresis_initial = 1
"""
#: hydraulic supply pressure and oil temperature: units the grammar does not know, declared
UNITS = """
[units."psi"]
kg = 1
m = -1
s = -2
factor = 6894.757293168361

[units."degF"]
K = 1
factor = 0.5555555555555556
offset = 255.3722222222222
"""
PSI = ({"kg": 1, "m": -1, "s": -2}, 6894.757293168361, 0.0)
DEGF = ({"K": 1}, 0.5555555555555556, 255.3722222222222)


def _arm(q2_unit="rad", tau2_unit="kg.m2/s2", units=UNITS):
    return ARM.format(q2_unit=q2_unit, tau2_unit=tau2_unit, units=units)


def _read(text):
    return parse_description(tomllib.loads(text), "arm.toml")


def test_declared_units_are_read_and_named_units_use_them():
    description = _read(_arm())
    assert description.units == {"psi": PSI, "degF": DEGF}
    assert parse("psi/s", description.units) == ({"kg": 1, "m": -1, "s": -3}, 6894.757293168361, 0.0)
    # alone a declared unit keeps its offset; a rate of it has none (value_SI' = factor value')
    assert parse("degF", description.units) == DEGF
    assert parse("degF/s", description.units) == ({"s": -1, "K": 1}, 0.5555555555555556, 0.0)


@pytest.mark.parametrize("change, message", [
    (('unit = "psi"', 'unit = "bar"'), "network_inputs[3].unit: 'bar' is not a unit the build knows (its atoms: "),
    (('unit = "psi"', 'unit = "bar"'), """; declare it: [units."bar"] with its exponents of kg, m, s, A, K, mol, cd, """
                                       "rad (integers) and factor to SI"),
    (('unit = "N.m"', 'unit = "N.m/furlong"'), "commands[1].unit: 'N.m/furlong': 'furlong' is not a unit the build "
                                               """knows (its atoms: kg, m,"""),
    (('unit = "N.m"', 'unit = "N..m"'), "commands[1].unit: 'N..m' is not a unit name: '' is not an atom"),
    (("s = -2\n", "s = -2\nkgs = 1\n"), """units."psi".kgs: unknown key (allowed: kg, m, s, A, K, mol, cd, rad, """
                                        "factor, offset)"),
    (("m = -1", "m = -1.0"), """units."psi".m: -1.0 must be an integer exponent"""),
    (("m = -1", "m = true"), """units."psi".m: True must be an integer exponent"""),
    (("factor = 6894.757293168361", "factor = 0.0"), """units."psi".factor: 0.0 must be non-zero"""),
    (("factor = 6894.757293168361", "factor = inf"), """units."psi".factor: inf must be a finite number"""),
    (("offset = 255.3722222222222", "offset = nan"), """units."degF".offset: nan must be a finite number"""),
    (('[units."psi"]', '[units."N"]'), """units."N": 'N' is a unit the build knows already: leave it out"""),
    (('[units."psi"]', '[units."lbf.in"]'), """units."lbf.in": 'lbf.in' cannot be declared: a declared unit is one """
                                            "atom"),
    (('[units."psi"]', '[units."psi2"]'), """units."psi2": 'psi2' cannot be declared"""),
])
def test_a_unit_neither_known_nor_declared_or_a_bad_declaration_is_refused_naming_the_key(change, message):
    old, new = change
    text = _arm()
    assert old in text
    with pytest.raises(DescriptionError) as error:
        _read(text.replace(old, new, 1))
    assert str(error.value).startswith("arm.toml: ") and message in str(error.value), str(error.value)


def test_units_must_be_a_table_of_units():
    with pytest.raises(DescriptionError, match=r"arm.toml: units: must be a table of units"):
        _read(_arm(units='units = "psi"'))


# -- dimensional analysis of the controller's units on descriptions of mixed units ---------------------------------

def _times(*units):
    """The product of (exponents, factor) pairs."""
    exponents, factor = dict.fromkeys(BASES, 0), 1.0
    for unit_exponents, unit_factor in units:
        for base, k in unit_exponents.items():
            exponents[base] += k
        factor *= unit_factor
    return {base: k for base, k in exponents.items() if k}, factor


def _power(unit, k):
    return {base: k * e for base, e in unit[0].items()}, unit[1] ** k


SECOND = ({"s": 1}, 1.0)


def _common(units):
    """The unit every channel has (dimension and factor), or None: a plain number."""
    first = units[0]
    return first if all(u[0] == first[0] and u[1] == pytest.approx(first[1], rel=1e-12) for u in units) else None


def _expected(description):
    """(exponents, factor) of each variable that carries the loop's units, from the paper's equations (None: a
    plain number). y_i^(r_i) = f_i + (B u)_i (2.1): B takes u_i to y_i^(r_i), and S^T B S = mu ||S||^2 (Lemma 1)
    makes mu one scalar in units of y_i^(r_i) per u_i, the same in every channel or none."""
    expected, surfaces, gains, commands = {}, [], [], []
    for o, c in zip(description.outputs, description.commands):
        y, u = (parse(unit, description.units)[:2] for unit in (o.unit, c.unit))
        S = _times(y, _power(SECOND, 1 - o.relative_degree))            # S_i = (d/dt + lambda)^(r-1) e_i (2.2)
        f = _times(S, _power(SECOND, -1))
        expected.update({f"S_{o.name}": S, f"v_{o.name}": f, f"f_a_{o.name}": f,
                         f"{c.name}_rate_limit": _times(u, _power(SECOND, -1))})
        surfaces.append(S)
        gains.append(_times(f, _power(u, -1)))
        commands.append(u)
    S, mu, u = _common(surfaces), _common(gains), _common(commands)
    expected.update({"S_norm": S, "Phi": S, "u_bar": u,                  # u = u_bar S_1, S_1 a number (4.4)
                     **dict.fromkeys(("mu_a", "mu_c", "b", "delta_mu", "Delta", "eps_mu", "mu_initial"), mu),
                     # theta_mu' = k_mu ||S|| u_bar g_mu, theta_mu in units of mu (4.7)
                     "k_mu": None if None in (S, mu, u) else _times(mu, _power(S, -1), _power(SECOND, -1),
                                                                    _power(u, -1)),
                     "k_pd": ({"s": -1}, 1.0)})                          # k_PD ||S|| adds to S_e^T f (4.5)
    return expected


@pytest.mark.parametrize("q2_unit, tau2_unit, mu_unit", [
    ("rad", "kg.m2/s2", "rad/s2.N.m"),  # revolute joints: mu in rad/s2 per N.m = rad kg-1 m-2, however tau2 is spelt
    ("m", "N", None),                   # a prismatic second joint: rad/s2 per N.m against m/s2 per N
    ("rad", "lbf.ft", None),            # the same dimension, another factor
])
def test_the_controllers_units_follow_the_equations_on_a_description_of_mixed_units(q2_unit, tau2_unit, mu_unit):
    description = _read(_arm(q2_unit, tau2_unit))
    table = {v.name: v for v in controller_table(description).table}
    expected = _expected(description)
    declared = {name: (table[name].unit, parse(table[name].unit, description.units)[:2]) for name in expected}
    wrong = {name: (declared[name], d) for name, d in expected.items()
             if (declared[name][0] != "1" if d is None else _common([declared[name][1], d]) is None)}
    assert not wrong, wrong
    assert table["mu_a"].unit == (mu_unit or "1")
    mixed = "(numeric: the channels' units differ)"
    for name in ("mu_a", "mu_c", "b", "delta_mu", "Delta", "eps_mu", "mu_initial", "k_mu"):
        assert table[name].description.endswith(mixed) == (mu_unit is None), name
    # the declared units pass to the network inputs' rows, their rates to the rate limits
    assert (table["p_supply"].unit, table["net_scale[4]"].unit, table["tau1_rate_limit"].unit) == \
        ("psi", "degF", "N.m/s")


def test_a_unit_of_another_factor_is_no_common_unit():
    table = {v.name: v for v in controller_table(_read(_arm("rad", "lbf.ft"))).table}
    assert table["u_bar"].unit == "1" and table["u_bar"].description.endswith("(numeric: the commands' units differ)")
    assert table["S_norm"].unit == "rad/s"   # the surfaces still agree


# -- the exported FMUs' UnitDefinitions ------------------------------------------------------------------------------

COMMAND = str(Path(sys.executable).with_name("hypersonic-cosim"))


@pytest.fixture(scope="module")
def arm_fmus(tmp_path_factory):
    """The arm's export as the pythonfmu FMU and as the native source FMU (compiled once, here)."""
    fmus = {}
    for kind, options in (("pythonfmu", ["--pythonfmu"]), ("native", [])):
        folder = tmp_path_factory.mktemp(f"arm_{kind}")
        path = folder / "arm.toml"
        path.write_text(_arm())
        done = subprocess.run([COMMAND, "export-controller", str(path), "--out", str(folder), *options],
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr
        fmus[kind] = folder / "TwoLinkArm.fmu"
    return fmus


def _units(fmu):
    md = read_model_description(str(fmu))
    definitions = {u.name: u.baseUnit for u in md.unitDefinitions}
    return {v.name: v.unit for v in md.modelVariables if v.type == "Real"}, definitions


def test_the_exports_define_every_unit_they_use_with_its_base_unit(arm_fmus):
    declared = _read(_arm()).units
    variables = {}
    for kind, fmu in arm_fmus.items():
        assert validate_fmu(str(fmu)) == [], kind
        variables[kind], definitions = _units(fmu)
        assert set(definitions) == set(variables[kind].values()), kind  # every unit used, defined, and no other
        for name, base in definitions.items():
            unit = parse(name, declared)
            written = ({b: getattr(base, b) for b in BASES if getattr(base, b)}, base.factor, base.offset)
            assert written == (unit.exponents, pytest.approx(unit.factor, rel=1e-15), unit.offset), name
    assert variables["native"] == variables["pythonfmu"]
    units = variables["native"]
    assert (units["mu_a"], units["b"], units["u_bar"], units["k_mu"], units["f_a_q1"]) == \
        ("rad/s2.N.m", "rad/s2.N.m", "N.m", "1/s2.N2.m2", "rad/s2")
    definitions = _units(arm_fmus["native"])[1]
    assert (definitions["rad/s2.N.m"].kg, definitions["rad/s2.N.m"].m, definitions["rad/s2.N.m"].rad) == (-1, -2, 1)
    assert (definitions["degF"].K, definitions["degF"].offset) == (1, 255.3722222222222)
