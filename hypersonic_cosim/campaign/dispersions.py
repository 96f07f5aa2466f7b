"""A dispersions file: which FMU variables a campaign draws, from which distribution, and why.

TOML, read with the standard library. One ``[[dispersion]]`` table per variable::

    [[dispersion]]
    variable = "plant.mass"          # component.variable, as --set takes it
    distribution = "normal"          # "uniform", "normal" (truncated), "choice" or "integers"
    mean = 9375.0                    # in the variable's unit
    std = 468.75
    truncate = 3.0                   # normal: drawn within mean +- truncate std (default 3)
    source = "..."                   # where the range comes from (shown in the summary)

``uniform`` takes ``low`` and ``high``; ``choice`` takes ``values`` (and optional
``weights``); ``integers`` takes whole numbers ``low`` and ``high`` and draws each of low ... high
(both included) alike: a noise seed per run. Reading checks every key and names the table at fault
(:class:`DispersionError`); the values are checked against the FMUs, like
``--set``, by :func:`hypersonic_cosim.campaign.engine.check_dispersions` before any run starts.
"""
import math
from dataclasses import dataclass

import numpy as np

from hypersonic_cosim.fmu_runtime.toml_file import read_toml

DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "choice": ("values",),
                 "integers": ("low", "high")}
OPTIONAL = {"uniform": (), "normal": ("truncate",), "choice": ("weights",), "integers": ()}


class DispersionError(ValueError):
    """A dispersions file is malformed; the message names the file and the table."""


@dataclass(frozen=True)
class Dispersion:
    variable: str               #: component.variable
    distribution: str
    parameters: tuple           #: ((name, value), ...) of the distribution, in the variable's unit
    source: str = ""

    def get(self, name, default=None):
        return dict(self.parameters).get(name, default)

    def extremes(self):
        """The values a draw can reach at most and at least (every value, for a choice)."""
        if self.distribution in ("uniform", "integers"):
            return [self.get("low"), self.get("high")]
        if self.distribution == "normal":
            reach = self.get("truncate", 3.0) * self.get("std")
            return [self.get("mean") - reach, self.get("mean") + reach]
        return list(self.get("values"))

    def draw(self, rng):
        """One value from ``rng`` (a numpy Generator)."""
        if self.distribution == "uniform":
            return float(rng.uniform(self.get("low"), self.get("high")))
        if self.distribution == "integers":
            return int(rng.integers(self.get("low"), self.get("high"), endpoint=True))
        if self.distribution == "normal":
            k = self.get("truncate", 3.0)
            while True:  # rejection: exact truncation, a few draws at most for k >= 1
                z = rng.standard_normal()
                if abs(z) <= k:
                    return float(self.get("mean") + self.get("std") * z)
        values, weights = self.get("values"), self.get("weights")
        p = None if weights is None else np.asarray(weights, float) / math.fsum(weights)
        return values[int(rng.choice(len(values), p=p))]


def _number(where, key, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise DispersionError(f"{where}: {key} = {value!r} must be a finite number")
    return value


def parse_dispersions(data, source="<dispersions>"):
    """The :class:`Dispersion` list of parsed TOML ``data``."""
    if set(data) - {"dispersion"}:
        raise DispersionError(f"{source}: unknown key {sorted(set(data) - {'dispersion'})[0]!r} "
                              f"(only [[dispersion]] tables)")
    tables = data.get("dispersion")
    if not isinstance(tables, list) or not tables:
        raise DispersionError(f"{source}: no [[dispersion]] tables")
    result, seen = [], set()
    for k, table in enumerate(tables, 1):
        where = f"{source}: dispersion {k}"
        variable = table.get("variable")
        if not isinstance(variable, str) or "." not in variable:
            raise DispersionError(f"{where}: variable = {variable!r} must be 'component.variable'")
        where = f"{source}: dispersion {k} ({variable})"
        if variable in seen:
            raise DispersionError(f"{where}: drawn twice")
        seen.add(variable)
        kind = table.get("distribution")
        if kind not in DISTRIBUTIONS:
            raise DispersionError(f"{where}: distribution = {kind!r} is not one of {', '.join(DISTRIBUTIONS)}")
        allowed = {"variable", "distribution", "source", *DISTRIBUTIONS[kind], *OPTIONAL[kind]}
        unknown = sorted(set(table) - allowed)
        if unknown:
            raise DispersionError(f"{where}: unknown key {unknown[0]!r} for a {kind} distribution "
                                  f"(allowed: {', '.join(sorted(allowed))})")
        missing = [key for key in DISTRIBUTIONS[kind] if key not in table]
        if missing:
            raise DispersionError(f"{where}: a {kind} distribution needs {missing[0]!r}")
        parameters = {key: table[key] for key in (*DISTRIBUTIONS[kind], *OPTIONAL[kind]) if key in table}
        if kind == "uniform":
            low, high = (_number(where, key, parameters[key]) for key in ("low", "high"))
            if not low < high:
                raise DispersionError(f"{where}: low = {low!r} must be below high = {high!r}")
        elif kind == "integers":
            low, high = (parameters[key] for key in ("low", "high"))
            for key, value in (("low", low), ("high", high)):
                if isinstance(value, bool) or not isinstance(value, int):
                    raise DispersionError(f"{where}: {key} = {value!r} must be a whole number")
            if not low <= high:
                raise DispersionError(f"{where}: low = {low!r} must be at most high = {high!r}")
        elif kind == "normal":
            _number(where, "mean", parameters["mean"])
            if not _number(where, "std", parameters["std"]) > 0:
                raise DispersionError(f"{where}: std = {parameters['std']!r} must be > 0")
            if not _number(where, "truncate", parameters.get("truncate", 3.0)) >= 1:
                raise DispersionError(f"{where}: truncate = {parameters['truncate']!r} must be >= 1 (sigmas)")
        else:
            values = parameters["values"]
            if not isinstance(values, list) or not values:
                raise DispersionError(f"{where}: values = {values!r} must be a non-empty array")
            for value in values:
                _number(where, "values[]", value)
            weights = parameters.get("weights")
            if weights is not None and (not isinstance(weights, list) or len(weights) != len(values)
                                        or not all(_number(where, "weights[]", w) >= 0 for w in weights)
                                        or not math.fsum(weights) > 0):
                raise DispersionError(f"{where}: weights = {weights!r} must be one number >= 0 per value, "
                                      f"not all 0")
            parameters = {key: tuple(value) for key, value in parameters.items()}
        text = table.get("source", "")
        if not isinstance(text, str):
            raise DispersionError(f"{where}: source = {text!r} must be a string")
        result.append(Dispersion(variable, kind, tuple(parameters.items()), text))
    return tuple(result)


def load_dispersions(path):
    """Read and check the dispersions file ``path``."""
    return parse_dispersions(read_toml(path, DispersionError), str(path))


def run_generator(seed, index):
    """The random generator of run ``index`` of a campaign seeded ``seed``: the ``index``-th child of
    ``SeedSequence(seed)`` (what ``SeedSequence(seed).spawn(n)[index]`` gives), so any run is drawn alone."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))


def draw(dispersions, seed, index):
    """{variable: value} of run ``index``: one draw per dispersion, in the file's order."""
    rng = run_generator(seed, index)
    return {d.variable: d.draw(rng) for d in dispersions}
