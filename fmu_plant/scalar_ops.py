"""The elementary functions the equations of motion are written in.

The equations in :mod:`fmu_plant.dynamics` are written once, over an ``ops``
namespace, so that the same source is evaluated with floats (this module, the
simulation's fast path) and with sympy symbols (:mod:`hypersonic_cosim.builder.derive`, which
derives the output derivatives from it). There is no second copy of the
physics to drift out of step.
"""
from math import cos, exp, sin  # noqa: F401  (re-exported as the float ops)


def where(condition, if_true, if_false):
    """``if_true`` where ``condition`` holds, else ``if_false`` (float version)."""
    return if_true if condition else if_false
