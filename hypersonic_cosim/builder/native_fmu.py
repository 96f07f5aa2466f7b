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

The steps every native FMU shares are here once: :func:`native_model_description` (the model
description of a table), :func:`build_description` and :func:`build_source_fmu` (sources, layer,
buildDescription.xml, both binaries, validation); the native reference generator and the native
controller (:mod:`hypersonic_cosim.builder.native_controller`) are built by them too.
"""
import os
import shutil
import subprocess
import sys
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
from .native_interface import (
    MODEL_IDENTIFIER,
    REFERENCE_IDENTIFIER,
    REFERENCE_SOURCES,
    REFERENCE_TABLE,
    SOURCES,
    STATE_OF,
    TABLE,
    guid,
    reference_guid,
)
from .package import CAPABILITIES, FmuBuildError

#: the translation units, in the order they are listed
SOURCE_FILES = ("plant_equations_generated.c", "plant_sensors.c", "plant_model.c", "plant_fmi2.c")
REFERENCE_SOURCE_FILES = ("reference_core.c", "reference_fmi2.c")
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
REFERENCE_DESCRIPTION = ("Reference commands with exact derivatives, native (C, equal to fmu_reference.commands to "
                         "the bit): V_d, a prefiltered step (up to its third derivative), and "
                         "h_d = h_0 + A sin(omega t) (up to its fourth); Co-Simulation")


def native_model_description(model_identifier, guid_text, description, table, source_files, model_exchange,
                             stop_time, states_of=None, units=None):
    """The modelDescription.xml (bytes) of a native FMU on the layer: Co-Simulation (and Model Exchange where
    ``model_exchange``), the layer's log categories, the variables of ``table`` by value reference = position,
    completed by :func:`hypersonic_cosim.builder.model_description.complete` as every FMU's (``units``: the
    units a controller description declares)."""
    root = etree.Element("fmiModelDescription", fmiVersion="2.0", modelName=model_identifier, guid=f"{{{guid_text}}}",
                         description=description, author="hypersonic-cosim", generationTool="hypersonic-cosim "
                         "hypersonic_cosim.builder.native_fmu", variableNamingConvention="structured",
                         numberOfEventIndicators="0")
    flags = {k: str(v).lower() for k, v in CAPABILITIES.items()}
    common = dict(modelIdentifier=model_identifier, canNotUseMemoryManagementFunctions="true", **flags)
    interfaces = (("ModelExchange", {}),) if model_exchange else ()
    interfaces += (("CoSimulation", dict(canHandleVariableCommunicationStepSize="true",
                                         canInterpolateInputs="false")),)
    for interface, extra in interfaces:
        node = etree.SubElement(root, interface, **common, **extra)
        files = etree.SubElement(node, "SourceFiles")
        for name in source_files:
            etree.SubElement(files, "File", name=name)
    categories = etree.SubElement(root, "LogCategories")
    for name, text in (("logStatusDiscard", "why a step or a derivative evaluation was refused"),
                       ("logStatusError", "why a call was refused"), ("logAll", "every message")):
        etree.SubElement(categories, "Category", name=name, description=text)
    etree.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=repr(float(stop_time)), stepSize="0.001")
    variables = etree.SubElement(root, "ModelVariables")
    for reference, v in enumerate(table):
        scalar = etree.SubElement(variables, "ScalarVariable", name=v.name, valueReference=str(reference),
                                  causality=v.causality, variability=v.fmi_variability)
        etree.SubElement(scalar, v.type)
    etree.SubElement(root, "ModelStructure")
    return complete(etree.tostring(root), table, states_of, units)


def model_description():
    """The native plant FMU's modelDescription.xml (bytes)."""
    return native_model_description(MODEL_IDENTIFIER, guid(), DESCRIPTION, TABLE, SOURCE_FILES, True, 10.0, STATE_OF)


def reference_model_description():
    """The native reference generator's modelDescription.xml (bytes): Co-Simulation only, as the Python one."""
    return native_model_description(REFERENCE_IDENTIFIER, reference_guid(), REFERENCE_DESCRIPTION, REFERENCE_TABLE,
                                    REFERENCE_SOURCE_FILES, False, 60.0)


