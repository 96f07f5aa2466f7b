"""Two masses with cubic coupling springs: a second plant of the paper's class, for the controller exporter.

M q'' = u - K q - k3 (q1 - q2)^3 [1, -1] - C q' - g sin(q): y = (q1, q2), both of
relative degree 2, B = M^-1 symmetric positive definite (Assumption 1 with
b = lambda_min(M^-1)). The core (:mod:`fmu_masses.model`) is plain Python;
``adapter.py`` is its FMU.
"""
from importlib.util import find_spec

if find_spec(f"{__name__}.fmi") is None:  # a checkout or the product, not a built FMU: no copy of the runtime
    from hypersonic_cosim.fmu_runtime import lend
    lend(__name__)
