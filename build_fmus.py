"""Build the project's FMUs and the runnable .ssp into build/ (``python build_fmus.py [--out DIR]``).

Each FMU is built by pythonfmu from its package's adapter, its model
description completed from the package's variable table, and validated by
fmpy; the build fails on any validation problem.
"""
import argparse
from pathlib import Path

from fmu_build.package import build_fmu, pack_system
from fmu_controller import variables as controller_variables
from fmu_plant import variables as plant_variables
from fmu_reference import variables as reference_variables

ROOT = Path(__file__).resolve().parent
#: The closed-loop system (SSD and parameter sets) packed with the FMUs into <out>/HypersonicLoop.ssp.
SYSTEM = ROOT / "ssp" / "HypersonicLoop"

#: (FMU file name, pythonfmu script, package shipped in the FMU, variable table)
FMUS = (
    ("HypersonicPlant.fmu", ROOT / "fmu_plant" / "plant_fmu.py", ROOT / "fmu_plant", plant_variables.VARIABLES),
    ("AdaptiveSlidingController.fmu", ROOT / "fmu_controller" / "controller_fmu.py", ROOT / "fmu_controller",
     controller_variables.VARIABLES),
    ("ReferenceGenerator.fmu", ROOT / "fmu_reference" / "reference_fmu.py", ROOT / "fmu_reference",
     reference_variables.VARIABLES),
)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "build", help="destination folder (default: build/)")
    args = parser.parse_args(argv)
    built = []
    for name, script, package, variables in FMUS:
        fmu = build_fmu(script, package, variables, args.out)
        if fmu.name != name:
            raise RuntimeError(f"pythonfmu named the FMU {fmu.name}, expected {name}")
        print(f"built {fmu} (fmpy validate: no problems)")
        built.append(fmu)
    print(f"packed {pack_system(SYSTEM, built, args.out / (SYSTEM.name + '.ssp'))}")


if __name__ == "__main__":
    main()
