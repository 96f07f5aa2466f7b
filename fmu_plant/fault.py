"""An elevator fault: the elevator's effectiveness c_e falls to a fraction of its value from a given time on.

The vehicle is trimmed before the fault, with the nominal c_e (a real vehicle is trimmed before the fault
happens), whatever the fault's time: a fault at the run's start leaves the vehicle trimmed for the healthy
elevator and out of trim from the first step. The simulation cuts its RK4 substeps at the fault's time, so the
fault acts exactly from then on whatever the host's communication step (:meth:`PlantSimulation.step`).
"""
import math
from dataclasses import dataclass, replace

from .errors import InvalidParameterError


@dataclass(frozen=True)
class ElevatorFault:
    """From ``time`` on, the elevator's pitching-moment slope c_e is ``factor`` times the vehicle's."""

    time: float = 0.0    #: when the fault starts acting [s], on the simulation's time
    factor: float = 1.0  #: factor on c_e from then on [-]: 1 no fault, 0.3 "down 70 %", 0 an elevator lost

    def check(self):
        """Raise :class:`InvalidParameterError` naming the first invalid field."""
        if not (math.isfinite(self.time) and self.time >= 0.0):
            raise InvalidParameterError(f"elevator_fault_time = {self.time!r} s must be finite and >= 0")
        if not (math.isfinite(self.factor) and 0.0 <= self.factor <= 1.0):
            raise InvalidParameterError(f"elevator_fault_factor = {self.factor!r} must be finite and in [0, 1]")
        return self

    def faulty(self, vehicle):
        """The vehicle with the fault's elevator: c_e times the factor (every other constant the vehicle's)."""
        return replace(vehicle, elevator_effectiveness=vehicle.elevator_effectiveness * self.factor)
