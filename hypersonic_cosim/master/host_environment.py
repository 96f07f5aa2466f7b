"""What a non-Python FMI host (the ``ecos`` CLI, Ecos' proxyfmu, a C or Java master) must set to run
pythonfmu FMUs: ``hypersonic-cosim host-env`` prints it for the Python it runs under.

pythonfmu's FMU binary embeds Python but does not link libpython, and the
embedded interpreter must find its standard library and the packages the
models import (numpy). Measured with Ecos 0.7.2 under ``env -i``:

* without ``LD_PRELOAD``: ``undefined symbol: _Py_NoneStruct`` when the FMU's
  library loads, then a segmentation fault;
* without ``PYTHONHOME``: the embedded Python looks for its standard library
  through whichever ``python3`` is first on PATH (Debian's here), fails in
  fmi2Instantiate with ``ModuleNotFoundError("No module named 'math'")``, and
  hosts that do not check the NULL instance crash;
* without ``PYTHONPATH`` (when numpy lives in a virtual environment):
  ``Fatal py exception encountered: [ctor] findClass ModuleNotFoundError("No
  module named 'numpy'")``.

Python hosts (fmpy, libcosimpy, ecospy in-process) need none of it.
"""
import os
import shlex
import site
import sys
import sysconfig
from pathlib import Path


def host_environment():
    """{variable: value} a non-Python host needs for this interpreter's pythonfmu FMUs."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        raise RuntimeError(f"{sys.executable} was built without a shared libpython: non-Python hosts cannot "
                           "load pythonfmu FMUs with it")
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    if not libpython.exists():
        raise RuntimeError(f"{libpython} does not exist")
    return {"LD_PRELOAD": str(libpython), "PYTHONHOME": sys.base_prefix,
            "PYTHONPATH": os.pathsep.join(site.getsitepackages())}


def shell_lines(environment):
    return "\n".join(f"export {name}={shlex.quote(value)}" for name, value in environment.items())
