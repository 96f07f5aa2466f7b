"""Build the project's FMUs and the runnable .ssp into build/ (``python build_fmus.py [--out DIR]``).

Each FMU is built by pythonfmu from its package's adapter (the controller by
the exporter, from its description file) and ships the package with its step
loop compiled beside the sources (fmu_build.compiled), its model description completed
from the package's variable table, and validated by fmpy; the build fails on
any validation problem and on a model-core parameter the table does not expose.
The native plant (HypersonicPlantNative.fmu, Model Exchange and Co-Simulation)
is a source FMU compiled here with cmake and the C compiler (fmu_build.native_fmu),
its model description written from the plant's table by the same step; the
system HypersonicLoopNative.ssp is the closed loop with it in the plant's place.
"""
import argparse
from pathlib import Path

from fmu_build.compiled import compiled_package
from fmu_build.export import export_controller
from fmu_build.native_fmu import build_native_plant
from fmu_build.package import build_fmu, check_exposed, pack_system
from fmu_controller.description import DESCRIPTIONS
from fmu_masses import variables as masses_variables
from fmu_masses.model import MassesParameters
from fmu_plant import variables as plant_variables
from fmu_plant.configuration import PlantConfiguration
from fmu_reference import variables as reference_variables
from fmu_reference.commands import ReferenceParameters
from fmu_runtime.table import unexposed

ROOT = Path(__file__).resolve().parent
#: The closed-loop system (SSD and parameter sets) packed with the FMUs into <out>/HypersonicLoop.ssp.
SYSTEM = ROOT / "ssp" / "HypersonicLoop"
#: The controller's description: the exporter builds AdaptiveSlidingController.fmu from it.
CONTROLLER = DESCRIPTIONS / "winged_cone.toml"
#: The second system of the paper's class: the coupled masses, their exported controller, two references.
MASSES_SYSTEM = ROOT / "ssp" / "CoupledMasses"
MASSES_CONTROLLER = DESCRIPTIONS / "coupled_masses.toml"
#: The closed loop with the native plant FMU: its own SSD (the plant's source), HypersonicLoop's parameter sets.
NATIVE_SYSTEM = ROOT / "ssp" / "HypersonicLoopNative"

#: (model name, package, its adapter module, the package's variable table, the core's parameter record)
FMUS = (
    ("HypersonicPlant", "fmu_plant", "adapter", plant_variables.VARIABLES, PlantConfiguration()),
    ("ReferenceGenerator", "fmu_reference", "adapter", reference_variables.VARIABLES, ReferenceParameters()),
    ("CoupledMasses", "fmu_masses", "adapter", masses_variables.VARIABLES, MassesParameters()),
)


def build(out):
    """Build every FMU and the .ssp into ``out``; returns {file name: path}."""
    built = {}
    for name, package, module, variables, record in FMUS:
        check_exposed(f"{name}.fmu", unexposed(variables, record))
        built[f"{name}.fmu"] = build_fmu(name, package, f"from {package}.{module} import {name}  # noqa: E402",
                                         [compiled_package(package)], variables, out)
    built["AdaptiveSlidingController.fmu"] = export_controller(CONTROLLER, out)
    built["MassesController.fmu"] = export_controller(MASSES_CONTROLLER, out)
    built["HypersonicPlantNative.fmu"] = build_native_plant(out)
    for fmu in built.values():
        print(f"built {fmu} (fmpy validate: no problems)")
    systems = ((SYSTEM, ("HypersonicPlant", "ReferenceGenerator", "AdaptiveSlidingController"), None),
               (MASSES_SYSTEM, ("CoupledMasses", "ReferenceGenerator", "MassesController"), None),
               (NATIVE_SYSTEM, ("HypersonicPlantNative", "ReferenceGenerator", "AdaptiveSlidingController"),
                SYSTEM / "resources"))
    for folder, names, resources in systems:
        fmus = [built[f"{name}.fmu"] for name in names]
        print(f"packed {pack_system(folder, fmus, Path(out) / (folder.name + '.ssp'), resources)}")
    return built


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "build", help="destination folder (default: build/)")
    build(parser.parse_args(argv).out)


if __name__ == "__main__":
    main()
