"""The modules of each FMU's step loop compiled with Cython, shipped beside their sources.

The cores stay plain Python (one source of truth, read and tested as Python);
what an FMU ships is its package with, beside each module of its step loop
(the registry's ``step_loop``), that same module compiled by Cython for the building
interpreter (``<module>.cpython-311-x86_64-linux-gnu.so``). Python's import
system takes an extension module before a source file of the same name, so
the FMU runs the compiled one wherever its Python is the building one, and the
source elsewhere (another Python version: same results, slower).

Why Cython: compiled as it is, hand-written code keeps Python's semantics,
objects and operations, so every float operation is the one the interpreter
would do, in the same order, and the results are the same bits (a test runs
the compiled FMUs against the source direct loop at tolerance zero); what goes
is the interpreter's dispatch. Only generated code carries type declarations:
the plant's output derivatives (``fmu_plant/_derivatives_generated.pxd``,
written by :mod:`hypersonic_cosim.builder.derive`: every local a C double), 600 operations
that then run on C doubles, IEEE operations like Python's, in the same order,
with the C library's functions (:data:`EXTRA_COMPILE_ARGS`).

Compiling takes a minute and a half on two cores; the result is kept in
``build/compiled/`` (:data:`CACHE`) under a hash of everything it depends on (the package's
sources, Cython's version, the interpreter's ABI, the flags), so a rebuild of
unchanged sources costs nothing and a changed source is always recompiled.
"""
import hashlib
import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import Cython

from .. import fmu_runtime
from ..registry import package as registered

ROOT = Path(__file__).resolve().parents[2]
#: where compiled packages are kept, one folder per hash: build/compiled/ in a checkout of the project, the
#: user's cache folder for an installed package (not a folder inside site-packages)
CACHE = (ROOT / "build" / "compiled" if (ROOT / "pyproject.toml").exists() else
         Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hypersonic-cosim" / "compiled")
#: the runtime every pythonfmu FMU package carries as its subpackage ``fmi`` (copied here, at build time)
RUNTIME = Path(fmu_runtime.__file__).parent
#: the C compiler's flags beyond Python's own, for Python's bits where Cython computes on C doubles: no fused
#: multiply-add (one rounding where Python does two), pow() always the C library's, as Python calls it (gcc
#: would make pow(x, 2.0) x * x: correctly rounded, and so in about one state in 2,000 not the library's
#: result); and no debugging information (three quarters of the libraries' size)
EXTRA_COMPILE_ARGS = ("-ffp-contract=off", "-fno-builtin-pow", "-g0")
DIRECTIVES = {"language_level": 3, "binding": True}

_SETUP = """
import json, sys
from Cython.Build import cythonize
from setuptools import Extension, setup
modules, flags, directives = sys.argv[1].split(","), sys.argv[2].split(","), json.loads(sys.argv[3])
extensions = [Extension(m, [m.replace(".", "/") + ".py"], extra_compile_args=flags) for m in modules]
sys.argv[1:] = ["build_ext", "--inplace", "--build-temp", sys.argv[4], "--parallel", sys.argv[5]]
setup(ext_modules=cythonize(extensions, compiler_directives=directives, build_dir=sys.argv[4], quiet=True),
      script_name="setup.py")
"""


class CompileError(RuntimeError):
    """Cython or the C compiler failed on a module of a step loop."""


def _files(folder):
    """Every file under ``folder`` but Python's caches, by relative path."""
    files = []
    for parent, subfolders, names in os.walk(folder):
        subfolders[:] = [s for s in subfolders if s != "__pycache__"]
        files += [Path(parent) / name for name in names]
    return [(p.relative_to(folder).as_posix(), p) for p in files]


def _sources(package_dir):
    """What the FMU ships of the package, by relative path: its files, and the runtime's as ``fmi/``."""
    return sorted(_files(package_dir) + [(f"fmi/{name}", path) for name, path in _files(RUNTIME)])


def _key(package, sources, modules):
    digest = hashlib.sha256()
    for part in (package, Cython.__version__, sysconfig.get_config_var("EXT_SUFFIX"), sys.version,
                 repr(EXTRA_COMPILE_ARGS), repr(sorted(DIRECTIVES.items())), repr(modules)):
        digest.update(part.encode() + b"\0")
    for name, path in sources:
        digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def compiled_package(record, cache=CACHE, modules=None):
    """The folder of the FMU package ``record`` (a registry record, or its name) to ship in an FMU's resources:
    its sources, the runtime as ``fmi/`` and the step loop compiled.

    ``modules`` (default: the record's ``step_loop``) are compiled. Returns ``<cache>/<package>-<hash>/<package>``;
    compiles only when there is no folder of that hash. Raises :class:`CompileError` with the compiler's last
    output if a module does not compile.
    """
    record = registered(record) if isinstance(record, str) else record
    package = record.name
    modules = tuple(record.step_loop if modules is None else modules)
    sources = _sources(record.folder())
    key = f"{package}-{_key(package, sources, modules)}"
    final = Path(cache) / key
    if final.exists():
        return final / package
    stage = Path(cache) / f".{key}-{os.getpid()}"  # built aside, then renamed: a folder of that name is complete
    shutil.rmtree(stage, ignore_errors=True)
    target = stage / package
    for name, path in sources:  # a copy with real files and folders: the FMU's resources/<package>
        (target / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, target / name)
    modules = [f"{package}.{m}" for m in modules]
    work = stage / "work"
    done = subprocess.run([sys.executable, "-c", _SETUP, ",".join(modules), ",".join(EXTRA_COMPILE_ARGS),
                           json.dumps(DIRECTIVES), str(work), str(os.cpu_count() or 1)],
                          cwd=stage, capture_output=True, text=True)
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    missing = [m for m in modules if not (stage / (m.replace(".", "/") + suffix)).exists()]
    if done.returncode != 0 or missing:
        shutil.rmtree(stage, ignore_errors=True)
        absent = f", no {', '.join(missing)}" if missing else ""
        raise CompileError(f"compiling {package}'s step loop failed (exit {done.returncode}{absent}):\n"
                           f"{(done.stdout + done.stderr)[-3000:]}")
    shutil.rmtree(work)
    for older in Path(cache).glob(f"{package}-*"):  # earlier sources' builds
        shutil.rmtree(older, ignore_errors=True)
    try:
        stage.rename(final)
    except OSError:  # another build of the same sources finished first: its folder is the same
        shutil.rmtree(stage, ignore_errors=True)
    return final / package
