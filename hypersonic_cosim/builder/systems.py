"""Build every FMU of the registry and pack the project's runnable .ssp systems (``python build_fmus.py``).

Each pythonfmu FMU is built by pythonfmu from its package's adapter (the controllers by the exporter, from
their descriptions) and ships the package with its step loop compiled beside the sources
(:mod:`hypersonic_cosim.builder.compiled`), its model description completed from the package's variable
table, and validated by fmpy; the build fails on any validation problem and on a model-core parameter the
table does not expose. The native plant (HypersonicPlantNative.fmu, Model Exchange and Co-Simulation) is a
source FMU compiled here with cmake and the C compiler (:mod:`hypersonic_cosim.builder.native_fmu`). What is
built comes from :data:`hypersonic_cosim.registry.PACKAGES`; how the FMUs are wired, from the SSP folders
(:data:`SYSTEMS`); the systems of native FMUs are generated from them (:data:`NATIVE_SYSTEMS`).
"""
import tempfile
import time
from pathlib import Path

from ..fmu_runtime.table import unexposed
from ..registry import PACKAGES
from .compiled import compiled_package
from .export import export_controller
from .native_controller import NATIVE_CONTROLLERS
from .native_fmu import NATIVE_BUILDS
from .native_system import NATIVE, native_ssd
from .package import build_fmu, check_exposed, pack_system

#: the project's SSP folders (SystemStructure.ssd, resources/), in a checkout: ssp/ beside the packages
SSP = Path(__file__).resolve().parents[2] / "ssp"
#: (the SSP folder, the FMUs packed with it, the folder of its parameter sets if not its own resources/)
SYSTEMS = (("HypersonicLoop", ("HypersonicPlant", "ReferenceGenerator", "AdaptiveSlidingController"), None),
           ("CoupledMasses", ("CoupledMasses", "ReferenceGenerator", "MassesController"), None))
#: (a system of native FMUs, the SSP folder of SYSTEMS it is generated from, the native FMUs that replace their
#: pythonfmu twins in it); a system whose native FMUs are not all built is skipped, with a log line
NATIVE_SYSTEMS = (("HypersonicLoopNative", "HypersonicLoop", ("HypersonicPlantNative",)),
                  ("HypersonicLoopAllNative", "HypersonicLoop",
                   ("HypersonicPlantNative", "ReferenceGeneratorNative", "AdaptiveSlidingControllerNative")))


def _log(message, log):
    if log:
        log(message)


def build_package(record, out, log=print):
    """Build every FMU of the FMU package ``record`` into ``out``; returns {file name: path}."""
    built = {}
    started = time.perf_counter()
    for fmu in record.fmus:
        _log(f"building {fmu.model_name}.fmu (pythonfmu, step loop compiled) ...", log)
        variables = record.load(fmu.variables)
        check_exposed(f"{fmu.model_name}.fmu", unexposed(variables, record.load(fmu.parameters)()))
        body = f"from {record.name}.{fmu.adapter} import {fmu.model_name}  # noqa: E402"
        built[f"{fmu.model_name}.fmu"] = build_fmu(fmu.model_name, record.name, body, [compiled_package(record)],
                                                   variables, out)
    for description in record.descriptions:
        _log(f"exporting the controller of {description} ...", log)
        path = export_controller(record.folder() / "descriptions" / description, out)
        built[path.name] = path
    for model_name in record.native_fmus:
        _log(f"building {model_name}.fmu (C sources, compiled for this platform) ...", log)
        path = {**NATIVE_BUILDS, **NATIVE_CONTROLLERS}[model_name](out)
        built[path.name] = path
    for path in built.values():
        _log(f"built {path} (fmpy validate: no problems; {time.perf_counter() - started:.0f} s so far)", log)
    return built


def build(out, packages=PACKAGES, ssp=SSP, log=print):
    """Build every FMU of ``packages``, the .ssp of :data:`SYSTEMS` and of :data:`NATIVE_SYSTEMS` into ``out``;
    returns {file name: path}."""
    built = {}
    for record in packages:
        built.update(build_package(record, out, log))
    for folder, names, resources in SYSTEMS:
        fmus = [built[f"{name}.fmu"] for name in names]
        system = pack_system(ssp / folder, fmus, Path(out) / f"{folder}.ssp",
                             ssp / resources / "resources" if resources else None)
        _log(f"packed {system}", log)
    for name, source, natives in NATIVE_SYSTEMS:
        system = pack_native_system(name, source, natives, built, out, ssp)
        _log(f"packed {system}" if system else f"skipped {name}.ssp: not every one of {', '.join(natives)} is built",
             log)
    return built


def pack_native_system(name, source, natives, built, out, ssp=SSP):
    """Pack ``<out>/<name>.ssp``: the system ``source`` of :data:`SYSTEMS` with the native FMUs ``natives`` in
    their twins' places (:func:`hypersonic_cosim.builder.native_system.native_ssd`), its parameter sets, the
    FMUs from ``built`` {file name: path}; None (nothing packed) if a native FMU is not in ``built``."""
    if any(f"{model}.fmu" not in built for model in natives):
        return None
    _, names, resources = next(system for system in SYSTEMS if system[0] == source)
    fmus = [built[f"{n}{NATIVE}.fmu" if f"{n}{NATIVE}" in natives else f"{n}.fmu"] for n in names]
    with tempfile.TemporaryDirectory(prefix="native_system_") as work:
        folder = Path(work) / name
        folder.mkdir()
        (folder / "SystemStructure.ssd").write_bytes(native_ssd(ssp / source / "SystemStructure.ssd", name, natives))
        return pack_system(folder, fmus, Path(out) / f"{name}.ssp", ssp / (resources or source) / "resources")
