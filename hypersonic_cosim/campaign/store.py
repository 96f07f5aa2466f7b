"""A campaign's folder: its settings, the runs as they finish, and the consolidated tables.

    campaign.json          the settings that define the campaign (a resume must match them)
    parts/runs-NNNNN.parquet, parts/traces-NNNNN.parquet
                           the runs finished so far, written in batches as they come in
                           (each file written under a temporary name, then renamed: a part is
                           whole or absent, so an interrupted campaign keeps every finished batch)
    parts/set-aside/       what a resume found in parts/ and would not read: a damaged (cut)
                           part, a file the campaign did not write (another name, another
                           campaign's part, a copy), a traces part without its runs part.
                           Their runs run again; the summary names them
    runs.parquet           one row per run, by index: index, seed, the drawn values, the metrics,
                           passed, failure, crashed, seconds
    traces.parquet         the decimated traces: index, time, e_V, e_h, delta_e, beta_c

A part is read only when its name is one the campaign writes and its Parquet
metadata carries the digest of this campaign's settings (written with it), its
runs are this campaign's (its seed, indices in range, none stored twice).

Parquet (pyarrow): columnar, typed, compressed and read by pandas, polars,
DuckDB and Spark alike, which is what a campaign's rows are for.
"""
import hashlib
import json
import os
import re
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq


class CampaignMismatch(ValueError):
    """An existing campaign folder holds a campaign with other settings, or a campaign.json that cannot be read."""


#: the names of the parts the campaign writes
PART = re.compile(r"(runs|traces)-(\d{5,})\.parquet")
#: the Parquet metadata key holding the digest of the settings a part was written for
CAMPAIGN_KEY = b"hypersonic_cosim.campaign"
#: the settings every campaign.json holds, and their types
SETTINGS = {"system": str, "system_sha256": str, "dispersions": str, "runs": int, "seed": int,
            "algorithm": str, "trace_interval": float, "spec": str}


def _parsed(path, what):
    """campaign.json's object; one line naming ``what`` if it is cut, damaged or not an object."""
    try:
        settings = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CampaignMismatch(f"{what}: no campaign there (no {path.name})") from None
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise CampaignMismatch(f"{what}: {path} cannot be read ({error}): damaged or cut; remove the folder "
                               f"or use another") from None
    if not isinstance(settings, dict):
        raise CampaignMismatch(f"{what}: {path} is not a campaign's settings (not a JSON object)")
    return settings


def read_settings(folder, what):
    """The settings in ``folder``/campaign.json, every one present with its type; else one line naming ``what``
    (the option or folder)."""
    path = Path(folder) / "campaign.json"
    settings = _parsed(path, what)
    wrong = [key for key, kind in SETTINGS.items() if isinstance(settings.get(key), bool)
             or not isinstance(settings.get(key), (int, float) if kind is float else kind)]
    wrong += [key for key in ("stop_time", "step_size") if key not in settings or isinstance(settings[key], bool)
              or not isinstance(settings[key], (int, float, type(None)))]  # None: the SSD's
    if wrong:
        raise CampaignMismatch(f"{what}: {path} is not a campaign's settings ({', '.join(wrong)} missing or of "
                               f"another type)")
    return settings


def _digest(settings):
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest().encode()


