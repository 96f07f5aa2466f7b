"""Build one FMU with pythonfmu, complete its model description, and validate it.

Every FMU's pythonfmu script is written here, from the same template: it
imports (or, for an exported controller, makes) the FMU's class from the
model's package and keeps pythonfmu from freeing the script's globals
(:func:`hypersonic_cosim.fmu_runtime.slave.hold_script_globals`). pythonfmu 0.7.0 executes a
script's source again at every fmi2Instantiate; a script that only binds an
existing class creates nothing new each time, so instances cost no memory that
outlives them.
"""
import platform
import py_compile
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

from fmpy.validation import validate_fmu
from lxml import etree
from pythonfmu import FmuBuilder

from .model_description import complete, insert_in_order

#: FMI capability flags every project FMU declares: it runs without an external
#: tool, and get/set/serialize of the FMU state cover its whole internal state.
CAPABILITIES = dict(needsExecutionTool=False, canGetAndSetFMUstate=True, canSerializeFMUstate=True)


class FmuBuildError(RuntimeError):
    """The FMU cannot be built as specified, or the built FMU does not pass fmpy's validation."""


def _bytecode(name, source, work):
    """The byte code of the module source ``source`` as a hash-checked .pyc (valid whatever the file times)."""
    path, cached = Path(work) / "module.py", Path(work) / "module.pyc"
    path.write_bytes(source)
    py_compile.compile(str(path), str(cached), dfile=name, doraise=True,
                       invalidation_mode=py_compile.PycInvalidationMode.CHECKED_HASH)
    return cached.read_bytes()


def requirement(name):
    """What a host needs to run the pythonfmu FMU ``name``, in one sentence (its log line and its description)."""
    needed = ".".join(map(str, PYTHON_REQUIRED))
    return (f"{name}.fmu is a pythonfmu FMU: it runs inside a host process with CPython {needed} or newer and "
            f"numpy (built with CPython {platform.python_version()}, whose compiled step loops it ships)")


def _state_requirement(xml_bytes, name):
    """The model description with its requirement stated: in ``description`` and as a vendor annotation
    (``python``, ``packages``, and for a host without Python what to preload)."""
    root = etree.fromstring(xml_bytes)
    root.set("description", f"{root.get('description', '').rstrip('.')}. {requirement(name)}.")
    annotations = root.find("VendorAnnotations")
    if annotations is None:
        annotations = etree.Element("VendorAnnotations")
        insert_in_order(root, annotations)
    tool = etree.SubElement(annotations, "Tool", name="hypersonic-cosim")
    etree.SubElement(tool, "Requires", python=".".join(map(str, PYTHON_REQUIRED)) + "+",
                     built=platform.python_version(), packages="numpy",
                     nonPythonHost=f"preload {sysconfig.get_config_var('INSTSONAME') or 'libpython'} and set "
                                   f"PYTHONHOME and PYTHONPATH to an environment with numpy: hypersonic-cosim "
                                   f"host-env prints them")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8")


def _complete_archive(fmu, variables, units):
    """Replace modelDescription.xml in the archive ``fmu`` (zip entries cannot be replaced in place) and add the
    byte code of every Python module it runs from source.

    An FMU is unpacked into a new folder at every load, where Python would compile each module again (0.1 s
    of a one-step run of the three pythonfmu FMUs); a hash-checked .pyc beside the source is taken instead,
    for the building interpreter's version (another ignores it). A module shipped compiled needs none."""
    with zipfile.ZipFile(fmu) as source:
        entries = [(info, source.read(info)) for info in source.infolist()]
    names = {info.filename for info, _ in entries}
    extension = sysconfig.get_config_var("EXT_SUFFIX")
    with tempfile.NamedTemporaryFile(dir=fmu.parent, suffix=".fmu", delete=False) as handle:
        staging = Path(handle.name)
    with zipfile.ZipFile(staging, "w", zipfile.ZIP_DEFLATED) as target, tempfile.TemporaryDirectory() as work:
        for info, data in entries:
            if info.filename == "modelDescription.xml":
                data = _state_requirement(complete(data, variables, units=units), fmu.stem)
            target.writestr(info.filename, data)
            folder, _, module = info.filename.rpartition("/")
            if (info.filename.startswith("resources/") and module.endswith(".py")
                    and f"{folder}/{module[:-3]}{extension}" not in names):
                cached = f"{folder}/__pycache__/{module[:-3]}.{sys.implementation.cache_tag}.pyc"
                target.writestr(cached, _bytecode(info.filename, data, work))
    staging.chmod(0o644)  # an FMU is a document to share, not a private file (NamedTemporaryFile makes 0600)
    staging.replace(fmu)


