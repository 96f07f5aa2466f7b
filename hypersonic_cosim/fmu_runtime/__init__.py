"""What every project FMU shares: the variable-table row and the table-driven pythonfmu slave.

Each FMU package imports this package as its subpackage ``fmi`` (``from .fmi.table import Variable``).
Inside a built FMU that is a copy, put there by the build (:mod:`hypersonic_cosim.builder.compiled`), so
that every FMU has its own module names (``fmu_plant.fmi.slave``, ``fmu_controller.fmi.slave``): pythonfmu
FMUs in one process share ``sys.modules``, and FMUs built from different versions of this project must not
pick up each other's copy. In a checkout or the installed product there is no copy: the package's
``__init__`` calls :func:`lend`, and ``hypersonic_cosim.fmu_plant.fmi`` is this package.
"""
import sys
import types

#: the runtime's modules a model core may import (pure Python, no state): one module object for every package
SHARED = ("table", "toml_file", "units")


def lend(package):
    """Make this runtime the subpackage ``fmi`` of the FMU package ``package``, which carries no copy of it.

    ``table``, ``toml_file`` and ``units`` are this package's own modules (one ``Variable`` class, one
    ``UnitError`` everywhere); a module imported later (``slave``, which imports pythonfmu) loads on first use
    as the package's own module, as it does inside an FMU.
    """
    import importlib
    alias = types.ModuleType(f"{package}.fmi", __doc__)
    alias.__path__ = list(__path__)
    alias.__package__ = alias.__name__
    for name in SHARED:
        module = importlib.import_module(f".{name}", __name__)
        setattr(alias, name, module)
        sys.modules[f"{alias.__name__}.{name}"] = module
    sys.modules[alias.__name__] = alias
    sys.modules[package].fmi = alias
