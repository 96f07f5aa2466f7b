"""Build the native plant FMU: a source FMU (Model Exchange and Co-Simulation) compiled for this platform.

The archive holds the model description, written here from the variable table
(:mod:`hypersonic_cosim.builder.native_interface`) and completed by the same step as every
pythonfmu FMU's (:func:`hypersonic_cosim.builder.model_description.complete`); the C sources
(``fmu_plant_native/sources``: the generated equations and interface, the core, the model file
``plant_fmi2.c``) with the generic FMI 2.0 layer every native FMU compiles with its model
(``fmu_native/``: ``fmi2_functions.c``, which the model file includes, and its model interface
``fmi2_model.h``) and the FMI 2.0 headers fmpy ships; ``sources/buildDescription.xml``
(the FMI 3.0 format FMI 2.0.4 adopted, for other tools); the binary fmpy's
build support compiles with cmake and the platform's C compiler (``fmpy compile``
does the same from the archive alone, elsewhere); and ``binaries/win64/<model>.dll``,
cross-compiled with Debian's mingw-w64 (``make setup`` installs it).
"""
import os
import shutil
import subprocess
import tempfile
from contextlib import contextmanager
from pathlib import Path

import fmpy
from fmpy.build import build_platform_binary
from fmpy.util import create_zip_archive
from fmpy.validation import validate_fmu
from lxml import etree

from ..registry import package
from .model_description import complete
from .native_interface import MODEL_IDENTIFIER, SOURCES, STATE_OF, TABLE, guid
from .package import CAPABILITIES, FmuBuildError

#: the translation units, in the order they are listed
SOURCE_FILES = ("plant_equations_generated.c", "plant_model.c", "plant_fmi2.c")
#: the FMI 2.0 headers the layer includes (the standard's, as fmpy ships them)
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: the generic FMI 2.0 layer's folder: its files go into every native FMU's sources/
LAYER = package("fmu_native").folder()
#: the warnings every native FMU compiles without (gcc and the cross-compiler alike)
WARNINGS = ("-Wall", "-Wextra", "-Wpedantic", "-Werror")
#: Debian's mingw-w64 cross-compiler for the win64 binary
WIN64_CC = "x86_64-w64-mingw32-gcc"

DESCRIPTION = ("Winged-cone generic hypersonic vehicle, longitudinal, with second-order engine "
               "(Wang & Stengel 2000), native (C generated from the sympy derivation of fmu_plant.dynamics): "
               "Model Exchange and Co-Simulation")


def model_description():
    """The native FMU's modelDescription.xml (bytes)."""
    root = etree.Element("fmiModelDescription", fmiVersion="2.0", modelName=MODEL_IDENTIFIER, guid=f"{{{guid()}}}",
                         description=DESCRIPTION, author="hypersonic-cosim", generationTool="hypersonic-cosim "
                         "hypersonic_cosim.builder.native_fmu", variableNamingConvention="structured",
                         numberOfEventIndicators="0")
    flags = {k: str(v).lower() for k, v in CAPABILITIES.items()}
    common = dict(modelIdentifier=MODEL_IDENTIFIER, canNotUseMemoryManagementFunctions="true", **flags)
    for interface, extra in (("ModelExchange", {}),
                             ("CoSimulation", dict(canHandleVariableCommunicationStepSize="true",
                                                   canInterpolateInputs="false"))):
        node = etree.SubElement(root, interface, **common, **extra)
        files = etree.SubElement(node, "SourceFiles")
        for name in SOURCE_FILES:
            etree.SubElement(files, "File", name=name)
    categories = etree.SubElement(root, "LogCategories")
    for name, text in (("logStatusDiscard", "why a step or a derivative evaluation was refused"),
                       ("logStatusError", "why a call was refused"), ("logAll", "every message")):
        etree.SubElement(categories, "Category", name=name, description=text)
    etree.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="10.0", stepSize="0.001")
    variables = etree.SubElement(root, "ModelVariables")
    for reference, v in enumerate(TABLE):
        scalar = etree.SubElement(variables, "ScalarVariable", name=v.name, valueReference=str(reference),
                                  causality=v.causality, variability=v.fmi_variability)
        etree.SubElement(scalar, v.type)
    etree.SubElement(root, "ModelStructure")
    return complete(etree.tostring(root), TABLE, STATE_OF)