class CampaignStore:
    def __init__(self, folder):
        self.folder = Path(folder)
        self.parts = self.folder / "parts"
        self._pending = []
        self._count = 0
        self._runs = []           #: the runs parts read (and written), in order
        self._traces = []         #: their traces parts
        self.set_aside = []       #: (name, reason) of each file moved to parts/set-aside/ by open()
        self._finished = set()

    # -- settings -----------------------------------------------------------
    def open(self, settings):
        """Create the folder, or check that the one there holds the same campaign; returns the finished indices.

        The parts a resume cannot use are set aside (:attr:`set_aside`), so their runs run again."""
        self.parts.mkdir(parents=True, exist_ok=True)
        path = self.folder / "campaign.json"
        if path.exists():
            existing = _parsed(path, f"--out {str(self.folder)!r}")  # a well-formed one is compared whole
            different = sorted(k for k in set(existing) | set(settings) if existing.get(k) != settings.get(k))
            if different:
                raise CampaignMismatch(f"{self.folder} holds a campaign with other settings ({', '.join(different)}):"
                                       f" use another --out, or remove it")
        else:
            _atomic_write(path, json.dumps(settings, indent=2, sort_keys=True).encode())
        self._settings = settings
        self._mark = _digest(settings)
        self._scan()
        return set(self._finished)

    def _scan(self):
        """The parts in parts/ this campaign wrote and can read; everything else set aside."""
        numbers = {}
        for path in sorted(p for p in self.parts.iterdir() if p.is_file() or p.is_symlink()):
            match = PART.fullmatch(path.name) if path.is_file() and not path.is_symlink() else None
            if match is None:
                self._put_aside(path, "not a part this campaign writes (its name, or a link)")
                continue
            numbers.setdefault(int(match[2]), {})[match[1]] = path
        self._count = max(numbers, default=-1) + 1
        for number in sorted(numbers):
            files = numbers[number]
            if "runs" not in files:  # its batch was cut before its runs part was written
                self._put_aside(files["traces"], "a traces part without its runs part")
                continue
            reason = self._unusable(files)
            if reason:
                for file in files.values():
                    self._put_aside(file, reason)
                continue
            self._runs.append(files["runs"])
            if "traces" in files:
                self._traces.append(files["traces"])

    def _unusable(self, files):
        """Why the part ``files`` {kind: path} cannot be read as this campaign's, or "" (its indices noted)."""
        indices = None
        for kind, path in sorted(files.items()):
            try:
                table = pq.read_table(path)
            except (OSError, pa.ArrowException) as error:
                return f"damaged ({' '.join(str(error).split())[:120]})"
            if (table.schema.metadata or {}).get(CAMPAIGN_KEY) != self._mark:
                return "not written by this campaign (no mark of its settings)"
            if kind == "runs":
                if "index" not in table.column_names or "seed" not in table.column_names:
                    return "not a runs part (no index or seed column)"
                indices = table.column("index").to_pylist()
                seeds = set(table.column("seed").to_pylist())
                if seeds != {self._settings["seed"]}:
                    return f"runs of another seed ({sorted(seeds, key=str)[:3]})"
                if any(i is None or not 0 <= i < self._settings["runs"] for i in indices):
                    return "run indices outside the campaign"
                if len(set(indices)) != len(indices) or self._finished & set(indices):
                    return "runs already stored in another part (a copy)"
        self._finished |= set(indices)
        return ""

    def _put_aside(self, path, reason):
        aside = self.parts / "set-aside"
        aside.mkdir(exist_ok=True)
        target, k = aside / path.name, 1
        while target.exists() or target.is_symlink():  # never over an earlier one
            target, k = aside / f"{path.name}.{k}", k + 1
        os.replace(path, target)
        self.set_aside.append((f"parts/{path.name}", reason))

    def finished(self):
        """The indices of the runs already stored."""
        return set(self._finished)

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
            path = self.parts / f"traces-{name}.parquet"
            _write_parquet(self._marked(pa.concat_tables(traces)), path)
        names = list(dict.fromkeys(key for row in rows for key in row))  # a failed run has no metrics: null
        table = pa.table({key: [row.get(key) for row in rows] for key in names})
        runs = self.parts / f"runs-{name}.parquet"
        _write_parquet(self._marked(table), runs)  # last: marks the part done
        self._runs.append(runs)
        if traces:
            self._traces.append(path)
        self._finished |= {row["index"] for row in rows}
        self._count += 1
        self._pending = []

    def _marked(self, table):
        return table.replace_schema_metadata({**(table.schema.metadata or {}), CAMPAIGN_KEY: self._mark})

    @property
    def pending(self):
        return len(self._pending)

    # -- the whole campaign ------------------------------------------------
    def consolidate(self):
        """runs.parquet and traces.parquet from the parts, sorted by run index; returns the runs table."""
        runs = pa.concat_tables([pq.read_table(f) for f in self._runs], promote_options="default")
        runs = runs.sort_by("index").replace_schema_metadata(None)
        _write_parquet(runs, self.folder / "runs.parquet")
        if self._traces:
            traces = pa.concat_tables([pq.read_table(f) for f in self._traces]).sort_by([("index", "ascending"),
                                                                                         ("time", "ascending")])
            _write_parquet(traces.replace_schema_metadata(None), self.folder / "traces.parquet")
        return runs


def _trace_table(index, trace):
    n = len(trace["time"])
    columns = {"index": pa.array(np.full(n, index, np.int32)), "time": pa.array(np.asarray(trace["time"], np.float32))}
    columns.update({k: pa.array(np.asarray(v, np.float32)) for k, v in trace.items() if k != "time"})
    return pa.table(columns)


def _write_parquet(table, path):
    temporary = path.with_name(path.name + ".partial")
    try:
        pq.write_table(table, temporary)
        os.replace(temporary, path)
    except BaseException:  # a full disk, an interruption: no partial file left for a resume to find
        temporary.unlink(missing_ok=True)
        raise


def _atomic_write(path, data):
    temporary = path.with_name(path.name + ".partial")
    try:
        temporary.write_bytes(data)
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
