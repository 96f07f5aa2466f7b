"""Results: which signals are recorded, and where the rows go as they are made.

A result is a table with ``time`` [s] and one float64 column per recorded
signal, named ``component.variable``. Each signal is described by a
:class:`Signal`: its FMU variable's unit, description and causality (the
master hands them to the writer from the model descriptions). Every recorder
takes ``record(times, rows)``, a block of rows at a time (``times`` 1-D,
``rows`` 2-D, one row per time: arrays the caller reuses, so a recorder copies
what it keeps). It goes to any of:

* memory (:class:`MemoryRecorder`): the structured numpy array that
  :func:`hypersonic_cosim.master.simulate_ssp` returns, as fmpy's ``simulate_fmu`` does;
* an Apache Arrow IPC stream (``.arrows``, the command line's default):
  the exact float64 bits, 8 bytes a value, written in batches of 1,000 rows,
  each field carrying metadata ``unit``, ``description`` and ``causality``.
  A stream is valid up to its last complete batch, so a run that fails or is
  killed keeps what it had written; one that fails with an error also writes
  its last partial batch. Readable by pyarrow, pandas, polars, R and Julia;
* CSV (``.csv``): the FMI cross-check layout that fmpy's ``read_csv`` reads
  (one header line of names, no units),
  each value with repr's shortest round-trip digits (exact), each block
  written as it is handed over, in one write of whole rows: a write cut
  short (a full disk, a file-size limit) is truncated back to the last whole
  row before its error is raised, so the file always ends on a whole row.
  Formatting costs about 27 us a row of 47 values, against 0.8 us for the
  Arrow stream (the paper scenario's rows, in blocks of 1,000);
* CSV with units (``.units.csv``): the same rows under four header lines,
  the names, the units, the causalities and the descriptions (time's are
  ``time``, ``s``, ``independent``, ...); ``pandas.read_csv(path, header=[0, 1, 2, 3])``
  reads it.

:func:`read_results` reads any of them back as a structured array,
:func:`read_signals` the :class:`Signal` of each column (units "" where the
file holds none: a plain CSV, an Arrow stream written before units were).
A CSV cut in a row (by another program, a copy cut short) is read up to its
last whole row, with a :class:`CutResultsWarning` naming how many.

Every writer creates its file anew (an existing one is removed first, so a
hard link elsewhere is untouched) and refuses a symbolic link at its path
(:func:`check_results_path`, which the command line calls before any FMU loads).
"""
import csv
import fnmatch
import io
import os
import stat
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import formats
from .errors import SystemDescriptionError

#: rows a recorder is handed at a time by a run (and the Arrow stream's batch)
BLOCK_ROWS = 1000


def select_signals(signals, patterns):
    """Indices into ``signals`` of the names matching any of ``patterns`` (fnmatch), in ``signals`` order.

    ``patterns`` None selects every signal; a pattern that matches nothing is refused.
    """
    if patterns is None:
        return list(range(len(signals)))
    if isinstance(patterns, str):
        patterns = [patterns]
    chosen = set()
    for pattern in patterns:
        matched = {i for i, name in enumerate(signals) if fnmatch.fnmatchcase(name, pattern)}
        if not matched:
            raise SystemDescriptionError(f"outputs: {pattern!r} matches no output of the system "
                                         f"(outputs are named component.variable)")
        chosen |= matched
    return sorted(chosen)


class Signal(NamedTuple):
    """What a recorded column is: the unit of its values ("" where none is known), its description and its FMI
    causality (output, input, parameter, ...), as its FMU's model description declares them."""

    unit: str = ""
    description: str = ""
    causality: str = ""


#: the ``time`` column's, in every format
TIME = Signal("s", "Communication point (simulation time)", "independent")
#: the header lines of a CSV with units, in order: the names, then these fields of each column's Signal
_UNIT_CSV_ROWS = ("unit", "causality", "description")


def describe(variable):
    """The :class:`Signal` of an FMU variable (fmpy's ScalarVariable): its unit, else its declared type's."""
    declared = variable.declaredType
    unit = variable.unit or (declared.unit if declared is not None else None) or ""
    return Signal(unit, variable.description or "", variable.causality or "")


def _described(names, signals):
    """The Signal of ``time`` and of each of ``names``, from ``signals`` {name: Signal or (unit, description,
    causality)}; a name it lacks (or None for all) has an empty one."""
    signals = signals or {}
    return [TIME] + [Signal(*signals.get(name, ())) for name in names]


def result_dtype(names):
    return np.dtype([("time", np.float64)] + [(name, np.float64) for name in names])


class CutResultsWarning(UserWarning):
    """A results file ends in a partial row: it was read up to its last whole row."""