def build_description(model_identifier=MODEL_IDENTIFIER, source_files=SOURCE_FILES, compiler_options=()):
    """sources/buildDescription.xml: one build configuration, C99, the translation units, libm."""
    root = etree.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = etree.SubElement(root, "BuildConfiguration", modelIdentifier=model_identifier)
    options = {"compilerOptions": " ".join(compiler_options)} if compiler_options else {}
    files = etree.SubElement(configuration, "SourceFileSet", language="C99", **options)
    for name in source_files:
        etree.SubElement(files, "SourceFile", name=name)
    etree.SubElement(configuration, "Library", name="m", description="the C math library (exp, sin, cos, pow)")
    etree.indent(root)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def build_win64_binary(unzipdir, model_identifier, source_files=SOURCE_FILES, compiler_options=()):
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
    done = subprocess.run([compiler, "-shared", "-O2", "-std=c99", *WARNINGS, *compiler_options, f"-I{sources}",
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


@contextmanager
def _output_into(path):
    """Standard output and error of this process and its children (cmake, the compiler) into the file ``path``:
    a build says one line where it succeeds, and the log where it fails."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(path, "wb") as log:
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def build_source_fmu(destination, model_identifier, description_xml, source_folders, source_files,
                     compiler_options=(), generated=None):
    """Build ``<destination>/<model_identifier>.fmu``, validated: the model description ``description_xml``;
    in sources/ the ``*.c``/``*.h`` of ``source_folders``, the layer, the FMI 2.0 headers, the files
    ``generated`` {name: text} and buildDescription.xml (``source_files`` the translation units); the binary of
    this platform (fmpy's cmake build) and binaries/win64 (mingw-w64), both compiled with ``compiler_options``."""
    destination = Path(destination)
    destination.mkdir(parents=True, exist_ok=True)
    fmu = destination / f"{model_identifier}.fmu"
    with tempfile.TemporaryDirectory(prefix="native_fmu_") as work:
        unzipdir = Path(work) / "fmu"
        sources = unzipdir / "sources"
        sources.mkdir(parents=True)
        (unzipdir / "modelDescription.xml").write_bytes(description_xml)
        for folder in (*source_folders, LAYER):
            for path in sorted(Path(folder).glob("*.[ch]")):
                shutil.copy(path, sources / path.name)
        for name in FMI_HEADERS:
            shutil.copy(Path(fmpy.__file__).parent / "c-code" / name, sources / name)
        for name, text in (generated or {}).items():
            (sources / name).write_text(text)
        (sources / "buildDescription.xml").write_bytes(build_description(model_identifier, source_files,
                                                                         compiler_options))
        # C99 as the build description says; libm at the end of the link line, where --as-needed keeps it
        options = {"CMAKE_C_STANDARD:STRING": "99", "CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm",
                   "CMAKE_C_FLAGS:STRING": " ".join((*WARNINGS[:-1], *compiler_options)),
                   "CMAKE_COMPILE_WARNING_AS_ERROR:BOOL": "ON"}
        log = Path(work) / "cmake.log"
        with _cmake_on_path(), _output_into(log):
            try:
                (Path(work) / "cmake").mkdir()
                build_platform_binary(unzipdir, Path(work) / "cmake", all_warnings=True, cmake_options=options)
                failure = None
            except Exception as error:
                failure = error
        if failure is not None:  # cmake's output, with the compiler's, says why
            raise FmuBuildError(f"{fmu.name}: compiling the sources failed: {failure}\n"
                                f"{log.read_text(errors='replace')[-4000:]}")
        build_win64_binary(unzipdir, model_identifier, source_files, compiler_options)
        create_zip_archive(str(fmu), str(unzipdir))
    fmu.chmod(0o644)
    problems = validate_fmu(str(fmu))
    if problems:
        raise FmuBuildError(f"{fmu.name} fails validation:\n" + "\n".join(problems))
    return fmu


def build_native_plant(destination):
    """Build ``<destination>/HypersonicPlantNative.fmu`` (sources and this platform's binary), validated."""
    return build_source_fmu(destination, MODEL_IDENTIFIER, model_description(), [SOURCES], SOURCE_FILES)


def build_native_reference(destination):
    """Build ``<destination>/ReferenceGeneratorNative.fmu`` (sources and this platform's binary), validated."""
    return build_source_fmu(destination, REFERENCE_IDENTIFIER, reference_model_description(), [REFERENCE_SOURCES],
                            REFERENCE_SOURCE_FILES)


#: the native FMUs the registry names (``native_fmus``), by model name: the function that builds one into a folder
NATIVE_BUILDS = {MODEL_IDENTIFIER: build_native_plant, REFERENCE_IDENTIFIER: build_native_reference}
