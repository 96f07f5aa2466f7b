"""Typed errors of the plant core; their messages quote the value and the limit."""


class PlantError(Exception):
    """Base class of the plant core's errors."""


class InvalidParameterError(PlantError, ValueError):
    """A vehicle or initial-condition parameter is out of its admissible range."""


class InvalidInputError(PlantError, ValueError):
    """An input is NaN or infinite."""


class EnvelopeError(PlantError):
    """The state has left the region where the model is valid."""
