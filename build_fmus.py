"""Build the project's FMUs and the runnable .ssp into build/ (``python build_fmus.py [--out DIR]``).

What is built and how: :mod:`hypersonic_cosim.builder.systems`, from the registry of FMU packages
(hypersonic_cosim/registry.py) and the SSP folders in ssp/.
"""
import argparse
from pathlib import Path

from hypersonic_cosim.builder.systems import build

ROOT = Path(__file__).resolve().parent


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "build", help="destination folder (default: build/)")
    build(parser.parse_args(argv).out, ssp=ROOT / "ssp")


if __name__ == "__main__":
    main()
