"""The master's errors. Both carry a message that names what is at fault."""


def one_line(text):
    """``text`` with its line breaks folded: a message is one line (lxml's and pythonfmu's may hold several)."""
    return "; ".join(part.strip() for part in str(text).splitlines() if part.strip())


class SystemDescriptionError(ValueError):
    """The SSP system is malformed or inconsistent with its FMUs; nothing was run.

    The message starts with the file and line of the element at fault where
    there is one: ``SystemStructure.ssd:42: Connection plant.V -> controller.Vx: ...``.
    """


class CoSimulationError(RuntimeError):
    """An FMU failed during the run (error, discard or fatal status); the rows up to it are kept."""

    def __init__(self, message, time=None, component=None):
        super().__init__(message)
        self.time = time
        self.component = component
