"""Export a reference FMU from a reference description (the ``export-reference`` command's work).

The variable table is :func:`~hypersonic_cosim.builder.reference_description.reference_table` of the description,
the values its channels (:mod:`hypersonic_cosim.fmu_reference.signals`). The pythonfmu FMU's script embeds both as
Python source (the core's records and the table's rows), so the FMU needs no parser and its model description and
adapter cannot disagree; it ships the description beside it (``resources/<model_name>.toml``). The native source
FMU (the default) is ``fmu_reference_native/signals`` with the header :func:`generate` writes: the same table by
value reference and every coefficient of the channels' terms as the Python core computed it, so that the C core
only evaluates them (equal to the Python core's outputs). Both go through the same build steps as every FMU of
the project (:func:`~hypersonic_cosim.builder.package.build_fmu`,
:func:`~hypersonic_cosim.builder.native_fmu.build_source_fmu`).
"""
import builtins
import keyword
import shutil
import tempfile
import uuid
from pathlib import Path

from hypersonic_cosim.fmu_reference.signals import Sine

from ..registry import package
from .compiled import compiled_package
from .controller_c import c_real
from .native_fmu import build_source_fmu, native_model_description
from .native_interface import table_header
from .package import build_fmu
from .reference_description import ReferenceDescriptionError, load_reference, reference_table

#: the native reference's C sources: the core, the model file (the header is generated per description)
SOURCES = package("fmu_reference_native").folder() / "signals"
SOURCE_FILES = ("signals_core.c", "signals_fmi2.c")
HEADER = "signals_description.h"
#: the C core rounds as the Python core only without fused multiply-adds (signals_core.c)
COMPILER_OPTIONS = ("-ffp-contract=off",)
#: the pythonfmu FMU's default experiment's stop time, the native one's too [s]
STOP_TIME = 60.0

#: the rest of the pythonfmu script (see hypersonic_cosim.builder.package.SCRIPT)
_BODY = '''# The channels as the core's records and the outputs as the table's rows, embedded as Python source
# (no parser in the FMU), their names from the adapter (fmu_reference.adapter says why). pythonfmu runs this
# source again at every instance: the class made at the first import is bound again, not remade.
from fmu_reference.adapter import Channel, FilteredInput, Sine, Variable, described_reference  # noqa: E402

{name} = globals().get("{name}") or described_reference("{name}", {text!r}, (
{table}
), (
{channels}
))'''
#: the names the script binds (package.SCRIPT and _BODY above): a model_name among them would rebind one
_SCRIPT_NAMES = ("hold_script_globals", "sys", "described_reference", "Variable", "Channel", "FilteredInput", "Sine",
                 "globals", "fmu_reference")


def _check_model_name(description):
    """The model name binds the pythonfmu FMU's class in its script: not a keyword, not a name the script uses."""
    name = description.model_name
    if keyword.iskeyword(name) or keyword.issoftkeyword(name) or name in _SCRIPT_NAMES or name in dir(builtins):
        raise ReferenceDescriptionError(f"{description.source}: model_name: {name!r} is a keyword or a name the "
                                        f"FMU's generated script uses (it names the FMU's class): choose another")


def guid(description, table):
    """The native FMU's GUID: a name-based UUID of its interface and its values (fixed at export)."""
    signals = tuple(c.signal for c in description.channels)
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"hypersonic-cosim:{description.model_name}:{table!r}:{signals!r}"))


def _array(name, values):
    return f"static const double {name}[{len(values)}] = {{{', '.join(c_real(v) for v in values)}}};"


def _term(k, term, arrays):
    """The initializer of signals_term ``k`` (its coefficient arrays appended to ``arrays``)."""
    if isinstance(term, Sine):
        arrays.append(_array(f"TERM_{k}_SINE", term.terms))
        return (f"    {{.kind = SIGNALS_SINE, .time = {c_real(term.start)}, .omega = {c_real(term.omega)}, "
                f".phase = {c_real(term.phase)}, .sine_terms = TERM_{k}_SINE}},")
    fields = [f".kind = SIGNALS_FILTERED, .time = {c_real(term.time)}, .omega = {c_real(term.omega)}",
              f".scale = {c_real(term.scale)}, .lag = {c_real(term.lag)}, .degree = {term.degree}",
              f".order = {term.order}, .count = {len(term.polynomials)}, .series = TERM_{k}_SERIES"]
    arrays.append(_array(f"TERM_{k}_SERIES", term.series))
    if term.ramp_series:
        arrays.append(_array(f"TERM_{k}_RAMP", term.ramp_series))
        fields.append(f".ramp_series = TERM_{k}_RAMP")
    if term.polynomials:
        arrays.append(_array(f"TERM_{k}_POLYNOMIALS", [c for p in term.polynomials for c in p]))
        fields.append(f".polynomials = TERM_{k}_POLYNOMIALS")
    return "    {" + ", ".join(fields) + "},"


