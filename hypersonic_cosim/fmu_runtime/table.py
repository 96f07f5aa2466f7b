"""The row of an FMU's variable table: everything the adapter and the model description need.

One table per FMU is the single source of its interface: the adapter
registers its variables, their start values and where each parameter goes in
the model core from it; the build step (``hypersonic_cosim.builder.model_description``)
writes units, ranges, start values and the model structure from it.
"""
from dataclasses import fields, is_dataclass, replace
from typing import NamedTuple

#: FMI variability by causality where a row does not set it (Real; Integer inputs and outputs are discrete)
DEFAULT_VARIABILITY = {"parameter": "fixed", "calculatedParameter": "fixed", "input": "continuous",
                       "output": "continuous"}


class Variable(NamedTuple):
    """One FMI variable.

    ``unit`` is a name in the grammar of :mod:`hypersonic_cosim.fmu_runtime.units` ("1": dimensionless);
    ``start`` is required for parameters and inputs; ``min``/``max`` are inclusive
    bounds or None; ``depends_on`` lists, for an output, the inputs it depends on
    within a step (empty: none); ``core`` says which field of the model core's
    parameter record a parameter sets: (field, None) for a scalar field,
    (field, k) for entry k of a tuple field, None for an adapter's own parameter.
    """

    name: str
    causality: str
    unit: str
    description: str
    start: object = None
    min: float | None = None
    max: float | None = None
    type: str = "Real"
    variability: str | None = None
    depends_on: tuple = ()
    core: tuple | None = None

    @property
    def fmi_variability(self):
        if self.variability is not None:
            return self.variability
        if self.type == "Integer" and self.causality in ("input", "output"):
            return "discrete"
        return DEFAULT_VARIABILITY[self.causality]


def rows(table, causality):
    """The rows of ``table`` with ``causality``, in table order."""
    return tuple(v for v in table if v.causality == causality)


def core_arguments(table, values):
    """Keyword arguments of the core's parameter record from FMU parameter ``values`` {name: value}.

    Tuple fields are assembled from their entries in index order.
    """
    scalars, entries = {}, {}
    for v in table:
        if v.core is None:
            continue
        field, index = v.core
        if index is None:
            scalars[field] = values[v.name]
        else:
            entries.setdefault(field, {})[index] = values[v.name]
    for field, by_index in entries.items():
        scalars[field] = tuple(by_index[k] for k in sorted(by_index))
    return scalars


def core_defaults(record, prefix=""):
    """{(field, index): value} of every value in a parameter record (a dataclass instance).

    A field holding another record contributes its own fields as ``field.subfield``.
    """
    defaults = {}
    for f in fields(record):
        value = getattr(record, f.name)
        if is_dataclass(value):
            defaults.update(core_defaults(value, f"{prefix}{f.name}."))
        elif isinstance(value, tuple):
            defaults.update({(prefix + f.name, k): item for k, item in enumerate(value)})
        else:
            defaults[(prefix + f.name, None)] = value
    return defaults


def build_record(record, arguments):
    """``record`` (a dataclass instance) with the fields ``arguments`` {field or field.subfield: value} replaced."""
    nested, own = {}, {}
    for name, value in arguments.items():
        head, _, rest = name.partition(".")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            own[name] = value
    for head, values in nested.items():
        own[head] = build_record(getattr(record, head), values)
    return replace(record, **own)


def unexposed(table, record, derived=()):
    """Core fields of ``record`` that no table row sets (``derived``: fields the adapter fills itself)."""
    exposed = {v.core for v in table if v.core is not None}
    return sorted(f"{field}[{index}]" if index is not None else field
                  for field, index in core_defaults(record) if (field, index) not in exposed and field not in derived)
