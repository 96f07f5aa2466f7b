"""The ``hypersonic-cosim`` executable's entry: a Ctrl-C is noted from its first line, before the command line's
modules are imported (a KeyboardInterrupt there would be a traceback, or an ImportError inside a C
extension's import); :func:`hypersonic_cosim.cli.console` then takes the note over."""
import signal

_NOTED = []
signal.signal(signal.SIGINT, lambda signum, frame: _NOTED.append(signum))


def console():
    from .cli import console as command_line
    # Python's own handler again: the command line installs its own and, where a command wants Python's
    # KeyboardInterrupt back (a campaign), restores the one it found
    signal.signal(signal.SIGINT, signal.default_int_handler)
    command_line(interrupted=bool(_NOTED))