def generate(description):
    """signals_description.h for ``description``: the variables (by value reference, the pythonfmu FMU's), the
    channels and their terms with every coefficient, and each output's channel and derivative."""
    table = reference_table(description)
    arrays, terms, channels, channel_of, derivative_of = [], [], [], [], []
    count = 0  # the terms so far
    for k, channel in enumerate(description.channels):
        signal = channel.signal
        terms.append(f"    /* {channel.name} */")
        channels.append(f"    {{{c_real(signal.offset)}, {signal.derivatives}, {len(signal.terms)}, "
                        f"SIGNALS_TERMS + {count}}},  /* {channel.name} */")
        terms += [_term(count + j, term, arrays) for j, term in enumerate(signal.terms)]
        count += len(signal.terms)
        channel_of += [k] * (signal.derivatives + 1)
        derivative_of += range(signal.derivatives + 1)
    tail = ["/* the terms' coefficients, as fmu_reference.signals computed them */", *arrays, "",
            f"#define SIGNALS_CHANNEL_COUNT {len(channels)}",
            f"static const signals_term SIGNALS_TERMS[{count}] = {{", *terms, "};",
            "/* per channel: its offset [unit of y], its highest derivative, its terms */",
            "static const signals_channel SIGNALS_CHANNELS[SIGNALS_CHANNEL_COUNT] = {", *channels, "};",
            "/* by value reference: the output's channel and which derivative of it it is */",
            f"static const int SIGNALS_CHANNEL_OF[SIGNALS_VARIABLES] = {{{', '.join(map(str, channel_of))}}};",
            f"static const int SIGNALS_DERIVATIVE_OF[SIGNALS_VARIABLES] = {{{', '.join(map(str, derivative_of))}}};"]
    return table_header("SIGNALS", description.model_name, guid(description, table), table,
                        Path(description.source).name.replace("*/", "* /"), ("signals_core.h",), (), tail,
                        "hypersonic_cosim.builder.reference_export")


def model_description(description):
    """The native reference FMU's modelDescription.xml (bytes)."""
    table = reference_table(description)
    text = (f"{description.description}; native: the C core on the generic FMI 2.0 layer, equal to the pythonfmu "
            f"export (Co-Simulation)")
    return native_model_description(description.model_name, guid(description, table), text, table, SOURCE_FILES,
                                    False, STOP_TIME)


def _script(description, table):
    """The pythonfmu script's body: the class of the description, its table and channels embedded."""
    return _BODY.format(name=description.model_name, text=description.description,
                        table="\n".join(f"    {row!r}," for row in table),
                        channels="\n".join(f"    {c.signal!r}," for c in description.channels))


def export_reference(description_path, destination, native=True):
    """Build ``<destination>/<model_name>.fmu`` from the description file; returns its path. ``native``: the
    native source FMU (C, compiled for this platform and win64), else the pythonfmu FMU; the same variables and
    value references, the same values."""
    description = load_reference(description_path)
    name = description.model_name
    if native:
        return build_source_fmu(destination, name, model_description(description), [SOURCES], SOURCE_FILES,
                                COMPILER_OPTIONS, {HEADER: generate(description)})
    _check_model_name(description)
    table = reference_table(description)
    with tempfile.TemporaryDirectory(prefix="export_") as work:
        shipped = Path(work) / f"{name}.toml"  # the description as written, for the reader of the FMU
        shutil.copyfile(description_path, shipped)
        return build_fmu(name, "fmu_reference", _script(description, table),
                         [compiled_package("fmu_reference"), shipped], table, destination)
