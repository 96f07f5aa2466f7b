"""Build one FMU with pythonfmu, complete its model description, and validate it."""
import tempfile
import zipfile
from pathlib import Path

from fmpy.validation import validate_fmu
from pythonfmu import FmuBuilder

from .model_description import complete

#: FMI capability flags every project FMU declares: it runs without an external
#: tool, and get/set/serialize of the FMU state cover its whole internal state.
CAPABILITIES = dict(needsExecutionTool=False, canGetAndSetFMUstate=True, canSerializeFMUstate=True)


class FmuBuildError(RuntimeError):
    """The built FMU does not pass fmpy's validation."""


def _rewrite_model_description(fmu, variables):
    """Replace modelDescription.xml in the archive ``fmu`` (zip entries cannot be replaced in place)."""
    with zipfile.ZipFile(fmu) as source:
        entries = [(info, source.read(info)) for info in source.infolist()]
    with tempfile.NamedTemporaryFile(dir=fmu.parent, suffix=".fmu", delete=False) as handle:
        staging = Path(handle.name)
    with zipfile.ZipFile(staging, "w", zipfile.ZIP_DEFLATED) as target:
        for info, data in entries:
            if info.filename == "modelDescription.xml":
                data = complete(data, variables)
            target.writestr(info.filename, data)
    staging.replace(fmu)


def build_fmu(script, package, variables, destination):
    """Build the FMU whose pythonfmu class is in ``script``, shipping the folder ``package``.

    ``variables`` is the package's variable table. Returns the FMU's path; raises
    :class:`FmuBuildError` listing fmpy's validation problems, if any.
    """
    destination = Path(destination)
    destination.mkdir(parents=True, exist_ok=True)
    fmu = Path(FmuBuilder.build_FMU(script, dest=destination, project_files=[package], **CAPABILITIES))
    _rewrite_model_description(fmu, variables)
    problems = validate_fmu(str(fmu))
    if problems:
        raise FmuBuildError(f"{fmu.name} fails validation:\n" + "\n".join(problems))
    return fmu


def pack_system(system_folder, fmus, destination):
    """Pack the runnable .ssp: ``system_folder``'s SystemStructure.ssd at the root, its resources/
    (parameter sets) and the built ``fmus`` under resources/. Returns the archive's path."""
    system_folder, destination = Path(system_folder), Path(destination)
    with zipfile.ZipFile(destination, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.write(system_folder / "SystemStructure.ssd", "SystemStructure.ssd")
        for resource in sorted((system_folder / "resources").iterdir()):
            archive.write(resource, f"resources/{resource.name}")
        for fmu in fmus:
            archive.write(fmu, f"resources/{Path(fmu).name}")
    return destination
