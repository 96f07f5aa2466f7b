"""Results written as they are made: one CSV row per communication point, line-buffered.

A run that fails keeps every row it wrote; the file is valid CSV at any moment.
"""
from pathlib import Path

import numpy as np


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


def read_results(path):
    """{column: array} of a results CSV written by :class:`ResultWriter`."""
    with Path(path).open() as handle:
        names = handle.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(names)}