def check_exposed(name, missing):
    """Fail the build when a field of the model core's parameter record has no FMU parameter."""
    if missing:
        raise FmuBuildError(f"{name}: the core's parameter(s) {', '.join(missing)} have no FMU parameter in the "
                            f"variable table")


#: the oldest CPython the FMUs' packages run on (pyproject.toml's requires-python; a test holds them together)
PYTHON_REQUIRED = (3, 11)

SCRIPT = '''"""pythonfmu script of the {name} FMU, written by hypersonic_cosim.builder.package."""
import sys

if sys.version_info < {required!r}:  # said in every host's log (standard error), then refused (fmi2Fatal)
    sys.stderr.write("{requirement}; this host runs CPython " + sys.version.split()[0] + "\\n")
    raise RuntimeError("{requirement}; this host runs CPython " + sys.version.split()[0])
from {package}.fmi.slave import hold_script_globals  # noqa: E402

hold_script_globals(globals())
{body}
'''


def build_fmu(name, package, body, project_files, variables, destination, units=None):
    """Build ``<destination>/<name>.fmu``: pythonfmu class ``name`` of the model package ``package``.

    ``body`` is the script's code after the globals are held: it must bind ``name`` to
    the class. ``project_files`` (folders or files) are shipped in resources/;
    ``variables`` is the FMU's variable table, ``units`` the units it names that a controller description
    declares ({atom: BaseUnit}). Returns the FMU's path; raises
    :class:`FmuBuildError` listing fmpy's validation problems, if any.
    """
    destination = Path(destination)
    destination.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="fmu_script_") as work:
        script = Path(work) / f"{name}_fmu.py"  # the FMU's top-level module: unique among the project's FMUs
        script.write_text(SCRIPT.format(name=name, package=package, body=body, required=PYTHON_REQUIRED,
                                        requirement=requirement(name)))
        # pythonfmu imports the script (and so the FMU's package) to read the class before it copies the
        # project files: the shipped folder of the package is importable under the FMU's name meanwhile
        shipped = [str(Path(p).parent) for p in project_files if Path(p).name == package]
        sys.path[:0] = shipped
        try:
            fmu = Path(FmuBuilder.build_FMU(script, dest=destination, project_files=project_files,
                                            **CAPABILITIES))
        finally:
            del sys.path[:len(shipped)]
            # the next build must read its script and package afresh, and an FMU this process loads later
            # must import its own unpacked copy, not the one shipped from the build's folder
            for module in [m for m in sys.modules if m == script.stem or m.split(".")[0] == package]:
                del sys.modules[module]
    if fmu.name != f"{name}.fmu":
        raise FmuBuildError(f"pythonfmu named the FMU {fmu.name}, expected {name}.fmu")
    _complete_archive(fmu, variables, units)
    problems = validate_fmu(str(fmu))
    if problems:
        raise FmuBuildError(f"{fmu.name} fails validation:\n" + "\n".join(problems))
    return fmu


def pack_system(system_folder, fmus, destination, resources=None):
    """Pack the runnable .ssp: ``system_folder``'s SystemStructure.ssd at the root, the parameter sets of
    ``resources`` (default: the system's resources/ folder) and the built ``fmus`` under resources/.
    Returns the archive's path."""
    system_folder, destination = Path(system_folder), Path(destination)
    resources = Path(resources) if resources is not None else system_folder / "resources"
    with zipfile.ZipFile(destination, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.write(system_folder / "SystemStructure.ssd", "SystemStructure.ssd")
        for resource in sorted(resources.iterdir()):
            archive.write(resource, f"resources/{resource.name}")
        for fmu in fmus:
            archive.write(fmu, f"resources/{Path(fmu).name}")
    destination.chmod(0o644)
    return destination