def build_description():
    """sources/buildDescription.xml: one build configuration, C99, the three translation units."""
    root = etree.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = etree.SubElement(root, "BuildConfiguration", modelIdentifier=MODEL_IDENTIFIER)
    files = etree.SubElement(configuration, "SourceFileSet", language="C99")
    for name in SOURCE_FILES:
        etree.SubElement(files, "SourceFile", name=name)
    etree.SubElement(configuration, "Library", name="m", description="the C math library (exp, sin, cos, pow)")
    etree.indent(root)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def build_win64_binary(unzipdir, model_identifier, source_files=SOURCE_FILES):
    """``binaries/win64/<model>.dll`` of the unpacked FMU ``unzipdir``: its sources cross-compiled with mingw-w64,
    libgcc linked in, so that the DLL imports system libraries only (KERNEL32.dll, msvcrt.dll)."""
    compiler = shutil.which(WIN64_CC)
    if compiler is None:
        raise FmuBuildError(f"{model_identifier}.fmu: the win64 binary needs the cross-compiler {WIN64_CC}: run "
                            "make setup (or: apt-get install gcc-mingw-w64-x86-64)")
    unzipdir = Path(unzipdir)
    out = unzipdir / "binaries" / "win64" / f"{model_identifier}.dll"
    out.parent.mkdir(parents=True, exist_ok=True)
    sources = unzipdir / "sources"
    done = subprocess.run([compiler, "-shared", "-O2", "-std=c99", *WARNINGS, f"-I{sources}",
                           *(str(sources / name) for name in source_files), "-static-libgcc", "-o", str(out)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise FmuBuildError(f"{model_identifier}.fmu: cross-compiling the win64 binary failed:\n{done.stderr}")
    return out


@contextmanager
def _cmake_on_path():
    """fmpy calls ``cmake`` from PATH: put the cmake of this environment (the ``cmake`` package) first."""
    try:
        import cmake
    except ImportError:
        raise FmuBuildError("the native plant FMU needs cmake: install the project (pip install -e .), which "
                            "installs the cmake package") from None
    saved = os.environ.get("PATH", "")
    os.environ["PATH"] = f"{cmake.CMAKE_BIN_DIR}{os.pathsep}{saved}"
    try:
        yield
    finally:
        os.environ["PATH"] = saved


def build_native_plant(destination):
    """Build ``<destination>/HypersonicPlantNative.fmu`` (sources and this platform's binary), validated."""
    destination = Path(destination)
    destination.mkdir(parents=True, exist_ok=True)
    fmu = destination / f"{MODEL_IDENTIFIER}.fmu"
    with tempfile.TemporaryDirectory(prefix="native_fmu_") as work:
        unzipdir = Path(work) / "fmu"
        sources = unzipdir / "sources"
        sources.mkdir(parents=True)
        (unzipdir / "modelDescription.xml").write_bytes(model_description())
        for path in sorted(SOURCES.glob("*.[ch]")):
            shutil.copy(path, sources / path.name)
        for path in sorted(LAYER.glob("*.[ch]")):
            shutil.copy(path, sources / path.name)
        for name in FMI_HEADERS:
            shutil.copy(Path(fmpy.__file__).parent / "c-code" / name, sources / name)
        (sources / "buildDescription.xml").write_bytes(build_description())
        # C99 as the build description says; libm at the end of the link line, where --as-needed keeps it
        options = {"CMAKE_C_STANDARD:STRING": "99", "CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm",
                   "CMAKE_C_FLAGS:STRING": " ".join(WARNINGS[:-1]), "CMAKE_COMPILE_WARNING_AS_ERROR:BOOL": "ON"}
        with _cmake_on_path():
            try:
                (Path(work) / "cmake").mkdir()
                build_platform_binary(unzipdir, Path(work) / "cmake", all_warnings=True, cmake_options=options)
            except Exception as error:  # cmake's output, with the compiler's, is on the console above
                raise FmuBuildError(f"{fmu.name}: compiling the sources failed: {error}") from None
        build_win64_binary(unzipdir, MODEL_IDENTIFIER)
        create_zip_archive(str(fmu), str(unzipdir))
    fmu.chmod(0o644)
    problems = validate_fmu(str(fmu))
    if problems:
        raise FmuBuildError(f"{fmu.name} fails validation:\n" + "\n".join(problems))
    return fmu


#: the native FMUs the registry names (``native_fmus``), by model name: the function that builds one into a folder
NATIVE_BUILDS = {MODEL_IDENTIFIER: build_native_plant}
