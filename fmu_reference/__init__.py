"""Reference commands with exact derivatives, for controllers that track y_d up to y_d^(r).

Plain Python core (no FMI import); the FMU adapter arrives with the SSP system.
"""