def check_results_path(path, label=None):
    """Refuse (:class:`SystemDescriptionError`, naming ``label``, default the path) a results path a writer
    must not write: a symbolic link (it would write the file it points to), something that is not a regular
    file, a read-only file."""
    path = Path(path)
    label = label or f"{path}:"
    if path.is_symlink():
        raise SystemDescriptionError(f"{label} is a symbolic link: results are not written through a link "
                                     f"(remove it, or choose another --out)")
    if path.exists() and not path.is_file():
        raise SystemDescriptionError(f"{label} is not a file; the results cannot be written")
    if path.exists() and (not os.access(path, os.W_OK) or not path.stat().st_mode & 0o222):
        raise SystemDescriptionError(f"{label} is read-only: remove it or make it writable to replace it")


def _create(path):
    """The file descriptor of ``path`` created anew for writing: checked, the old file removed, then created
    exclusively without following a link (one made meanwhile is refused by the OS)."""
    check_results_path(path)
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass
    return os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | getattr(os, "O_CLOEXEC", 0),
                   stat.S_IRUSR | stat.S_IWUSR | stat.S_IRGRP | stat.S_IWGRP | stat.S_IROTH | stat.S_IWOTH)


class MemoryRecorder:
    """Rows into a preallocated array of ``capacity`` rows; :meth:`result` is the structured array."""

    def __init__(self, names, capacity):
        self.names = tuple(names)
        self._data = np.empty((capacity, 1 + len(self.names)))
        self._rows = 0

    def record(self, times, rows):
        k, end = self._rows, self._rows + len(times)
        self._data[k:end, 0] = times
        self._data[k:end, 1:] = rows
        self._rows = end

    def result(self):
        return self._data[:self._rows].copy().view(result_dtype(self.names)).reshape(-1)

    def close(self):
        pass


class CsvWriter:
    """``time`` then one column per signal, one line per row, exact digits; a header line of names only
    (``signals`` is taken and not written: the FMI cross-check layout has no place for units)."""

    def __init__(self, path, names, signals=None):
        self.path = Path(path)
        self._fd = _create(self.path)
        self._size = 0  #: bytes written up to the last whole line
        self._format = ",".join(["%r"] * (1 + len(names))) + "\n"
        self.rows = 0
        self._write(self._header(names, signals))

    def record(self, times, rows):
        form = self._format
        self._write("".join(form % (t, *row) for t, row in zip(times.tolist(), rows.tolist())))
        self.rows += len(times)

    def _write(self, text):
        """Whole lines, or none: a write cut short is truncated back to the last whole line, then raised."""
        data = text.encode()
        rest = memoryview(data)
        try:
            while rest:
                rest = rest[os.write(self._fd, rest):]
        except OSError:
            os.ftruncate(self._fd, self._size)
            raise
        self._size += len(data)

    def close(self):
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)

    @staticmethod
    def _header(names, signals):
        return ",".join(["time", *names]) + "\n"


class UnitCsvWriter(CsvWriter):
    """A :class:`CsvWriter` whose header is four lines: the names, then each column's unit, causality and
    description (CSV-quoted where they need it, line breaks in a description made spaces)."""

    @staticmethod
    def _header(names, signals):
        described = _described(names, signals)
        text = io.StringIO()
        lines = csv.writer(text, lineterminator="\n")
        lines.writerow(["time", *names])
        for field in _UNIT_CSV_ROWS:
            lines.writerow([" ".join(getattr(signal, field).splitlines()) for signal in described])
        return text.getvalue()


class ArrowStreamWriter:
    """Record batches of ``batch_rows`` rows to an Arrow IPC stream; each field's metadata holds the
    ``unit``, ``description`` and ``causality`` of its :class:`Signal` (from ``signals``)."""

    def __init__(self, path, names, batch_rows=BLOCK_ROWS, signals=None):
        import pyarrow as pa
        self._pa = pa
        self.path = Path(path)
        self._schema = pa.schema([pa.field(name, pa.float64(), metadata={key.encode(): value.encode() for key, value
                                                                         in signal._asdict().items()})
                                  for name, signal in zip(("time", *names), _described(names, signals))])
        os.close(_create(self.path))  # created anew, never through a link; then opened by Arrow
        self._sink = pa.OSFile(str(self.path), "wb")
        self._writer = pa.ipc.new_stream(self._sink, self._schema)
        self._times = np.empty(batch_rows)
        self._block = np.empty((len(names), batch_rows))  # a row per signal: each column of the batch contiguous
        self._rows = 0      # in the block
        self.rows = 0       # in all

    def record(self, times, rows):
        done = 0
        while done < len(times):  # into the batch, a whole batch written as soon as it is full
            k = self._rows
            take = min(len(times) - done, len(self._times) - k)
            self._times[k:k + take] = times[done:done + take]
            self._block[:, k:k + take] = rows[done:done + take].T
            self._rows = k + take
            done += take
            if self._rows == len(self._times):
                self._flush()
        self.rows += len(times)

    def _flush(self):
        if self._rows:
            k, pa = self._rows, self._pa
            # each column wraps its contiguous float64 slice as is (pa.array would first import numpy.ma to
            # look for a mask: 18 ms of a one-step run); the batch is written before the slices are reused
            columns = [pa.Array.from_buffers(pa.float64(), k, [None, pa.py_buffer(values[:k])])
                       for values in (self._times, *self._block)]
            self._writer.write_batch(pa.record_batch(columns, schema=self._schema))
            self._sink.flush()
            self._rows = 0

    def close(self):
        try:
            self._flush()
            self._writer.close()
        finally:
            self._sink.close()


