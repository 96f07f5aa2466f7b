"""Everything that defines one plant run, and the simulation it starts.

:class:`PlantConfiguration` is the plant FMU's parameter record: the vehicle,
the trimmed flight condition the run starts from, the initial offsets from
that trim and the numerics. The FMU's variable table maps each parameter to
one of its fields, and its defaults are the FMU's start values.
"""
from dataclasses import dataclass, field

from .actuators import Actuators
from .errors import InvalidParameterError
from .fault import ElevatorFault
from .sensors import Sensors
from .simulation import DEFAULT_ALPHA_LIMIT, DEFAULT_MAX_SUBSTEP, PlantSimulation
from .trim import trim
from .vehicle import VehicleParameters

#: The seed's flight condition: Mach 15 at 110,000 ft.
NOMINAL_MACH, NOMINAL_ALTITUDE = 15.0, 110_000.0


@dataclass(frozen=True)
class PlantConfiguration:
    vehicle: VehicleParameters = field(default_factory=VehicleParameters)
    trim_mach: float = NOMINAL_MACH                #: [-]
    trim_altitude: float = NOMINAL_ALTITUDE        #: [ft]
    initial_offset: tuple = (0.0,) * 7             #: initial state minus trim, in the state's units
    alpha_limit: float = DEFAULT_ALPHA_LIMIT       #: [rad]
    max_substep: float = DEFAULT_MAX_SUBSTEP       #: [s]
    actuators: Actuators = field(default_factory=Actuators)
    sensors: Sensors = field(default_factory=Sensors)
    fault: ElevatorFault = field(default_factory=ElevatorFault)

    def start(self, time=0.0):
        """(the trim, the simulation at trim + offset from ``time`` [s] on); raises InvalidParameterError naming
        what is wrong. The trim is the nominal vehicle's, the fault's elevator too (:mod:`fmu_plant.fault`)."""
        point = trim(self.vehicle.check(), self.trim_mach, self.trim_altitude)
        throttle = point.inputs[0]
        if not self.actuators.check().throttle_min <= throttle <= self.actuators.throttle_max:
            raise InvalidParameterError(f"the trim's throttle command {throttle!r} is outside [throttle_min, "
                                        f"throttle_max] = [{self.actuators.throttle_min!r}, "
                                        f"{self.actuators.throttle_max!r}]")
        initial = [x + d for x, d in zip(point.state, self.initial_offset)]
        return point, PlantSimulation(self.vehicle, initial, self.alpha_limit, self.max_substep, self.actuators,
                                      point.inputs[1], self.sensors, self.fault, time)
