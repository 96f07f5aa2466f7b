"""A toy plant package, added the way docs/adding-a-plant.md says: a first-order lag y' = (u - y) / tau."""
from importlib.util import find_spec

if find_spec(f"{__name__}.fmi") is None:  # a checkout or the product, not a built FMU: no copy of the runtime
    from hypersonic_cosim.fmu_runtime import lend
    lend(__name__)
