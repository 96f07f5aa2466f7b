"""The project's FMU packages, one record each: everything that treats them alike reads this table.

An FMU package is a folder at the project's root (``fmu_plant/``, ...): an FMU's own source, installed as
``hypersonic_cosim.<name>`` and shipped inside its FMUs as the top-level package ``<name>``. What derives
from :data:`PACKAGES`: the packaging (``setup.py`` maps each folder into the one installed package, with its
data files), the build list (:mod:`hypersonic_cosim.builder.systems`), the step loops compiled by Cython
(:mod:`hypersonic_cosim.builder.compiled`), and the tests of units and of the compiled cores. A test checks
that every ``fmu_*`` folder of the project is here. Adding a plant FMU: ``docs/adding-a-plant.md``.

Pure data, no import beyond the standard library: ``setup.py`` reads this file before anything is installed.
"""
import importlib.util
from dataclasses import dataclass
from pathlib import Path

#: the one installed package; an FMU package ``fmu_x`` is its subpackage ``hypersonic_cosim.fmu_x``
PRODUCT = "hypersonic_cosim"


@dataclass(frozen=True)
class PythonFmu:
    """An FMU pythonfmu builds from the package's adapter module, which defines the class ``model_name``."""
    model_name: str
    #: ``module:NAME`` in the package: the FMU's variable table (a sequence of fmu_runtime.table.Variable)
    variables: str
    #: ``module:NAME`` in the package: the core's parameter record (a dataclass; its defaults must all be
    #: FMU parameters, the build checks it)
    parameters: str
    adapter: str = "adapter"


@dataclass(frozen=True)
class FmuPackage:
    """One FMU package: where it is, what it builds, what a communication step of its FMUs runs."""
    name: str
    summary: str
    #: modules a communication step runs, compiled by Cython beside their sources (``fmi.slave`` is the
    #: package's copy of the runtime); tests/test_compiled_cores.py checks that a step calls nothing else
    step_loop: tuple = ()
    #: FMUs built from the package's adapter
    fmus: tuple = ()
    #: controller descriptions in the package's ``descriptions/`` exported as FMUs (the controller package)
    descriptions: tuple = ()
    #: FMUs of C sources (source FMUs compiled for this platform) built from the package's ``sources/``
    native_fmus: tuple = ()
    #: files beside the modules that the package needs (installed with it), as globs relative to it
    package_data: tuple = ()
    #: the folder that holds the package's folder; None: the project's (found through the installed package)
    root: Path | None = None

    @property
    def import_name(self):
        """The package's name in this process: ``hypersonic_cosim.<name>``, or ``<name>`` for a package of
        a folder of its own (``root`` set: a plant added outside the project, which is on sys.path)."""
        return self.name if self.root is not None else f"{PRODUCT}.{self.name}"

    def folder(self):
        """The package's folder: in a checkout the project's ``<name>/``, installed the package's own."""
        if self.root is not None:
            return Path(self.root) / self.name
        spec = importlib.util.find_spec(self.import_name)
        if spec is None or not spec.submodule_search_locations:
            raise LookupError(f"{self.import_name} is not installed: install the project (pip install -e .)")
        return Path(next(iter(spec.submodule_search_locations)))

    def load(self, reference):
        """The object ``module:NAME`` of the package (a variable table, a parameter record class)."""
        module, _, attribute = reference.partition(":")
        return getattr(importlib.import_module(f"{self.import_name}.{module}"), attribute)


PACKAGES = (
    FmuPackage("fmu_plant", "the winged-cone hypersonic vehicle, longitudinal, with second-order engine",
               step_loop=("adapter", "fmi.slave", "simulation", "dynamics", "aerodynamics", "atmosphere",
                          "scalar_ops", "actuators", "sensors", "derivatives", "_derivatives_generated"),
               fmus=(PythonFmu("HypersonicPlant", "variables:VARIABLES", "configuration:PlantConfiguration"),),
               package_data=("_derivatives_generated.pxd",)),
    FmuPackage("fmu_controller", "the robust adaptive sliding controller (Xu & Mirmirani), for any description",
               step_loop=("adapter", "fmi.slave", "controller", "network", "surfaces", "switching", "reductions",
                          "control_law", "adaptation", "differentiator"),
               descriptions=("winged_cone.toml", "coupled_masses.toml"), package_data=("descriptions/*.toml",)),
    FmuPackage("fmu_reference", "reference commands with their exact derivatives, for any description",
               step_loop=("adapter", "fmi.slave", "commands", "signals"),
               fmus=(PythonFmu("ReferenceGenerator", "variables:VARIABLES", "commands:ReferenceParameters"),),
               package_data=("descriptions/*.toml",)),
    FmuPackage("fmu_masses", "two masses with cubic coupling springs, a second plant of the paper's class",
               step_loop=("adapter", "fmi.slave", "model"),
               fmus=(PythonFmu("CoupledMasses", "variables:VARIABLES", "model:MassesParameters"),)),
    FmuPackage("fmu_plant_native", "the winged-cone plant in C, generated from fmu_plant's one source",
               native_fmus=("HypersonicPlantNative",), package_data=("sources/*.c", "sources/*.h")),
    FmuPackage("fmu_reference_native", "the reference commands in C, equal to fmu_reference's to the bit",
               native_fmus=("ReferenceGeneratorNative",),
               package_data=("sources/*.c", "sources/*.h", "signals/*.c", "signals/*.h")),
    FmuPackage("fmu_native", "the generic FMI 2.0 layer in C every native FMU compiles with its model (no FMU)",
               package_data=("*.c", "*.h")),
    FmuPackage("fmu_controller_native", "the adaptive sliding controller's core in C, equivalent to fmu_controller's",
               native_fmus=("AdaptiveSlidingControllerNative", "MassesControllerNative"),
               package_data=("sources/*.c", "sources/*.h")),
)


def package(name):
    """The record of the FMU package ``name``; a name that is not registered is refused, naming the registered."""
    for record in PACKAGES:
        if record.name == name:
            return record
    raise LookupError(f"{name!r} is not an FMU package of hypersonic_cosim.registry "
                      f"(registered: {', '.join(p.name for p in PACKAGES)}); add its record to PACKAGES")
