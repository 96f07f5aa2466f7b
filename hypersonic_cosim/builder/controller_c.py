"""The native controller's description header, generated from a controller description (TOML).

``python -m hypersonic_cosim.builder.controller_c DESCRIPTION OUT_DIR`` writes ``OUT_DIR/controller_description.h``
for the C core (``fmu_controller_native/sources/controller_core.c``): the sizes (m, r_i, the networks'
dimension and default grids), and the FMU's variables exactly as the pythonfmu controller has them
(:func:`hypersonic_cosim.fmu_controller.variables.controller_table`, value reference = position in the table, as
pythonfmu assigns them, so the two FMUs are interchangeable): names, units, causalities, start values, ranges;
where the core's grouped inputs and its outputs sit by value reference; and ``ctrl_parameters_from``, which
fills the core's :c:type:`ctrl_parameters` from the parameters' values, each field from the parameter the
table maps to it (the fields the table does not expose, r_i and the differentiators' extra order, are the
description's constants; a command transform the description does not give is NULL). Generated per description
and not committed (tests/test_controller_native_core.py writes it into a temporary folder; so will the exporter's
native option).
"""
import argparse
import math
import sys
import uuid
from dataclasses import fields
from pathlib import Path

from hypersonic_cosim.fmu_controller.description import DescriptionError, load_description
from hypersonic_cosim.fmu_controller.parameters import ControllerParameters
from hypersonic_cosim.fmu_controller.variables import controller_table

HEADER = "controller_description.h"
#: ControllerParameters' fields the C core takes as int (the others are double)
INTEGER_FIELDS = {"relative_degrees", "f_nodes", "mu_nodes", "centre_at_start", "centre_reference",
                  "hysteresis_initial", "measurement", "differentiator_extra_order", "protected_input",
                  "protected_output"}
#: fields no FMU parameter sets: fixed when the FMU is exported (the interface's shape depends on them)
FIXED_FIELDS = ("relative_degrees", "differentiator_extra_order", "protected_input", "protected_output")
#: fields fixed (at their record's value, 0: none) where the description has no protection to expose them for
PROTECTION_FIELDS = ("protection_limit", "protection_gain", "protection_lead")
_CAUSALITY = {"parameter": "CTRL_PARAMETER", "input": "CTRL_INPUT", "output": "CTRL_OUTPUT"}


def c_name(name):
    """A C identifier for a variable name (``f_nodes[1]`` -> ``f_nodes_1``)."""
    return name.replace("[", "_").replace("]", "")


def c_string(text):
    """``text`` as a C string literal (non-ASCII as UTF-8 octal escapes)."""
    out = []
    for byte in text.encode():
        char = chr(byte)
        if char in '"\\':
            out.append("\\" + char)
        elif 32 <= byte < 127:
            out.append(char)
        else:
            out.append(f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def c_real(value):
    """A double literal that reads back to ``value`` (NAN: none)."""
    if value is None:
        return "NAN"
    value = float(value)
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(value)


def guid(description, table):
    """A name-based UUID of the interface: it changes whenever the table does."""
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"hypersonic-cosim:{description.model_name}Native:{table!r}"))


def _core_outputs(description):
    """The output names in the order ``ctrl_outputs`` writes them."""
    names = [o.name for o in description.outputs]
    return ([c.name for c in description.commands] + [f"e_{n}" for n in names] + [f"S_{n}" for n in names]
            + ["S_norm"] + [f"v_{n}" for n in names] + [f"f_a_{n}" for n in names]
            + ["mu_a", "mu_c", "sgn_h", "rho", "u_bar", "limited"])


