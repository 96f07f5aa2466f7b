"""The results formats, one record each: the command line's choices, the suffixes, the writers and readers.

Pure data (no numpy, no pyarrow): the command line builds its options from it without importing them.
:mod:`hypersonic_cosim.master.results` holds the writers and readers these records name.
"""
from pathlib import Path
from typing import NamedTuple


class ResultFormat(NamedTuple):
    name: str     #: the ``--format`` value
    suffix: str   #: the results file's suffix
    label: str    #: what the format is, for help texts and messages
    writer: str   #: the recorder class in hypersonic_cosim.master.results
    reader: str   #: the reading function in hypersonic_cosim.master.results
    signals: str  #: the function in hypersonic_cosim.master.results reading the signals' units and descriptions
    value_bytes: int  #: what a value takes in the file at most (8 bytes of float64; CSV: repr's digits and a comma)


FORMATS = (
    ResultFormat("arrow", ".arrows", "Arrow IPC stream with units and descriptions (default)", "ArrowStreamWriter",
                 "_read_arrow", "_signals_arrow", 8),
    ResultFormat("csv", ".csv", "CSV, the FMI cross-check layout (names only)", "CsvWriter", "_read_csv",
                 "_signals_csv", 25),
    ResultFormat("csv-units", ".units.csv", "CSV with rows of units, causalities and descriptions under the names",
                 "UnitCsvWriter", "_read_unit_csv", "_signals_unit_csv", 25),
)
DEFAULT = FORMATS[0]


def named(name):
    """The format called ``name``; raises ValueError naming the formats."""
    for record in FORMATS:
        if record.name == name:
            return record
    raise ValueError(f"output format {name!r} is not one of {', '.join(f.name for f in FORMATS)}")


def of_path(path):
    """The format of a file by its suffix (case-insensitive; the longest that fits: ``.units.csv`` before
    ``.csv``); raises ValueError naming the suffixes."""
    name = Path(path).name.lower()
    fitting = [record for record in FORMATS if name.endswith(record.suffix)]
    if fitting:
        return max(fitting, key=lambda record: len(record.suffix))
    raise ValueError(f"{path}: not a results file ({' or '.join(f.suffix for f in FORMATS)})")
