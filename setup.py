"""Packaging that pyproject.toml cannot state: the one installed package and the master's compiled loop.

* One installed name, ``hypersonic_cosim``: the FMU packages (``fmu_plant/``, ... at the project's root,
  each an FMU's own source) are its subpackages ``hypersonic_cosim.<name>``, mapped from the registry
  (hypersonic_cosim/registry.py, read as a file: nothing is installed yet), with their data files.
* The master's communication loop, a C extension written in Cython (hypersonic_cosim/master/stepping.pyx):
  ``pip install -e .`` builds it in place; after editing the .pyx, ``make build`` rebuilds it.
"""
import runpy

from Cython.Build import cythonize
from setuptools import Extension, find_packages, setup

REGISTRY = runpy.run_path("hypersonic_cosim/registry.py")
PRODUCT = REGISTRY["PRODUCT"]

# an FMU package is one folder of modules (its data files in subfolders), mapped into the product
mapped = {f"{PRODUCT}.{record.name}": record for record in REGISTRY["PACKAGES"]}
packages = find_packages(include=[PRODUCT, f"{PRODUCT}.*"]) + list(mapped)
package_dir = {name: record.name for name, record in mapped.items()}
package_data = {name: list(record.package_data) for name, record in mapped.items()}

# no fused multiply-add: a unit conversion factor * value + offset rounds twice, as the Python it replaced did
LOOP = Extension(f"{PRODUCT}.master.stepping", [f"{PRODUCT}/master/stepping.pyx"],
                 extra_compile_args=["-ffp-contract=off"])

setup(packages=packages, package_dir=package_dir, package_data=package_data,
      ext_modules=cythonize([LOOP], quiet=True))
