"""The modules of each FMU's step loop compiled with Cython, shipped beside their sources.

The cores stay plain Python (one source of truth, read and tested as Python);
what an FMU ships is its package with, beside each module of its step loop
(:data:`STEP_LOOP`), that same module compiled by Cython for the building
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
written by :mod:`fmu_build.derive`: every local a C double), 600 operations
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

ROOT = Path(__file__).resolve().parents[1]
#: where compiled packages are kept, one folder per hash: build/compiled/ in a checkout of the project, the
#: user's cache folder for an installed package (not a folder inside site-packages)
CACHE = (ROOT / "build" / "compiled" if (ROOT / "pyproject.toml").exists() else
         Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hypersonic-cosim" / "compiled")
#: per package, the modules a communication step runs (dotted, relative to the package; ``fmi`` is the
#: package's copy of fmu_runtime); tests/test_compiled_cores.py checks that a step calls nothing else of ours
STEP_LOOP = {
    "fmu_plant": ("adapter", "fmi.slave", "simulation", "dynamics", "aerodynamics", "atmosphere", "scalar_ops",
                  "actuators", "sensors", "derivatives", "_derivatives_generated"),
    "fmu_controller": ("adapter", "fmi.slave", "controller", "network", "surfaces", "switching", "reductions",
                       "control_law", "adaptation", "differentiator"),
    "fmu_reference": ("adapter", "fmi.slave", "commands"),
    "fmu_masses": ("adapter", "fmi.slave", "model"),
}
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


def _sources(package_dir):
    """Every file of the package (symbolic links followed: fmi/ is a link to fmu_runtime), by relative path."""
    files = []
    for folder, subfolders, names in os.walk(package_dir, followlinks=True):
        subfolders[:] = [s for s in subfolders if s != "__pycache__"]
        files += [Path(folder) / name for name in names]
    return sorted((p.relative_to(package_dir).as_posix(), p) for p in files)


def _key(package, sources, modules):
    digest = hashlib.sha256()
    for part in (package, Cython.__version__, sysconfig.get_config_var("EXT_SUFFIX"), sys.version,
                 repr(EXTRA_COMPILE_ARGS), repr(sorted(DIRECTIVES.items())), repr(modules)):
        digest.update(part.encode() + b"\0")
    for name, path in sources:
        digest.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def compiled_package(package, cache=CACHE, root=ROOT, modules=None):
    """The folder of ``package`` (sources and compiled step loop) to ship in an FMU's resources.

    ``package`` is the folder ``root/package``; ``modules`` (default: its :data:`STEP_LOOP`) are compiled.
    Returns ``<cache>/<package>-<hash>/<package>``; compiles only when there is no folder of that hash.
    Raises :class:`CompileError` with the compiler's last output if a module does not compile.
    """
    modules = tuple(STEP_LOOP[package] if modules is None else modules)
    sources = _sources(Path(root) / package)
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
