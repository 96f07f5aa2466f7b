"""A campaign's folder: its settings, the runs as they finish, and the consolidated tables.

    campaign.json          the settings that define the campaign (a resume must match them)
    parts/runs-NNNNN.parquet, parts/traces-NNNNN.parquet
                           the runs finished so far, written in batches as they come in
                           (each file written under a temporary name, then renamed: a part is
                           whole or absent, so an interrupted campaign keeps every finished batch)
    runs.parquet           one row per run, by index: index, seed, the drawn values, the metrics,
                           passed, failure, crashed, seconds
    traces.parquet         the decimated traces: index, time, e_V, e_h, delta_e, beta_c

Parquet (pyarrow): columnar, typed, compressed and read by pandas, polars,
DuckDB and Spark alike, which is what a campaign's rows are for.
"""
import json
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq


class CampaignMismatch(ValueError):
    """An existing campaign folder holds a campaign with other settings."""


class CampaignStore:
    def __init__(self, folder):
        self.folder = Path(folder)
        self.parts = self.folder / "parts"
        self._pending = []
        self._count = 0

    # -- settings -----------------------------------------------------------
    def open(self, settings):
        """Create the folder, or check that the one there holds the same campaign; returns the finished indices."""
        self.parts.mkdir(parents=True, exist_ok=True)
        path = self.folder / "campaign.json"
        if path.exists():
            existing = json.loads(path.read_text())
            different = sorted(k for k in set(existing) | set(settings) if existing.get(k) != settings.get(k))
            if different:
                raise CampaignMismatch(f"{self.folder} holds a campaign with other settings ({', '.join(different)}):"
                                       f" use another --out, or remove it")
        else:
            _atomic_write(path, json.dumps(settings, indent=2, sort_keys=True).encode())
        self._count = len(list(self.parts.glob("runs-*.parquet")))
        return self.finished()

    def settings(self):
        return json.loads((self.folder / "campaign.json").read_text())

    def finished(self):
        """The indices of the runs already stored."""
        return {i for f in sorted(self.parts.glob("runs-*.parquet"))
                for i in pq.read_table(f, columns=["index"]).column("index").to_pylist()}

    # -- rows as they come in --------------------------------------------------
    def add(self, row, trace):
        self._pending.append((row, trace))

    def flush(self):
        """Write the pending runs as one part (runs and traces)."""
        if not self._pending:
            return
        rows = [row for row, _ in self._pending]
        name = f"{self._count:05d}"
        traces = [_trace_table(row["index"], trace) for row, trace in self._pending if trace]
        if traces:
            _write_parquet(pa.concat_tables(traces), self.parts / f"traces-{name}.parquet")
        names = list(dict.fromkeys(key for row in rows for key in row))  # a failed run has no metrics: null
        table = pa.table({key: [row.get(key) for row in rows] for key in names})
        _write_parquet(table, self.parts / f"runs-{name}.parquet")  # last: marks the part done
        self._count += 1
        self._pending = []

    @property
    def pending(self):
        return len(self._pending)

    # -- the whole campaign ------------------------------------------------
    def consolidate(self):
        """runs.parquet and traces.parquet from the parts, sorted by run index; returns the runs table."""
        runs = pa.concat_tables([pq.read_table(f) for f in sorted(self.parts.glob("runs-*.parquet"))],
                                promote_options="default")
        runs = runs.sort_by("index")
        _write_parquet(runs, self.folder / "runs.parquet")
        trace_files = sorted(self.parts.glob("traces-*.parquet"))
        if trace_files:
            traces = pa.concat_tables([pq.read_table(f) for f in trace_files]).sort_by([("index", "ascending"),
                                                                                         ("time", "ascending")])
            _write_parquet(traces, self.folder / "traces.parquet")
        return runs


def _trace_table(index, trace):
    n = len(trace["time"])
    columns = {"index": pa.array(np.full(n, index, np.int32)), "time": pa.array(np.asarray(trace["time"], np.float32))}
    columns.update({k: pa.array(np.asarray(v, np.float32)) for k, v in trace.items() if k != "time"})
    return pa.table(columns)


def _write_parquet(table, path):
    temporary = path.with_name(path.name + ".partial")
    pq.write_table(table, temporary)
    os.replace(temporary, path)


def _atomic_write(path, data):
    temporary = path.with_name(path.name + ".partial")
    temporary.write_bytes(data)
    os.replace(temporary, path)