def open_writer(path, names, format=None, signals=None):
    """A writer for ``path``: ``format`` a name of :data:`~hypersonic_cosim.master.formats.FORMATS`, or None to
    take it from the suffix; ``signals`` {name: :class:`Signal` or (unit, description, causality)} describes
    the columns, written where the format holds it (a name it lacks is written with an empty one)."""
    path = Path(path)
    try:
        record = formats.of_path(path) if format is None else formats.named(format)
    except ValueError as error:
        raise SystemDescriptionError(f"output file {str(path)!r}: {error}") from None
    return globals()[record.writer](path, names, signals=signals)


def _read_arrow(path):
    import pyarrow as pa
    batches = []
    with pa.OSFile(str(path), "rb") as source:
        reader = pa.ipc.open_stream(source)
        schema = reader.schema
        while True:  # batch by batch: a stream cut short (a killed run) is read up to its last whole batch
            try:
                batches.append(reader.read_next_batch())
            except StopIteration:
                break
            except pa.ArrowInvalid:
                break
    table = pa.Table.from_batches(batches, schema=schema)
    result = np.empty(table.num_rows, dtype=result_dtype(schema.names[1:]))
    for name, column in zip(schema.names, table.columns):
        result[name] = column.to_numpy()
    return result


def _signals_arrow(path):
    import pyarrow as pa
    with pa.OSFile(str(path), "rb") as source:
        schema = pa.ipc.open_stream(source).schema
    signals = {}
    for field in schema:
        metadata = {key.decode(): value.decode() for key, value in (field.metadata or {}).items()}
        signals[field.name] = Signal(*(metadata.get(key, "") for key in Signal._fields))
    if not any(signals["time"]):  # a stream written before the fields carried metadata
        signals["time"] = TIME
    return signals


def _csv_header(path, lines):
    """The first ``lines`` lines of a CSV file, split into cells."""
    with Path(path).open(newline="") as handle:
        reader = csv.reader(handle)
        rows = [next(reader, None) for _ in range(lines)]
    if rows[-1] is None:
        raise ValueError(f"fewer than the {lines} header line(s) of its format")
    return rows


def _table(path, names, skip):
    """The rows after ``skip`` header lines, up to the last whole line (a file cut in a row: a warning)."""
    text = Path(path).read_bytes()
    end = text.rfind(b"\n") + 1
    if end < len(text):  # the last line has no line end: a cut, not a row
        whole = max(0, text.count(b"\n") - skip)
        warnings.warn(CutResultsWarning(f"{path}: cut in a row: read up to its last whole row ({whole} rows; "
                                        f"the {len(text) - end} bytes after it left out)"), stacklevel=3)
    data = np.loadtxt(io.StringIO(text[:end].decode()), delimiter=",", skiprows=skip, ndmin=2)
    if data.size == 0:
        data = np.empty((0, len(names)))
    return np.ascontiguousarray(data).view(result_dtype(names[1:])).reshape(-1)


def _read_csv(path):
    return _table(path, _csv_header(path, 1)[0], 1)


def _signals_csv(path):
    names = _csv_header(path, 1)[0]
    return {"time": TIME, **{name: Signal() for name in names[1:]}}


def _unit_csv_header(path):
    rows = _csv_header(path, 1 + len(_UNIT_CSV_ROWS))
    if rows[1][:1] != [TIME.unit] or any(len(row) != len(rows[0]) for row in rows):
        raise ValueError(f"not a CSV with units: its second line is not the units (time's {TIME.unit!r}, "
                         f"one per column)")
    return rows


def _read_unit_csv(path):
    return _table(path, _unit_csv_header(path)[0], 1 + len(_UNIT_CSV_ROWS))


def _signals_unit_csv(path):
    names, *fields = _unit_csv_header(path)
    return {name: Signal(**dict(zip(_UNIT_CSV_ROWS, cells))) for name, *cells in zip(names, *fields)}


def read_results(path):
    """The structured array (``time``, then ``component.variable`` columns) of a results file."""
    path = Path(path)
    return globals()[formats.of_path(path).reader](path)


def read_signals(path):
    """{name: :class:`Signal`} of every column of a results file, ``time`` first: unit, description and
    causality where the file holds them, "" where it does not (a plain CSV; time is in s in every format)."""
    path = Path(path)
    return globals()[formats.of_path(path).signals](path)
