"""Export a controller FMU from a controller description (the ``export-controller`` command's work).

The FMU's pythonfmu script makes the class from the description embedded in
it (and shipped beside it, ``resources/<model_name>.toml``); the variable table is
:func:`hypersonic_cosim.fmu_controller.variables.controller_table` of the description, so the
model description and the adapter cannot disagree. The FMU goes through the
same build step as every other FMU of the project (:func:`hypersonic_cosim.builder.package.build_fmu`).
"""
import shutil
import tempfile
from pathlib import Path

from hypersonic_cosim.fmu_controller.description import DescriptionError, load_description
from hypersonic_cosim.fmu_controller.errors import InvalidParameterError
from hypersonic_cosim.fmu_controller.variables import controller_table
from hypersonic_cosim.fmu_runtime.table import unexposed

from .compiled import compiled_package
from .package import build_fmu, check_exposed
from .units import CATALOGUE, lookup

#: the rest of the exported controller's pythonfmu script (see hypersonic_cosim.builder.package.SCRIPT)
_BODY = '''# The description is embedded: pythonfmu keeps this module in sys.modules across instances, and the folder an
# earlier instance was unpacked into (this module's __file__) may be gone when the next one starts. pythonfmu
# runs this source again at every instance: the class made at the first import is bound again, not remade.
import tomllib  # noqa: E402

from fmu_controller.adapter import controller_slave  # noqa: E402
from fmu_controller.description import parse_description  # noqa: E402

DESCRIPTION = {text!r}
{name} = globals().get("{name}") or controller_slave(parse_description(tomllib.loads(DESCRIPTION), "{name}.toml"))'''


def _check_units(description):
    """Every unit the description names is one the build can define (the catalogue's, or a derivative of one)."""
    groups = (("outputs", description.outputs), ("commands", description.commands),
              ("network_inputs", description.network_inputs))
    for key, entries in groups:
        for k, entry in enumerate(entries, 1):
            try:
                lookup(entry.unit)
            except KeyError:
                raise DescriptionError(f"{description.source}: {key}[{k}].unit: {entry.unit!r} is not a unit the "
                                       f"build knows ({', '.join(CATALOGUE)}, or one of them per second^N)") from None


def export_controller(description_path, destination):
    """Build ``<destination>/<model_name>.fmu`` from the description file; returns its path."""
    description = load_description(description_path)
    try:  # the theorem's conditions on the constants, before anything is built
        description.parameters().check()
    except InvalidParameterError as error:
        raise InvalidParameterError(f"{description_path}: [design]: {error}") from None
    _check_units(description)
    layout = controller_table(description)
    name = description.model_name
    # fixed by the description: the outputs' relative degrees and the differentiators' order (it sets L's unit)
    fixed = ("relative_degrees", "differentiator_extra_order")
    check_exposed(f"{name}.fmu", unexposed(layout.table, description.parameters(), derived=fixed))
    text = Path(description_path).read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory(prefix="export_") as work:
        shipped = Path(work) / f"{name}.toml"  # for the FMU's reader: resources/<model_name>.toml
        shutil.copyfile(description_path, shipped)
        return build_fmu(name, "fmu_controller", _BODY.format(name=name, text=text),
                         [compiled_package("fmu_controller"), shipped], layout.table, destination)