def generate(description):
    """The header's text for ``description`` (a ControllerDescription)."""
    layout = controller_table(description)
    table = layout.table
    vr = {v.name: k for k, v in enumerate(table)}
    m, dimension = len(description.outputs), len(description.network_inputs)
    outputs = [v.name for v in table if v.causality == "output"]
    if outputs != _core_outputs(description):
        raise AssertionError(f"the table's outputs {outputs} are not in the order the C core writes them")
    first = vr[outputs[0]]
    if [vr[n] for n in outputs] != list(range(first, first + len(outputs))):
        raise AssertionError("the table's outputs are not contiguous")
    record = description.parameters()
    sized = {f.name: len(getattr(record, f.name)) for f in fields(ControllerParameters)
             if isinstance(getattr(record, f.name), tuple)}
    exposed = {v.core[0] for v in table if v.core is not None}
    # an empty tuple (a command transform not given) has no parameter: the core gets NULL for it
    missing = [f.name for f in fields(ControllerParameters)
               if f.name not in exposed and f.name not in FIXED_FIELDS + PROTECTION_FIELDS and sized.get(f.name) != 0]
    if missing:
        raise AssertionError(f"ControllerParameters fields {missing} are neither FMU parameters nor fixed: "
                             f"map them in {__name__}")

    def integers(values):
        return "{" + ", ".join(str(int(x)) for x in values) + "}"

    storage = [f"    {'int' if name in INTEGER_FIELDS else 'double'} {name}[{size}];"
               for name, size in sized.items() if size]
    assignments = []
    for v in table:
        if v.causality != "parameter" or v.core is None:
            continue
        field, index = v.core
        cast = "(int)" if field in INTEGER_FIELDS else ""
        target = f"s->{field}[{index}]" if index is not None else f"p->{field}"
        assignments.append(f"    {target} = {cast}values[VR_{c_name(v.name)}];")
    pointers = [f"    p->{name} = {'s->' + name if size else 'NULL'};" for name, size in sized.items()]
    fixed = [f"    s->relative_degrees[{k}] = {r};" for k, r in enumerate(record.relative_degrees)]
    fixed.append(f"    p->differentiator_extra_order = {int(record.differentiator_extra_order)};")
    fixed += [f"    p->{name} = {int(getattr(record, name))};" for name in ("protected_input", "protected_output")]
    fixed += [f"    p->{name} = {c_real(getattr(record, name))};" for name in PROTECTION_FIELDS if name not in exposed]
    position_vr = [vr[name] if name else -1 for name in layout.positions]
    lines = [
        f"/* Generated by python -m hypersonic_cosim.builder.controller_c from {Path(description.source).name}: "
        "do not edit. */",
        "#ifndef CONTROLLER_DESCRIPTION_H", "#define CONTROLLER_DESCRIPTION_H", "",
        "#include <math.h>", "#include <stddef.h>", '#include "controller_core.h"', "",
        f"#define CTRL_MODEL_IDENTIFIER {c_string(description.model_name)}",
        f"#define CTRL_DESCRIPTION {c_string(description.description)}",
        f'#define CTRL_GUID "{{{guid(description, table)}}}"', "",
        "/* sizes: m outputs (and commands), their relative degrees, the networks' inputs and default grids */",
        f"#define CTRL_OUTPUTS {m}", f"#define CTRL_NETWORK_INPUTS {dimension}",
        f"#define CTRL_MEASURED_SIZE {sum(record.relative_degrees)}",
        f"#define CTRL_REFERENCE_SIZE {sum(r + 1 for r in record.relative_degrees)}",
        f"#define CTRL_F_SIZE {math.prod(record.f_nodes)}  /* with the default f_nodes */",
        f"#define CTRL_MU_SIZE {math.prod(record.mu_nodes)}  /* with the default mu_nodes */",
        f"static const int CTRL_RELATIVE_DEGREES[CTRL_OUTPUTS] = {integers(record.relative_degrees)};",
        f"static const int CTRL_F_NODES[CTRL_NETWORK_INPUTS] = {integers(record.f_nodes)};",
        f"static const int CTRL_MU_NODES[CTRL_NETWORK_INPUTS] = {integers(record.mu_nodes)};", "",
        f"#define CTRL_VARIABLES {len(table)}",
        "/* value references: the table's order, as the pythonfmu controller's */",
        *(f"#define VR_{c_name(v.name)} {k}" for k, v in enumerate(table)), "",
        f"#define CTRL_FIRST_OUTPUT {first}  /* the outputs, contiguous, in the order ctrl_outputs writes */",
        f"#define CTRL_OUTPUT_COUNT {len(outputs)}", "",
        "typedef enum { CTRL_PARAMETER, CTRL_INPUT, CTRL_OUTPUT } ctrl_causality;", "",
        "static const char *const CTRL_NAMES[CTRL_VARIABLES] = {", *(f"    {c_string(v.name)}," for v in table), "};",
        "static const char *const CTRL_UNITS[CTRL_VARIABLES] = {", *(f"    {c_string(v.unit)}," for v in table), "};",
        "static const ctrl_causality CTRL_CAUSALITY[CTRL_VARIABLES] = {",
        *(f"    {_CAUSALITY[v.causality]}," for v in table), "};",
        "/* 1: an Integer variable (its value kept as a double), 0: a Real */",
        "static const int CTRL_INTEGER[CTRL_VARIABLES] = {", *(f"    {int(v.type == 'Integer')}," for v in table),
        "};",
        "/* start values, ranges (NAN: none) */",
        "static const double CTRL_START[CTRL_VARIABLES] = {", *(f"    {c_real(v.start)}," for v in table), "};",
        "static const double CTRL_MIN[CTRL_VARIABLES] = {", *(f"    {c_real(v.min)}," for v in table), "};",
        "static const double CTRL_MAX[CTRL_VARIABLES] = {", *(f"    {c_real(v.max)}," for v in table), "};", "",
        "/* the core's grouped inputs by value reference: per output y_i .. y_i^(r_i - 1), y_d,i .. y_d,i^(r_i);",
        " * the network inputs; per command the input of the actuator's position (-1: none) */",
        "static const int CTRL_MEASURED_VR[CTRL_MEASURED_SIZE] = "
        + integers(vr[n] for names in layout.measured for n in names) + ";",
        "static const int CTRL_REFERENCE_VR[CTRL_REFERENCE_SIZE] = "
        + integers(vr[n] for names in layout.references for n in names) + ";",
        f"static const int CTRL_NETWORK_VR[CTRL_NETWORK_INPUTS] = {integers(vr[n] for n in layout.network)};",
        f"static const int CTRL_POSITION_VR[CTRL_OUTPUTS] = {integers(position_vr)};", "",
        "/* the arrays ctrl_parameters points into */",
        "typedef struct {", *storage, "} ctrl_parameter_storage;", "",
        "/* the core's parameters from the variables' values (by value reference); inline: no warning where unused */",
        "static inline void ctrl_parameters_from(const double *values, ctrl_parameter_storage *s, "
        "ctrl_parameters *p) {",
        f"    p->outputs = {m};", f"    p->dimension = {dimension};",
        *fixed, *assignments, *pointers, "}", "", "#endif", ""]
    return "\n".join(lines)


def write(description, folder):
    """Write the header for ``description`` into ``folder``; returns its path."""
    target = Path(folder) / HEADER
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(generate(description))
    return target


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("description", type=Path, help="a controller description (TOML)")
    parser.add_argument("out", type=Path, help="the folder to write controller_description.h into")
    args = parser.parse_args(argv)
    try:
        description = load_description(args.description)
    except (DescriptionError, OSError) as error:
        sys.stderr.write(f"error: {error}\n")
        return 2
    sys.stdout.write(f"wrote {write(description, args.out)}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
