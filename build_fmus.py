"""Build the project's FMUs and the runnable .ssp into build/ (``python build_fmus.py [--out DIR]``).

What is built and how: :mod:`hypersonic_cosim.builder.systems`, from the registry of FMU packages
(hypersonic_cosim/registry.py) and the SSP folders in ssp/.
"""
import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
# the installed package (pip install . or -e .), not this folder's hypersonic_cosim/ of the same name: the FMU
# packages beside it are mapped into the package at install, so the folder alone holds none of them
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != ROOT]
try:
    from hypersonic_cosim.builder.systems import build
except ModuleNotFoundError as error:
    sys.exit(f"build_fmus.py: {error}: install the project first (make setup, or pip install .)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "build", help="destination folder (default: build/)")
    build(parser.parse_args(argv).out, ssp=ROOT / "ssp")


if __name__ == "__main__":
    main()
