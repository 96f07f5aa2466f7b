"""The FMU pages' signal tables, from the variable tables (``python -m hypersonic_cosim.builder.signal_tables``).

Each FMU's variable table is the single source of its interface; the
documentation's tables (``docs/fmus/*-signals.md``, included in the FMU pages
by ``pymdownx.snippets``) are generated from it here, so a renamed variable,
a changed unit or start value cannot leave the documentation behind. The
files are committed; a test (tests/test_docs.py) regenerates them and
compares.
"""
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parents[2] / "docs" / "fmus"

#: the table's rows in this causality order (table order within one causality)
CAUSALITY_ORDER = ("input", "output", "parameter", "calculatedParameter", "local")


def _tables():
    """{file stem: (FMU file name, variable table)}, imported here: the tables' packages import numpy."""
    from hypersonic_cosim.builder.native_interface import TABLE as NATIVE
    from hypersonic_cosim.fmu_controller.description import winged_cone
    from hypersonic_cosim.fmu_controller.variables import controller_table
    from hypersonic_cosim.fmu_masses.variables import VARIABLES as MASSES
    from hypersonic_cosim.fmu_plant.variables import VARIABLES as PLANT
    from hypersonic_cosim.fmu_reference.variables import VARIABLES as REFERENCE
    return {
        "plant": ("HypersonicPlant.fmu", PLANT),
        "native-plant": ("HypersonicPlantNative.fmu", NATIVE),
        "controller": ("AdaptiveSlidingController.fmu", controller_table(winged_cone()).table),
        "reference": ("ReferenceGenerator.fmu", REFERENCE),
        "coupled-masses": ("CoupledMasses.fmu", MASSES),
    }


def _number(value):
    """A start value or bound with every digit (repr: the shortest that reads back the same double)."""
    if value is None:
        return ""
    return repr(float(value)) if isinstance(value, float) else str(value)


def _range(row):
    if row.min is None and row.max is None:
        return ""
    if row.max is None:
        return f">= {_number(row.min)}"
    if row.min is None:
        return f"<= {_number(row.max)}"
    return f"[{_number(row.min)}, {_number(row.max)}]"


def _cell(text):
    """Markdown table cell: a literal | would end the cell."""
    return text.replace("|", "\\|")


def signal_table(fmu, table):
    """The Markdown of one FMU's signal table (every variable of ``table``)."""
    order = {c: k for k, c in enumerate(CAUSALITY_ORDER)}
    rows = sorted(table, key=lambda v: order[v.causality])  # sorted() is stable: table order within a causality
    lines = [f"<!-- generated from the variable table by python -m {__spec__.name}: do not edit -->",
             f"Every variable of `{fmu}` ({len(rows)}), in the FMU's own units (radians for angles; `1`: "
             "dimensionless). Start: the value the FMU starts with (blank for outputs, which are computed); "
             "range: FMI's inclusive min/max.", "",
             "| name | causality | unit | start | range | description |",
             "|---|---|---|---|---|---|"]
    for v in rows:
        kind = "" if v.type == "Real" else f" ({v.type})"
        lines.append(f"| `{v.name}` | {v.causality}{kind} | {v.unit} | {_number(v.start)} | {_range(v)} | "
                     f"{_cell(v.description)} |")
    return "\n".join(lines) + "\n"


def generated_files():
    """{path: text} of every generated signal table."""
    return {DOCS / f"{stem}-signals.md": signal_table(fmu, table) for stem, (fmu, table) in _tables().items()}


def main():
    for path, text in generated_files().items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
