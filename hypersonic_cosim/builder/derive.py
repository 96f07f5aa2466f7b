"""Derive the plant's output derivatives symbolically and write them as Python.

Run ``python -m hypersonic_cosim.builder.derive`` (needs the ``derive`` extra: sympy) after any
change to :mod:`hypersonic_cosim.fmu_plant.dynamics` or :mod:`hypersonic_cosim.fmu_plant.aerodynamics`; it rewrites
:mod:`hypersonic_cosim.fmu_plant._derivatives_generated` and its Cython declarations
``_derivatives_generated.pxd`` (every local a C double, or a C truth value for a
condition: the compiled functions the FMU ships, :mod:`hypersonic_cosim.builder.compiled`, then
do their arithmetic on C doubles, the same operations as Python's in the same
order). A test regenerates both and compares, so the committed files cannot
drift from the equations of motion.

What is derived, from the one source :func:`hypersonic_cosim.fmu_plant.dynamics.rates` (F):

* the Lie derivatives of the outputs along F: V', V'' and h', h'', h'''
  (inputs do not appear in them: V has relative degree 3, h relative degree 4);
* the input-output form [V''' ; h''''] = f(x) + B(x) u: f is the third/fourth
  Lie derivative at u = 0, B its (constant in u) Jacobian with respect to u;
* the Jacobians dF/dx and dF/du of the linearisation;
* F itself, for the native plant's C (:mod:`hypersonic_cosim.builder.derive_c`).
"""
import sys
import types

import sympy
from sympy.printing.pycode import PythonCodePrinter

from hypersonic_cosim.fmu_plant.aerodynamics import COEFFICIENT_SETS
from hypersonic_cosim.fmu_plant.dynamics import INPUT_NAMES, STATE_NAMES, forces, rates
from hypersonic_cosim.fmu_plant.vehicle import VehicleParameters
from hypersonic_cosim.registry import package

GENERATED = package("fmu_plant").folder() / "_derivatives_generated.py"
DECLARATIONS = GENERATED.with_suffix(".pxd")
PARAMETER_NAMES = tuple(n for n in VehicleParameters.__dataclass_fields__ if n != "coefficient_set")

SYMPY_OPS = types.SimpleNamespace(
    sin=sympy.sin, cos=sympy.cos, exp=sympy.exp,
    where=lambda condition, if_true, if_false: sympy.Piecewise((if_true, condition), (if_false, True)),
)


def _lie(expression, field, states):
    """Derivative of ``expression`` along the vector field ``field``."""
    return sum(sympy.diff(expression, s) * f for s, f in zip(states, field))


def derive(coefficient_set):
    """The symbolic expressions, as a dict of name -> list of expressions."""
    x = sympy.symbols(STATE_NAMES, real=True)
    u = sympy.symbols(INPUT_NAMES, real=True)
    p = types.SimpleNamespace(coefficient_set=coefficient_set,
                              **{n: sympy.Symbol(n, positive=True) for n in PARAMETER_NAMES})
    field = rates(x, u, p, SYMPY_OPS)
    V_1 = field[0]
    V_2 = _lie(V_1, field, x)
    V_3 = _lie(V_2, field, x)
    h_1 = field[2]
    h_2 = _lie(h_1, field, x)
    h_3 = _lie(h_2, field, x)
    h_4 = _lie(h_3, field, x)
    lift, drag, thrust, _, mach, qbar = forces(x, u, p, SYMPY_OPS)
    free_of_inputs = (V_1, V_2, h_1, h_2, h_3, mach, qbar, lift, drag, thrust)
    if any(e.has(*u) for e in free_of_inputs):
        raise AssertionError("an output derivative below the relative degree, or a reported force, depends on the "
                             "inputs")
    at_zero_input = dict(zip(u, (0, 0)))
    top = (V_3, h_4)
    return {
        "outputs": list(free_of_inputs),
        "io_form": [e.subs(at_zero_input) for e in top]
                   + [sympy.diff(e, ui) for e in top for ui in u],
        "jacobians": [sympy.diff(fi, xi) for fi in field for xi in x]
                     + [sympy.diff(fi, ui) for fi in field for ui in u],
        "rates": list(field),  # the native plant's C (builder.derive_c); the Python core has dynamics.rates
    }


