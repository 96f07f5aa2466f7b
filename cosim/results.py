"""Results: which signals are recorded, and where the rows go as they are made.

A result is a table with ``time`` [s] and one float64 column per recorded
signal, named ``component.variable``. Every recorder takes ``record(times,
rows)``, a block of rows at a time (``times`` 1-D, ``rows`` 2-D, one row per
time: arrays the caller reuses, so a recorder copies what it keeps). It goes
to any of:

* memory (:class:`MemoryRecorder`): the structured numpy array that
  :func:`cosim.simulate_ssp` returns, as fmpy's ``simulate_fmu`` does;
* an Apache Arrow IPC stream (``.arrows``, the command line's default):
  the exact float64 bits, 8 bytes a value, written in batches of 1,000 rows.
  A stream is valid up to its last complete batch, so a run that fails or is
  killed keeps what it had written; one that fails with an error also writes
  its last partial batch. Readable by pyarrow, pandas, polars, R and Julia;
* CSV (``.csv``): the FMI cross-check layout that fmpy's ``read_csv`` reads,
  each value with repr's shortest round-trip digits (exact), written as each
  block is handed over, flushed every 64 KiB and at the end (a killed run
  loses its last block, up to 1,000 rows, and what the buffer held).
  Formatting costs about 27 us a row of 47 values, against 0.8 us for the
  Arrow stream (the paper scenario's rows, in blocks of 1,000).

:func:`read_results` reads either back as a structured array.
"""
import fnmatch
from pathlib import Path

import numpy as np

from .errors import SystemDescriptionError

FORMATS = {".arrows": "arrow", ".csv": "csv"}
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


def result_dtype(names):
    return np.dtype([("time", np.float64)] + [(name, np.float64) for name in names])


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
    """``time`` then one column per signal, one line per row, exact digits."""

    def __init__(self, path, names):
        self.path = Path(path)
        self._file = self.path.open("w", buffering=1 << 16, newline="")
        self._file.write(",".join(["time", *names]) + "\n")
        self._format = ",".join(["%r"] * (1 + len(names))) + "\n"
        self.rows = 0

    def record(self, times, rows):
        form = self._format
        self._file.write("".join(form % (t, *row) for t, row in zip(times.tolist(), rows.tolist())))
        self.rows += len(times)

    def close(self):
        self._file.close()


class ArrowStreamWriter:
    """Record batches of ``batch_rows`` rows to an Arrow IPC stream."""

    def __init__(self, path, names, batch_rows=BLOCK_ROWS):
        import pyarrow as pa
        self._pa = pa
        self.path = Path(path)
        self._schema = pa.schema([(name, pa.float64()) for name in ("time", *names)])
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
            columns = [pa.array(self._times[:k])] + [pa.array(signal[:k]) for signal in self._block]
            self._writer.write_batch(pa.record_batch(columns, schema=self._schema))
            self._sink.flush()
            self._rows = 0

    def close(self):
        try:
            self._flush()
            self._writer.close()
        finally:
            self._sink.close()


def open_writer(path, names, format=None):
    """A writer for ``path``: ``format`` "arrow" or "csv", or None to take it from the suffix."""
    path = Path(path)
    if format is None:
        format = FORMATS.get(path.suffix.lower())
        if format is None:
            raise SystemDescriptionError(f"output file {str(path)!r}: unknown format (give a .arrows or .csv "
                                         f"name, or the format)")
    writers = {"arrow": ArrowStreamWriter, "csv": CsvWriter}
    if format not in writers:
        raise SystemDescriptionError(f"output format {format!r} is not one of {sorted(writers)}")
    return writers[format](path, names)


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


def _read_csv(path):
    with Path(path).open() as handle:
        names = [name.strip('"') for name in handle.readline().rstrip("\n").split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return np.ascontiguousarray(data).view(result_dtype(names[1:])).reshape(-1)


def read_results(path):
    """The structured array (``time``, then ``component.variable`` columns) of a results file."""
    path = Path(path)
    format = FORMATS.get(path.suffix.lower())
    if format is None:
        raise ValueError(f"{path}: not a .arrows or .csv results file")
    return _read_arrow(path) if format == "arrow" else _read_csv(path)
