"""Typed errors of the controller core; their messages quote the value and the limit."""


class ControllerError(Exception):
    """Base class of the controller core's errors."""


class InvalidParameterError(ControllerError, ValueError):
    """A design constant violates its admissible range or a theorem condition."""


class InvalidInputError(ControllerError, ValueError):
    """A measurement or reference input is NaN or infinite."""
