"""Results written as they are made: one CSV row per communication point, line-buffered.

A run that fails keeps every row it wrote; the file is valid CSV at any moment.
"""
from pathlib import Path


class ResultWriter:
    """``time`` then one column per recorded variable (``component.variable``)."""

    def __init__(self, path, columns):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = self.path.open("w", buffering=1, newline="")  # line-buffered: each row reaches the disk
        self._file.write(",".join(["time", *columns]) + "\n")
        self.rows = 0

    def write(self, time, values):
        """One row; ``values`` a sequence of floats (numpy arrays: pass ``.tolist()``)."""
        self._file.write(repr(float(time)) + "," + ",".join(map(repr, values)) + "\n")
        self.rows += 1

    def close(self):
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
