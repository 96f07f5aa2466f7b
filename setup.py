"""The master's communication loop is a C extension (cosim/stepping.pyx, Cython); everything else is in
pyproject.toml. ``pip install -e .`` builds it in place; after editing the .pyx, ``make build`` rebuilds it."""
from Cython.Build import cythonize
from setuptools import Extension, setup

# no fused multiply-add: a unit conversion factor * value + offset rounds twice, as the Python it replaced did
LOOP = Extension("cosim.stepping", ["cosim/stepping.pyx"], extra_compile_args=["-ffp-contract=off"])

setup(ext_modules=cythonize([LOOP], quiet=True))
