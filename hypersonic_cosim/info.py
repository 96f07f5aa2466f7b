"""``hypersonic-cosim info``: the components of a system (or one FMU) and their variables, as plain columns.

It answers "which component.variable names can I --set or record?": the system is read by the master's own
reader (:func:`hypersonic_cosim.master.ssd.read_system`, so a malformed one is refused as ``run`` refuses it)
and each FMU's modelDescription.xml by fmpy.
"""
import tempfile
from pathlib import Path, PurePosixPath

from .master.errors import SystemDescriptionError, one_line

COLUMNS = ("variable", "causality", "variability", "unit", "start", "description")
#: a system's columns: "bound" is the value its parameter sets give (what a run starts from, --set aside)
SYSTEM_COLUMNS = ("variable", "causality", "variability", "unit", "start", "bound", "description")


def model_description(path, label):
    """fmpy's ModelDescription of the FMU ``path``; an unreadable one is refused naming ``label``."""
    from fmpy import read_model_description
    try:
        return read_model_description(str(path), validate=False)
    except Exception as error:  # fmpy raises bare Exceptions (and zip and XML errors) for a damaged FMU
        raise SystemDescriptionError(f"{label}: not a readable FMU: {one_line(error)}") from None


def kind(description):
    """ "FMI 2.0 co-simulation" (and/or model exchange) of a ModelDescription."""
    kinds = [name for name, part in (("co-simulation", description.coSimulation),
                                     ("model exchange", description.modelExchange)) if part is not None]
    return f"FMI {description.fmiVersion} {' + '.join(kinds)}"


def _unit(variable):
    declared = variable.declaredType
    return variable.unit or (declared.unit if declared is not None else None) or ""


def variable_rows(description, prefix="", bound=None):
    """One row of :data:`COLUMNS` per variable, named ``prefix`` + its name; with ``bound`` ({name:
    ParameterValue} of a component), of :data:`SYSTEM_COLUMNS`."""
    rows = []
    for v in description.modelVariables:
        start = "" if v.start is None else str(v.start)
        row = [prefix + v.name, v.causality or "", v.variability or "", _unit(v), start]
        if bound is not None:
            value = bound.get(v.name)
            unit = getattr(value.unit, "name", value.unit) if value is not None else None  # an ssc:Unit, by name
            row.append("" if value is None else f"{value.value}{f' {unit}' if unit and unit != _unit(v) else ''}")
        rows.append((*row, v.description or ""))
    return rows


def columns(rows, header=None):
    """``rows`` as left-aligned text columns (the last column unpadded)."""
    rows = ([header] if header else []) + [tuple(map(str, r)) for r in rows]
    if not rows:
        return ""
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]) - 1)]
    return "\n".join("  ".join([c.ljust(w) for c, w in zip(r, widths)] + [r[-1]]).rstrip() for r in rows)


def describe(path):
    """The text ``info`` prints for the system or FMU at ``path``."""
    path = Path(path)
    if path.suffix.lower() == ".fmu":
        if not path.is_file():
            raise SystemDescriptionError(f"{path}: no such file")
        md = model_description(path, str(path))
        head = columns([(path.name, md.modelName, kind(md))], ("FMU", "model", "FMI kind"))
        return f"{head}\n\n{columns(variable_rows(md), COLUMNS)}"
    from .master.ssd import read_system
    system = read_system(path)
    components, variables = [], []
    with tempfile.TemporaryDirectory(prefix="hypersonic-cosim-info-") as folder:
        for name, component in system.components.items():
            where = f"{system.files.label}: component {name!r} ({component.source})"
            copy = system.files.copy_to(component.source, Path(folder) / f"{name}.fmu")
            md = model_description(copy, where)
            components.append((name, PurePosixPath(component.source).name, md.modelName, kind(md)))
            variables += variable_rows(md, f"{name}.", {p.name: p for p in component.parameters})
    head = columns(components, ("component", "FMU", "model", "FMI kind"))
    return f"system {system.name} ({system.files.label})\n\n{head}\n\n{columns(variables, SYSTEM_COLUMNS)}"