class _FloatExactPrinter(PythonCodePrinter):
    """Prints floats with repr (17 digits), not sympy's 15, so constants keep every bit."""

    def _print_Float(self, expr):
        return repr(float(expr))


def _reduced(expressions):
    return sympy.cse(expressions, symbols=sympy.numbered_symbols("t"))


def _function_source(name, expressions, arguments, docstring):
    """Python source of one function that evaluates ``expressions`` with common subexpressions."""
    printer = _FloatExactPrinter({"fully_qualified_modules": False})
    replacements, reduced = _reduced(expressions)
    lines = [f"def {name}({', '.join(arguments)}, p):", f'    """{docstring}"""',
             f"    {', '.join(STATE_NAMES)} = x"]
    if "u" in arguments:
        lines.append(f"    {', '.join(INPUT_NAMES)} = u")
    lines.append(f"    {', '.join(PARAMETER_NAMES)} = "
                 + ", ".join(f"p.{n}" for n in PARAMETER_NAMES))
    lines += [f"    {symbol} = {printer.doprint(value)}" for symbol, value in replacements]
    lines.append("    return (" + ", ".join(printer.doprint(e) for e in reduced) + ",)")
    return "\n".join(lines)


def _function_declaration(name, expressions, arguments):
    """Cython declaration of the function :func:`_function_source` writes: the types of its locals."""
    replacements, _ = _reduced(expressions)
    names = [*STATE_NAMES, *(INPUT_NAMES if "u" in arguments else ()), *PARAMETER_NAMES]
    types_of = [f"{n}=cython.double" for n in names]
    types_of += [f"{symbol}=cython.{'bint' if isinstance(value, sympy.logic.boolalg.Boolean) else 'double'}"
                 for symbol, value in replacements]
    return f"@cython.locals({', '.join(types_of)})\ncpdef tuple {name}({', '.join(arguments)}, p)"


_DOCS = {
    "outputs": ("x", "(V', V'', h', h'', h''') in (ft/s^2, ft/s^3, ft/s, ft/s^2, ft/s^3), then (Mach, qbar, lift, "
                     "drag, thrust) in (-, lbf/ft^2, lbf, lbf, lbf): the plant's outputs beyond its state."),
    "io_form": ("x", "(f_V, f_h, b11, b12, b21, b22) of [V''', h''''] = f(x) + B(x) [beta_c, delta_e]."),
    "jacobians": ("x, u", "dF/dx (7x7, row-major) then dF/du (7x2, row-major) of F = rates(x, u)."),
}


def _functions():
    for coefficient_set in COEFFICIENT_SETS:
        expressions = derive(coefficient_set)
        for kind, (arguments, docstring) in _DOCS.items():
            yield f"{coefficient_set}_{kind}", expressions[kind], arguments.split(", "), docstring


def generate():
    """The whole generated module as a string."""
    parts = ['"""Generated by ``python -m hypersonic_cosim.builder.derive`` from fmu_plant.dynamics: do not edit."""',
             "from math import cos, exp, sin  # noqa: F401", ""]
    for name, expressions, arguments, docstring in _functions():
        parts += ["", _function_source(name, expressions, arguments, docstring), ""]
    parts += ["", "FUNCTIONS = {", *(f'    ("{c}", "{k}"): {c}_{k},' for c in COEFFICIENT_SETS for k in _DOCS), "}", ""]
    return "\n".join(parts)


def generate_declarations():
    """The generated module's Cython declarations (``_derivatives_generated.pxd``) as a string."""
    parts = ["# Generated by ``python -m hypersonic_cosim.builder.derive`` with _derivatives_generated.py: no edits.",
             "# Read by Cython only (hypersonic_cosim.builder.compiled): the locals' C types.", "cimport cython", ""]
    for name, expressions, arguments, _ in _functions():
        parts += [_function_declaration(name, expressions, arguments), ""]
    return "\n".join(parts)


if __name__ == "__main__":
    GENERATED.write_text(generate())
    DECLARATIONS.write_text(generate_declarations())
    sys.stdout.write(f"wrote {GENERATED} and {DECLARATIONS}\n")
