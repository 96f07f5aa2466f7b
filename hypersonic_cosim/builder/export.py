"""Export a controller FMU from a controller description (the ``export-controller`` command's work).

The FMU's pythonfmu script makes the class from the description embedded in
it (and shipped beside it, ``resources/<model_name>.toml``); the variable table is
:func:`hypersonic_cosim.fmu_controller.variables.controller_table` of the description, so the
model description and the adapter cannot disagree. The FMU goes through the
same build step as every other FMU of the project (:func:`hypersonic_cosim.builder.package.build_fmu`).
"""
import ast
import builtins
import keyword
import shutil
import tempfile
from pathlib import Path

from hypersonic_cosim.fmu_controller.description import DescriptionError, load_description
from hypersonic_cosim.fmu_controller.errors import InvalidParameterError
from hypersonic_cosim.fmu_controller.variables import controller_table
from hypersonic_cosim.fmu_runtime.table import unexposed
from hypersonic_cosim.fmu_runtime.toml_file import read_toml

from .compiled import compiled_package
from .controller_c import FIXED_FIELDS, PROTECTION_FIELDS
from .native_controller import build_native_controller
from .package import build_fmu, check_exposed

#: the rest of the exported controller's pythonfmu script (see hypersonic_cosim.builder.package.SCRIPT)
_BODY = '''# The description is embedded, parsed (a Python literal: no TOML reader at instantiation): pythonfmu
# keeps this module in sys.modules across instances, and the folder an earlier instance was unpacked into (this module's
# __file__) may be gone when the next one starts. pythonfmu runs this source again at every instance: the
# class made at the first import is bound again, not remade.
from fmu_controller.adapter import controller_slave  # noqa: E402
from fmu_controller.description import parse_description  # noqa: E402

DESCRIPTION = {data!r}
{name} = globals().get("{name}") or controller_slave(parse_description(DESCRIPTION, "{name}.toml"))'''


#: the names the FMU's script binds (package.SCRIPT and _BODY above): a model_name among them would rebind one
_SCRIPT_NAMES = ("hold_script_globals", "sys", "controller_slave", "parse_description", "DESCRIPTION", "globals",
                 "fmu_controller")


def _check_model_name(description):
    """The model name binds the FMU's class in its script: not a keyword, not a name the script uses."""
    name = description.model_name
    if keyword.iskeyword(name) or keyword.issoftkeyword(name):
        raise DescriptionError(f"{description.source}: model_name: {name!r} is a Python keyword (it names the "
                               f"FMU's class)")
    if name in _SCRIPT_NAMES or name in dir(builtins):
        raise DescriptionError(f"{description.source}: model_name: {name!r} is a name the FMU's generated script "
                               f"uses (it names the FMU's class): choose another")


def _check_clashes(description, table):
    """Every variable name of the FMU once: a name of the description (an output, command, position or network
    input) that is also one the table generates (q1_d, e_q1, k_pd, limited, ...) is refused, naming its key."""
    given = [(f"outputs[{k}].name", o.name) for k, o in enumerate(description.outputs, 1)]
    given += [(f"commands[{k}].name", c.name) for k, c in enumerate(description.commands, 1)]
    given += [(f"commands[{k}].position", c.position) for k, c in enumerate(description.commands, 1) if c.position]
    given += [(f"network_inputs[{k}].name", n.name) for k, n in enumerate(description.network_inputs, 1)]
    seen = {}
    for variable in table:
        if variable.name in seen:
            first = seen[variable.name]
            key = " and ".join(key for key, name in given if name == variable.name) or "the generated names"
            raise DescriptionError(f"{description.source}: {key}: {variable.name!r} clashes with a variable the "
                                   f"controller FMU has already ({first.causality} {first.name}: "
                                   f"{first.description}): choose another name")
        seen[variable.name] = variable


def export_controller(description_path, destination, native=False):
    """Build ``<destination>/<model_name>.fmu`` from the description file; returns its path. ``native``: the
    native source FMU (:mod:`hypersonic_cosim.builder.native_controller`, the same variables and value
    references), else the pythonfmu FMU."""
    description = load_description(description_path)
    try:  # the theorem's conditions on the constants, before anything is built
        description.parameters().check()
    except InvalidParameterError as error:
        raise InvalidParameterError(f"{description_path}: [design]: {error}") from None
    if not native:  # the name binds the class of the pythonfmu script (the native FMU has none)
        _check_model_name(description)
    layout = controller_table(description)
    _check_clashes(description, layout.table)
    name = description.model_name
    # fixed by the description: the outputs' relative degrees, the differentiators' order (it sets L's unit), the
    # protected input and output (they set the protection's units), and without a protection its constants (0)
    check_exposed(f"{name}.fmu", unexposed(layout.table, description.parameters(),
                                           derived=FIXED_FIELDS + PROTECTION_FIELDS))
    if native:
        return build_native_controller(description, destination)
    data = read_toml(description_path, DescriptionError)
    try:  # what the script embeds must read back as the description
        literal = ast.literal_eval(repr(data)) == data
    except (ValueError, SyntaxError):  # nan, inf, a date: no literal
        literal = False
    if not literal:
        raise DescriptionError(f"{description_path}: holds a value the FMU cannot embed (nan, inf or a date)")
    with tempfile.TemporaryDirectory(prefix="export_") as work:
        shipped = Path(work) / f"{name}.toml"  # the description as written, for the reader of the FMU
        shutil.copyfile(description_path, shipped)
        return build_fmu(name, "fmu_controller", _BODY.format(name=name, data=data),
                         [compiled_package("fmu_controller"), shipped], layout.table, destination, description.units)
